"""The dispatcher's ear on the safety monitor (docs/safety.md): its commands to the arms, which are
also its heartbeat (tessera/safety/*/command, at least 20 a second).

An arm that hears no command for 200 ms stops by itself (agents/safety/governor.py); a mission
whose arms still have work then cannot go on. It waits up to GRACE_S for the monitor to come back
(a restarted monitor, a router outage), saying so in the log, and then fails with the reason. A
mission whose arms have nothing left to do is not held by a silent monitor.

It also keeps what the monitor said of each arm (its last mode, and the protective stops it heard
begin), for the run's report.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from agents.bus import Bus
from agents.inbound import DropLog, receive
from agents.protocol import Keys, SafetyCommand

__all__ = ["GRACE_S", "SafetyWatch"]

log = logging.getLogger("tessera.dispatcher")

GRACE_S = 10.0   # how long a mission whose arms have work waits for a silent monitor
SILENT_S = 0.5   # silence this long is said in the log (the arms stopped at 0.2 s)


class SafetyWatch:
    def __init__(self, bus: Bus, *, grace_s: float = GRACE_S, clock: Callable[[], float] = time.monotonic):
        self.bus, self.grace_s, self.clock = bus, grace_s, clock
        self.drops = DropLog(log)
        self.started_at: float | None = None
        self.heard_at: float | None = None
        self.modes: dict[str, str] = {}    # arm -> its last commanded mode
        self.stops: dict[str, int] = {}    # arm -> protective stops heard begin
        self._said_silent = False
        self._lock = threading.Lock()
        self._handle = None

    def start(self) -> None:
        self.started_at = self.clock()
        self._handle = self.bus.subscribe(Keys.SAFETY_COMMANDS_ALL, self._on_command)

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def _on_command(self, key: str, payload: bytes) -> None:
        command = receive(key, payload, SafetyCommand, self.drops)
        if command is None:
            return
        with self._lock:
            self.heard_at = self.clock()
            if command.mode == "stop" and self.modes.get(command.arm_id, "stop") != "stop":
                self.stops[command.arm_id] = self.stops.get(command.arm_id, 0) + 1
            self.modes[command.arm_id] = command.mode

    def silent_s(self) -> float:
        """Seconds since the monitor was last heard (since the watch started, if never)."""
        with self._lock:
            last = self.heard_at if self.heard_at is not None else self.started_at
        return 0.0 if last is None else self.clock() - last

    def failure(self, arms_have_work: bool) -> str | None:
        """Why the mission cannot go on, once the monitor has been silent for `grace_s` while arms
        have work; None until then."""
        silent = self.silent_s()
        if silent < SILENT_S:
            if self._said_silent:
                log.info("the safety monitor is heard again")
            self._said_silent = False
            return None
        if not self._said_silent:
            self._said_silent = True
            log.warning("the safety monitor is silent: the arms stopped by themselves; waiting up to %.0f s for it",
                        self.grace_s)
        if not arms_have_work or silent < self.grace_s:
            return None
        never = self.heard_at is None
        return (f"the safety monitor {'was never heard' if never else 'fell silent'}: the arms stopped by themselves "
                f"200 ms after its last command, and the mission waited {self.grace_s:.0f} s for it "
                "(is `tessera safety` running on this bus?)")
