"""Releasing tasks: a task goes to its agent when everything it waits for is done (plan_state.py's
dependencies: its agent's previous task, its order rules, the clear its block or cell waits for,
the tasks it conflicts with that the plan put earlier), its agent is there, and its block lies
where a task can take it. The message carries the block where the table says it is now, and is
written in the version the agent speaks.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

from agents.protocol import ClearAssignment, TaskAssignment, TaskCancel, Therblig, encode
from planner_service.domain.durations import estimate_task
from planner_service.domain.status import TaskKind, TaskStatus

from .repairs import excluded_agents
from .tasks import ACTIVE, TaskRecord

if TYPE_CHECKING:
    from .dispatcher import Dispatcher

__all__ = ["assignment", "release_ready", "send", "withdraw"]


def release_ready(d: Dispatcher) -> TaskRecord | None:
    """Send every task that is ready; the first one found whose block is no longer free, if any
    (the caller has the table reconciled: another block, or a repair)."""
    free = set(d.table.free_blocks())
    for record in d.state.ready():
        if record.agent_id not in d.adaptation.available or record.agent_id in excluded_agents(record):
            continue  # its agent is gone, or may not have it again: a repair is giving it to another
        if record.kind == TaskKind.PLACE and record.block_id not in free:
            return record
        message = assignment(d, record)
        if message is None:
            continue
        d.state.move(record, TaskStatus.RELEASED)
        record.released_s, record.sent_at, record.sends = d.now(), time.monotonic(), 1
        send(d, record.agent_id, message)
    return None


def send(d: Dispatcher, agent_id: str, message) -> None:
    if d.fenced():  # another replica holds the lease: nothing more from this one (its loop stops next turn)
        return
    if isinstance(message, (TaskAssignment, ClearAssignment)):
        d.given.add((agent_id, message.block_id))  # a block this agent was given, in this mission
    d.bus.publish(d.sessions.tasks_key(agent_id), encode(message, d.versions.of(agent_id)))


def withdraw(d: Dispatcher, agent_id: str, wire_id: str, reason: str) -> None:
    send(d, agent_id, TaskCancel(mission_id=d.mission_id, task_id=wire_id, agent_id=agent_id, reason=reason, epoch=d.epoch))


def assignment(d: Dispatcher, record: TaskRecord) -> TaskAssignment | ClearAssignment | None:
    """The message for a task about to go, with the block where the table says it is now."""
    agent = d.world.agent(record.agent_id)
    block_xy = d.table.xy(record.block_id)
    common = dict(mission_id=d.mission_id, task_id=record.wire_id, agent_id=record.agent_id,
                  block_id=record.block_id, block_position_m=block_xy, planned_start_s=round(record.planned_start_s, 3),
                  planned_duration_s=round(record.planned_duration_s, 3), epoch=d.epoch)
    if record.kind == TaskKind.CLEAR:
        destination = _destination(d, record, agent, block_xy)
        if destination is None:
            return None
        record.stock_id, record.destination_m = destination
        estimate = estimate_task(agent, block_xy, record.destination_m)
        record.mean_s = estimate.mean_s
        return ClearAssignment(**common, destination_m=record.destination_m, stock_id=record.stock_id,
                               therbligs=_therbligs(estimate))
    cell_xy = d.world.grid.cell_center_m(record.cell)
    estimate = estimate_task(agent, block_xy, cell_xy)
    record.mean_s = estimate.mean_s  # from where the block lies now: what the agent is asked to do
    return TaskAssignment(**common, cell=record.cell, cell_position_m=cell_xy, therbligs=_therbligs(estimate))


def _destination(d: Dispatcher, record: TaskRecord, agent, block_xy):
    """The slot the plan chose, while it is free; else the nearest free one the agent reaches."""
    taken = [r.destination_m for r in d.records.values()
             if r is not record and r.status in ACTIVE and r.destination_m]
    slots = [(stock, xy) for stock, xy in d.table.free_slots(taken) if agent.reaches(xy)]
    planned = (record.stock_id, record.destination_m)
    if record.destination_m is not None and any(math.dist(xy, record.destination_m) < 1e-6 for _, xy in slots):
        return planned
    return min(slots, key=lambda s: math.dist(s[1], block_xy)) if slots else None


def _therbligs(estimate) -> list[Therblig]:
    return [Therblig(name=n, mean_s=m, sigma_s=sd) for n, m, sd in estimate.therbligs]
