"""How a long-running agents process (a worker, a router, the sensing, the safety monitor) stops:
SIGTERM or Ctrl-C set an Event the process waits on, so that it leaves its zenoh session cleanly
instead of hanging; and, for the processes a planner started, the planner gone for long."""

from __future__ import annotations

import signal
import threading
import time

from .protocol import Keys

__all__ = ["ORPHAN_TIMEOUT_S", "stop_on_signals", "watch_planner"]

ORPHAN_TIMEOUT_S = 120.0


def stop_on_signals(stop: threading.Event | None = None) -> threading.Event:
    """`stop` (or a new Event), set by SIGTERM and SIGINT when this is the main thread."""
    stop = stop or threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        try:
            signal.signal(sig, lambda *_: stop.set())
        except ValueError:  # not the main thread: the caller owns the signals
            pass
    return stop


def watch_planner(bus, stop: threading.Event, timeout_s: float = ORPHAN_TIMEOUT_S) -> None:
    """Set `stop` once the planner that was here has been gone for `timeout_s`: long enough for a
    restarted service to pick its workers up again, short enough that none lingers for ever."""
    planners: set[str] = set()
    gone_since: list[float | None] = [None]

    def on_change(key: str, up: bool) -> None:
        (planners.add if up else planners.discard)(key)
        gone_since[0] = None if planners else time.monotonic()

    bus.watch_liveliness(Keys.PLANNER_ALIVE, on_change)

    def loop() -> None:
        while not stop.wait(1.0):
            if gone_since[0] is not None and time.monotonic() - gone_since[0] > timeout_s:
                stop.set()

    threading.Thread(target=loop, daemon=True, name="planner-watch").start()
