"""`tessera world reset`: the operator's reset of a running service's table, from the table's
sensing (POST /v1/world/reset: the service re-reads every block from tessera/world/sensing)."""

from __future__ import annotations

import argparse

import httpx
from rich.console import Console

from planner_service.service.exposure import api_token

from .output import EXIT_CANNOT, EXIT_OK, emit_json

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    token = api_token(args.settings)  # TESSERA_API_TOKEN or TESSERA_API_TOKEN_FILE, as the service reads it
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    url = args.url.rstrip("/") + "/v1/world/reset"
    try:
        r = httpx.post(url, headers=headers, timeout=10)
    except httpx.HTTPError as exc:
        console.print(f"cannot reach the service at {args.url}: {exc}")
        return EXIT_CANNOT
    body = r.json() if r.headers.get("content-type", "").startswith("application/json") else {}
    if r.status_code != 200:
        message = (body.get("error") or {}).get("message") or r.text
        console.print(f"the table was not reset ({r.status_code}): {message}")
        return EXIT_CANNOT
    if args.json:
        emit_json(body)
    else:
        changed = ", ".join(body["changed"]) or "none"
        console.print(
            f"table reset from the sensing: {body['sensed']} blocks sensed; moved on the table: {changed}"
            + (f"; refused: {', '.join(body['refused'])}" if body["refused"] else "")
        )
    return EXIT_OK
