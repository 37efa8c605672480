"""`python -m bench safety`: speed and separation monitoring measured (issue 25, docs/safety.md).

Seeded runs of `tessera demo --speed 2 --json` building the L (a Zenoh router, one MuJoCo worker
process per agent, the safety monitor), each with the simulated person reaching into one of the
arm's cells at a random moment (`intrude:h1:COL,ROW@Ts`), against runs without an intrusion and
runs without the monitor (`--no-safety`). Per run, what the monitor measured (its `safety`
section): violations (time an arm moved while the separation was below the protective distance
for its speed), the least separation with the protective distance at that moment, protective
stops, time slowed and stopped, and its loop latency (a pose in to the commands out, wall ms);
and the run's makespan and whether it verified. Figures: the sums and spreads of those, the
makespan each intrusion cost against the runs without, what the monitor costs at all (against
`--no-safety`), and the monitor's p50 and p99 latency over the runs (goal p99 <= 20 ms).

`--lock FILE` takes that file lock (flock) around each run, so a shared machine interleaves other
heavy jobs between runs instead of waiting for the whole benchmark; the run's timeout starts once
the lock is held (a wait for the lock is not a run that hung).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import random
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["bench_safety", "markdown"]

ROOT = Path(__file__).resolve().parent.parent
MISSION = "Build the letter L within the grid"
SPEED = 2.0
RUN_TIMEOUT_S = 400.0
INTRUSION_WINDOW_S = (1.0, 30.0)  # mission seconds an intrusion may come at


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _arm_cells() -> list[tuple[int, int]]:
    """The cells the plan of the L gives the arm (planned here as the demo plans it, but without
    the workers' estimates: the same allocation in the default world)."""
    import cp_models as cp
    from planner_service.domain.world import default_world
    from planner_service.pipeline import plan

    result = plan(MISSION, default_world(), parameters=cp.SolveParameters(time_limit_s=5, workers=2, seed=0))
    arms = {a.id for a in result.problem.agents if a.kind == "manipulator"}
    cells = [
        tuple(t.cell)
        for t in result.problem.tasks
        for a in result.schedule.assignments
        if a.task_id == t.id and a.agent_id in arms and getattr(t, "cell", None) is not None
    ]
    return sorted(set(cells)) or [(1, 1)]


@contextlib.contextmanager
def _locked(path: str | None):
    if path is None:
        yield
        return
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)  # released when the file closes
        yield


def _demo(args: list[str], out: Path, lock: str | None) -> dict:
    command = [
        sys.executable,
        "-m",
        "planner_service.cli",
        "demo",
        MISSION,
        "--speed",
        str(SPEED),
        "--json",
        "--time-limit",
        "5",
        "--out",
        str(out),
        "--zenoh-listen",
        f"tcp/127.0.0.1:{_free_port()}",
        *args,
    ]
    with _locked(lock):
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=RUN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            return {"timeout": True, "wall_s": RUN_TIMEOUT_S}
    data = json.loads(proc.stdout) if proc.stdout.strip().startswith("{") else {"error": proc.stderr[-600:]}
    data["wall_s"] = round(time.perf_counter() - t0, 2)
    return data


def _row(kind: str, seed: int, fault: str | None, data: dict) -> dict:
    safety = data.get("safety") or {}
    return {
        "kind": kind,
        "seed": seed,
        "fault": fault,
        "verified": bool(data.get("verified")),
        "message": data.get("message", data.get("error", "timeout" if data.get("timeout") else "")),
        "makespan_s": data.get("actual_makespan_s"),
        "planned_makespan_s": data.get("planned_makespan_s"),
        "wall_s": data.get("wall_s"),
        "replans": len(data.get("replans", [])),
        "rules_ok": (data.get("rules") or {}).get("ok"),
        "fault_note": next((f["note"] for f in data.get("faults", [])), ""),
        **{
            k: safety.get(k)
            for k in (
                "monitored",
                "violations_s",
                "min_separation_m",
                "protective_distance_m",
                "stops",
                "reduced_speed_s",
                "stopped_s",
                "monitor_p50_ms",
                "monitor_p99_ms",
                "monitor_over_budget",
                "pose_age_p99_ms",
            )
        },
    }


def _spread(values: list[float]) -> dict | None:
    values = [v for v in values if v is not None]
    if not values:
        return None
    ordered = sorted(values)
    return {
        "n": len(values),
        "min": round(ordered[0], 3),
        "p50": round(statistics.median(ordered), 3),
        "mean": round(statistics.fmean(ordered), 3),
        "max": round(ordered[-1], 3),
    }


