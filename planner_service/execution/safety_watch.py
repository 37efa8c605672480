"""The dispatcher's ear on run-time safety (docs/safety.md): the safety monitor's commands to the
arms (tessera/safety/*/command, at least 20 a second: its heartbeat), and what each arm says in
its own safety pose it obeys (tessera/agents/*/pose).

An arm that hears no command for 200 ms stops by itself and says so in its poses ('silent',
agents/safety/governor.py). A mission with work left for such an arm waits up to GRACE_S for the
monitor (a restarted monitor, a router outage), saying so in the log, and then fails with the
reason. An arm that runs without a monitor ('unmonitored', `--no-safety`) or publishes no safety
pose at all (an agent that predates them) is never waited for: nothing stops it.

It also keeps each arm's last commanded mode and the protective stops it heard begin, for the
live view; every change of an arm's mode, for the dispatcher to hear (a protective stop is a delay,
a cell contested again is re-allocated: dispatcher._watch_safety) and to put on the mission's
stream; and where each person's hands were last, to tell which cell they reached for.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable

from agents.bus import Bus
from agents.inbound import DropLog, receive
from agents.protocol import Keys, SafetyCommand, SafetyPose

__all__ = ["GRACE_S", "SafetyWatch"]

log = logging.getLogger("tessera.dispatcher")

GRACE_S = 10.0  # how long a mission waits for the monitor while an arm with work is stopped for want of it
SAID_S = 0.5  # a silence this long is said in the log once (the arms stopped at 0.2 s)


class SafetyWatch:
    def __init__(self, bus: Bus, *, grace_s: float = GRACE_S, clock: Callable[[], float] = time.monotonic):
        self.bus, self.grace_s, self.clock = bus, grace_s, clock
        self.drops = DropLog(log)
        self.heard_at: float | None = None  # the monitor's last command
        self.modes: dict[str, str] = {}  # arm -> its last commanded mode
        self.stops: dict[str, int] = {}  # arm -> protective stops heard begin
        self._silent_since: dict[str, float] = {}  # arm -> since when its poses say it hears no monitor
        self._changes: list[SafetyCommand] = []  # each command that changed its arm's mode, not yet taken
        self.hands: dict[str, list[tuple[float, float, float]]] = {}  # person -> their hands' centres, last pose
        self._said: set[str] = set()
        self._lock = threading.Lock()
        self._handles: list = []

    def start(self) -> None:
        self._handles = [self.bus.subscribe(Keys.SAFETY_COMMANDS_ALL, self._on_command), self.bus.subscribe(Keys.POSES_ALL, self._on_pose)]

    def close(self) -> None:
        for handle in self._handles:
            handle.close()
        self._handles = []

    def _on_command(self, key: str, payload: bytes) -> None:
        command = receive(key, payload, SafetyCommand, self.drops)
        if command is None:
            return
        with self._lock:
            self.heard_at = self.clock()
            before = self.modes.get(command.arm_id)
            if command.mode == "stop" and (before or "stop") != "stop":
                self.stops[command.arm_id] = self.stops.get(command.arm_id, 0) + 1
            # An arm's first command is a stop until the monitor has seen it: not a change worth hearing.
            if (before is not None and before != command.mode) or (before is None and command.mode != "stop"):
                self._changes.append(command)
            self.modes[command.arm_id] = command.mode

    def hands_now(self) -> dict[str, list[tuple[float, float, float]]]:
        """Each person's hands' centres, from their last safety pose."""
        with self._lock:
            return dict(self.hands)

    def take_changes(self) -> list[SafetyCommand]:
        """The commands that changed an arm's mode since the last call, in the order heard."""
        with self._lock:
            changes, self._changes = self._changes, []
        return changes

    def _on_pose(self, key: str, payload: bytes) -> None:
        pose = receive(key, payload, SafetyPose, self.drops)
        if pose is None or pose.agent_id != Keys.agent_of(key):
            return
        if pose.kind == "human":
            with self._lock:
                self.hands[pose.agent_id] = [tuple(h.center_m) for h in pose.hands]
            return
        with self._lock:
            if pose.obeying == "silent":
                self._silent_since.setdefault(pose.agent_id, self.clock())
            else:
                self._silent_since.pop(pose.agent_id, None)

    def failure(self, arms_with_work: Iterable[str]) -> str | None:
        """Why the mission cannot go on: an arm with work left has been stopped for want of a
        monitor for `grace_s`; None until then."""
        now = self.clock()
        with self._lock:
            silent = {arm: now - since for arm, since in self._silent_since.items() if arm in set(arms_with_work)}
            heard_at = self.heard_at
        for arm in sorted(self._said - set(silent)):
            log.info("arm %s hears the safety monitor again", arm)
            self._said.discard(arm)
        for arm, for_s in sorted(silent.items()):
            if for_s >= SAID_S and arm not in self._said:
                self._said.add(arm)
                log.warning("arm %s hears no safety monitor and stopped by itself; the mission waits up to %.0f s for it", arm, self.grace_s)
        late = sorted(arm for arm, for_s in silent.items() if for_s >= self.grace_s)
        if not late:
            return None
        last = "was never heard" if heard_at is None else f"was last heard {now - heard_at:.1f} s ago"
        return (
            f"the safety monitor {last}: {', '.join(late)} stopped by itself 200 ms after its last command, "
            f"and the mission waited {self.grace_s:.0f} s for it (is `tessera safety` running on this bus?)"
        )
