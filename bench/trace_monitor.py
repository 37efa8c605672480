"""`python -m bench trace_monitor`: the mission's rules checked on what really happened.

Every mission of the public corpus that plans is built by `tessera demo --speed max --json` (real
workers, a real router); the run's trace (trace.json) is judged by the reelay monitors
(planner_service/trace_monitor). Figures: violations found on the real runs (the goal is 0), and
the mutation check: each recorded trace broken on purpose (an order, a zone, a limit, a deadline,
a person and an arm on neighbouring cells at once, two agents in one stock area) must be reported.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["bench_trace_monitor", "markdown"]

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "planner_service" / "data" / "shared" / "missions" / "public.jsonl"


def _plans(case: dict) -> bool:
    expect = case.get("expect", {})
    return expect.get("feasible", True) and not expect.get("clarify")


def _demo(case: dict, out: Path, port: int) -> dict:
    command = [
        sys.executable,
        "-m",
        "planner_service.cli",
        "demo",
        case["mission"],
        *case.get("args", []),
        "--speed",
        "max",
        "--json",
        "--out",
        str(out),
        "--zenoh-listen",
        f"tcp/127.0.0.1:{port}",
        "--time-limit",
        "5",
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=600)
    data = json.loads(proc.stdout) if proc.stdout.strip().startswith("{") else {}
    return {"exit": proc.returncode, "wall_s": round(time.perf_counter() - t0, 2), "data": data, "stderr": proc.stderr[-400:] if not data else ""}


def _mutations(trace_path: Path) -> dict:
    from planner_service.trace_monitor import Trace, judge
    from planner_service.trace_monitor.mutations import MUTATIONS

    trace = Trace.load(trace_path)
    out = {}
    for name, (mutate, kind) in MUTATIONS.items():
        pair = mutate(trace)
        if pair is None:
            out[name] = "n/a"
            continue
        kept, broken = pair
        if not judge(kept).ok:
            out[name] = "false alarm"  # the added rule already fails on the real trace: a judge bug
            continue
        caught = kind in {v.kind for v in judge(broken).violations}
        out[name] = "caught" if caught else "missed"
    return out


def bench_trace_monitor(folder: Path, port: int = 17_811) -> dict:
    cases = [json.loads(line) for line in CORPUS.read_text().splitlines() if line.strip()]
    rows = []
    for k, case in enumerate(c for c in cases if _plans(c)):
        run = _demo(case, folder / "trace-runs" / case["id"], port + k)
        data = run["data"]
        rules = data.get("rules") or {}
        row = {
            "id": case["id"],
            "verified": data.get("verified"),
            "exit": run["exit"],
            "wall_s": run["wall_s"],
            "monitors": rules.get("monitors"),
            "steps": rules.get("steps"),
            "kinds": rules.get("kinds", {}),
            "violations": [v["message"] for v in rules.get("violations", [])],
        }
        if data.get("trace"):
            row["mutations"] = _mutations(Path(data["trace"]))
        elif run["stderr"]:
            row["error"] = run["stderr"]
        rows.append(row)
    tally: dict[str, dict[str, int]] = {}
    for row in rows:
        for name, verdict in row.get("mutations", {}).items():
            tally.setdefault(name, {}).setdefault(verdict, 0)
            tally[name][verdict] += 1
    return {
        "missions": len(rows),
        "verified": sum(1 for r in rows if r["verified"]),
        "violations": sum(len(r["violations"]) for r in rows),
        "monitors": sum(r["monitors"] or 0 for r in rows),
        "mutations": tally,
        "mutations_missed": sum(t.get("missed", 0) + t.get("false alarm", 0) for t in tally.values()),
        "rows": rows,
    }


def markdown(r: dict) -> list[str]:
    lines = [
        "## The mission's rules on the trace (`python -m bench trace_monitor`)",
        "",
        f"{r['missions']} public-corpus missions that plan, each built by `tessera demo --speed max`, its trace "
        f"judged by {r['monitors']} reelay monitors in all: **{r['violations']} violations** (goal 0), "
        f"{r['verified']} verified. Mutation check (each recorded trace broken on purpose; caught / missed / "
        f"not applicable): "
        + "; ".join(
            f"{name} {t.get('caught', 0)}/{t.get('missed', 0) + t.get('false alarm', 0)}/{t.get('n/a', 0)}" for name, t in r["mutations"].items()
        )
        + ".",
        "",
        "| mission | verified | monitors | violations | wall |",
        "|---|---|---|---|---|",
    ]
    for row in r["rows"]:
        lines.append(f"| {row['id']} | {row['verified']} | {row['monitors']} | {len(row['violations'])} | {row['wall_s']} s |")
    return [*lines, ""]
