"""`python -m bench missions_in_a_row`: missions one after another on one table, through the chat of
`tessera serve --spawn-workers` (real worker processes with MuJoCo scenes, its own router on
loopback, workers at speed 4: plan seconds are wall seconds x 4).

Each mission is checked as tests/test_service_e2e.py checks its two (a small L, then a small T on
the L's table): its plan is made for the table the last one left (the blocks already on its
cells kept, the others cleared first, and the reply says so), it executes to done and verified
through its SSE stream with no rule broken on the trace and no repair for a changed cell, GET
/v1/world's table is then its target, and the actual makespan is within 25% of the promise. Here
the whole row runs (by default the L, the T, the digit 7 and the L again) and each mission's
figures are written: tasks, kept, clears, promised and actual makespan, their ratio.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

__all__ = ["MISSIONS", "SPEED", "bench_missions_in_a_row", "markdown", "run_row"]

ROOT = Path(__file__).resolve().parent.parent
MISSIONS = ("Build the letter L within the grid", "Build the letter T", "Build the digit 7", "Build the letter L within the grid")
SPEED = 4.0
TOLERANCE = 0.25               # actual makespan within 25% of the promise
READY_LIMIT_S = 120.0
MISSION_LIMIT_S = 240.0
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "TESSERA_TIME_LIMIT_S": "5"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_ready(base: str, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + READY_LIMIT_S
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            r = httpx.get(f"{base}/readyz", timeout=2)
            if r.status_code == 200 and {"r1", "h1"} <= set(r.json()["agents"]):
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.3)
    raise RuntimeError("the service never became ready with r1 and h1")


def _through_the_stream(base: str, mission: str) -> list[dict]:
    """Execute the mission and read its SSE stream to the final status."""
    assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
    events = []
    with httpx.stream("GET", f"{base}/v1/missions/{mission}/events", timeout=MISSION_LIMIT_S) as stream:
        for line in stream.iter_lines():
            if line.startswith("data:"):
                events.append(json.loads(line[5:]))
                if "status" in events[-1] and events[-1].get("kind") is None:
                    break
    return events


def _actual_makespan_s(events: list[dict]) -> float | None:
    """From the first task event to the last done, by the agents' own wall clocks, in plan seconds."""
    tasks = [e for e in events if e.get("type") == "task_event"]
    done = [e["wall_time_s"] for e in tasks if e["event"] == "done"]
    return (max(done) - min(e["wall_time_s"] for e in tasks)) * SPEED if done else None


def _mission(base: str, text: str, conversation: str | None, on_grid: set) -> tuple[dict, str, set]:
    t0 = time.monotonic()
    r = httpx.post(f"{base}/v1/chat", json={"message": text, "conversation_id": conversation}, timeout=60).json()
    conversation, mission, plan = r["conversation_id"], r["mission_id"], r["plan"]
    target = set(map(tuple, plan["target_cells"]))
    kept, clears = set(map(tuple, plan["kept_cells"])), {tuple(c["cell"]) for c in plan["clears"]}
    events = _through_the_stream(base, mission)
    view = httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json()
    table = httpx.get(f"{base}/v1/world", timeout=5).json()["table"]
    now_on_grid = {tuple(b["cell"]) for b in table["blocks"] if b["cell"]}
    promise, actual = plan["schedule"]["makespan_s"], _actual_makespan_s(events)
    checks = {
        "kept what stood on its cells": kept == target & on_grid,
        "cleared the other cells": clears == on_grid - target,
        "the reply says what it kept": not kept or "already stand where" in r["reply"],
        "done and verified": view["status"] == "done" and view["message"].startswith("verified"),
        "no rule broken on the trace": not [e for e in events if e.get("kind") == "rule_violation"],
        "no repair for a changed cell": not any(p["reason"] == "cell_changed" for p in view["replans"]),
        f"actual makespan within {TOLERANCE:.0%} of the promise": actual is not None and abs(actual - promise) <= TOLERANCE * promise,
        "the table is its target": now_on_grid == target,
    }
    row = {
        "mission": text, "tasks": len(plan["schedule"]["assignments"]), "kept": len(kept), "clears": len(clears),
        "promised_makespan_s": promise, "actual_makespan_s": None if actual is None else round(actual, 2),
        "actual_over_promise": None if actual is None else round(actual / promise, 3),
        "status": view["status"], "message": view["message"], "replans": [f"{p['reason']}/{p['decision']}" for p in view["replans"]],
        "checks": checks, "ok": all(checks.values()), "wall_s": round(time.monotonic() - t0, 2),
    }
    return row, conversation, now_on_grid


