"""The documented status enums: of a mission, of one task during execution, and of an execution.

They are `str` enums, so that JSON, SQLite and the HTTP answers carry the same words as before
("executing", "done", ...), and a comparison with the plain word still holds.

MissionStatus: planned -> queued -> executing -> done | failed | cancelled
TaskStatus:    waiting -> released -> accepted -> started -> done | failed   (cancelled: withdrawn)
ExecutionOutcome: how one run of the dispatcher ended
TaskKind:      what a task does: place a block on a cell, or clear one back to a stock
RepairReason, RepairDecision: why the plan was repaired while it ran, and how
"""

from __future__ import annotations

from enum import StrEnum

__all__ = ["ExecutionOutcome", "MissionStatus", "RepairDecision", "RepairReason", "TaskKind", "TaskStatus"]


class MissionStatus(StrEnum):
    PLANNED = "planned"        # a checked plan, not asked to run
    QUEUED = "queued"          # asked to run, waiting for the mission before it
    EXECUTING = "executing"    # the dispatcher is running it (or will resume it after a restart)
    DONE = "done"              # every task done and the table verified
    FAILED = "failed"          # ended without a verified table; the message says why
    CANCELLED = "cancelled"    # stopped by request

    @property
    def terminal(self) -> bool:
        return self in (MissionStatus.DONE, MissionStatus.FAILED, MissionStatus.CANCELLED)


class TaskStatus(StrEnum):
    WAITING = "waiting"        # not yet sent: something it must follow is not done
    RELEASED = "released"      # the assignment was sent, not yet acknowledged
    ACCEPTED = "accepted"      # the agent has it queued
    STARTED = "started"        # the agent is doing it
    DONE = "done"              # the agent reported it done
    FAILED = "failed"          # the agent reported a failure
    CANCELLED = "cancelled"    # withdrawn: no longer part of the plan


class ExecutionOutcome(StrEnum):
    VERIFIED = "verified"          # every task done and the blocks' poses match the target
    NOT_VERIFIED = "not_verified"  # every task done, but the table does not match the target
    FAILED = "failed"              # the run broke off: an invalid message, a worker crash, the deadline...
    IMPOSSIBLE = "impossible"      # the agents left cannot finish the remaining work (the message says why)
    CANCELLED = "cancelled"        # cancelled by request
    SHUTDOWN = "shutdown"          # the planner is stopping; the mission resumes at the next start
    LEASE_LOST = "lease_lost"      # this replica lost the dispatch lease: another one carries the mission on


class TaskKind(StrEnum):
    PLACE = "place"            # put a block on a target cell
    CLEAR = "clear"            # take a block off a cell it should not be on, back to a stock


class RepairReason(StrEnum):
    AGENT_LOST = "agent_lost"      # its liveliness token dropped or its process died
    TASK_FAILED = "task_failed"    # a failed event, or a done task whose block is not where it should be
    LATE = "late"                  # an agent runs behind the plan
    CELL_CHANGED = "cell_changed"  # a block appeared on or left a cell without a task saying so
    BLOCK_MOVED = "block_moved"    # a block a waiting task needs is no longer where it was
    FEEDBACK = "feedback"          # a person's follow-up while the mission runs
    PROTECTIVE_STOP = "protective_stop"  # the safety monitor held an arm, or a person kept reaching for its cell


class RepairDecision(StrEnum):
    SHIFT = "shift"                # same agents, same order: only the times move
    REALLOCATE = "reallocate"      # the remaining work was solved again (warm-started from the plan)
