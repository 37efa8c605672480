"""The prover's relaxation (the model without its no-overlaps, prover.py) keeps what bounds the
two-agent missions (issue 21): the conflict cliques' work as linear loads, and the cardinality
loads (model.add_relaxation_loads) that make its partition of durations provable. Neither cuts
off a schedule: the optimum stays the same."""

from __future__ import annotations

from hypothesis import HealthCheck, assume, given, settings
from ortools.sat.python import cp_model
from test_model_strengthening import letter, optimum, reference, separated
from test_properties import problems

from cp_models.conflicts import conflict_graph
from cp_models.model import OBJECTIVE_SCALE, add_relaxation_loads, build_model
from cp_models.prover import relaxation

SAME_OPTIMUM = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def relaxed_optimum(built) -> float:
    model = relaxation(built.model)
    add_relaxation_loads(built, model)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.linearization_level = 2
    solver.parameters.max_deterministic_time = 2.0
    assert solver.solve(model) == cp_model.OPTIMAL
    return solver.objective_value / OBJECTIVE_SCALE


def test_a_conflict_clique_bounds_the_relaxation_by_its_work():
    # 7 of the L's 11 cells are pairwise within 3 cells: one clique. Without its load as a linear
    # row (the relaxation drops the no-overlaps) the relaxation's optimum was 40.39; the optimum is 43.996.
    problem = letter("Build an L, and keep the human 3 cells away from the arm")
    built = build_model(problem)
    assert max(len(c) for c in conflict_graph(problem).cliques) == 7
    assert relaxed_optimum(built) > 43.5


@SAME_OPTIMUM
@given(problems())
def test_cardinality_loads_keep_the_optimum(problem):
    expected = reference(problem)
    assume(expected is not None)
    built = build_model(problem)
    add_relaxation_loads(built, built.model)
    assert optimum(built) == expected


@SAME_OPTIMUM
@given(separated())
def test_cardinality_loads_keep_the_optimum_with_people_and_arms_kept_apart(problem):
    expected = reference(problem)
    assume(expected is not None)
    built = build_model(problem)
    add_relaxation_loads(built, built.model)
    assert optimum(built) == expected


def test_cardinality_loads_prove_the_partition_of_an_H():
    # The prover's relaxed phase as it runs when the incumbent is the optimum (74.9445): nothing
    # better exists, which the relaxation shows within 0.3 deterministic s with the cardinality
    # loads (measured 0.07 and 0.20 at seeds 7 and 500) and did not without (seed 500: bound 74.61).
    problem = letter("Build the letter H.", cols=12, rows=8, blocks=30)
    built = build_model(problem)
    for seed in (7, 500):
        model = relaxation(built.model)
        add_relaxation_loads(built, model)
        model.add(built.objective <= round(74.9445 * OBJECTIVE_SCALE) - 1)
        solver = cp_model.CpSolver()
        solver.parameters.num_workers = 1
        solver.parameters.linearization_level = 2
        solver.parameters.cp_model_probing_level = 0
        solver.parameters.random_seed = seed
        solver.parameters.max_deterministic_time = 0.3
        assert solver.solve(model) == cp_model.INFEASIBLE
