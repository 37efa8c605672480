"""Picking a mission up again: after a restart of the planner, from its log and the last revision
persisted, corrected by what the agents report (events sent while the planner was down are lost on
the bus); and after a router outage, from what the agents report alone.

An assignment the agents do not hold any more was lost: it goes out again under the same id (an
agent ignores a repeat of a task it holds, and answers one it finished with its `done` again), so
no task is ever done twice. The agents are asked once the run hears the mission's events
(Dispatcher.resume): a task an agent has in hand when it answers ends later, and its `done`, sent
before the run starts, waits in the inbox for the start (issue 26: between the answer and the run's
subscription it reached nobody, the task stayed `started` and the mission waited for it).

Plan times stay one clock across the pick-up: a paced mission's clock goes on from the latest plan
time its log holds (clock.py), and after an outage a task the agents finished meanwhile ended by
the time it is heard of. Else a task started afterwards would overlap, in the plan, its agent's
tasks done before it, and the checker would refuse every revision from then on.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from agents.protocol import AgentProgress, BlockPose, PlanUpdate, TaskEvent, TaskRef
from planner_service.domain.status import TaskStatus

from .link_watch import ask_progress
from .tasks import FINISHED, TaskRecord

if TYPE_CHECKING:
    from .dispatcher import Dispatcher

__all__ = ["catch_up", "resume"]

log = logging.getLogger("tessera.dispatcher")


def resume(d: Dispatcher, events: list[TaskEvent], poses: list[BlockPose], progress: list[AgentProgress],
           plan: PlanUpdate | None = None) -> None:
    """A restarted planner's (or a new lease holder's) run, before it starts: the mission as the
    log, the last revision and the agents have it, and its clock going on from there."""
    _pick_up(d, events, poses, progress, plan)
    if d.paced:
        d.clock.go_on_from(_latest_plan_s(d, plan))


def _pick_up(d: Dispatcher, events: list[TaskEvent], poses: list[BlockPose], progress: list[AgentProgress],
             plan: PlanUpdate | None, now_s: float | None = None) -> None:
    if plan is not None:
        _restore(d, plan)
    for pose in poses:
        d.table.update(pose)
    for event in events:
        record = d.state.by_wire(event.task_id)
        if record is None:
            continue
        d.event_log.append(event)
        _replay(d, record, event.event)
    _from_progress(d, progress, now_s)
    d.state.refresh()


def _latest_plan_s(d: Dispatcher, plan: PlanUpdate | None) -> float:
    """The latest plan time the picked-up mission holds: its tasks' ends and starts (done ones, and
    those under way), and the last revision's. The run that wrote them counted plan seconds from its
    own start; this one's clock starts there, so that nothing it hears is placed before them (a
    task started now, at plan second 0, would overlap its agent's tasks done before the restart)."""
    times = [t for r in d.records.values() for t in (r.plan_start_s, r.plan_end_s) if t is not None]
    if plan is not None:
        times += [plan.replan.at_s, plan.replan.plan_time_s]
    return max(times, default=0.0)


def _replay(d: Dispatcher, record: TaskRecord, event: str) -> None:
    if record.status in FINISHED:
        return
    if event == "done":
        record.plan_start_s = record.plan_start_s if record.plan_start_s is not None else record.planned_start_s
        record.plan_end_s = record.planned_end_s
        d.state.move(record, TaskStatus.DONE)
    elif event == "started" and record.status != TaskStatus.STARTED:
        record.plan_start_s = record.planned_start_s
        d.state.move(record, TaskStatus.STARTED)
    elif event == "accepted" and record.status in (TaskStatus.WAITING, TaskStatus.RELEASED):
        d.state.move(record, TaskStatus.ACCEPTED)


