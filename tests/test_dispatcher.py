"""The dispatcher's closed loop over an in-memory bus with instant agents (real AgentClients that
move nothing), and faults injected as the demo injects them. Every run's table is judged from the
block poses the agents and the 'observer' published."""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field

import pytest
from scripted import ScriptedAgent

import cp_models as cp
from agents.bus import InMemoryBus
from agents.faults import FaultInjector, parse_fault
from agents.protocol import BlockPose, Keys, TaskAssignment, TaskEvent, decode, encode
from planner_service.domain.status import ExecutionOutcome, TaskKind, TaskStatus
from planner_service.domain.world import default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.live_table import LiveTable
from planner_service.execution.run_view import fault_hook
from planner_service.execution.world_layout import world_layout
from planner_service.pipeline import plan

PARAMS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
L = "Build the letter L within the grid"


@dataclass
class Run:
    result: object
    report: object
    workers: dict
    faults: list = field(default_factory=list)
    plans: list = field(default_factory=list)


def run(mission=L, world=None, *, faults=(), fail=(), misplace=None, result=None, table=None, threshold=0.1,
        deadline_s=None, on_start=None, speed=0.0, before_run=None) -> Run:
    """`on_start(bus, mission_id, result)`: what an outsider publishes once the run has begun;
    `before_run(dispatcher)`: what its owner does before the run begins."""
    world = world or default_world()
    result = result or plan(mission, world, parameters=PARAMS)
    hub = InMemoryBus.Hub()
    stops = {a.id: threading.Event() for a in world.agents}
    workers = {a.id: ScriptedAgent(InMemoryBus(hub), a.id, a.kind, fail=fail, misplace=misplace, speed=speed)
               for a in world.agents}
    for agent_id, worker in workers.items():
        threading.Thread(target=worker.run, args=(stops[agent_id],), daemon=True).start()

    def kill(agent_id: str) -> bool:
        stops[agent_id].set()  # its run loop ends...
        workers[agent_id].close()  # ...and its token drops now, as when the process dies
        return True

    planner = InMemoryBus(hub)
    plans = []
    planner.subscribe(Keys.PLANS_ALL, lambda k, p: plans.append(decode(p)))
    injector = FaultInjector(InMemoryBus(hub), [parse_fault(f) for f in faults], kill=kill,
                             layout=world_layout(result.world))
    dispatcher = Dispatcher(planner, result, speed=speed, deadline_s=deadline_s, hooks=[fault_hook(injector)], table=table,
                            replan_threshold=threshold,
                            on_start=on_start and (lambda: on_start(InMemoryBus(hub), dispatcher.mission_id, result)))
    if before_run is not None:
        before_run(dispatcher)
    report = dispatcher.run(wait_for_agents_s=5)
    for stop in stops.values():
        stop.set()
    hub.drain()
    return Run(result, report, workers, injector.finish(), plans)


def reasons(r: Run) -> list[tuple[str, str]]:
    return [(p.reason, p.decision) for p in r.report.replans]


def test_dispatch_builds_the_target_and_verifies_from_block_poses():
    r = run()
    assert r.report.outcome == ExecutionOutcome.VERIFIED, r.report.message
    assert sorted(r.report.verification.final_cells) == sorted(r.result.target.cells)
    assert r.report.events == 3 * len(r.result.schedule.assignments)  # accepted, started, done
    assert all(t.status == TaskStatus.DONE for t in r.report.tasks) and r.report.replans == []


def test_dispatch_keeps_order_rules():
    r = run("Build a T. Place the top bar before the stem.")
    assert r.report.ok
    ended = {t.task_id: t.ended_s for t in r.report.tasks}
    started = {t.task_id: t.started_s for t in r.report.tasks}
    order = next(c for c in r.result.problem.constraints if isinstance(c, cp.Order))
    first, then = set(order.first) - set(order.then), set(order.then) - set(order.first)
    assert max(ended[t] for t in first) <= min(started[t] for t in then)


def test_each_agent_works_its_tasks_in_plan_order():
    r = run()
    for agent, worker in r.workers.items():
        planned = [a.task_id for a in sorted(r.result.schedule.assignments, key=lambda a: a.start_s) if a.agent_id == agent]
        assert worker.done == planned


def _shared_cell_task(result, world):
    """A task of the arm on a cell the person reaches too."""
    person = world.agent("h1")
    return next(a for a in result.schedule.assignments
                if a.agent_id == "r1" and person.reaches(world.grid.cell_center_m(a.cell)))


