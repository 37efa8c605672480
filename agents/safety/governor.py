"""An arm's side of the safety monitor: the command it obeys, and its own stop when the monitor
falls silent (docs/safety.md).

The arm reads `target()` every control tick: the speed scale of the most restrictive command heard
within SILENCE_S from any monitor (1, the reduced share, or 0), or 0 when none was heard that
recently, so that a dead monitor, a cut cable or a router outage never leaves an arm running near
people. A command older than the last one of the same monitor session (seq) is ignored. Started
without a monitor on purpose (`enabled=False`, `tessera worker --no-safety`), it always answers
full speed, and says so in its poses ('unmonitored').
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from ..bus import Bus, Handle
from ..inbound import DropLog, receive
from ..protocol import Keys, SafetyCommand

__all__ = ["SILENCE_S", "SafetyGovernor"]

log = logging.getLogger("tessera.safety.governor")

SILENCE_S = 0.2  # wall s without a command after which the arm stops by itself


class SafetyGovernor:
    def __init__(self, bus: Bus, arm_id: str, *, enabled: bool = True, silence_s: float = SILENCE_S, clock: Callable[[], float] = time.monotonic):
        self.bus, self.arm_id, self.enabled = bus, arm_id, enabled
        self.silence_s, self.clock = silence_s, clock
        self.drops = DropLog(log)
        self._heard: dict[str, tuple[SafetyCommand, float]] = {}  # monitor session -> its last command, when
        self._lock = threading.Lock()
        self._silent = True
        self._handle: Handle | None = None

    def start(self) -> None:
        if self.enabled:
            self._handle = self.bus.subscribe(Keys.safety_command(self.arm_id), self._on_command)
        else:
            log.warning("arm %s runs WITHOUT a safety monitor (--no-safety): nothing slows or stops it near people", self.arm_id)

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def _on_command(self, key: str, payload: bytes) -> None:
        command = receive(key, payload, SafetyCommand, self.drops)
        if command is None or command.arm_id != self.arm_id:
            return
        with self._lock:
            last = self._heard.get(command.monitor)
            if last is None or command.seq > last[0].seq:
                self._heard[command.monitor] = (command, self.clock())

    def state(self) -> tuple[float, str, int | None]:
        """(speed scale, what it obeys, the command's seq): 'full' / 'reduced' / 'stop', 'silent'
        (nothing heard for `silence_s`: 0) or 'unmonitored' (1)."""
        if not self.enabled:
            return 1.0, "unmonitored", None
        now = self.clock()
        with self._lock:
            fresh = [c for c, at in self._heard.values() if now - at <= self.silence_s]
        silent = not fresh
        if silent != self._silent:
            self._silent = silent
            if silent:
                log.warning("arm %s: no command from the safety monitor for %.0f ms: stopping by itself", self.arm_id, self.silence_s * 1000)
            else:
                log.info("arm %s: the safety monitor is heard", self.arm_id)
        if silent:
            return 0.0, "silent", None
        command = min(fresh, key=lambda c: c.speed_scale)
        return command.speed_scale, command.mode, command.seq

    def target(self) -> float:
        return self.state()[0]
