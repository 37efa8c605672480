"""Hearing back from the agents: assignments nobody accepted are sent again, and a `done` counts
only once the table shows its block where the task put it.

- Messages sent while a client reconnects are lost (STACK-NOTES): an assignment not accepted
  within RESEND_AFTER_S goes out again, and after MAX_SENDS it counts as refused. Agents ignore
  repeats.
- The block's pose travels on another key than the event, and may come a moment later. A `done`
  whose block the table does not show on its cell waits CONFIRM_WITHIN_S from its *arrival*; before
  it is failed, every pose already in the inbox is taken in, so a planner that was busy never fails
  a task whose block did arrive.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from agents.protocol import FailureCode
from planner_service.domain.status import TaskKind, TaskStatus

from .release import assignment, send, withdraw
from .tasks import ACTIVE, TaskRecord

if TYPE_CHECKING:
    from .dispatcher import Dispatcher

__all__ = ["CONFIRM_WITHIN_S", "MAX_SENDS", "RESEND_AFTER_S", "landed", "resend_unacknowledged", "settle_dones"]

RESEND_AFTER_S = 5.0
MAX_SENDS = 3            # an assignment never acknowledged after this many sends counts as refused
CONFIRM_WITHIN_S = 1.0   # a 'done' whose block's pose has not shown it in place by then is a failure


def landed(d: Dispatcher, record: TaskRecord) -> bool:
    """Is the task's block where the task puts it, as the table sees it?"""
    where = d.table.cell_of(record.block_id)
    return where == (record.cell if record.kind == TaskKind.PLACE else None)


def resend_unacknowledged(d: Dispatcher) -> None:
    now = time.monotonic()
    for record in d.state.with_status(TaskStatus.RELEASED):
        if record.sent_at is None or now - record.sent_at <= RESEND_AFTER_S:
            continue
        if record.sends >= MAX_SENDS:
            withdraw(d, record.agent_id, record.wire_id, "withdrawn")
            record.ended_s = d.now()
            d.carry_out(d.adaptation.task_failed(record, record.agent_id, FailureCode.OTHER,
                                                 f"never acknowledged the assignment ({record.sends} sends)"))
            continue
        message = assignment(d, record)
        if message is not None:
            record.sent_at, record.sends = now, record.sends + 1
            send(d, record.agent_id, message)


def settle_dones(d: Dispatcher) -> None:
    """Dones waiting for their block's pose: confirmed when the table shows it, failed when it has
    not within CONFIRM_WITHIN_S of the done's arrival, with every pose that arrived taken in first."""
    waiting = [r for r in d.records.values() if r.done_at is not None and r.status in ACTIVE]
    if not waiting:
        return
    if any(time.monotonic() > r.done_at + CONFIRM_WITHIN_S for r in waiting):
        for item in d.inbox.drain_poses():
            d.take_pose(item)
    for record in waiting:
        if record.done_at is None or record.status not in ACTIVE:
            continue
        if landed(d, record):
            d.confirm(record)
        elif time.monotonic() > record.done_at + CONFIRM_WITHIN_S:
            record.done_at = None
            where = d.table.cell_of(record.block_id)
            place = f"on [{where[0]}, {where[1]}]" if where else "on no cell"
            d.carry_out(d.adaptation.task_failed(record, record.agent_id, FailureCode.MISPLACED,
                                                 f"reported done, but block {record.block_id} is {place}"))