def test_a_failed_task_is_retried_once_on_the_same_agent():
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    victim = result.schedule.assignments[3]
    r = run(result=result, fail=[victim.task_id])
    assert r.report.ok, r.report.message
    assert reasons(r) == [("task_failed", "shift")]
    record = next(t for t in r.report.tasks if t.task_id == victim.task_id)
    assert record.agent_id == victim.agent_id and record.attempt == 2 and record.failures[0].reason == "gripper jammed"
    assert f"{victim.task_id}.2" in r.workers[victim.agent_id].done


def test_a_task_failing_twice_goes_to_another_agent():
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    victim = _shared_cell_task(result, world)
    r = run(result=result, fail=[victim.task_id, f"{victim.task_id}.2"])
    assert r.report.ok, r.report.message
    assert reasons(r)[:2] == [("task_failed", "shift"), ("task_failed", "reallocate")]
    record = next(t for t in r.report.tasks if t.task_id == victim.task_id)
    assert record.agent_id == "h1" and record.status == TaskStatus.DONE


def test_a_misplaced_block_is_redone_and_the_stray_cleared():
    result = plan(L, default_world(), parameters=PARAMS)
    victim = result.schedule.assignments[0].task_id
    r = run(result=result, misplace=victim)
    assert r.report.ok, r.report.message
    # One revision says it all: the task failed, its block lies off the grid's target, a clear is added.
    assert reasons(r)[0] == ("task_failed", "reallocate")
    redone = next(t for t in r.report.tasks if t.task_id == victim)
    assert redone.status == TaskStatus.DONE and redone.attempt == 2  # and the table verified: no stray is left


def test_killing_the_only_arm_ends_at_once_naming_the_cells_only_it_reaches():
    # Paced, and killed during its first task: whichever optimal order the solver picks, r1 has the
    # row-0 cell still to place.
    r = run(faults=["kill:r1@0.5s"], speed=1)
    assert r.report.outcome == ExecutionOutcome.IMPOSSIBLE, r.report.message
    message = r.report.message
    assert "reachable only by r1, which disappeared" in message and "[1, 0]" in message
    assert any(t.status == TaskStatus.FAILED and t.cell[1] == 0 for t in r.report.tasks)


def test_killing_one_of_two_arms_reallocates_its_work():
    r = run(world=default_world(robots=2), faults=["kill:r1@3done"])
    assert r.report.ok, r.report.message
    assert ("agent_lost", "reallocate") in reasons(r)
    assert r.faults[0].applied
    after = next(p for p in r.report.replans if p.reason == "agent_lost")
    assert all(t.agent_id != "r1" for t in r.report.tasks if t.started_s is not None and t.started_s > after.at_s)


def test_missing_agents_are_reported():
    result = plan(L, default_world(), parameters=PARAMS)
    report = Dispatcher(InMemoryBus(), result, speed=0).run(wait_for_agents_s=0.5)
    assert report.outcome == ExecutionOutcome.FAILED and "r1" in report.message and "h1" in report.message


def test_a_slow_person_gets_fewer_tasks_through_a_reallocation():
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    planned = sum(1 for a in result.schedule.assignments if a.agent_id == "h1")
    # Paced agents (20 times real time): the team keeps working while the re-allocation is solved.
    r = run(result=result, faults=["slow:h1:3@1done"], speed=20)
    assert r.report.ok, r.report.message
    assert ("late", "reallocate") in reasons(r)
    assert sum(1 for t in r.report.tasks if t.agent_id == "h1" and t.status == TaskStatus.DONE) < planned


def test_a_takeover_cancels_the_planned_task_and_leaves_one_block_on_the_cell():
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    last = max((a for a in result.schedule.assignments if a.agent_id == "r1"), key=lambda a: a.start_s)
    r = run(result=result, faults=[f"takeover:h1:{last.cell[0]},{last.cell[1]}@1done"])
    assert r.report.ok, r.report.message
    assert r.faults[0].applied, r.faults[0].note
    record = next(t for t in r.report.tasks if t.task_id == last.task_id)
    assert record.status == TaskStatus.CANCELLED
    assert ("cell_changed", "shift") in reasons(r)
    assert r.report.verification.stacked == []


def test_a_removed_block_is_placed_again():
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    first = min(result.schedule.assignments, key=lambda a: a.end_s)
    r = run(result=result, faults=[f"remove:{first.cell[0]},{first.cell[1]}@3done"])
    assert r.report.ok, r.report.message
    again = [t for t in r.report.tasks if t.cell == tuple(first.cell) and t.task_id != first.task_id]
    assert again and again[0].status == TaskStatus.DONE and again[0].kind == TaskKind.PLACE
    assert ("cell_changed", "reallocate") in reasons(r)


