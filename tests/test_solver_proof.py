"""Small problems stop as soon as they are proven optimal, and the proof decides the schedule.

Facts of deterministic work only (CP-SAT's deterministic time, statuses, schedules), never wall
clock windows: how fast that is in seconds is measured by bench/ (latency, service_load)."""

import pytest
from conftest import FJSP_DIR

import cp_models as cp
from cp_models.assemble import assemble_schedule
from cp_models.cp_sat import cp_model
from cp_models.greedy import best_greedy_choices
from cp_models.model import OBJECTIVE_SCALE, build_model
from cp_models.prover import PROVE_SHARE, RELAXED, TWO_AGENT_CLIQUE_PHASES, prove, relaxation, sequence
from cp_models.search import DTIME_PER_S, Budget
from cp_models.symmetry import canonical
from planner_service.cli.options import world_from_args
from planner_service.domain.world import default_world
from planner_service.grounding import ground
from planner_service.interpret.grammar import parse_mission

GENEROUS = {"wall_limit_s": 300}  # the clock must never decide these runs, however loaded the machine


def letter(mission: str) -> cp.SchedulingProblem:
    return ground(parse_mission(mission), default_world()).problem


def assignments(schedule: cp.Schedule) -> list[tuple]:
    return [(a.task_id, a.agent_id, a.block_id, a.start_s, a.end_s) for a in schedule.assignments]


@pytest.mark.parametrize("mission", ["Build the letter H", "Build the letter A", "Build the letter L within the grid"])
def test_the_prover_proves_small_letters_in_a_few_hundredths_of_a_deterministic_second(mission):
    # CP-SAT's default single-threaded search needs 0.26 deterministic s (about 2 s here) for the
    # H, improving one tick at a time; the prover's core phase proves it in under 0.01.
    problem = letter(mission)
    built = build_model(problem)
    proof = prove(built, Budget(cp.SolveParameters(time_limit_s=10, **GENEROUS)), work=1.0)
    assert proof.proven and proof.choices is not None
    assert proof.dtime <= 0.04
    assert proof.bound == proof.objective == built.objective_of(proof.choices)
    optimum = cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=2, seed=0, reproducible=False))
    assert optimum.status == cp.SolveStatus.OPTIMAL
    assert proof.objective == round(optimum.objective * OBJECTIVE_SCALE)


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_a_small_letter_is_proven_within_a_small_budget_with_the_same_schedule_every_time(workers):
    # A 1 s limit gives each search 0.1 deterministic s: the full search alone (half of it) would
    # stop short of the H's proof, the prover's share suffices.
    problem = letter("Build the letter H")
    parameters = cp.SolveParameters(time_limit_s=1, workers=workers, seed=0, **GENEROUS)
    assert parameters.time_limit_s * DTIME_PER_S * PROVE_SHARE >= 0.03
    first, second = cp.solve(problem, parameters), cp.solve(problem, parameters)
    for schedule in (first, second):
        assert schedule.status == cp.SolveStatus.OPTIMAL and schedule.reproducible
        assert schedule.gap == 0 and cp.check_schedule(problem, schedule) == []
    assert assignments(first) == assignments(second)


def test_the_proof_decides_whatever_runs_beside_it():
    # The prover runs with the same seed whatever the number of workers, and the rule takes its
    # proof before anything else: the neighbourhood searches beside it cannot change the answer.
    problem = letter("Build the letter A")
    schedules = [cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=w, seed=0, **GENEROUS)) for w in (1, 2, 4)]
    assert all(s.status == cp.SolveStatus.OPTIMAL for s in schedules)
    assert assignments(schedules[0]) == assignments(schedules[1]) == assignments(schedules[2])


def test_brandimarte_mk05_is_proven_where_the_full_search_alone_stopped_at_173():
    problem = cp.to_problem(cp.read_fjsp(FJSP_DIR / "mk05.fjs"))
    built = build_model(problem)
    proof = prove(built, Budget(cp.SolveParameters(time_limit_s=10, **GENEROUS)), work=1.0)
    assert proof.proven and max(c.end_ms for c in proof.choices.values()) == 172_000  # the best known
    assert proof.dtime <= 0.05


def u_with_20_blocks() -> cp.SchedulingProblem:
    # The corpus's "Create a U shape" --blocks 20 (phrasings.jsonl, goal-12): 15 cells, an arm and a
    # person, two stock zones of 10 blocks; unproven with a 1.07% gap before the relaxation phase.
    return ground(parse_mission("Create a U shape"), world_from_args(["--blocks", "20"])).problem


def test_the_assignment_relaxation_of_a_U_is_a_lower_bound_that_meets_its_optimum():
    # What makes the U hard is splitting the cells between the agents and the zones, not ordering
    # them: without any no-overlap the model's optimum is the same, and CP-SAT proves it alone.
    problem = u_with_20_blocks()
    built = build_model(problem)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers, solver.parameters.random_seed = 1, 0
    solver.parameters.max_deterministic_time, solver.parameters.linearization_level = 2.0, 2
    assert solver.solve(relaxation(built.model)) == cp_model.OPTIMAL
    schedule = cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=2, seed=0, **GENEROUS))
    assert schedule.status == cp.SolveStatus.OPTIMAL and cp.check_schedule(problem, schedule) == []
    assert round(solver.objective_value) == round(schedule.objective * OBJECTIVE_SCALE)
    assert built.model.proto.constraints != relaxation(built.model).proto.constraints  # the copy, not the model, lost them


