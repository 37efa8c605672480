"""A Zenoh router in Python (`tessera router`), for tests and small deployments.

It is a zenoh session in router mode and nothing else: no planner, no queryables, so it can stop
and start again under running clients, which reconnect by themselves (an outage the dispatcher
rides out). With a users file it admits only the sessions with credentials from it and enforces
the world's access rules (access_control.py). compose.yaml keeps the official zenohd image, with
the same rules in its config (`tessera router --print-access-control`).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .bus import ZenohBus
from .credentials import Credentials
from .stopping import stop_on_signals

__all__ = ["run_router"]


def run_router(listen: str, *, users_file: str | Path | None = None, access: dict[str, Any] | None = None,
               stop: threading.Event | None = None, on_ready=None, mesh: Sequence[str] = (),
               credentials: Credentials | None = None, zid: str | None = None) -> None:
    """Route until `stop` is set (SIGTERM and SIGINT set it when this is the main thread), linked
    to the routers of `mesh` (signing in as `credentials`, known by `zid`). Raises BusError when it
    cannot listen on `listen`."""
    stop = stop_on_signals(stop)
    with ZenohBus(listen=listen, users_file=users_file, access=access, mesh=mesh, credentials=credentials, zid=zid):
        if on_ready is not None:
            on_ready()
        stop.wait()
