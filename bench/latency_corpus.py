"""The corpus row of `python -m bench latency`: every planned mission of the public corpus and of
bench/corpus/*.jsonl, planned with the default solver settings.

A mission is *planned* when its corpus expectation is a plan (neither a question back nor a
refusal); it runs with its case's `args` (the world flags), through the offline interpreter, as
`tessera plan --json` does.

Two measurements, because a fresh process for each of the ~1,700 missions would take hours:
- in-process, every mission: interpretation and grounding, then `cp_models.solve` with the
  default parameters, timed. A SchedulingProblem that several missions share (many phrasings mean
  the same) is solved once and its schedule counted for each of them: the default solve is
  reproducible, so a second solve gives the same plan; its solve time is counted for each as well.
- in a fresh process, a deterministic sample: every `sample_every`-th planned mission in corpus
  order (public corpus first, then bench/corpus in name order), plus the missions issue 21 names,
  as `tessera plan MISSION ARGS --json`, wall time from launch to exit (imports included).

Both are reported for all planned missions and for the issue's Done-when population: missions of
at most 30 tasks and 4 agents. The machine's load average is recorded before and after.
"""

from __future__ import annotations

import asyncio
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import cp_models as cp
from planner_service.cli.options import world_from_args
from planner_service.errors import TesseraError
from planner_service.interpret.interpreter import interpret
from planner_service.interpret.llm import OfflineModel
from planner_service.shared_data import MISSIONS

__all__ = ["CORPUS_DIR", "DONE_WHEN", "NAMED", "bench_corpus", "planned_cases", "summarise"]

ROOT = Path(__file__).resolve().parent.parent
CORPUS_DIR = ROOT / "bench" / "corpus"
DONE_WHEN = (30, 4)  # at most this many tasks and agents: issue 21's Done-when population
# Missions issue 21 names as slow (the X with a 2-cell separation, "Spell HI", the 42): always in
# the fresh-process sample.
NAMED = ("h5-deadlines-5", "word-HI", "h13-multi_glyph-11", "h13-control-7", "h13-control-38")
FRESH_TIMEOUT_S = 120


def _load_average() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def planned_cases() -> list[dict]:
    """Every case whose expectation is a plan, in corpus order, with its file."""
    cases = []
    for path in [MISSIONS, *sorted(CORPUS_DIR.glob("*.jsonl"))]:
        for line in path.read_text().splitlines():
            if not line.strip():
                continue
            case = json.loads(line)
            expect = case.get("expect", {})
            if expect.get("clarify") or expect.get("feasible") is False:
                continue
            cases.append({"file": path.name, "id": case["id"], "mission": case["mission"], "args": case.get("args", [])})
    return cases


def _ground(case: dict) -> cp.SchedulingProblem | str:
    """The mission's SchedulingProblem, or why there is none (the interpreter said no)."""
    try:
        interpretation = asyncio.run(interpret(case["mission"], world_from_args(case["args"]), OfflineModel()))
    except TesseraError as exc:
        return type(exc).__name__
    return interpretation.grounded.problem


def _in_process(cases: list[dict], parameters: cp.SolveParameters) -> list[dict]:
    solved: dict[str, dict] = {}
    rows = []
    for case in cases:
        problem = _ground(case)
        row = {"file": case["file"], "id": case["id"]}
        if isinstance(problem, str):
            rows.append({**row, "planned": False, "error": problem})
            continue
        key = hashlib.sha256(problem.model_dump_json().encode()).hexdigest()[:16]
        if key not in solved:
            t0 = time.perf_counter()
            schedule = cp.solve(problem, parameters)
            solved[key] = {
                "status": schedule.status.value, "gap": schedule.gap, "objective": schedule.objective,
                "solve_s": round(schedule.solve_time_s, 4), "solve_wall_s": round(time.perf_counter() - t0, 4),
                "reproducible": schedule.reproducible, "valid": not cp.check_schedule(problem, schedule),
            }
        rows.append({**row, "planned": True, "problem": key, "tasks": len(problem.tasks), "agents": len(problem.agents),
                     "options": sum(len(t.options) for t in problem.tasks), **solved[key]})
    return rows


