"""The decisions of the closed loop, without a bus: Lippi's rule as the paper states it (the shifted
plan against the last optimised plan, by the problem's objective), paces that never compound, what
a repair keeps fixed and when its result still fits, the task state machine, and the checker that
every revision passes."""

from __future__ import annotations

import pytest

import cp_models as cp
from planner_service.domain.status import RepairReason, TaskStatus
from planner_service.domain.world import default_world
from planner_service.execution.adaptation import Adaptation
from planner_service.execution.clock import PlanClock
from planner_service.execution.live_table import LiveTable
from planner_service.execution.plan_state import PlanState
from planner_service.execution.repairs import Impossible, RepairContext, RepairRequest, compute, snapshot, still_valid
from planner_service.execution.revision_check import check_revision
from planner_service.execution.tasks import IllegalTransition
from planner_service.pipeline import plan

PARAMS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
REPAIR = cp.SolveParameters(time_limit_s=1, workers=2, seed=0)


@pytest.fixture(scope="module")
def lab():
    world = default_world()
    return world, plan("Build the letter L within the grid", world, parameters=PARAMS)


def start(world, result, threshold: float) -> Adaptation:
    state = PlanState.from_schedule(result.problem, result.schedule, PlanClock(0))
    adaptation = Adaptation(RepairContext(world, result.problem, REPAIR), state, LiveTable(world),
                            list(result.target_cells), threshold=threshold, clock=lambda: 0.0)
    adaptation.available = {a.id for a in world.agents}
    return adaptation


def finish_next_task_of(a: Adaptation, agent: str, factor: float):
    """The agent's next task run and done, taking `factor` times its booking: (record, time it took)."""
    state = a.state
    record = next(r for r in state.ordered() if r.agent_id == agent and r.status == TaskStatus.WAITING)
    took = record.booked_s * factor
    state.move(record, TaskStatus.RELEASED)
    state.move(record, TaskStatus.STARTED)
    record.plan_start_s = max([state.agent_free_s(agent)] + [state.records[d].plan_end_s or 0.0
                                                              for d in state.after.get(record.task_id, ())])
    record.plan_end_s = record.plan_start_s + took
    state.move(record, TaskStatus.DONE)
    return record, took


def solve_request(a: Adaptation, request: RepairRequest):
    job = snapshot(a.ctx, a.state, a.table.snapshot(), a.available, (request,))
    return job, compute(job, dict(a.ctx.lost))


def test_a_task_a_little_late_changes_nothing(lab):
    world, result = lab
    a = start(world, result, 0.1)
    record, took = finish_next_task_of(a, "r1", 1.1)  # within the lateness tolerance
    change = a.task_done(record, took)
    assert change.replans == [] and change.repair is None and a.state.replans == []


def test_pace_is_each_tasks_time_over_its_own_booking_and_never_compounds(lab):
    """An agent steadily 1.5 times slow is predicted at 1.5, however many shifts there were."""
    world, result = lab
    a = start(world, result, 10.0)  # a threshold nothing reaches: every late task is a shift
    for _ in range(4):
        record, took = finish_next_task_of(a, "h1", 1.5)
        a.task_done(record, took)
        assert a.state.pace("h1") == pytest.approx(1.5)
    waiting = [r for r in a.state.unfinished() if r.agent_id == "h1"]
    assert waiting and all(r.planned_duration_s == pytest.approx(1.5 * r.booked_s, abs=2e-3) for r in waiting)
    assert all(r.reason == "late" and r.decision == "shift" for r in a.state.replans)


def test_the_threshold_is_against_the_last_optimised_plan_not_the_last_shift(lab):
    """Lippi: a series of small shifts, each within the threshold of the plan before it, adds up; once
    the shifted plan is beyond (1 + threshold) x the last optimised plan, it is re-allocated (a
    baseline that moved with every shift would never have re-allocated)."""
    world, result = lab
    threshold = 0.25
    a = start(world, result, threshold)
    baseline = a.state.baseline
    decisions, steps = [], []
    for factor in (1.2, 1.3, 1.45, 1.6, 1.8, 2.0):  # a person getting slower and slower
        record, took = finish_next_task_of(a, "h1", factor)
        before = a.state.objective()
        change = a.task_done(record, took)
        steps.append(a.state.objective() / before)
        decisions.append("reallocate" if change.repair else (change.replans[0].decision if change.replans else "-"))
        if change.repair:
            break
        assert a.state.objective() <= (1 + threshold) * baseline + 1e-6
    assert decisions[-1] == "reallocate" and decisions.count("shift") >= 1, decisions
    assert a.state.objective() > (1 + threshold) * baseline
    assert all(step <= 1 + threshold for step in steps), steps  # no single step was beyond it
    assert a.state.baseline == baseline  # a shift is no optimised plan


