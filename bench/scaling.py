"""The scaling table: stock-zone problems from 12 tasks x 2 agents to 1000 x 20 (bench/stock_zones.py).

Each row is solved in a fresh process, so that its peak memory is its own: the problem goes
through JSON and `tessera solve`'s loader (the public schema), then the greedy baseline, the model
build on its own (timed), and `cp_models.solve` with explicit parameters. Every schedule goes
through the independent checker, and each row is run `repeat` times: the schedules' fingerprints
show whether the runs gave the same schedule.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import resource
import tempfile
import time
from pathlib import Path

__all__ = ["SIZES", "bench_big", "bench_scaling", "fingerprint", "scaling_row"]

SIZES = [(12, 2), (25, 3), (50, 4), (100, 6), (200, 10), (400, 20), (1000, 20)]


def peak_rss_mb(pid: int | str = "self") -> float | None:
    """The process's peak resident memory (VmHWM). Not getrusage's ru_maxrss: Linux carries that
    over exec from the forking parent, so a child of a big bench process would report the parent."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return round(int(line.split()[1]) / 1024, 1)
    except OSError:
        return None
    return None


def fingerprint(schedule_json: dict) -> str:
    """What the schedule says, without its timings: who does what, from which block, when."""
    rows = sorted((a["task_id"], a["agent_id"], a.get("block_id"), a["start_s"], a["end_s"]) for a in schedule_json["assignments"])
    return hashlib.sha256(json.dumps(rows).encode()).hexdigest()[:12]


def _cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _row(tasks: int, agents: int, seed: int, parameters: dict) -> dict:
    """In the child process: everything about one problem."""
    import cp_models as cp
    from bench.stock_zones import stock_zone_problem
    from cp_models.bounds import workload_relaxation
    from cp_models.model import build_model
    from planner_service.cli.solve import load_problem

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "problem.json"
        path.write_text(json.dumps(stock_zone_problem(tasks, agents, seed, nearest=min(6, agents))))
        t0 = time.perf_counter()
        problem = load_problem(path)
        load_s = time.perf_counter() - t0
    greedy = cp.greedy_schedule(problem)
    lp_s = workload_relaxation(problem).bound_ms / 1000
    t0 = time.perf_counter()
    build_model(problem)
    build_s = time.perf_counter() - t0
    t0, cpu0 = time.perf_counter(), _cpu_s()
    schedule = cp.solve(problem, cp.SolveParameters(**parameters))
    wall_s, cpu_s = time.perf_counter() - t0, _cpu_s() - cpu0
    data = schedule.model_dump(mode="json")
    valid = schedule.has_solution and not cp.check_schedule(problem.model_dump(mode="json"), data)
    return {
        "tasks": tasks, "agents": agents, "options": sum(len(t.options) for t in problem.tasks),
        "status": schedule.status.value, "solution_source": schedule.solution_source,
        "makespan_s": schedule.makespan_s, "lp_bound_s": lp_s, "makespan_bound_s": schedule.makespan_bound_s,
        "gap_to_lp_bound": round((schedule.makespan_s - lp_s) / schedule.makespan_s, 6), "makespan_gap": schedule.makespan_gap,
        "greedy_makespan_s": greedy.makespan_s,
        "greedy_gap_to_lp_bound": round((greedy.makespan_s - lp_s) / greedy.makespan_s, 6),
        "first_solution_s": schedule.first_solution_s, "solve_time_s": schedule.solve_time_s, "wall_s": round(wall_s, 3),
        "cpu_s": round(cpu_s, 2), "load_s": round(load_s, 3), "build_model_s": round(build_s, 3),
        "peak_rss_mb": peak_rss_mb(),
        "reproducible": schedule.reproducible, "valid": valid, "fingerprint": fingerprint(data),
    }


def scaling_row(tasks: int, agents: int, seed: int, parameters: dict) -> dict:
    """One row, measured in a fresh process."""
    context = multiprocessing.get_context("spawn")
    with context.Pool(1, maxtasksperchild=1) as pool:
        return pool.apply(_row, (tasks, agents, seed, parameters))


def bench_scaling(parameters, repeat: int = 2, sizes=SIZES, progress=None) -> dict:
    """The table: each size `repeat` times, each time in a fresh process."""
    rows = []
    for tasks, agents in sizes:
        runs = [scaling_row(tasks, agents, seed=tasks, parameters=parameters.model_dump()) for _ in range(repeat)]
        row = dict(runs[0])
        row["runs_identical"] = len({r["fingerprint"] for r in runs}) == 1
        for key in ("solve_time_s", "wall_s", "cpu_s", "first_solution_s", "build_model_s", "peak_rss_mb"):
            row[key] = [r[key] for r in runs]
        row["valid"] = all(r["valid"] for r in runs)
        rows.append(row)
        if progress:
            progress()
    return {"parameters": parameters.model_dump(), "repeat": repeat, "rows": rows}


