"""What reaches the dispatcher's loop, from the bus's threads, its owner and the repair worker: one
queue, read by the loop alone, so that the plan in force has a single writer.

Every item carries `at`, the wall clock (time.monotonic) when it reached the planner: the times of
the plan are taken from there, never from when the loop got round to an item. `drain_poses` takes
the block poses already waiting, ahead of their turn: a `done` is judged against every pose that
has arrived, not only against those the loop has read.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

import cp_models as cp
from agents.protocol import BlockPose, TaskEvent

from .claims import Judged

__all__ = ["AgentAlive", "CancelRequested", "ClaimJudged", "EventReceived", "FeedbackReceived", "Inbox", "InboxItem",
           "LeaseLost", "PoseReceived", "ProfileReceived", "RepairFinished", "ShutdownRequested"]


def _now() -> float:
    return time.monotonic()


@dataclass(frozen=True)
class AgentAlive:
    agent_id: str
    alive: bool
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class ProfileReceived:
    """The protocol versions an agent said it speaks (its agent_profile), asked when it came alive."""

    agent_id: str
    versions: tuple[str, ...]
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class EventReceived:
    event: TaskEvent
    sender: str  # the {agent} of its key, which the router's access rules vouch for
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class PoseReceived:
    pose: BlockPose
    sender: str | None = None  # the key's sender from the bus ("" on a bare key); None: not from the bus
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class ClaimJudged:
    """A claim the sensing was asked about, with its verdict (claims.py)."""

    judged: Judged
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class CancelRequested:
    reason: str
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class FeedbackReceived:
    problem: cp.SchedulingProblem
    text: str                         # the follow-up as said, and what it was read as
    answer: Future = field(default_factory=Future, compare=False)  # the repair's Replan, or why there is none
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class ShutdownRequested:
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class LeaseLost:
    """Another replica dispatches the mission now (its lease expired or was taken): stop at once."""

    why: str
    at: float = field(default_factory=_now, compare=False)


@dataclass(frozen=True)
class RepairFinished:
    """A repair computed off the loop (repairs.py), back for the loop to apply if it still fits."""

    result: Any
    at: float = field(default_factory=_now, compare=False)


InboxItem = (AgentAlive | ProfileReceived | EventReceived | PoseReceived | ClaimJudged | CancelRequested | FeedbackReceived
             | ShutdownRequested | LeaseLost | RepairFinished)


class Inbox:
    def __init__(self) -> None:
        self._items: deque[InboxItem] = deque()
        self._ready = threading.Condition()

    def put(self, item: InboxItem) -> None:
        with self._ready:
            self._items.append(item)
            self._ready.notify()

    def get(self, timeout_s: float = 0.1) -> InboxItem | None:
        with self._ready:
            if not self._items:
                self._ready.wait(timeout_s)
            return self._items.popleft() if self._items else None

    def drain_poses(self) -> list[PoseReceived]:
        """The poses waiting now, in order, taken out; the rest keep their places."""
        with self._ready:
            poses = [i for i in self._items if isinstance(i, PoseReceived)]
            if poses:
                self._items = deque(i for i in self._items if not isinstance(i, PoseReceived))
            return poses

    def __len__(self) -> int:
        with self._ready:
            return len(self._items)