def test_a_two_agent_mission_the_relaxation_proves_has_the_same_schedule_every_time():
    problem = u_with_20_blocks()
    built = build_model(problem)
    assert RELAXED in [name for name, _, _ in TWO_AGENT_CLIQUE_PHASES] and built.conflict_cliques
    parameters = cp.SolveParameters(time_limit_s=10, workers=2, seed=0, **GENEROUS)
    first, second = cp.solve(problem, parameters), cp.solve(problem, parameters)
    for schedule in (first, second):
        assert schedule.status == cp.SolveStatus.OPTIMAL and schedule.reproducible and schedule.gap == 0
        assert schedule.stopped_by == cp.StopReason.PROOF and cp.check_schedule(problem, schedule) == []
    assert assignments(first) == assignments(second)


def test_the_relaxations_assignment_sequenced_is_spell_HIs_optimum_found_and_proven():
    # "Spell HI" (28 cells, an arm and a person; 22 corpus missions): the relaxation (no
    # no-overlaps) proves 122.056 optimal, and its assignment, its options fixed in the whole
    # model (sequence()), is ordered at that objective at once. Before, the relaxation's solution
    # was thrown away and the search after the prover had to find that schedule (0.9 deterministic
    # s of this thread's budget, and unproven with one worker).
    problem = ground(parse_mission("Spell HI"), world_from_args(["--grid", "12x8", "--blocks", "30"])).problem
    built = build_model(problem)
    incumbent = canonical(problem, best_greedy_choices(problem))
    proof = prove(built, Budget(cp.SolveParameters(time_limit_s=10, **GENEROUS)), work=PROVE_SHARE, incumbent=incumbent)
    assert proof.proven and RELAXED in proof.phases and proof.dtime <= 0.3
    assert proof.objective == round(122.056 * OBJECTIVE_SCALE) == built.objective_of(proof.choices)
    schedule = assemble_schedule(problem, proof.choices, status=cp.SolveStatus.OPTIMAL, bound=0.0, solve_time_s=0.0,
                                 parameters=cp.SolveParameters(), solution_source="cp_sat")
    assert cp.check_schedule(problem, schedule) == []


def test_a_sequenced_assignment_keeps_every_option_the_relaxation_chose():
    problem = u_with_20_blocks()
    built = build_model(problem)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers, solver.parameters.max_deterministic_time = 1, 2.0
    solver.parameters.linearization_level = 2
    assert solver.solve(relaxation(built.model)) == cp_model.OPTIMAL
    assignment = built.choices(solver)
    run = sequence(built, Budget(cp.SolveParameters(time_limit_s=10, **GENEROUS)), assignment, dtime=0.05, seed_offset=0)
    assert run.choices is not None
    assert {t: c.option for t, c in run.choices.items()} == {t: c.option for t, c in assignment.items()}
    assert run.objective == round(solver.objective_value)  # ordered at the relaxation's optimum


@pytest.mark.parametrize("workers", [1, 2])
def test_an_H_by_two_arms_and_a_person_is_proven_by_its_counted_relaxation(workers):
    # 17 blocks, balance weight 1, two arms and a person (no conflict cliques): the relaxation with
    # the count loads has the optimum, and the prover's COUNTED_PHASES sequence it; it ended 14% from
    # its bound before. The proof decides, so any number of workers gives the same schedule.
    from cp_models.prover import COUNTED_PHASES, _phases

    problem = ground(parse_mission("Build an H with both arms and the person"),
                     world_from_args(["--robots", "2", "--humans", "1", "--blocks", "20"])).problem
    built = build_model(problem)
    assert built.count_loads and not built.conflict_cliques and _phases(built) == COUNTED_PHASES
    schedule = cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=workers, seed=0, **GENEROUS))
    assert schedule.status == cp.SolveStatus.OPTIMAL and schedule.objective == pytest.approx(43.9175)
    assert schedule.stopped_by == cp.StopReason.PROOF and schedule.reproducible
    if workers == 2:
        alone = cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=1, seed=0, **GENEROUS))
        assert assignments(alone) == assignments(schedule)


def test_a_U_with_the_whole_team_ends_near_its_counted_relaxation():
    # Two arms and a person, 15 blocks, balance weight 1: the relaxation (optimum 37.071) is proven
    # within the prover's share with CP-SAT's default linearization; with linearization_level 2 it
    # was not, and the solve ended 7.3% from its bound.
    problem = ground(parse_mission("Build the letter U, and everyone on the team should place some blocks."),
                     world_from_args(["--robots", "2", "--humans", "1", "--blocks", "20"])).problem
    schedule = cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=1, seed=0, **GENEROUS))
    assert schedule.bound == pytest.approx(37.071) and schedule.gap < 0.001
