"""A task while a mission runs: its record, and the one function that changes its status.

A task's status (domain/status.py) moves only along these arrows, through `transition`:

    waiting -> released -> accepted -> started -> done
    waiting, released, accepted -> started, done   an event that overtook another, or what a
                                                    restarted planner learns from the agents
    released, accepted, started -> waiting         a new attempt: it goes out again under a new wire id
                                                    (or, `resend`, the same one: its message was lost)
    any unfinished -> cancelled                    withdrawn: no longer needed, or the run ended
    any unfinished -> failed                       nobody left can do it: the mission is impossible

done, failed and cancelled are final. Anything else is a bug, and raises IllegalTransition.
Identity is the task's `TaskRef` (agents/protocol.py); nothing here reads meaning out of an id.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from agents.protocol import FailureCode, PlannedTask, TaskRef
from planner_service.domain.status import TaskKind, TaskStatus
from planner_service.domain.world import Cell, Point
from planner_service.errors import TesseraError

__all__ = ["ACTIVE", "FINISHED", "OPEN", "Failure", "IllegalTransition", "TaskRecord", "transition"]

OPEN = (TaskStatus.WAITING, TaskStatus.RELEASED, TaskStatus.ACCEPTED)   # not started: may still change
ACTIVE = (TaskStatus.RELEASED, TaskStatus.ACCEPTED, TaskStatus.STARTED)  # sent to its agent
FINISHED = (TaskStatus.DONE, TaskStatus.FAILED, TaskStatus.CANCELLED)

_ALLOWED: dict[TaskStatus, set[TaskStatus]] = {
    TaskStatus.WAITING: {TaskStatus.RELEASED, TaskStatus.ACCEPTED, TaskStatus.STARTED, TaskStatus.DONE,
                         TaskStatus.CANCELLED, TaskStatus.FAILED},
    TaskStatus.RELEASED: {TaskStatus.ACCEPTED, TaskStatus.STARTED, TaskStatus.DONE, TaskStatus.WAITING,
                          TaskStatus.CANCELLED, TaskStatus.FAILED},
    TaskStatus.ACCEPTED: {TaskStatus.STARTED, TaskStatus.DONE, TaskStatus.WAITING, TaskStatus.CANCELLED,
                          TaskStatus.FAILED},
    TaskStatus.STARTED: {TaskStatus.DONE, TaskStatus.WAITING, TaskStatus.CANCELLED, TaskStatus.FAILED},
}


class IllegalTransition(TesseraError):
    """A status change the state machine does not have: a bug in the dispatcher."""


@dataclass(frozen=True)
class Failure:
    agent_id: str
    code: FailureCode
    reason: str


@dataclass
class TaskRecord:
    ref: TaskRef
    agent_id: str                    # "" until a repair gives it to someone
    block_id: str
    cell: Cell | None                # place: the target cell; clear: the cell the block is taken from
    planned_start_s: float
    planned_end_s: float
    booked_s: float                  # the duration booked for its agent's option, before any pace
    effort_millipoints: int = 0
    source_id: str | None = None     # the group of interchangeable blocks it draws from
    destination_m: Point | None = None  # clear: the stock slot its block goes to
    stock_id: str | None = None
    after: str | None = None         # a task that must end first (the clear of its cell's wrong block)
    status: TaskStatus = TaskStatus.WAITING
    stamp: int = 0                   # the plan state's version at its last transition
    failures: list[Failure] = field(default_factory=list)
    reason: str = ""
    released_s: float | None = None  # mission clock, from when the planner sent it and heard of it
    started_s: float | None = None
    ended_s: float | None = None
    sent_at: float | None = None     # wall clock of the last assignment message
    sends: int = 0
    sim_started_s: float | None = None  # the agent's own clock, from its events
    plan_start_s: float | None = None   # plan seconds it really started and ended
    plan_end_s: float | None = None
    done_at: float | None = None     # wall clock a 'done' arrived that the table has not confirmed yet
    done_took_s: float | None = None
    took_seen: bool = False          # done_took_s was observed, not its booking standing in for a lost event
    mean_s: float | None = None      # the world model's mean for it as last sent (a person's learned model's yardstick)
    held_s: float = 0.0              # plan s its agent was held by protective stops while it was under way
    excluded: set[str] = field(default_factory=set)  # agents it may not go to again (a cell contested: protective_stops.py)

    @property
    def task_id(self) -> str:
        return self.ref.task_id

    @property
    def wire_id(self) -> str:
        return self.ref.wire

    @property
    def attempt(self) -> int:
        return self.ref.attempt

    @property
    def kind(self) -> TaskKind:
        return TaskKind(self.ref.kind)

    @property
    def assigned(self) -> bool:
        return bool(self.agent_id)

    @property
    def planned_duration_s(self) -> float:
        return max(0.0, self.planned_end_s - self.planned_start_s)

    @property
    def label(self) -> str:
        if self.kind == TaskKind.CLEAR:
            where = f" off [{self.cell[0]}, {self.cell[1]}]" if self.cell else ""
            return f"clear block {self.block_id}{where}"
        return f"{'block ' + self.block_id if self.block_id else 'a block'} to [{self.cell[0]}, {self.cell[1]}]"

    def planned(self) -> PlannedTask:
        return PlannedTask(task_id=self.task_id, kind=self.kind.value, agent_id=self.agent_id, block_id=self.block_id,
                           cell=self.cell, destination_m=self.destination_m, planned_start_s=round(self.planned_start_s, 3),
                           planned_end_s=round(self.planned_end_s, 3), status=self.status.value, attempt=self.attempt,
                           source_id=self.source_id, booked_s=round(self.booked_s, 3), stock_id=self.stock_id)


def transition(record: TaskRecord, to: TaskStatus, stamp: int, *, resend: bool = False) -> None:
    """Move a task along the state machine above. Back to waiting from an agent's hands is a new
    attempt, unless `resend`: the assignment was lost on the way, and the agent, which ignores a
    repeat of a task it holds, gets the very same one again."""
    if to not in _ALLOWED.get(record.status, set()):
        raise IllegalTransition(f"task {record.wire_id}: {record.status.value} -> {to.value} is not a transition "
                                "of the task state machine")
    if to == TaskStatus.WAITING:
        if not resend:
            record.ref = record.ref.next_attempt()
        record.sent_at, record.sends, record.released_s = None, 0, None
        record.started_s = record.sim_started_s = record.plan_start_s = None
        record.done_at = record.done_took_s = None
        record.took_seen = False
    record.status, record.stamp = to, stamp
