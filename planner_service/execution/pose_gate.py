"""The gate every block pose from the bus passes before the planner believes it: a valid
`block_pose` (the protocol refuses NaN and infinity already), on its own block's key, of a block
of the world, in a place the world can hold (domain/poses.py). What fails is logged (DropLog: a
line per key and reason every 10 s) and counted per sender, never put on the table and never stored.

The sender is the key's last chunk (protocol 5: `tessera/world/blocks/{block}/{sender}`, which the
router's access rules vouch for under a users file), and such a pose must name its sender as
`moved_by` too, but for the sensing's (the `observer` may say whom it saw move a block). On the
bare key of protocol 4 the sender is unknown (`Heard.sender` ""), and the counts fall back on the
name the pose claims (`moved_by`; an invalid payload's too, if it is JSON with one), bounded
(MAX_SENDERS names, each cut to SENDER_CHARS) because whoever publishes chooses them. A payload
that names no sender counts under UNREADABLE. What the planner then does with a pose that passed
(take it, or confirm it first) is claims.py's.

One gate serves the planner: the mission manager's, shared with every dispatcher it runs, so that
`GET /v1/agents` shows one count (`refused_poses`). Thread-safe: the bus calls it from its threads.
"""

from __future__ import annotations

import json
import logging
import threading
from collections import Counter
from dataclasses import dataclass

from agents.inbound import DropLog, receive
from agents.protocol import BlockPose, Keys
from planner_service.domain.poses import impossible
from planner_service.domain.world import World

__all__ = ["INVALID", "MAX_SENDERS", "NOT_THE_SENDER", "OTHER_SENDERS", "Heard", "PoseGate", "UNREADABLE", "WRONG_KEY"]

MAX_SENDERS = 256          # distinct sender names counted; more go under OTHER_SENDERS
SENDER_CHARS = 64          # a sender's name is counted under its first this many characters
UNREADABLE = "(unreadable)"  # the sender of a payload that names none
INVALID = "not a valid block_pose (a NaN or infinity, a field missing or unknown: docs/protocol.md)"
OTHER_SENDERS = "(others)"
WRONG_KEY = "a pose of another block than its key's"
NOT_THE_SENDER = "a pose whose moved_by is not the sender in its key"


@dataclass(frozen=True)
class Heard:
    """A pose the world can hold, and who sent it: the key's sender (protocol 5), "" when the key
    names none (protocol 4's bare key)."""

    pose: BlockPose
    sender: str


class PoseGate:
    def __init__(self, world: World, logger: logging.Logger, drops: DropLog | None = None):
        self.world = world
        self.drops = drops or DropLog(logger)
        self._refused: dict[str, Counter[str]] = {}
        self._lock = threading.Lock()

    def receive(self, key: str, payload: bytes) -> Heard | None:
        """The pose in `payload` and its sender if the world can hold it; None, logged and counted, if not."""
        parsed = Keys.pose_key_of(key)
        sender = parsed[1] if parsed else ""
        pose = receive(key, payload, BlockPose, self.drops)
        if pose is None:
            self._count(sender or _claimed_sender(payload), INVALID)
            return None
        if sender and sender != Keys.OBSERVER and pose.moved_by != sender:
            self._refuse(key, pose, NOT_THE_SENDER, sender)
            return None
        return Heard(pose, sender) if self.admit(key, pose, sender) else None

    def admit(self, key: str | None, pose: BlockPose, sender: str = "") -> bool:
        """Whether the world can hold this pose (that came on `key`; None: not from the bus, a
        worker's progress report or the store, say); a refusal is logged and counted."""
        parsed = Keys.pose_key_of(key) if key is not None else None
        why = WRONG_KEY if key is not None and (parsed is None or parsed[0] != pose.block_id) else \
            impossible(self.world, pose.block_id, pose.position_m, pose.quaternion_wxyz, pose.sim_time_s)
        if why is None:
            return True
        self._refuse(key, pose, why, sender)
        return False

    def _refuse(self, key: str | None, pose: BlockPose, why: str, sender: str) -> None:
        who = sender or pose.moved_by
        self.drops.drop(key or Keys.block(pose.block_id), f"{why} (from {who[:SENDER_CHARS]!r})",
                        f"block {pose.block_id!r} at {list(pose.position_m)}")
        self._count(who, why)

    def _count(self, sender: str, why: str) -> None:
        sender = sender[:SENDER_CHARS]
        with self._lock:
            if sender not in self._refused and len(self._refused) >= MAX_SENDERS:
                sender = OTHER_SENDERS
            self._refused.setdefault(sender, Counter())[why] += 1

    def refused(self) -> dict[str, dict[str, int]]:
        """Poses refused since the start, per sender (the key's; on a bare key, the pose's own
        `moved_by`) and reason."""
        with self._lock:
            return {sender: dict(reasons) for sender, reasons in sorted(self._refused.items())}


def _claimed_sender(payload: bytes) -> str:
    """Who an invalid pose says moved the block (its `moved_by`, if it is JSON with one), else UNREADABLE."""
    try:
        sender = json.loads(payload).get("moved_by")
    except (ValueError, AttributeError, RecursionError):
        return UNREADABLE
    return sender if isinstance(sender, str) and sender else UNREADABLE
