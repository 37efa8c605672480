"""Part of `python -m bench security`: how much work one request can ask for (issue 23, finding 4).

The service in this process (an in-memory bus, its own SQLite file), through its HTTP API:
- *new history*: one `/v1/chat/completions` request of 197 user turns, never seen before (the
  hostile test's kind, which made 197 plans): a mission and 196 follow-ups is refused before
  anything is planned (TESSERA_MAX_REPLAYED_TURNS), in OpenAI's shape; 197 turns of new missions
  replay only from the last new mission;
- *known history*: a conversation that keeps Tessera's answers goes on from its last message alone,
  however long: each request makes one plan.
Each row: the answer's status, its wall time and the missions the request stored (its plans).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from agents.bus import InMemoryBus

__all__ = ["bench_amplification", "markdown_rows"]

TURNS = 197
MISSIONS = ["Build an L", "bigger", "Build a T", "Build an E"]  # short: the whole request under the body limit


def _missions(client) -> int:
    return len(client.get("/v1/missions").json()["missions"])


def bench_amplification() -> list[dict]:
    from fastapi.testclient import TestClient

    from planner_service.service.app import create_app
    from planner_service.settings import Settings

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        settings = Settings(db_path=Path(tmp) / "t.db", zenoh_connect=None, time_limit_s=2, offload_workers=1)
        with TestClient(create_app(settings, bus=InMemoryBus())) as client:
            for name, history in (
                    (f"new history, a mission and {TURNS - 1} follow-ups", ["Build an L"] + ["bigger"] * (TURNS - 1)),
                    (f"new history, {TURNS} turns alternating 4 missions", [MISSIONS[i % 4] for i in range(TURNS)])):
                messages_ = [{"role": "user", "content": text} for text in history]
                before, t0 = _missions(client), time.monotonic()
                r = client.post("/v1/chat/completions", json={"model": "tessera", "messages": messages_})
                rows.append({"request": f"{name} ({len(r.request.content)} bytes)", "status": r.status_code,
                             "code": (r.json().get("error") or {}).get("code"),
                             "wall_s": round(time.monotonic() - t0, 3), "plans": _missions(client) - before})
            # A known conversation: Tessera's answers stay in the history, each names its mission.
            messages: list[dict] = []
            walls, plans = [], []
            for i in range(8):
                messages.append({"role": "user", "content": MISSIONS[i % len(MISSIONS)]})
                before, t0 = _missions(client), time.monotonic()
                r = client.post("/v1/chat/completions", json={"model": "tessera", "messages": messages})
                walls.append(time.monotonic() - t0)
                plans.append(_missions(client) - before)
                messages.append({"role": "assistant", "content": r.json()["choices"][0]["message"]["content"]})
            rows.append(
                {
                    "request": f"known history, up to {len(messages) - 1} turns",
                    "status": r.status_code,
                    "code": None,
                    "wall_s": round(max(walls), 3),
                    "plans": max(plans),
                }
            )
    return rows


def markdown_rows(rows: list[dict]) -> list[str]:
    lines = [
        "One request's work (`/v1/chat/completions`, offline adapter, the service in-process):",
        "",
        "| request | status | wall s (longest) | plans it made (most per request) |",
        "|---|---|---|---|",
    ]
    for r in rows:
        status = f"{r['status']}" + (f" `{r['code']}`" if r["code"] else "")
        lines.append(f"| {r['request']} | {status} | {r['wall_s']:.3f} | {r['plans']} |")
    return [*lines, ""]
