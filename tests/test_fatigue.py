"""Fatigue and recovery within a mission (issue 24): the dose of work a person carries
(domain/fatigue.py) and the simulated person's (agents/fatigue.py) agree; the Kalman filter on
log-pace (domain/duration_model.py) is the NIG update when nobody tires, the batch regression
otherwise, and learns a rate; the store's tasks give their doses; and a plan books a tiring
person's later tasks longer, with more effort, checked by the independent checker."""

from __future__ import annotations

import math
import random

import pytest

import cp_models as cp
from agents.fatigue import Tiring
from planner_service.domain.duration_model import DurationModel, NormalInverseGamma, Observation, PaceFilter
from planner_service.domain.fatigue import RECOVERY_PER_S, REST_MULTIPLIER, after_rest, after_work, doses
from planner_service.domain.world import HumanTiming, default_world
from planner_service.grounding import ground
from planner_service.pipeline import plan
from planner_service.service.people import observations
from planner_service.service.store import DurationRow


def test_the_dose_grows_with_work_saturates_and_recovers_at_rest():
    assert after_work(0.0, 60) == pytest.approx((1 - math.exp(-RECOVERY_PER_S * 60)) / RECOVERY_PER_S)
    assert after_work(0.0, 60) == pytest.approx(60, rel=0.06)  # a minute of work is about a minute of dose
    assert after_work(0.0, 1e6) == pytest.approx(1 / RECOVERY_PER_S)  # it saturates at 1 / R
    assert after_rest(60.0, 120) == pytest.approx(60 * math.exp(-REST_MULTIPLIER * RECOVERY_PER_S * 120))
    assert after_rest(60.0, 120) < 0.05 * 60  # two minutes of rest take nearly all of it away
    # a gap between tasks is rest; a task without a start follows the last at once
    assert doses([(0.0, 10.0), (10.0, 10.0), (40.0, 10.0)]) == pytest.approx(
        [0.0, after_work(0, 10), after_rest(after_work(after_work(0, 10), 10), 20)]
    )
    assert doses([(None, 10.0), (None, 10.0)]) == pytest.approx([0.0, after_work(0, 10)])


def test_the_simulated_person_tires_and_recovers_as_the_model_says():
    now = [0.0]
    person = Tiring(0.1, speed=2.0, clock=lambda: now[0])
    model_dose = 0.0
    for work_s, wall_rest_s in ((8.0, 0.0), (8.0, 1.5), (8.0, 10.0)):
        now[0] += wall_rest_s
        model_dose = after_rest(model_dose, wall_rest_s * 2.0)  # wall seconds x speed: plan seconds of rest
        assert person.start() == pytest.approx(1 + 0.1 * model_dose / 60)
        person.worked(work_s)
        model_dose = after_work(model_dose, work_s)
    assert person.dose_s == pytest.approx(model_dose)
    flat_out = Tiring(0.1)  # no clock to rest by: it never rests
    flat_out.worked(30)
    assert flat_out.start() == pytest.approx(1 + 0.1 * after_work(0, 30) / 60)
    with pytest.raises(ValueError):
        Tiring(-0.1)


def test_without_doses_the_filter_is_the_normal_inverse_gamma_update():
    prior = NormalInverseGamma(0.1, 2.0, 3.0, 0.5)
    xs = [0.2, -0.1, 0.4, 0.35, 0.0]
    state = PaceFilter.prior(prior)
    for x in xs:
        state = state.updated(x, 0.0)
    for a, b in zip(state.baseline().to_json().values(), prior.updated(xs).to_json().values(), strict=True):
        assert a == pytest.approx(b)
    assert state.predictive(0.0).scale == pytest.approx(prior.updated(xs).predictive().scale)


def test_the_filter_is_the_batch_bayesian_linear_regression():
    prior = NormalInverseGamma(0.0, 1.0, 4.0, 0.06)
    data = [(0.3, 0.0), (0.35, 0.5), (0.5, 1.2), (0.42, 0.8), (0.6, 2.0)]
    state = PaceFilter.prior(prior, 0.01, 0.05)
    for x, d in data:
        state = state.updated(x, d)
    # The batch posterior: V_n = (V0^-1 + H'H)^-1, b_n = V_n (V0^-1 b0 + H'x), beta_n by the quadratic forms.
    v0 = PaceFilter.prior(prior, 0.01, 0.05).v
    p = [[1 / v0[0][0], 0.0], [0.0, 1 / v0[1][1]]]
    for _, d in data:
        p[0][0] += 1
        p[0][1] += d
        p[1][0] += d
        p[1][1] += d * d
    det = p[0][0] * p[1][1] - p[0][1] * p[1][0]
    vn = [[p[1][1] / det, -p[0][1] / det], [-p[1][0] / det, p[0][0] / det]]
    rhs = [prior.mu / v0[0][0] + sum(x for x, _ in data), 0.01 / v0[1][1] + sum(x * d for x, d in data)]
    bn = [vn[0][0] * rhs[0] + vn[0][1] * rhs[1], vn[1][0] * rhs[0] + vn[1][1] * rhs[1]]
    quad0 = prior.mu**2 / v0[0][0] + 0.01**2 / v0[1][1]
    quadn = bn[0] * rhs[0] + bn[1] * rhs[1]
    beta = prior.beta + (sum(x * x for x, _ in data) + quad0 - quadn) / 2
    assert state.b == pytest.approx(tuple(bn))
    assert [list(r) for r in state.v] == [pytest.approx(r) for r in vn]
    assert state.beta == pytest.approx(beta) and state.alpha == pytest.approx(prior.alpha + len(data) / 2)


