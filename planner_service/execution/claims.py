"""Which block poses the planner takes outright, and which it confirms against the table's sensing
first (protocol 5; docs/protocol.md, "What the planner believes").

Outright: a pose from the sensing itself (the `observer` sender, `tessera/world/blocks/{block}/observer`),
or one from the agent whose own task moves that block (the dispatcher knows which: a task of that
agent with that block, sent or done). Any other pose is a claim: an agent reporting a block it was
not given, a person's tablet, a pose on protocol 4's bare key (no sender anyone vouches for). The
planner puts no claim on its table. It asks the sensing (`tessera/world/sensing`, a `sensed_table`)
where the block is, and the verdict is one of:

- confirmed: the sensing has the block where the claim says (within CONFIRM_M, turned alike within
  CONFIRM_TURN_DEG); the table takes the sensing's pose;
- contradicted: the sensing has it elsewhere; the claim is dropped, and the sensing's pose, the
  truth, is what the table takes if it differs;
- unconfirmed: no sensing answered within SENSING_TIMEOUT_S (a deployment without one): dropped.

Verdicts are counted per sender (GET /v1/agents, `claims`). The dispatcher counts a mission's
contradicted claims per agent and quarantines one with more than MAX_CONTRADICTED (dispatcher.py).
Thread-safe: the bus answers on its threads; `judge` hands the verdict to `on_judged` there.
"""

from __future__ import annotations

import logging
import math
import threading
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from pydantic import ValidationError

from agents.bus import Bus
from agents.inbound import DropLog
from agents.protocol import BlockPose, Keys, SensedTable, read

from .pose_gate import MAX_SENDERS, OTHER_SENDERS, SENDER_CHARS, Heard

__all__ = ["CONFIRM_M", "CONFIRM_TURN_DEG", "Claims", "Judged", "MAX_CONTRADICTED", "SENSING_TIMEOUT_S", "UNKNOWN_SENDER", "Verdict", "sensed_table"]

CONFIRM_M = 0.02  # half a block: where the sensing and a true claim may differ (a block settling)
CONFIRM_TURN_DEG = 15.0  # the same tolerance as "upright" (domain/table.py)
SENSING_TIMEOUT_S = 1.0  # how long a claim waits for the sensing's answer
MAX_CONTRADICTED = 3  # contradicted claims an agent may make in a mission; one more and it is quarantined
UNKNOWN_SENDER = "(unknown sender)"  # a claim on protocol 4's bare key, counted under this name


class Verdict(StrEnum):
    CONFIRMED = "confirmed"
    CONTRADICTED = "contradicted"
    UNCONFIRMED = "unconfirmed"


@dataclass(frozen=True)
class Judged:
    claim: BlockPose
    sender: str  # "" on a bare key
    verdict: Verdict
    sensed: BlockPose | None  # the sensing's pose of the block (None: no sensing answered)


def agrees(claim: BlockPose, sensed: BlockPose) -> bool:
    """The claim and the sensing put the block in the same place, turned alike."""
    turn = abs(sum(a * b for a, b in zip(claim.quaternion_wxyz, sensed.quaternion_wxyz)))
    return math.dist(claim.position_m, sensed.position_m) <= CONFIRM_M and turn >= math.cos(math.radians(CONFIRM_TURN_DEG) / 2)


def sensed_table(replies: list[bytes]) -> SensedTable | None:
    """The first reply that is a sensed_table (None: no sensing answered, or none readably)."""
    for reply in replies:
        try:
            return read(SensedTable, reply)
        except ValidationError:
            continue
    return None


class Claims:
    def __init__(self, bus: Bus, logger: logging.Logger, drops: DropLog | None = None):
        self.bus = bus
        self.drops = drops or DropLog(logger)
        self._counts: dict[str, Counter[str]] = {}
        self._lock = threading.Lock()

    def judge(self, heard: Heard, on_judged: Callable[[Judged], None]) -> None:
        """Ask the sensing about the claim; `on_judged(verdict)` once it answered or timed out."""

        def answered(replies: list[bytes]) -> None:
            on_judged(self.verdict(heard, sensed_table(replies)))

        self.bus.query_nowait(Keys.SENSING, b"", answered, timeout_s=SENSING_TIMEOUT_S)

    def verdict(self, heard: Heard, table: SensedTable | None) -> Judged:
        claim = heard.pose
        sensed = next((p for p in table.poses if p.block_id == claim.block_id), None) if table else None
        if sensed is None:
            verdict = Verdict.UNCONFIRMED
        else:
            verdict = Verdict.CONFIRMED if agrees(claim, sensed) else Verdict.CONTRADICTED
        self._count(heard.sender or UNKNOWN_SENDER, verdict)
        if verdict is not Verdict.CONFIRMED:
            why = (
                "the table's sensing has it elsewhere"
                if verdict is Verdict.CONTRADICTED
                else f"no sensing answered {Keys.SENSING} within {SENSING_TIMEOUT_S:g} s"
            )
            self.drops.drop(
                Keys.block(claim.block_id, heard.sender),
                f"a claim not taken ({verdict.value}: {why})",
                f"block {claim.block_id!r} at {list(claim.position_m)} by {claim.moved_by[:SENDER_CHARS]!r}",
            )
        return Judged(claim, heard.sender, verdict, sensed)

    def _count(self, sender: str, verdict: Verdict) -> None:
        sender = sender[:SENDER_CHARS]
        with self._lock:
            if sender not in self._counts and len(self._counts) >= MAX_SENDERS:
                sender = OTHER_SENDERS
            self._counts.setdefault(sender, Counter())[verdict.value] += 1

    def counts(self) -> dict[str, dict[str, int]]:
        """Claims judged since the start, per sender and verdict."""
        with self._lock:
            return {sender: dict(c) for sender, c in sorted(self._counts.items())}
