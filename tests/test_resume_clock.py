"""A paced mission picked up again (a restarted planner, a replica that took over the lease) goes
on from the plan time its log left off at, not from 0; after a router outage, what the agents
finished meanwhile ended by the time it is heard of.

Found by tests/test_replicas_failover.py without `--no-safety`: the new lease holder's clock began
at plan second 0, so h1's next task, started after the takeover, began in the plan before the
tasks h1 had done before it; the first revision after that failed the schedule checker ("agent h1
does place_1_5 and place_3_6 at the same time"), and so did the greedy repair, which works from the
same tasks. In-process here: the log of the first run is replayed into a new dispatcher, which
finishes the mission with paced instant agents on an in-memory bus."""

from __future__ import annotations

import time

import pytest
from test_dispatcher import PARAMS, L, run

from agents.bus import InMemoryBus
from agents.protocol import AgentProgress, BlockPose, Keys, SafetyPose, TaskEvent, TaskProgress, encode
from planner_service.domain.status import ExecutionOutcome, TaskStatus
from planner_service.domain.world import default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.resume import catch_up
from planner_service.execution.revision_check import check_revision
from planner_service.execution.safety_watch import SafetyWatch
from planner_service.pipeline import plan

SPEED = 8.0
TOL_S = 0.002
GRACE_S = 1.0  # wall s the mission waits for the monitor (10 in service): r1 has work left for longer


@pytest.fixture(scope="module")
def lab():
    """The world, the plan, and h1's first two tasks: done before the restart."""
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    firsts = sorted((a for a in result.schedule.assignments if a.agent_id == "h1"), key=lambda a: a.start_s)[:2]
    return world, result, firsts


def pick_up(d, world, firsts) -> None:
    """The first run's log, replayed into `d` before it runs: h1 did `firsts`, their blocks lie on
    their cells (no revision was stored, no agent reports a task in hand)."""
    events = [
        TaskEvent(mission_id=d.mission_id, task_id=d.records[a.task_id].wire_id, agent_id="h1", event=e)
        for a in firsts
        for e in ("accepted", "started", "done")
    ]
    poses = [
        BlockPose(
            block_id=a.block_id,
            position_m=(*world.grid.cell_center_m(a.cell), 0.02),
            quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
            moved_by="h1",
            cell=a.cell,
        )
        for a in firsts
    ]
    d.resume(events, poses, lambda: [])


def test_a_resumed_paced_mission_goes_on_from_its_log_and_no_agent_does_two_things_at_once(lab):
    world, result, firsts = lab
    left_off_s = firsts[-1].end_s
    resumed = []

    def picked_up(d) -> None:
        pick_up(d, world, firsts)
        resumed.append(d)

    r = run(result=result, speed=SPEED, before_run=picked_up)
    d = resumed[0]
    assert r.report.outcome == ExecutionOutcome.VERIFIED, r.report.message
    assert all(d.records[a.task_id].plan_end_s == a.end_s for a in firsts), "the log's tasks keep their times"
    for agent in {t.agent_id for t in r.report.tasks}:
        spans = sorted((t.plan_start_s, t.plan_end_s, t.task_id) for t in r.report.tasks if t.agent_id == agent and t.status == TaskStatus.DONE)
        for (_, end, first), (start, _, then) in zip(spans, spans[1:]):
            assert start >= end - TOL_S, f"{agent} does {first} and {then} at the same time"
    after = [t for t in r.report.tasks if t.status == TaskStatus.DONE and t.task_id not in {a.task_id for a in firsts}]
    assert after and min(t.plan_start_s for t in after) >= left_off_s - TOL_S, (
        f"a task started after the restart at plan {min(t.plan_start_s for t in after):.3f} s, before the log's last end {left_off_s:.3f} s"
    )
    overlaps = [e for e in check_revision(d.state) if "at the same time" in e]
    assert overlaps == [], overlaps
    assert r.report.revisions_failed_check == 0


def test_a_resumed_mission_whose_arm_hears_no_monitor_fails_saying_so(lab):
    """The failover's own case: the new holder picks the mission up, its arm has stopped for want of
    a safety monitor, and the mission waits for one and then fails with that reason, not a
    revision the checker refused."""
    world, result, firsts = lab

    def picked_up(d) -> None:
        pick_up(d, world, firsts)
        d.safety = SafetyWatch(d.bus, grace_s=GRACE_S)

    def arm_stops_by_itself(bus, mission_id, result) -> None:
        """r1's safety pose: it has heard no command (no `tessera safety` on this bus)."""
        bus.publish(Keys.pose("r1"), encode(SafetyPose(agent_id="r1", kind="manipulator", seq=0, wall_time_s=time.time(), obeying="silent")))

    r = run(result=result, speed=SPEED, before_run=picked_up, on_start=arm_stops_by_itself)
    assert r.report.outcome == ExecutionOutcome.FAILED
    assert r.report.message.startswith("the safety monitor was never heard: r1 stopped by itself"), r.report.message
    assert r.report.revisions_failed_check == 0


def test_a_task_finished_during_a_router_outage_ended_by_the_time_it_is_heard_of(lab):
    """The same run after a router outage (resume.catch_up): h1 reports done a task the plan has
    ending later than now. It ended by now (else h1's next task, started now, would overlap it)."""
    world, result, firsts = lab
    hub = InMemoryBus.Hub()
    d = Dispatcher(InMemoryBus(hub), result, speed=SPEED)
    d.clock.start()
    record = d.records[firsts[0].task_id]
    for status in (TaskStatus.RELEASED, TaskStatus.ACCEPTED, TaskStatus.STARTED):
        d.state.move(record, status)
    record.plan_start_s = d.now()
    report = AgentProgress(agent_id="h1", finished=[TaskProgress(mission_id=d.mission_id, task_id=record.wire_id, block_id=record.block_id, ok=True)])
    h1 = InMemoryBus(hub)
    h1.serve(Keys.progress("h1"), lambda _: encode(report))
    assert record.planned_end_s > d.now() + 1.0, "the plan has it ending well after now"
    catch_up(d, ["h1"])
    assert record.status == TaskStatus.DONE
    assert record.plan_start_s <= record.plan_end_s <= d.now()