def test_a_tiring_persons_rate_is_learned_and_books_their_tired_tasks_longer():
    rng = random.Random(5)
    pace, rate, sigma = 1.4, 0.1, 0.1
    observed = []
    for _ in range(8):  # eight missions of 15 tasks of 5 s, back to back
        dose = 0.0
        for _ in range(15):
            took = 5.0 * pace * math.exp(rate * dose / 60 + rng.gauss(0, sigma))
            observed.append(Observation(took, 5.0, dose / 60))
            dose = after_work(dose, took)
    model = DurationModel.from_timing(HumanTiming(), observed)
    assert model.fatigue_rate_per_min == pytest.approx(rate, abs=0.04)
    assert model.pace() == pytest.approx(pace, rel=0.05)
    assert model.booked_factor(dose_min=1.5) > model.booked_factor() * math.exp(0.05 * 1.5)
    rested = DurationModel.from_timing(HumanTiming(), [Observation(o.took_s, o.mean_s) for o in observed])
    assert rested.fatigue_rate_per_min == pytest.approx(model.rate_prior[0])  # nothing seen of doses: the prior's
    assert model.to_json()["fatigue"]["rate_per_min"] == pytest.approx(model.fatigue_rate_per_min, abs=1e-6)


def test_the_stores_tasks_carry_the_dose_of_the_work_before_them_in_their_mission():
    rows = [
        DurationRow("h1", "m1", "t2", 10.0, 8.0, 10.0, 20.0, 2.0),
        DurationRow("h1", "m1", "t1", 10.0, 8.0, 0.0, 10.0, 1.0),
        DurationRow("h1", "m1", "t3", 10.0, 8.0, 50.0, 60.0, 3.0),
        DurationRow("h1", "m2", "t1", 10.0, 8.0, 0.0, 10.0, 4.0),
        DurationRow("h1", "old", "a", 10.0, 8.0, None, None, 5.0),
        DurationRow("h1", "old", "b", 10.0, 8.0, None, None, 6.0),
    ]
    got = [o.dose_min * 60 for o in observations(rows)]
    one, two = after_work(0, 10), after_work(after_work(0, 10), 10)
    assert got == pytest.approx([0.0, one, after_rest(two, 30), 0.0, 0.0, one])  # m1 by start; m2 rested; old: no rest


def _tiring_world(rate: float):
    world = default_world(blocks=24)
    rng = random.Random(1)
    observed = []
    for _ in range(4):
        dose = 0.0
        for _ in range(12):
            took = 4.0 * 1.4 * math.exp(rate * dose / 60 + rng.gauss(0, 0.05))
            observed.append(Observation(took, 4.0, dose / 60))
            dose = after_work(dose, took)
    model = DurationModel.from_timing(world.agent("h1").timing, observed)
    return world.with_duration_models({"h1": model}), model


def test_a_plan_books_a_tiring_persons_later_tasks_longer_and_weighs_their_effort_more():
    parameters = cp.SolveParameters(time_limit_s=2, workers=2, seed=0)
    world, model = _tiring_world(0.3)
    assert model.fatigue_rate_per_min > 0.15
    result = plan("Build the letter E", world, parameters=parameters)
    assert any("h1's bookings grow with the fatigue predicted" in n for n in result.problem.notes), result.problem.notes
    options = {(t.id, o.agent_id, o.source_id): o for t in result.problem.tasks for o in t.options}
    mine = sorted((a for a in result.schedule.assignments if a.agent_id == "h1"), key=lambda a: a.start_s)
    assert len(mine) >= 3
    rested = result.interpretation.grounded  # the problem solved is the re-booked one
    assert rested.problem is result.problem
    # Over the booking of the same option rested (grounding alone): growing along h1's sequence.
    base = {(t.id, o.agent_id, o.source_id): o for t in ground(result.interpretation.spec, world).problem.tasks for o in t.options}
    key = [(a.task_id, "h1", a.source_id) for a in mine]
    grown = [options[k].duration_ms / base[k].duration_ms for k in key]
    strain = [options[k].effort_millipoints / base[k].effort_millipoints for k in key]
    assert grown[0] == pytest.approx(1.0, abs=0.002) and grown[-1] > 1.08, grown
    assert all(b >= a - 0.002 for a, b in zip(grown, grown[1:])), grown
    assert strain[0] == pytest.approx(1.0, abs=0.002) and strain[-1] > 1.05 and strain == sorted(strain), strain
    # a task given to the arm is booked for h1 as if it came after their last
    arms = [
        (t.id, "h1", o.source_id) for t in result.problem.tasks for o in t.options if o.agent_id == "h1" and t.id not in {a.task_id for a in mine}
    ]
    assert arms and all(options[k].duration_ms >= base[k].duration_ms * grown[-1] * 0.99 for k in arms)
    assert cp.check_schedule(result.problem, result.schedule) == []  # the independent checker, on the bookings it was solved with
    # Without a learned model nothing changes: no second solve, no note.
    plain = plan("Build the letter E", default_world(blocks=24), parameters=parameters)
    assert not any("fatigue" in n for n in plain.problem.notes)
