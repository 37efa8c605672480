"""A person's learned duration model (planner_service/domain/duration_model.py): the conjugate
update, the Student-t predictive, and how a learned model books a person's tasks."""

from __future__ import annotations

import math
import random
from statistics import NormalDist

import pytest

from planner_service.domain.duration_model import (
    DurationModel,
    NormalInverseGamma,
    Observation,
    StudentT,
    prior_from_timing,
)
from planner_service.domain.durations import estimate_task
from planner_service.domain.world import HumanTiming, default_world


@pytest.mark.parametrize(("p", "df", "expected"), [(0.9, 10, 1.372184), (0.95, 5, 2.015048), (0.975, 2, 4.302653),
                                                   (0.1, 8, -1.396815), (0.5, 3, 0.0)])
def test_student_t_quantiles_match_the_tables(p, df, expected):
    assert StudentT(df, 0.0, 1.0).quantile(p) == pytest.approx(expected, abs=1e-5)


def test_student_t_quantile_inverts_its_cdf():
    t = StudentT(7.0, 0.3, 0.2)
    for p in (0.01, 0.3, 0.9, 0.999):
        assert t.cdf(t.quantile(p)) == pytest.approx(p, abs=1e-9)


def test_one_batch_update_equals_one_at_a_time():
    prior = NormalInverseGamma(0.1, 2.0, 3.0, 0.5)
    xs = [0.2, -0.1, 0.4, 0.35, 0.0]
    stepwise = prior
    for x in xs:
        stepwise = stepwise.updated([x])
    batch = prior.updated(xs)
    for a, b in zip(batch.to_json().values(), stepwise.to_json().values(), strict=True):
        assert a == pytest.approx(b)


def test_prior_centres_on_the_world_models_mean():
    prior = prior_from_timing(HumanTiming())
    # E[exp(x)] = exp(mu + sigma^2 / 2) = 1 at the prior's expected variance
    assert math.exp(prior.mu + prior.expected_variance / 2) == pytest.approx(1.0)


def test_posterior_moves_to_a_slow_persons_pace_and_their_quantile():
    rng = random.Random(3)
    true_pace, true_sigma = 1.4, 0.12
    world_mean_s = 3.5
    observations = [Observation(world_mean_s * true_pace * math.exp(rng.gauss(0, true_sigma)), world_mean_s)
                    for _ in range(60)]
    model = DurationModel.from_timing(HumanTiming(), observations)
    assert model.pace() == pytest.approx(true_pace, rel=0.05)
    truth = true_pace * math.exp(true_sigma * NormalDist().inv_cdf(0.9))
    assert model.booked_factor() == pytest.approx(truth, rel=0.05)
    # it moved from where the prior was, monotonically in the evidence
    few = DurationModel.from_timing(HumanTiming(), observations[:3])
    assert 1.0 < few.pace() < model.pace() + 0.1


def test_unusable_observations_are_dropped():
    model = DurationModel.from_timing(HumanTiming(), [Observation(0.0, 3.0), Observation(3.0, 0.0),
                                                      Observation(math.inf, 3.0)])
    assert not model.learned and model.posterior == model.prior


def test_a_learned_person_books_the_posterior_quantile_the_rest_as_before():
    world = default_world()
    person = world.agents_of("human")[0]
    arm = world.agents_of("manipulator")[0]
    block, cell = world.blocks[-1].position_m, world.grid.cell_center_m((3, 5))
    before_person, before_arm = estimate_task(person, block, cell), estimate_task(arm, block, cell)
    unseen = world.with_duration_models({person.id: DurationModel.from_timing(person.timing)})
    assert estimate_task(unseen.agent(person.id), block, cell) == before_person  # no observation: the world's
    model = DurationModel.from_timing(person.timing, [Observation(2 * before_person.mean_s, before_person.mean_s)] * 8)
    learned = world.with_duration_models({person.id: model, arm.id: model})
    estimate = estimate_task(learned.agent(person.id), block, cell)
    assert estimate.mean_s == before_person.mean_s
    assert estimate.duration_s == pytest.approx(before_person.mean_s * model.booked_factor())
    assert estimate.duration_s > 1.8 * before_person.mean_s
    assert estimate_task(learned.agent(arm.id), block, cell) == before_arm  # arms are not people
    assert world.agent(person.id).duration_model is None  # the original world is untouched
    assert learned.model_dump() == world.model_dump()    # nor is any file or wire form