def test_beyond_the_threshold_the_better_of_shift_and_reallocation_is_kept(lab):
    world, result = lab
    a = start(world, result, 0.0)
    record, took = finish_next_task_of(a, "h1", 3.0)
    change = a.task_done(record, took)
    assert change.repair is not None and change.repair.compare_with_shift and change.replans == []
    shifted = a.state.objective()
    before = sum(1 for r in a.state.unfinished() if r.agent_id == "h1")
    job, outcome = solve_request(a, change.repair)
    assert not isinstance(outcome, Impossible) and still_valid(job, a.state, a.available, outcome)
    (replan,) = a.repaired(job, outcome, 0.05).replans
    assert replan.decision == "reallocate" and replan.objective_after < shifted
    assert sum(1 for r in a.state.unfinished() if r.agent_id == "h1") < before  # the slow person does less
    assert a.state.baseline == pytest.approx(a.state.objective())
    assert not check_revision(a.state)


def test_the_objective_is_the_problems_with_effort_and_balance(lab):
    world, result = lab
    weighted = result.problem.model_copy(update={"objective": cp.Objective(time_weight=1, effort_weight=2,
                                                                           balance_weight=0.5)})
    state = PlanState.from_schedule(weighted, result.schedule, PlanClock(0))
    spans = state.spans()
    loads = {}
    for r in state.records.values():
        loads[r.agent_id] = loads.get(r.agent_id, 0.0) + spans[r.task_id][1] - spans[r.task_id][0]
    effort = sum(r.effort_millipoints for r in state.records.values()) / 1000
    expected = max(e for _, e in spans.values()) + 2 * effort + 0.5 * (max(loads.values()) - min(loads.values()))
    assert effort > 0 and state.objective() == pytest.approx(expected)


def test_a_repair_keeps_done_and_running_tasks_and_starts_from_now(lab):
    world, result = lab
    a = start(world, result, 0.1)
    done, _ = finish_next_task_of(a, "r1", 1.0)
    running = next(r for r in a.state.ordered() if r.agent_id == "h1")
    a.state.move(running, TaskStatus.STARTED)
    running.plan_start_s = running.planned_start_s
    job, outcome = solve_request(a, RepairRequest(RepairReason.FEEDBACK, "test"))
    assert not isinstance(outcome, Impossible)
    ids = {t.id for t in outcome.problem.tasks}
    assert done.task_id not in ids and running.task_id in ids
    frozen = outcome.problem.task(running.task_id)
    assert [o.agent_id for o in frozen.options] == ["h1"] and frozen.options[0].source_id is None
    assert not cp.check_schedule(outcome.problem, outcome.schedule)  # the independent checker agrees
    assert outcome.offset_s == pytest.approx(a.state.now_s())


def test_a_repair_no_longer_fits_once_a_task_it_planned_went_elsewhere(lab):
    world, result = lab
    a = start(world, result, 0.1)
    job, outcome = solve_request(a, RepairRequest(RepairReason.FEEDBACK, "test"))
    given = {x.task_id: x.agent_id for x in outcome.schedule.assignments}
    assert still_valid(job, a.state, a.available, outcome)
    # A waiting task sent since, exactly as the repair has it: the team kept working along the repair.
    same = next(r for r in a.state.ready() if given[r.task_id] == r.agent_id)
    a.state.move(same, TaskStatus.RELEASED)
    assert still_valid(job, a.state, a.available, outcome)
    # One sent to another agent than the repair gives it: the repair is computed again.
    other = next(r for r in a.state.unfinished() if r.status == TaskStatus.WAITING)
    other.agent_id = "h1" if given[other.task_id] == "r1" else "r1"
    a.state.move(other, TaskStatus.RELEASED)
    assert not still_valid(job, a.state, a.available, outcome)


def test_without_the_arm_the_repair_names_the_cells_only_it_reaches(lab):
    world, result = lab
    a = start(world, result, 0.1)
    change = a.agent_lost("r1", "disappeared")
    assert change.repair is not None and change.repair.reason == RepairReason.AGENT_LOST
    _, outcome = solve_request(a, change.repair)
    assert isinstance(outcome, Impossible)
    assert outcome.message.startswith("cannot finish: cell")
    assert "reachable only by r1, which disappeared" in outcome.message
    top = [c for c in result.target_cells if c[1] == 0]
    assert top and all(tuple(c) in outcome.cells for c in top)
    # and what would let it finish (issue 27): an agent of the kind that reached them, or the one lost
    assert outcome.message.endswith("; it would finish with an arm that reaches cell [1, 0] (or r1 back)"), outcome.message


