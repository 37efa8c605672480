"""`tessera worker manipulator|human --id ID`: one simulated agent, connected over Zenoh.

zenoh-python style: `main(...)` does the work with a session opened as a context manager; the
argument parsing lives in planner_service/cli/parsers.py (and under __main__ here, for `python -m`).
"""

from __future__ import annotations

import argparse
import sys
import threading

from .body import apply_body, load_body
from .bus import ZenohBus
from .credentials import Credentials, read_password
from .errors import AgentsError, CredentialsError
from .human import HumanWorker, terminal_confirm
from .manipulator import ManipulatorWorker
from .pacing import parse_speed
from .stopping import ORPHAN_TIMEOUT_S, stop_on_signals
from .stopping import watch_planner as _watch_planner  # its old name here: agents/observer.py imports it
from .world_source import fetch_world_layout, load_world_layout

__all__ = ["DEFAULT_ENDPOINT", "ORPHAN_TIMEOUT_S", "main"]

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


def main(kind: str, agent_id: str, *, connect: str = DEFAULT_ENDPOINT, speed: float = 1.0, seed: int = 0,
         interactive: bool = False, world: str | None = None, stop: threading.Event | None = None,
         orphan_timeout_s: float = ORPHAN_TIMEOUT_S, body: str | None = None, zenoh_user: str | None = None,
         password_file: str | None = None, fatigue: float = 0.0, safety: bool = True) -> int:
    """Run one simulated agent until stopped. With `zenoh_user`, the session presents that user and
    the password from `password_file` or $TESSERA_ZENOH_PASSWORD (never from the command line).
    An arm obeys the safety monitor (`tessera safety`) and stops when it hears none; `safety=False`
    runs it without one, with a warning."""
    stop = stop_on_signals(stop)
    try:
        own_body = load_body(body) if body else None  # a bad file fails before anything connects
        if password_file and not zenoh_user:
            raise CredentialsError("--zenoh-password-file needs --zenoh-user (whose password it is)")
        credentials = Credentials(zenoh_user, read_password(password_file)) if zenoh_user else None
        with ZenohBus(connect=connect, stop=stop, credentials=credentials) as bus:
            layout = load_world_layout(world) if world else fetch_world_layout(bus, stop=stop)
            if own_body is not None:  # this agent's own reach and motion model, not the world's
                layout = apply_body(layout, agent_id, own_body)
            _watch_planner(bus, stop, orphan_timeout_s)
            if kind == "manipulator":
                worker = ManipulatorWorker(bus, layout, agent_id, speed=speed, safety=safety)
            else:
                worker = HumanWorker(bus, layout, agent_id, speed=speed, seed=seed,
                                     confirm=terminal_confirm if interactive else None, fatigue_per_min=fatigue)
            worker.run(stop)
            if worker.refused is not None:  # another process is this agent: one of them is enough
                print(f"worker {agent_id}: stopped: {worker.refused.reason}", file=sys.stderr)
                return 2
    except (AgentsError, ValueError) as exc:
        print(f"worker {agent_id}: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="python -m agents.worker")
    parser.add_argument("kind", choices=["manipulator", "human"])
    parser.add_argument("--id", required=True)
    parser.add_argument("--zenoh-connect", default=DEFAULT_ENDPOINT)
    parser.add_argument("--speed", type=parse_speed, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--interactive", action="store_true")
    parser.add_argument("--world")
    parser.add_argument("--body")
    parser.add_argument("--zenoh-user")
    parser.add_argument("--zenoh-password-file")
    parser.add_argument("--fatigue", type=float, default=0.0)
    parser.add_argument("--no-safety", action="store_true")
    a = parser.parse_args()
    sys.exit(main(a.kind, a.id, connect=a.zenoh_connect, speed=a.speed, seed=a.seed, interactive=a.interactive, world=a.world,
                  body=a.body, zenoh_user=a.zenoh_user, password_file=a.zenoh_password_file, fatigue=a.fatigue,
                  safety=not a.no_safety))