def bench_safety(folder: Path, *, runs: int = 50, baseline_runs: int = 5, seed: int = 0, lock: str | None = None) -> dict:
    rng = random.Random(seed)
    cells = _arm_cells()
    work = folder / "safety-runs"
    rows = []
    # The baselines spread among the intrusions, so that a benchmark cut short still has some of each.
    every = max(1, runs // max(1, baseline_runs))
    plan = []
    for i in range(runs):
        if i % every == 0 and i // every < baseline_runs:
            plan += [("no intrusion", i // every), ("no monitor", i // every)]
        plan.append(("intrusion", i))
    done = {(k, i) for k, i in plan}
    plan += [(k, i) for i in range(baseline_runs) for k in ("no intrusion", "no monitor") if (k, i) not in done]
    for kind, i in plan:
        fault = None
        args = ["--seed", str(seed + i)]
        if kind == "intrusion":
            cell = rng.choice(cells)
            fault = f"intrude:h1:{cell[0]},{cell[1]}@{rng.uniform(*INTRUSION_WINDOW_S):.1f}s"
            args += ["--fault", fault]
        elif kind == "no monitor":
            args.append("--no-safety")
        row = _row(kind, seed + i, fault, _demo(args, work / f"{kind.replace(' ', '-')}-{i}", lock))
        rows.append(row)
        with open(folder / "safety-rows.jsonl", "a") as log:  # kept as it goes: a long benchmark may be cut short
            log.write(json.dumps(row) + "\n")
        print(json.dumps(row), flush=True)
    return summarise(rows, cells)


def summarise(rows: list[dict], cells: list[tuple[int, int]]) -> dict:
    def of(kind: str) -> list[dict]:
        return [r for r in rows if r["kind"] == kind]

    intr, base, bare = of("intrusion"), of("no intrusion"), of("no monitor")
    base_mean = statistics.fmean([r["makespan_s"] for r in base if r["makespan_s"]]) if base else None
    bare_mean = statistics.fmean([r["makespan_s"] for r in bare if r["makespan_s"]]) if bare else None
    monitored = [r for r in rows if r["monitored"]]
    closest = min((r for r in monitored if r["min_separation_m"] is not None), key=lambda r: r["min_separation_m"], default=None)
    return {
        "speed": SPEED,
        "mission": MISSION,
        "arm_cells": [list(c) for c in cells],
        "runs": {"intrusion": len(intr), "no_intrusion": len(base), "no_monitor": len(bare)},
        "verified": {
            "intrusion": sum(r["verified"] for r in intr),
            "no_intrusion": sum(r["verified"] for r in base),
            "no_monitor": sum(r["verified"] for r in bare),
        },
        "violations_s": {
            "total": round(sum(r["violations_s"] or 0.0 for r in monitored), 4),
            "runs_with_any": sum(1 for r in monitored if (r["violations_s"] or 0) > 0),
        },
        "min_separation": None
        if closest is None
        else {
            "m": closest["min_separation_m"],
            "protective_distance_m": closest["protective_distance_m"],
            "run": f"{closest['kind']} seed {closest['seed']}",
            "fault": closest["fault"],
        },
        "stops_per_run": {"intrusion": _spread([r["stops"] for r in intr]), "no_intrusion": _spread([r["stops"] for r in base])},
        "reduced_speed_s": {
            "intrusion": _spread([r["reduced_speed_s"] for r in intr]),
            "no_intrusion": _spread([r["reduced_speed_s"] for r in base]),
        },
        "stopped_s": {"intrusion": _spread([r["stopped_s"] for r in intr]), "no_intrusion": _spread([r["stopped_s"] for r in base])},
        "makespan_s": {
            "intrusion": _spread([r["makespan_s"] for r in intr]),
            "no_intrusion": _spread([r["makespan_s"] for r in base]),
            "no_monitor": _spread([r["makespan_s"] for r in bare]),
            "planned": _spread([r["planned_makespan_s"] for r in rows]),
        },
        "intrusion_cost_s": None if base_mean is None else _spread([r["makespan_s"] - base_mean for r in intr if r["makespan_s"] is not None]),
        "monitor_cost_s": None if base_mean is None or bare_mean is None else round(base_mean - bare_mean, 3),
        "monitor_latency_ms": {
            "p50_median": _spread([r["monitor_p50_ms"] for r in monitored]),
            "p99": _spread([r["monitor_p99_ms"] for r in monitored]),
            "p99_goal_ms": 20.0,
            "over_budget_total": sum(r["monitor_over_budget"] or 0 for r in monitored),
            "pose_age_p99": _spread([r["pose_age_p99_ms"] for r in monitored]),
        },
        "rows": rows,
    }


def markdown(r: dict) -> list[str]:
    def span(s: dict | None, unit: str = " s") -> str:
        return "-" if not s else f"{s['p50']}{unit} (p50; {s['min']} to {s['max']})"

    ms = r["makespan_s"]
    lat = r["monitor_latency_ms"]
    closest = r["min_separation"] or {}
    return [
        "## Speed and separation monitoring (`python -m bench safety`)",
        "",
        f"`tessera demo --speed {r['speed']}` of the L: {r['runs']['intrusion']} runs with the person reaching into one of "
        f"the arm's cells at a random moment, {r['runs']['no_intrusion']} without, {r['runs']['no_monitor']} without the "
        f"monitor (`--no-safety`). Verified: {r['verified']['intrusion']}/{r['runs']['intrusion']}, "
        f"{r['verified']['no_intrusion']}/{r['runs']['no_intrusion']}, {r['verified']['no_monitor']}/{r['runs']['no_monitor']}.",
        "",
        f"- **violations**: {r['violations_s']['total']} s in all ({r['violations_s']['runs_with_any']} runs with any; goal 0)",
        f"- least separation: {closest.get('m')} m, the protective distance then {closest.get('protective_distance_m')} m ({closest.get('run')})",
        f"- protective stops per run: {span(r['stops_per_run']['intrusion'], '')} with an intrusion, "
        f"{span(r['stops_per_run']['no_intrusion'], '')} without",
        f"- slowed per run: {span(r['reduced_speed_s']['intrusion'])}; stopped: {span(r['stopped_s']['intrusion'])}",
        f"- makespan: {span(ms['intrusion'])} with an intrusion, {span(ms['no_intrusion'])} without, "
        f"{span(ms['no_monitor'])} with no monitor (planned {span(ms['planned'])}); an intrusion cost "
        f"{span(r['intrusion_cost_s'])}, the monitor itself {r['monitor_cost_s']} s",
        f"- monitor loop latency, a pose in to the commands out: p50 {span(lat['p50_median'], ' ms')}, "
        f"p99 {span(lat['p99'], ' ms')} (goal p99 <= {lat['p99_goal_ms']} ms); {lat['over_budget_total']} poses over its "
        f"budget; poses' age on arrival p99 {span(lat['pose_age_p99'], ' ms')}",
        "",
    ]