def test_without_the_arm_a_robot_only_mission_names_the_arm_it_would_take():
    world = default_world()
    result = plan("Build the letter L using only the robot", world, parameters=PARAMS)
    a = start(world, result, 0.1)
    change = a.agent_lost("r1", "disappeared")
    _, outcome = solve_request(a, change.repair)
    assert isinstance(outcome, Impossible)
    # Cells the person reaches, but the rules give only to the arm: an arm it would take, not a person.
    assert "the mission's rules leave nobody left allowed to place them" in outcome.message, outcome.message
    assert "; it would finish with " in outcome.message and "an arm that reaches" in outcome.message, outcome.message
    assert "a person" not in outcome.message.split("it would finish with")[1]


def test_the_task_state_machine_refuses_what_it_does_not_have(lab):
    world, result = lab
    a = start(world, result, 0.1)
    record = a.state.ordered()[0]
    a.state.move(record, TaskStatus.RELEASED)
    a.state.move(record, TaskStatus.WAITING)  # taken back: a new attempt, under a new wire id
    assert record.attempt == 2 and record.wire_id.endswith(".2")
    a.state.move(record, TaskStatus.RELEASED)
    a.state.move(record, TaskStatus.WAITING, resend=True)  # its message was lost: the same one again
    assert record.attempt == 2
    a.state.move(record, TaskStatus.DONE)
    with pytest.raises(IllegalTransition):
        a.state.move(record, TaskStatus.WAITING)
    with pytest.raises(IllegalTransition):
        a.state.move(record, TaskStatus.STARTED)


def test_the_revision_checker_catches_a_double_booking(lab):
    world, result = lab
    a = start(world, result, 0.1)
    assert check_revision(a.state) == []
    first, second = [r for r in a.state.ordered() if r.agent_id == "r1"][:2]
    second.planned_start_s, second.planned_end_s = first.planned_start_s, first.planned_start_s + second.booked_s
    problems = check_revision(a.state)
    assert any("r1" in p and "at the same time" in p for p in problems), problems


def test_the_warm_start_is_the_plan_in_force(lab):
    world, result = lab
    hint = cp.warm_start_choices(result.problem, result.schedule)
    assert hint is not None and set(hint) == {t.id for t in result.problem.tasks}
    assert all(hint[a.task_id].option.agent_id == a.agent_id for a in result.schedule.assignments)
    partial = result.schedule.model_copy(update={"assignments": result.schedule.assignments[1:]})
    assert cp.warm_start_choices(result.problem, partial) is None  # only a complete hint is given
    again = cp.solve(result.problem, REPAIR, warm_start=result.schedule)
    assert again.has_solution and again.makespan_s <= result.schedule.makespan_s + 1e-6


def test_a_late_agent_and_a_lost_one_in_one_repair_is_a_reallocation_whatever_the_shift_costs(lab):
    """Lippi's comparison is for a plan that is merely late: with a lost agent in the same repair the
    shift cannot stand (it leaves work with nobody), so the re-allocation is applied."""
    world = default_world(robots=2)
    result = plan("Build the letter L within the grid", world, parameters=PARAMS)
    a = start(world, result, 0.0)
    record, took = finish_next_task_of(a, "h1", 3.0)
    late = a.task_done(record, took).repair
    lost = a.agent_lost("r2", "disappeared").repair
    assert late.compare_with_shift and not lost.compare_with_shift
    job = snapshot(a.ctx, a.state, a.table.snapshot(), a.available, (late, lost))
    outcome = compute(job, dict(a.ctx.lost))
    (replan,) = a.repaired(job, outcome, 0.05).replans
    assert replan.decision == "reallocate"
    assert not any(r.agent_id == "r2" for r in a.state.unfinished())
    assert not check_revision(a.state)


def test_a_mission_taken_over_goes_on_under_its_clock_not_from_zero():
    """Issue 26: the replica that takes a mission over starts the clock from when the mission began
    on the one before (its first accepted task, by the wall clock); from 0, the repair of the work
    left lands before the tasks done there, and one agent has two tasks at once."""
    import time

    clock = PlanClock(8.0)
    clock.start(time.time() - 2.5)
    assert 19.5 <= clock.mission_s() <= 21.0, "2.5 wall seconds at speed 8"
    clock.start(time.time() + 60)  # an agent's clock ahead of this one's: never before now
    assert 0.0 <= clock.mission_s() < 0.5
    clock.start()
    assert clock.mission_s() < 0.5