def _from_progress(d: Dispatcher, progress: list[AgentProgress], now_s: float | None) -> None:
    """What the agents report; `now_s`: the plan time now, when the run's clock is running (a
    catch-up): a task they finished meanwhile ended by then, whatever the plan said (else it would
    overlap its agent's next task, started now)."""
    for report in progress:
        for finished in report.finished:
            record = d.state.by_wire(finished.task_id)
            if finished.mission_id != d.mission_id or record is None or not finished.ok or record.status in FINISHED:
                continue
            record.plan_start_s = record.plan_start_s if record.plan_start_s is not None else record.planned_start_s
            record.plan_end_s = record.planned_end_s if now_s is None else min(record.planned_end_s, now_s)
            record.plan_start_s = min(record.plan_start_s, record.plan_end_s)
            d.state.move(record, TaskStatus.DONE)
            if finished.block_pose is not None and d.gate.admit(None, finished.block_pose):
                d.table.update(finished.block_pose)
                d.on_pose(finished.block_pose)
            d.on_event(TaskEvent(mission_id=d.mission_id, task_id=finished.task_id, agent_id=report.agent_id,
                                 event="done"))
        in_hand = {report.current, *report.queued} - {None}
        for record in list(d.records.values()):
            if record.agent_id == report.agent_id and record.status in (TaskStatus.ACCEPTED, TaskStatus.STARTED) \
                    and f"{d.mission_id}/{record.wire_id}" not in in_hand:
                d.state.move(record, TaskStatus.WAITING, resend=True)  # the assignment was lost: send it again
    reporting = {p.agent_id for p in progress}
    for record in list(d.records.values()):
        if record.status in (TaskStatus.ACCEPTED, TaskStatus.STARTED) and record.agent_id not in reporting:
            d.state.move(record, TaskStatus.WAITING, resend=True)


def _restore(d: Dispatcher, plan: PlanUpdate) -> None:
    """The last revision persisted: every task as it stood, the revision count going on from it."""
    for task in plan.tasks:
        ref = TaskRef.parse_or_none(task.task_id)
        if ref is None:
            continue
        ref = TaskRef(ref.kind, ref.cell, ref.block, ref.round, task.attempt)
        record = d.records.get(task.task_id) or TaskRecord(ref, task.agent_id, task.block_id, None, 0.0, 0.0, 0.0)
        record.ref, record.agent_id, record.block_id = ref, task.agent_id, task.block_id
        record.cell = tuple(task.cell) if task.cell else None
        record.destination_m = tuple(task.destination_m) if task.destination_m else None
        record.planned_start_s, record.planned_end_s = task.planned_start_s, task.planned_end_s
        record.source_id = task.source_id or record.source_id
        record.stock_id = task.stock_id or record.stock_id
        record.booked_s = task.booked_s if task.booked_s is not None else (record.booked_s or record.planned_duration_s)
        record.status = TaskStatus(task.status) if task.status in ("done", "cancelled") else TaskStatus.WAITING
        if record.status == TaskStatus.DONE:
            record.plan_start_s, record.plan_end_s = task.planned_start_s, task.planned_end_s
        d.records[task.task_id] = record
    d.state.replans[:] = [plan.replan]
    d.state.revision = plan.revision
    d.state.makespan_s = plan.replan.makespan_after_s
    d.state.bump()


def catch_up(d: Dispatcher, agents: list[str]) -> None:
    """After a router outage: what the agents did while nobody heard them (their progress), as a
    restarted planner does, then on with the work."""
    reports = ask_progress(d.bus, agents)
    # The same run, its clock running: nothing to go on from, but nothing reported done ends after now.
    _pick_up(d, [], [], reports, None, d.now() if d.paced else None)
    in_hand = {item for r in reports for item in (r.current, *r.queued) if item}
    for record in d.state.with_status(TaskStatus.RELEASED):
        if f"{d.mission_id}/{record.wire_id}" not in in_hand:
            record.sent_at = 0.0  # lost with the router: sent again now, not after RESEND_AFTER_S
    d.republish()  # a revision published while the router was away reached nobody
    lasted = d.link.recovered()
    log.warning("mission %s: the Zenoh router was away for %.1f s; resumed from the progress of %s",
                d.mission_id, lasted, ", ".join(r.agent_id for r in reports) or "no agent")