def _tessera_solve(path: Path, *flags: str) -> dict:
    """`tessera solve PATH --json` as a user runs it: wall time from launch to exit, its CPU time,
    and its own peak memory."""
    import subprocess
    import sys
    import threading

    tessera = str(Path(sys.executable).with_name("tessera"))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.Popen([tessera, "solve", str(path), "--json", *flags], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    peak: list[float] = []

    def watch() -> None:  # VmHWM only grows: its last reading before exit is the peak, within 20 ms
        while proc.poll() is None:
            value = peak_rss_mb(proc.pid)
            if value is not None:
                peak.append(value)
            time.sleep(0.02)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    out, err = proc.communicate()
    watcher.join()
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"tessera solve {path} {' '.join(flags)} failed ({proc.returncode}): {err.decode()[-500:]}")
    schedule = json.loads(out)["schedule"]
    cpu = usage.ru_utime + usage.ru_stime - before.ru_utime - before.ru_stime
    return {"schedule": schedule, "wall_s": round(wall, 2), "cpu_s": round(cpu, 1), "peak_rss_mb": max(peak, default=None)}


# Other layouts of the same family: whose stock an agent may also use (its nearest other agent,
# with the agents moved off the even circle so that neighbours need not pair up in a ring), and
# stocks holding exactly the fair share of blocks.
VARIANTS = {
    "next agent's stock, 1.1 x blocks": {},
    "nearest agent's stock": {"neighbour": "nearest", "jitter_m": 0.6},
    "exact block supply": {"capacity": 1.0},
    "nearest agent's stock, exact block supply": {"neighbour": "nearest", "jitter_m": 0.6, "capacity": 1.0},
}


def bench_big(time_limits=(2.0, 10.0), workers: int = 2, seed: int = 0, repeat: int = 2) -> dict:
    """The issue's acceptance problem, 1000 tasks x 20 agents, generated to a file and solved by
    `tessera solve` at each limit: reproducible (the default, `repeat` times) and --fast; then the
    other layouts at the shorter limit, reproducible."""
    rows = []
    for number, (variant, kwargs) in enumerate(VARIANTS.items()):
        limits = time_limits if number == 0 else time_limits[:1]
        modes = (("reproducible", [], repeat), ("fast", ["--fast"], 1)) if number == 0 else (("reproducible", [], repeat),)
        rows += _big_rows(variant, kwargs, seed + number, limits, modes, workers)
    return {"problem": f"bench/stock_zones.py 1000 x 20, seed {seed} (and the next seeds for the other layouts)",
            "workers": workers, "rows": rows}


def _big_rows(variant: str, kwargs: dict, seed: int, time_limits, modes, workers: int) -> list[dict]:
    import cp_models as cp
    from bench.stock_zones import stock_zone_problem
    from cp_models.bounds import workload_relaxation

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "stock_zones_1000x20.json"
        data = stock_zone_problem(1000, 20, seed, **kwargs)
        path.write_text(json.dumps(data))
        lp_s = workload_relaxation(cp.SchedulingProblem.model_validate(data)).bound_ms / 1000
        for limit in time_limits:
            flags = ["--time-limit", f"{limit:g}", "--workers", str(workers), "--seed", "0"]
            for mode, extra, runs in modes:
                results = [_tessera_solve(path, *flags, *extra) for _ in range(runs)]
                s = results[0]["schedule"]
                rows.append({
                    "layout": variant, "time_limit_s": limit, "mode": mode, "status": s["status"], "makespan_s": s["makespan_s"],
                    "lp_bound_s": lp_s, "makespan_bound_s": s["makespan_bound_s"],
                    "gap_to_lp_bound": round((s["makespan_s"] - lp_s) / s["makespan_s"], 6),
                    "first_solution_s": s["first_solution_s"], "solve_time_s": [r["schedule"]["solve_time_s"] for r in results],
                    "wall_s": [r["wall_s"] for r in results], "cpu_s": [r["cpu_s"] for r in results],
                    "peak_rss_mb": [r["peak_rss_mb"] for r in results],
                    "reproducible": all(r["schedule"]["reproducible"] for r in results),
                    "runs_identical": len({fingerprint(r["schedule"]) for r in results}) == 1,
                    "valid": all(not cp.check_schedule(data, r["schedule"]) for r in results),
                })
    return rows
