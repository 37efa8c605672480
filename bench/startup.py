"""`python -m bench startup`: how fast `tessera` starts, and whether `--time-limit` holds.

- Import time of `tessera --help`, `tessera plan "Build the letter L" --json` and `tessera serve`,
  read from `python -X importtime` in fresh processes: the cumulative time of every top-level
  import after the interpreter's own start (site, encodings: what `python -c pass` imports),
  imports made while the command runs included (the command's module, OR-Tools on first solve).
  `tessera serve` is the CLI and its serve command's module: what it imports before uvicorn starts.
- Wall time of `tessera --help` and of `tessera plan "Build the letter L" --json`, from launch to
  exit of a fresh process, and its CPU time (user + sys, the process and its threads): on a shared,
  loaded machine the wall time is the CPU time stretched by whatever else runs, so both are kept.
- The time limit as a promise: problems that no proof ends within the limit, each solved in a
  fresh process with `--time-limit S` in both modes (reproducible, and --fast), on the machine as
  it is and with two busy-loop processes beside it (load 2 on these 2 cores): the solve's own
  time (`solve_time_s`), the process's wall time, what ended the search (`stopped_by`) and
  whether the schedule says it is reproducible.

Medians and maxima over `runs` fresh processes; the load average is recorded beside each figure.
"""

from __future__ import annotations

import json
import os
import re
import resource
import statistics
import subprocess
import sys
import time
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

__all__ = ["bench_startup", "markdown", "top_level_import_ms"]

ROOT = Path(__file__).resolve().parent.parent
TESSERA = str(Path(sys.executable).with_name("tessera"))
MISSION = "Build the letter L"
IMPORTS = {
    "tessera --help": ["-m", "planner_service.cli", "--help"],
    f'tessera plan "{MISSION}" --json': ["-m", "planner_service.cli", "plan", MISSION, "--json"],
    "tessera serve": ["-c", "import planner_service.cli, planner_service.cli.serve"],
    # What OR-Tools' CP-SAT API costs by itself, and without pandas (cp_models/cp_sat.py).
    "import ortools.sat.python.cp_model": ["-c", "import ortools.sat.python.cp_model"],
    "import cp_models.cp_sat": ["-c", "import cp_models.cp_sat"],
}
WALLS = {
    "tessera --help": ["--help"],
    f'tessera plan "{MISSION}" --json': ["plan", MISSION, "--json"],
}
FJSP_MK10 = ROOT / "planner_service" / "data" / "shared" / "benchmarks" / "fjsp" / "brandimarte" / "mk10.fjs"
# Solves that hit their limit: Brandimarte mk10 (never proven: 12% above best known at 10 s) and
# the X with a separation rule (the worst small mission: FEASIBLE, 6% gap, at 10 s).
LIMITED = {
    "tessera solve --fjsp mk10.fjs": ["solve", "--fjsp", str(FJSP_MK10)],
    'tessera plan "Build an X; keep the person at least 2 cells from the robot"':
        ["plan", "Build an X; keep the person at least 2 cells from the robot"],
}
_LINE = re.compile(r"^import time:\s+(\d+) \|\s+(\d+) \|( *)(\S+)$")


def _env() -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # a user's second run reads the cached bytecode
    return env


