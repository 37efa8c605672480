"""A conflict clique's work is a linear load of the model (issue 21): the prover's relaxation (the
model without its no-overlaps, prover.py) keeps it, and "Spell HI" is proven optimal with it.
That it never cuts off a schedule is test_model_strengthening's: the strengthened model's optimum
is the reference model's on random problems with people and arms kept apart."""

from __future__ import annotations

from ortools.sat.python import cp_model
from test_model_strengthening import letter

import cp_models as cp
from cp_models.conflicts import conflict_graph
from cp_models.model import OBJECTIVE_SCALE, build_model
from cp_models.prover import relaxation


def test_a_conflict_clique_bounds_the_relaxation_by_its_work():
    # 7 of the L's 11 cells are pairwise within 3 cells: one clique. Without its load as a linear
    # row (the relaxation drops the no-overlaps) the relaxation's optimum was 40.39; the optimum
    # is 43.996.
    problem = letter("Build an L, and keep the human 3 cells away from the arm")
    assert max(len(c) for c in conflict_graph(problem).cliques) == 7
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.linearization_level = 2
    solver.parameters.max_deterministic_time = 2.0
    assert solver.solve(relaxation(build_model(problem).model)) == cp_model.OPTIMAL
    assert solver.objective_value / OBJECTIVE_SCALE > 43.5


def test_spell_HI_is_proven_optimal():
    # 20 missions of the corpora ground to this problem; it stopped 0.14% from its bound (at
    # 122.223) without the clique loads. The wall clock is lifted: only the deterministic work
    # budget decides, as it does on an idle machine.
    problem = letter("Spell HI", cols=12, rows=8, blocks=30)
    schedule = cp.solve(problem, cp.SolveParameters(wall_limit_s=300))
    assert schedule.status == cp.SolveStatus.OPTIMAL
    assert abs(schedule.objective - 122.056) < 1e-6
    assert not cp.check_schedule(problem, schedule)