def test_a_stray_block_is_cleared_back_to_a_stock():
    r = run(faults=["add:6,1@2done"])
    assert r.report.ok, r.report.message
    stray = r.faults[0].note.split()[1]
    clears = [t for t in r.report.tasks if t.kind == TaskKind.CLEAR]
    # Back to a stock (where it may be placed again, once its clear has ended).
    assert [(c.block_id, c.cell, c.status) for c in clears] == [(stray, (6, 1), TaskStatus.DONE)]
    assert (6, 1) not in r.report.verification.final_cells


def test_a_dropped_block_is_picked_again():
    r = run(faults=["drop:r1@1done"])
    assert r.report.ok, r.report.message
    assert ("task_failed", "shift") in reasons(r)


def test_a_follow_up_before_the_run_starts_is_applied_at_its_start_and_answered():
    # Sent while the dispatcher still waits for its agents: kept, not dropped, and its repair's
    # revision is the answer, saying who lost and who gained tasks.
    robot_only = plan(f"{L}. only the robot", default_world(), parameters=PARAMS).problem
    answers = []
    r = run(before_run=lambda d: answers.append(d.feedback(robot_only, "'only the robot'")), speed=8.0)
    assert r.report.outcome == ExecutionOutcome.VERIFIED, r.report.message
    answer = answers[0].result(timeout=1)
    assert (answer.reason, answer.decision) == ("feedback", "reallocate") and answer in r.report.replans
    assert answer.detail.startswith("'only the robot': h1 ") and "r1 takes" in answer.detail, answer.detail
    assert answer.detail.endswith(f"makespan {answer.makespan_before_s:.1f} → {answer.makespan_after_s:.1f} s")


def test_a_follow_up_is_answered_even_when_the_run_ends_without_its_repair():
    robot_only = plan(f"{L}. only the robot", default_world(), parameters=PARAMS).problem
    answers = []

    def cancel_first(d):
        d.cancel("cancelled by the test")
        answers.append(d.feedback(robot_only, "'only the robot'"))

    r = run(before_run=cancel_first)
    assert r.report.outcome == ExecutionOutcome.CANCELLED
    assert answers[0].result(timeout=1) == "the mission ended before the rest of its work was re-planned"


def test_every_repair_is_published_as_a_plan_update():
    r = run(faults=["add:6,1@2done"])
    assert [p.replan for p in r.plans] == r.report.replans
    assert [p.revision for p in r.plans] == list(range(1, len(r.plans) + 1))
    assert {t.task_id for t in r.plans[-1].tasks} == {t.task_id for t in r.report.tasks}


def test_three_missions_in_a_row_on_one_table_each_end_verified():
    world = default_world()
    table = LiveTable(world)
    for mission in (L, "Build the letter T", "Build the digit 7"):
        r = run(mission, world, table=table)
        assert r.report.ok, (mission, r.report.message)
        assert sorted(table.occupied()) == sorted(map(tuple, r.result.target_cells))


def test_an_outside_pose_is_mirrored_by_the_table_not_by_the_plan():
    world = default_world()
    table = LiveTable(world)
    block = world.blocks[0]
    xy = world.grid.cell_center_m((2, 2))
    table.update(BlockPose(block_id=block.id, position_m=(*xy, 0.02), quaternion_wxyz=(1, 0, 0, 0), moved_by="observer"))
    assert table.cell_of(block.id) == (2, 2) and block.id not in table.free_blocks()
    r = run(world=world, table=table)  # the stray on [2, 2] is not part of the L: cleared first
    assert r.report.ok, r.report.message
    assert any(t.kind == TaskKind.CLEAR and t.block_id == block.id for t in r.report.tasks)


@pytest.mark.parametrize("spec", ["kill:r1", "slow:h1@1s", "boom:r1@2done", "remove:1@3s"])
def test_bad_fault_specs_are_refused_with_the_usage(spec):
    with pytest.raises(ValueError, match="KIND:ARGS@WHEN|unknown fault kind"):
        parse_fault(spec)


def test_an_assignment_survives_as_json():
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    a = result.schedule.assignments[0]
    message = TaskAssignment(mission_id="m", task_id=a.task_id, agent_id=a.agent_id, block_id=a.block_id,
                             block_position_m=(0, 0), cell=a.cell, cell_position_m=(0, 0), planned_start_s=0,
                             planned_duration_s=1)
    assert decode(encode(message)) == message