def _fresh(case: dict, parameters: cp.SolveParameters) -> dict:
    tessera = str(Path(sys.executable).with_name("tessera"))
    flags = ["--time-limit", f"{parameters.time_limit_s:g}", "--workers", str(parameters.workers), "--seed", str(parameters.seed)]
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([tessera, "plan", case["mission"], *case["args"], "--json", *flags], capture_output=True,
                              text=True, timeout=FRESH_TIMEOUT_S, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"id": case["id"], "file": case["file"], "exit": None, "wall_s": FRESH_TIMEOUT_S}
    wall = time.perf_counter() - t0
    row = {"id": case["id"], "file": case["file"], "exit": proc.returncode, "wall_s": round(wall, 3)}
    if proc.returncode == 0:
        out = json.loads(proc.stdout)
        s = out["schedule"]
        row.update(status=s["status"], gap=s["gap"], solve_s=s["solve_time_s"], tasks=len(out["problem"]["tasks"]),
                   agents=len(out["problem"]["agents"]))
    return row


def _quantile(values: list[float], q: float) -> float | None:
    if not values:
        return None
    ordered = sorted(values)
    position = (len(ordered) - 1) * q
    low, high = int(position), min(len(ordered) - 1, int(position) + 1)
    return round(ordered[low] + (ordered[high] - ordered[low]) * (position - low), 4)


def summarise(rows: list[dict], time_key: str) -> dict:
    """p50/p95/max of `time_key`, share proven optimal, worst gap: over the rows with a plan."""
    planned = [r for r in rows if r.get("status") in ("OPTIMAL", "FEASIBLE")]
    times = [r[time_key] for r in planned]
    worst = max(planned, key=lambda r: r["gap"], default=None)
    slowest = sorted(planned, key=lambda r: -r[time_key])[:10]
    return {
        "missions": len(rows), "with_plan": len(planned),
        "p50_s": _quantile(times, 0.5), "p95_s": _quantile(times, 0.95), "max_s": max(times, default=None),
        "over_1_5_s": sum(t > 1.5 for t in times), "over_3_s": sum(t > 3 for t in times),
        "proven_optimal": sum(r["status"] == "OPTIMAL" for r in planned),
        "proven_share": round(sum(r["status"] == "OPTIMAL" for r in planned) / len(planned), 4) if planned else None,
        "gap_over_1pct": sum(r["gap"] > 0.01 for r in planned),
        "worst_gap": worst["gap"] if worst else None, "worst_gap_id": worst["id"] if worst else None,
        "slowest": [{"id": r["id"], time_key: r[time_key], "status": r["status"], "gap": r["gap"]} for r in slowest],
        "unproven": sorted({r["id"] for r in planned if r["status"] != "OPTIMAL"}),
    }


def _population(rows: list[dict]) -> list[dict]:
    tasks, agents = DONE_WHEN
    return [r for r in rows if r.get("tasks", 0) <= tasks and r.get("agents", 0) <= agents]


def bench_corpus(parameters: cp.SolveParameters, *, sample_every: int = 12, fresh: bool = True) -> dict:
    cases = planned_cases()
    load_before = _load_average()
    t0 = time.perf_counter()
    rows = _in_process(cases, parameters)
    in_process_s = time.perf_counter() - t0
    sample = [c for i, c in enumerate(cases) if i % sample_every == 0 or c["id"] in NAMED] if fresh else []
    load_mid = _load_average()
    fresh_rows = [_fresh(c, parameters) for c in sample]
    load_after = _load_average()
    planned = [r for r in rows if r["planned"]]
    return {
        "parameters": parameters.model_dump(),
        "command": "python -m bench latency",
        "planned_cases": len(cases),
        "not_planned": [{"id": r["id"], "error": r["error"]} for r in rows if not r["planned"]],
        "distinct_problems": len({r["problem"] for r in planned}),
        "done_when": {"max_tasks": DONE_WHEN[0], "max_agents": DONE_WHEN[1]},
        "in_process": {"all": summarise(planned, "solve_s"), "done_when": summarise(_population(planned), "solve_s"),
                       "duration_s": round(in_process_s, 1), "all_valid": all(r["valid"] for r in planned)},
        "fresh": {"sample": f"every {sample_every}th planned mission in corpus order, plus {', '.join(NAMED)}",
                  "all": summarise([r for r in fresh_rows if r.get("exit") == 0], "wall_s"),
                  "done_when": summarise(_population([r for r in fresh_rows if r.get("exit") == 0]), "wall_s"),
                  "done_when_solve": summarise(_population([r for r in fresh_rows if r.get("exit") == 0]), "solve_s"),
                  "failed": [r for r in fresh_rows if r.get("exit") != 0]},
        "load_average": {"before": load_before, "after_in_process": load_mid, "after": load_after},
        "rows": rows,
        "fresh_rows": fresh_rows,
    }
