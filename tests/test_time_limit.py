"""The time limit is a promise: the wall clock stops every solve, and the schedule says which bound
ended the search (`stopped_by`) and, when the clock decided it, that it is not reproducible. The
wall times themselves are the benchmark's (`python -m bench startup`), never asserted here."""

from __future__ import annotations

import json

from conftest import FJSP_DIR

import cp_models as cp
from cp_models.problem import Agent, AllowedAgents, Deadline, Option, SchedulingProblem, Task
from planner_service.cli import main
from planner_service.execution.stored_plan import StoredPlan

MK10 = FJSP_DIR / "mk10.fjs"


def mk(name: str) -> cp.SchedulingProblem:
    return cp.to_problem(cp.read_fjsp(FJSP_DIR / f"{name}.fjs"))


def test_the_clock_stops_a_reproducible_solve_and_the_schedule_says_so():
    # A 10 s work budget (one deterministic second per search: about ten seconds here) with the
    # wall-clock stop at half a second: the clock must decide, on any machine this runs on.
    problem = mk("mk10")
    schedule = cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=2, seed=0, wall_limit_s=0.5))
    assert schedule.has_solution and cp.check_schedule(problem, schedule) == []
    assert schedule.stopped_by == cp.StopReason.TIME_LIMIT
    assert schedule.reproducible is False and schedule.parameters.reproducible is True
    assert schedule.solve_time_s < 10  # stopped, not run to its work budget (the bench has the real figures)


def test_a_solve_that_does_its_work_in_time_is_reproducible_and_says_why_it_stopped():
    problem = mk("mk06")
    parameters = cp.SolveParameters(time_limit_s=0.5, workers=2, seed=0, wall_limit_s=300)
    first, second = cp.solve(problem, parameters), cp.solve(problem, parameters)
    assert first.stopped_by == second.stopped_by == cp.StopReason.WORK_LIMIT
    assert first.reproducible and first.status == cp.SolveStatus.FEASIBLE
    assert first.assignments == second.assignments


def test_a_proof_ends_the_search():
    schedule = cp.solve(mk("mk01"), cp.SolveParameters(time_limit_s=10, workers=2, seed=0, wall_limit_s=300))
    assert schedule.status == cp.SolveStatus.OPTIMAL
    assert schedule.stopped_by == cp.StopReason.PROOF and schedule.reproducible


def test_fast_mode_is_stopped_by_the_clock_unless_it_proves():
    schedule = cp.solve(mk("mk10"), cp.SolveParameters(time_limit_s=0.5, workers=2, seed=0, reproducible=False))
    assert schedule.has_solution and schedule.stopped_by == cp.StopReason.TIME_LIMIT and not schedule.reproducible
    proven = cp.solve(mk("mk01"), cp.SolveParameters(time_limit_s=10, workers=2, seed=0, reproducible=False))
    assert proven.status == cp.SolveStatus.OPTIMAL and proven.stopped_by == cp.StopReason.PROOF


def test_no_time_left_after_the_setup_gives_the_greedy_schedule_at_once():
    # The wall-clock stop passes before the model is even built: no CP-SAT solve starts, the greedy
    # schedule stands, and nothing pretends to be reproducible.
    problem = mk("mk10")
    schedule = cp.solve(problem, cp.SolveParameters(time_limit_s=10, workers=2, seed=0, wall_limit_s=0.001))
    assert schedule.has_solution and schedule.solution_source == "greedy"
    assert schedule.stopped_by == cp.StopReason.TIME_LIMIT and not schedule.reproducible
    assert cp.check_schedule(problem, schedule) == []


def test_an_infeasible_problem_is_proven_so_within_the_limit():
    agents = [Agent(id="r", kind="manipulator"), Agent(id="h", kind="human")]
    tasks = [Task(id=t, options=[Option(agent_id=a.id, duration_ms=3000) for a in agents]) for t in "abcd"]
    problem = SchedulingProblem(agents=agents, tasks=tasks, constraints=[
        Deadline(id="soon", description="everything done within 6 s", task_ids=list("abcd"), deadline_ms=6000),
        AllowedAgents(id="only_r", description="only the robot places blocks", task_ids=list("abcd"), agent_ids=["r"]),
    ])
    schedule = cp.solve(problem, cp.SolveParameters(time_limit_s=2, workers=2, seed=0, wall_limit_s=300))
    assert schedule.status == cp.SolveStatus.INFEASIBLE and {c.id for c in schedule.conflicts} == {"soon", "only_r"}
    assert schedule.stopped_by == cp.StopReason.PROOF and schedule.reproducible


def test_plan_json_and_text_say_what_ended_the_search(capsys):
    assert main(["plan", "Build the letter L", "--json"]) == 0
    schedule = json.loads(capsys.readouterr().out)["schedule"]
    assert schedule["stopped_by"] == "proof" and schedule["reproducible"] is True
    # Too big to prove in 0.2 s (the small missions are proven at once now: issue 21).
    assert main(["plan", "Spell HELLO", "--grid", "24x8", "--blocks", "60", "--robots", "2", "--humans", "2",
                 "--time-limit", "10", "--wall-limit", "0.2"]) == 0
    assert "ended by the time limit: not reproducible" in capsys.readouterr().out
    assert main(["solve", "--fjsp", str(MK10), "--time-limit", "0.3", "--fast", "--json"]) == 0
    schedule = json.loads(capsys.readouterr().out)["schedule"]
    assert schedule["stopped_by"] == "time_limit" and schedule["reproducible"] is False


def test_a_plan_saved_before_stopped_by_still_loads(capsys):
    assert main(["plan", "Build the letter L", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    del data["schedule"]["stopped_by"]  # as a plan saved by the version before this field
    assert StoredPlan.from_json(data).schedule.stopped_by is None