def test_events_from_anyone_but_the_tasks_agent_are_not_counted():
    """Protocol 2: the sender is the {agent} of the events key; the event counts only when that agent
    and its agent_id are the task's. Forged 'failed' events would trigger repairs, forged 'done' ones
    would show in its log."""
    def forge(bus, mission, result):
        r1_tasks = [a.task_id for a in result.schedule.assignments if a.agent_id == "r1"]
        for task in r1_tasks:
            for sender, claimed, mission_id in (("h1", "r1", mission), ("h1", "h1", mission), ("r1", "h1", mission),
                                                ("r1", "r1", "m-other")):
                for kind in ("done", "failed"):
                    bus.publish(Keys.events(mission, sender), encode(TaskEvent(
                        mission_id=mission_id, task_id=task, agent_id=claimed, event=kind, reason="forged")))

    r = run(on_start=forge)
    assert r.report.outcome == ExecutionOutcome.VERIFIED, r.report.message
    assert not [e for e in r.report.event_log if e.reason == "forged"]
    assert r.report.events == 3 * len(r.result.schedule.assignments) and r.report.replans == []


def test_malformed_and_unknown_messages_are_dropped_and_never_fail_the_run():
    """Each of these failed the run (or its verification) before: they are logged and dropped."""
    def junk(bus, mission, result):
        events = Keys.events(mission, "r1")
        bus.publish(events, b"not json at all")
        bus.publish(events, b'{"type": "task_event", "schema_version": "2"}')          # fields missing
        bus.publish(events, b'{"type": "unheard_of", "schema_version": "2"}')           # unknown type
        done = json.loads(encode(TaskEvent(mission_id=mission, task_id=result.schedule.assignments[0].task_id,
                                           agent_id="r1", event="failed", reason="forged")))
        bus.publish(events, json.dumps({**done, "schema_version": "1"}).encode())      # protocol 1
        bus.publish(events, encode(BlockPose(block_id="b01", position_m=(0, 0, 0.02), quaternion_wxyz=(1, 0, 0, 0),
                                             moved_by="r1")))                           # a pose where events go
        # A valid pose of a block the world does not have, standing on a cell outside the target.
        ghost = BlockPose(block_id="b99", position_m=(0.28, -0.28, 0.02), quaternion_wxyz=(1, 0, 0, 0), moved_by="h1")
        bus.publish(Keys.block("b99"), encode(ghost))
        bus.publish(Keys.block("b01"), encode(ghost))  # the same pose on another block's key

    r = run(on_start=junk)
    assert r.report.outcome == ExecutionOutcome.VERIFIED, r.report.message
    assert not [e for e in r.report.event_log if e.reason == "forged"]


def test_a_remove_that_must_wait_says_what_it_waited_for():
    """`remove:C,R@0done` of a cell the plan fills later: due at once, applied when the cell is
    filled, and the record says so (the demo prints it and puts it in its JSON)."""
    result = plan(L, default_world(), parameters=PARAMS)
    last = max(result.schedule.assignments, key=lambda a: a.start_s)
    r = run(result=result, faults=[f"remove:{last.cell[0]},{last.cell[1]}@0done"])
    assert r.report.ok, r.report.message
    (fault,) = r.faults
    assert fault.applied and fault.due_s is not None and fault.at_s >= fault.due_s
    assert fault.waited_for.startswith(f"[{last.cell[0]}, {last.cell[1]}] was filled"), fault.waited_for
    assert "waited until" in fault.describe()


def test_an_unexpected_error_withdraws_what_was_sent_and_fails_with_the_reason(caplog):
    """A bug inside the loop must not leave sent tasks running unsupervised: they are withdrawn,
    the traceback is logged, and the mission fails saying why."""
    calls = []

    def broken(d):
        calls.append(1)
        done = sum(t.status == TaskStatus.DONE for t in d.records.values())
        if done >= 2 and any(t.status in (TaskStatus.RELEASED, TaskStatus.ACCEPTED) for t in d.records.values()):
            raise RuntimeError("a bug in a hook")

    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    hub = InMemoryBus.Hub()
    stop = threading.Event()
    for a in world.agents:
        threading.Thread(target=ScriptedAgent(InMemoryBus(hub), a.id, a.kind, speed=2).run, args=(stop,),
                         daemon=True).start()
    cancels = []
    watcher = InMemoryBus(hub)
    watcher.subscribe(Keys.TASKS_ALL, lambda k, p: cancels.append(decode(p)) if b"task_cancel" in p else None)
    try:
        report = Dispatcher(InMemoryBus(hub), result, speed=2, hooks=[broken]).run(wait_for_agents_s=5)
    finally:
        stop.set()
    hub.drain()
    assert report.outcome == ExecutionOutcome.FAILED
    assert report.message == "internal error: RuntimeError: a bug in a hook"
    assert cancels and all(c.reason == "the planner failed" for c in cancels)
    assert "Traceback" in caplog.text and "a bug in a hook" in caplog.text
    assert all(t.status in (TaskStatus.DONE, TaskStatus.STARTED, TaskStatus.CANCELLED) for t in report.tasks)