def run_row(missions: tuple[str, ...] = MISSIONS, workdir: Path | None = None) -> dict:
    workdir = Path(workdir or tempfile.mkdtemp(prefix="tessera-row-"))
    port, zport = _free_port(), _free_port()
    base = f"http://127.0.0.1:{port}"
    log = open(workdir / "serve.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "planner_service.cli", "serve", "--spawn-workers", "--port", str(port),
                             "--zenoh-listen", f"tcp/127.0.0.1:{zport}", "--db", str(workdir / "tessera.db"),
                             "--worker-speed", f"{SPEED:g}"], env=ENV, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    started, rows = time.monotonic(), []
    try:
        _wait_ready(base, proc)
        conversation, on_grid = None, set()
        for text in missions:
            row, conversation, on_grid = _mission(base, text, conversation, on_grid)
            rows.append(row)
            print(f"[{len(rows)}] {text}: {row['status']}, {row['tasks']} tasks ({row['kept']} kept, {row['clears']} clears), "
                  f"makespan {row['actual_makespan_s']} s of {row['promised_makespan_s']} s promised; "
                  + ("ok" if row["ok"] else "FAILED: " + ", ".join(k for k, v in row["checks"].items() if not v)), flush=True)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
        # The workers it spawned live in sessions of their own: stopped as an operator stops them.
        subprocess.run([sys.executable, "-m", "planner_service.cli", "stop-workers", "--db", str(workdir / "tessera.db")],
                       cwd=ROOT, env=ENV, capture_output=True, timeout=60)
        log.close()
    return {"rows": rows, "ok": len(rows) == len(missions) and all(r["ok"] for r in rows),
            "wall_s": round(time.monotonic() - started, 1), "workdir": str(workdir)}


def bench_missions_in_a_row(folder: Path) -> dict:
    """`folder` takes the figures (through __main__); the service's database and logs go to a
    temporary folder, named in them."""
    result = run_row()
    return {"command": "python -m bench missions_in_a_row", "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform(),
                        "load_average": list(os.getloadavg())},
            "speed": SPEED, "tolerance": TOLERANCE, "missions": list(MISSIONS), **result}


def markdown(r: dict) -> list[str]:
    lines = ["## Missions in a row (`python -m bench missions_in_a_row`)", "",
             f"`{r['command']}`, {r['date']}, {r['machine']['cpus']} cores: `tessera serve --spawn-workers`, workers at speed "
             f"{r['speed']:g}, each mission through /v1/chat on the table the last one left; {r['wall_s']:.0f} s in all. "
             f"{'Every check passed.' if r['ok'] else 'Some checks FAILED (below).'}", "",
             "| # | mission | tasks | kept | clears | promised s | actual s | actual / promised | status | failed checks |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for i, row in enumerate(r["rows"], 1):
        failed = ", ".join(k for k, v in row["checks"].items() if not v) or "-"
        lines.append(f"| {i} | {row['mission']} | {row['tasks']} | {row['kept']} | {row['clears']} | {row['promised_makespan_s']:.1f} | "
                     f"{'-' if row['actual_makespan_s'] is None else row['actual_makespan_s']} | "
                     f"{'-' if row['actual_over_promise'] is None else row['actual_over_promise']} | {row['status']} | {failed} |")
    return lines + [""]