def _importtime(args: list[str]) -> list[tuple[int, int, int, str]] | None:
    """(self µs, cumulative µs, depth, module) of every import of `python -X importtime ARGS`;
    None if the command failed (a module this checkout does not have)."""
    proc = subprocess.run([sys.executable, "-X", "importtime", *args], capture_output=True, text=True, env=_env(),
                          cwd=ROOT, timeout=300)
    if proc.returncode != 0:
        return None
    rows = []
    for line in proc.stderr.splitlines():
        if m := _LINE.match(line):
            rows.append((int(m[1]), int(m[2]), len(m[3]) // 2, m[4]))
    return rows


def top_level_import_ms(args: list[str], baseline: set[str]) -> tuple[float, Counter] | None:
    """The sum of the top-level imports' cumulative times, in ms, and the self time per top package."""
    rows = _importtime(args)
    if rows is None:
        return None
    total = sum(cum for _, cum, depth, name in rows if depth == 0 and name not in baseline)
    per_package: Counter = Counter()
    for own, _, _, name in rows:
        if name not in baseline:
            per_package[name.split(".")[0]] += own
    return total / 1000, per_package


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _wall_s(argv: list[str]) -> tuple[float, float, str]:
    """(wall s, CPU s, stdout) of `tessera ARGV` in a fresh process. The CPU time is what the
    children reaped meanwhile used: this one alone (the busy loops are reaped only at the end)."""
    cpu0, t0 = _children_cpu_s(), time.perf_counter()
    proc = subprocess.run([TESSERA, *argv], capture_output=True, text=True, env=_env(), cwd=ROOT, timeout=600)
    return time.perf_counter() - t0, _children_cpu_s() - cpu0, proc.stdout


def _load() -> float:
    return round(os.getloadavg()[0], 2)


@contextmanager
def _busy(processes: int):
    """`processes` busy loops beside the measurement (each one core's worth of load)."""
    loops = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(processes)]
    try:
        if loops:
            time.sleep(3)  # let them take their cores before the clock starts
        yield
    finally:
        for loop in loops:
            loop.kill()
            loop.wait()


def _limited(name: str, argv: list[str], limit_s: float, fast: bool, busy: int, runs: int) -> dict:
    flags = ["--time-limit", f"{limit_s:g}", "--workers", "2", "--seed", "0", "--json", *(["--fast"] if fast else [])]
    walls, solves, stops, reproducible, loads = [], [], Counter(), Counter(), []
    with _busy(busy):
        for _ in range(runs):
            loads.append(_load())
            wall, _, out = _wall_s([*argv, *flags])
            schedule = json.loads(out)["schedule"]
            walls.append(wall)
            solves.append(schedule["solve_time_s"])
            stops[str(schedule.get("stopped_by"))] += 1
            reproducible[str(schedule.get("reproducible"))] += 1  # `solve --fjsp --json` had none before issue 21
            loads.append(_load())
    return {
        "command": f"{name} --time-limit {limit_s:g}" + (" --fast" if fast else ""),
        "mode": "--fast" if fast else "reproducible", "busy_loops": busy, "runs": runs,
        "load_average": [min(loads), max(loads)],
        "solve_p50_s": round(statistics.median(solves), 3), "solve_max_s": round(max(solves), 3),
        "wall_p50_s": round(statistics.median(walls), 3), "wall_max_s": round(max(walls), 3),
        "stopped_by": dict(stops), "reproducible": dict(reproducible),
    }


def bench_startup(runs: int = 11, limit_runs: int = 3, limit_s: float = 10.0) -> dict:
    baseline = {name for _, _, depth, name in _importtime(["-c", "pass"]) if depth == 0}
    subprocess.run([TESSERA, "plan", MISSION, "--json"], capture_output=True, env=_env(), cwd=ROOT, timeout=600)  # bytecode
    imports = []
    for label, args in IMPORTS.items():
        load_before = _load()
        totals, packages = [], Counter()
        for _ in range(runs):
            measured = top_level_import_ms(args, baseline)
            if measured is None:
                break
            totals.append(measured[0])
            packages = measured[1]
        if not totals:
            continue
        imports.append({"command": label, "import_p50_ms": round(statistics.median(totals), 1),
                        "import_max_ms": round(max(totals), 1), "load_average": [load_before, _load()],
                        "largest": [[p, round(us / 1000, 1)] for p, us in packages.most_common(6)]})
    walls = []
    for label, argv in WALLS.items():
        load_before = _load()
        times, cpus = [], []
        for _ in range(runs):
            wall, cpu, _ = _wall_s(argv)
            times.append(wall)
            cpus.append(cpu)
        walls.append({"command": label, "wall_p50_s": round(statistics.median(times), 3),
                      "wall_max_s": round(max(times), 3), "cpu_p50_s": round(statistics.median(cpus), 3),
                      "cpu_max_s": round(max(cpus), 3), "load_average": [load_before, _load()]})
    limits = [_limited(name, argv, limit_s, fast, busy, limit_runs)
              for name, argv in LIMITED.items() for fast in (False, True) for busy in (0, 2)] if limit_runs else []
    return {"runs": runs, "limit_runs": limit_runs, "limit_s": limit_s, "cpus": os.cpu_count(),
            "imports": imports, "walls": walls, "limits": limits}


def markdown(r: dict) -> list[str]:
    lines = [
        "## Startup and the time limit (`python -m bench startup`)", "",
        f"Import time from `python -X importtime` (the top-level imports' cumulative time after the interpreter's own "
        f"start), wall time from launch to exit; median and max of {r['runs']} fresh processes each.", "",
        "| command | import p50 | import max | largest (self ms) | load average |", "|---|---|---|---|---|",
    ]
    for row in r["imports"]:
        largest = ", ".join(f"{p} {ms:g}" for p, ms in row["largest"])
        lines.append(f"| `{row['command']}` | {row['import_p50_ms']:.0f} ms | {row['import_max_ms']:.0f} ms | {largest} | "
                     f"{row['load_average'][0]}-{row['load_average'][1]} |")
    lines += ["", "CPU = user + sys of the process and its threads (the wall time on a loaded machine is that stretched).", "",
              "| command | wall p50 | wall max | CPU p50 | CPU max | load average |", "|---|---|---|---|---|---|"]
    for row in r["walls"]:
        cpu = f"{row['cpu_p50_s']:.3f} s | {row['cpu_max_s']:.3f} s" if "cpu_p50_s" in row else "- | -"  # saved before CPU was
        lines.append(f"| `{row['command']}` | {row['wall_p50_s']:.3f} s | {row['wall_max_s']:.3f} s | {cpu} | "
                     f"{row['load_average'][0]}-{row['load_average'][1]} |")
    if not r["limits"]:
        return lines + [""]
    lines += ["", f"A {r['limit_s']:g} s limit on solves that hit it, {r['limit_runs']} fresh processes per row, 2 workers, "
              "seed 0; load 2 is two busy-loop processes beside the solve on these "
              f"{r['cpus']} cores. Solve = the schedule's `solve_time_s`; wall = the whole process.", "",
              "| command | mode | busy loops | load average | solve p50 | solve max | wall p50 | wall max | stopped by | "
              "reproducible |", "|---|---|---|---|---|---|---|---|---|---|"]
    for row in r["limits"]:
        stops = ", ".join(f"{k} {v}" for k, v in sorted(row["stopped_by"].items()))
        repro = ", ".join(f"{k} {v}" for k, v in sorted(row["reproducible"].items()))
        lines.append(f"| `{row['command']}` | {row['mode']} | {row['busy_loops']} | {row['load_average'][0]}-"
                     f"{row['load_average'][1]} | {row['solve_p50_s']:.2f} s | {row['solve_max_s']:.2f} s | "
                     f"{row['wall_p50_s']:.2f} s | {row['wall_max_s']:.2f} s | {stops} | {repro} |")
    return lines + [""]
