#!/usr/bin/env python3
"""Container healthchecks for compose.yaml and the Dockerfile (installed as `tessera-healthcheck`).

    tessera-healthcheck http URL [--timeout S]
        exit 0 when GET URL answers 2xx within the timeout (the service: /readyz). Python's urllib,
        since python:*-slim has no curl or wget.
    tessera-healthcheck alive AGENT_ID [--zenoh-connect EP] [--zenoh-user U --zenoh-password-file F] [--timeout S]
        exit 0 when the agent's liveliness token (tessera/agents/AGENT_ID/alive) is on the bus,
        asked through the router, as the planner sees it (a worker); AGENT_ID `safety` is the
        safety monitor (its token tessera/safety/alive). A router with users wants credentials:
        the worker's own (the password from F, or $TESSERA_ZENOH_PASSWORD).

Exit 1 otherwise, with one line on stderr saying why (`docker inspect` shows it).
"""

from __future__ import annotations

import argparse
import sys
import urllib.error
import urllib.request


def check_http(url: str, timeout_s: float) -> tuple[bool, str]:
    try:
        with urllib.request.urlopen(url, timeout=timeout_s) as response:  # noqa: S310 (a fixed local URL)
            return 200 <= response.status < 300, f"{url}: HTTP {response.status}"
    except urllib.error.HTTPError as exc:  # 4xx/5xx, e.g. 503 while the Zenoh session is not up
        return False, f"{url}: HTTP {exc.code}"
    except (urllib.error.URLError, OSError) as exc:
        return False, f"{url}: {getattr(exc, 'reason', exc)}"


def check_alive(agent_id: str, endpoint: str, timeout_s: float, user: str | None = None,
                password_file: str | None = None) -> tuple[bool, str]:
    from agents.bus import ZenohBus
    from agents.credentials import Credentials, read_password
    from agents.errors import AgentsError
    from agents.protocol import Keys

    key = Keys.SAFETY_ALIVE if agent_id == Keys.SAFETY else Keys.alive_any(agent_id)
    try:
        credentials = Credentials(user, read_password(password_file)) if user else None
        with ZenohBus(connect=endpoint, open_timeout_s=timeout_s, credentials=credentials) as bus:
            found = bus.alive(key, timeout_s=timeout_s)
    except AgentsError as exc:
        return False, str(exc)
    return bool(found), (f"{found[0]} is alive" if found else f"no liveliness token {key} on {endpoint}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="tessera-healthcheck", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="check", required=True)
    h = sub.add_parser("http", help="GET a URL, healthy on 2xx")
    h.add_argument("url")
    h.add_argument("--timeout", type=float, default=3.0, metavar="S")
    a = sub.add_parser("alive", help="an agent's liveliness token on the Zenoh bus")
    a.add_argument("agent_id")
    a.add_argument("--zenoh-connect", default="tcp/zenoh:7447", metavar="EP")
    a.add_argument("--zenoh-user", metavar="USER")
    a.add_argument("--zenoh-password-file", metavar="FILE")
    a.add_argument("--timeout", type=float, default=3.0, metavar="S")
    args = parser.parse_args(argv)

    if args.check == "http":
        ok, why = check_http(args.url, args.timeout)
    else:
        ok, why = check_alive(args.agent_id, args.zenoh_connect, args.timeout, args.zenoh_user, args.zenoh_password_file)
    print(why, file=sys.stdout if ok else sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
