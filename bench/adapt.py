"""`python -m bench adapt`: the closed loop measured.

1. Repair latency: from a deviation reaching the planner to the new assignments sent (each
   repair's `handled_in_s`), p50 and p99, on the L (8x8, 2 agents, 11 tasks) and on a 100-task
   world (13x13, 6 agents). In-process: the real dispatcher, repair and CP-SAT on an in-memory bus,
   with instant agents, so that the figure is the planner's own time, not the simulation's.
2. Recovery: at least 30 seeded random fault scenarios mixing every kind, each a real
   `tessera demo --speed max` (a Zenoh router, one MuJoCo worker process per agent). The share that
   ended verified, the share correctly declared impossible (every cell the message names really
   is out of reach of every agent left), the hung ones (past the wall-clock limit, or stopped by
   the run's deadline), and the makespan each run really took against the plan without faults.
"""

from __future__ import annotations

import json
import os
import random
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import cp_models as cp
from agents.bus import InMemoryBus
from agents.faults import FaultInjector, parse_fault
from agents.instant import InstantAgent
from planner_service.domain.spec import CellsGoal, MissionSpec, ObjectiveWeights
from planner_service.domain.world import World, default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.run_view import fault_hook
from planner_service.execution.stored_plan import StoredPlan
from planner_service.execution.world_layout import world_layout
from planner_service.grounding import ground
from planner_service.pipeline import plan

__all__ = ["bench_adapt", "markdown"]

ROOT = Path(__file__).resolve().parent.parent
MISSION = "Build the letter L within the grid"
RUN_TIMEOUT_S = 300.0
PLAN_PARAMS = cp.SolveParameters(time_limit_s=10, workers=2, seed=0)
REPAIR_PARAMS = cp.SolveParameters(time_limit_s=1, workers=2, seed=0)


def _percentile(values: list[float], q: float) -> float | None:
    if not values:
        return None
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(q * (len(ordered) - 1)))]


# --- 1. latency, in-process ----------------------------------------------------------------------

def _l_plan() -> StoredPlan:
    world = default_world()
    result = plan(MISSION, world, parameters=PLAN_PARAMS)
    return StoredPlan(world, result.problem, result.schedule, result.target_cells)


def _hundred_task_plan(seed: int = 100) -> StoredPlan:
    world = default_world(cols=13, rows=13, blocks=152, humans=3, robots=3)
    cells = random.Random(seed).sample(world.cells(), 100)
    spec = MissionSpec(goal=CellsGoal(cells=cells), objective=ObjectiveWeights(time=1.0, effort=0.0, balance=0.0))
    problem = ground(spec, world).problem
    return StoredPlan(world, problem, cp.solve(problem, PLAN_PARAMS), [tuple(c) for c in cells])


def _latency_faults(stored: StoredPlan, rng: random.Random) -> list[str]:
    """Deviations that each force a repair: a block taken off a placed cell, a stray, a slowdown,
    a dropped grasp, and (with more than one arm) a lost arm."""
    cells = [tuple(c) for c in stored.target_cells]
    free = [c for c in stored.world.cells() if c not in set(cells)]
    n = len(cells)
    people = [a.id for a in stored.world.agents if a.kind == "human"]
    arms = [a.id for a in stored.world.agents if a.kind == "manipulator"]
    faults = [f"remove:{c[0]},{c[1]}@{rng.randrange(n // 4, n // 2)}done" for c in [rng.choice(cells)]]
    faults.append("add:{},{}@{}done".format(*rng.choice(free), rng.randrange(1, n // 2)))
    faults.append(f"slow:{rng.choice(people)}:3@{rng.randrange(1, n // 3)}done")
    faults.append(f"drop:{rng.choice(arms)}@{rng.randrange(1, n // 2)}done")
    if len(arms) > 1:
        faults.append(f"kill:{rng.choice(arms)}@{rng.randrange(n // 3, 2 * n // 3)}done")
    return faults


PACE = 20.0  # the instant agents take each task's time at 20 times real time: the team works while a repair is solved


def _instant_run(stored: StoredPlan, faults: list[str]):
    hub = InMemoryBus.Hub()
    stops = {a.id: threading.Event() for a in stored.world.agents}
    agents = {a.id: InstantAgent(InMemoryBus(hub), a.id, a.kind, speed=PACE) for a in stored.world.agents}
    for agent_id, agent in agents.items():
        threading.Thread(target=agent.run, args=(stops[agent_id],), daemon=True).start()

    def kill(agent_id: str) -> bool:
        stops[agent_id].set()
        agents[agent_id].close()  # its liveliness token drops at once, as when a process dies
        return True

    injector = FaultInjector(InMemoryBus(hub), [parse_fault(f) for f in faults], kill=kill,
                             layout=world_layout(stored.world))
    report = Dispatcher(InMemoryBus(hub), stored, speed=PACE, hooks=[fault_hook(injector)],
                        repair_parameters=REPAIR_PARAMS, deadline_s=600).run(wait_for_agents_s=10)
    for stop in stops.values():
        stop.set()
    return report


def latency(runs: int, seed: int) -> dict:
    out = {}
    for name, make in (("L (11 tasks, 2 agents)", _l_plan), ("100 tasks, 6 agents", _hundred_task_plan)):
        stored = make()
        samples: dict[str, list[float]] = {"shift": [], "reallocate": []}
        solves, outcomes, blocked, refused, loads = [], [], [], 0, []
        for i in range(runs):
            report = _instant_run(stored, _latency_faults(stored, random.Random(seed + i)))
            outcomes.append(report.outcome.value)
            blocked += report.blocked_s
            refused += report.revisions_failed_check
            loads.append(os.getloadavg()[0])
            for r in report.replans:
                samples[r.decision].append(r.handled_in_s)
                if r.decision == "reallocate":
                    solves.append(r.solve_time_s)
        every = samples["shift"] + samples["reallocate"]
        out[name] = {
            "runs": runs, "repairs": len(every), "outcomes": {o: outcomes.count(o) for o in sorted(set(outcomes))},
            "p50_s": _percentile(every, 0.5), "p99_s": _percentile(every, 0.99),
            "reallocate": {"n": len(samples["reallocate"]), "p50_s": _percentile(samples["reallocate"], 0.5),
                           "p99_s": _percentile(samples["reallocate"], 0.99),
                           "solve_p50_s": _percentile(solves, 0.5), "solve_p99_s": _percentile(solves, 0.99)},
            "shift": {"n": len(samples["shift"]), "p50_s": _percentile(samples["shift"], 0.5),
                      "p99_s": _percentile(samples["shift"], 0.99)},
            # How long the dispatcher's loop was busy with one inbox item (an event, a pose, a repair's
            # result): the repairs themselves are solved off it.
            "blocked_per_item": {"n": len(blocked), "p50_s": _percentile(blocked, 0.5), "p99_s": _percentile(blocked, 0.99),
                                 "max_s": max(blocked, default=None)},
            "revisions_failed_check": refused,
            "load_average_1min": {"min": min(loads), "max": max(loads)},
            "plan_makespan_s": stored.schedule.makespan_s,
        }
    return out


# --- 2. recovery, real workers --------------------------------------------------------------------

def scenario(i: int, target: list[tuple[int, int]], world_cells: list[tuple[int, int]]) -> tuple[list[str], list[str]]:
    """(world flags, faults) of scenario i: one or two random faults of any kind, half the runs
    with a second arm (so that a lost arm can be replaced), seeded by i."""
    rng = random.Random(1000 + i)
    robots = 2 if i % 2 else 1
    arms, people = [f"r{k + 1}" for k in range(robots)], ["h1"]
    n = len(target)
    free = [c for c in world_cells if c not in set(target)]
    kinds = ["kill", "slow", "drop", "remove", "takeover", "add"]
    chosen = [kinds[i % len(kinds)]] + ([rng.choice(kinds)] if rng.random() < 0.5 else [])
    faults = []
    for kind in chosen:
        when = f"{rng.randrange(0, n - 2)}done"
        if kind == "kill":
            faults.append(f"kill:{rng.choice(arms + people)}@{when}")
        elif kind == "slow":
            faults.append(f"slow:{rng.choice(arms + people)}:{rng.choice([2, 3, 4])}@{when}")
        elif kind == "drop":
            faults.append(f"drop:{rng.choice(arms + people)}@{when}")
        elif kind == "remove":
            faults.append("remove:{},{}@{}done".format(*rng.choice(target), rng.randrange(1, n - 2)))
        elif kind == "takeover":
            faults.append("takeover:h1:{},{}@{}".format(*rng.choice(target), when))
        else:
            faults.append("add:{},{}@{}".format(*rng.choice(free), when))
    return ["--robots", str(robots)], sorted(set(faults))


def _impossible_is_right(out: dict, world: World, faults: list[str]) -> bool:
    """Every cell the message names is out of reach of every agent still there."""
    killed = {parse_fault(f).agent for f in faults if f.startswith("kill:")}
    left = [a for a in world.agents if a.id not in killed]
    named = [tuple(t["cell"]) for t in out.get("tasks", []) if t["status"] == "failed" and t["cell"]]
    return bool(named) and all(not any(a.reaches(world.grid.cell_center_m(c)) for a in left) for c in named)


def _demo(args: list[str], out_dir: Path, port: int) -> tuple[dict, float, bool]:
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-m", "planner_service.cli", "demo", "--speed", "max", "--json",
                               "--time-limit", "5", "--out", str(out_dir), "--zenoh-listen", f"tcp/127.0.0.1:{port}",
                               *args], capture_output=True, text=True, cwd=ROOT, timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return {}, time.perf_counter() - t0, True
    out = json.loads(proc.stdout) if proc.stdout.strip().startswith("{") else {"error": proc.stderr[-500:]}
    return out, time.perf_counter() - t0, False


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def recovery(scenarios: int, results: Path) -> dict:
    base_world = default_world()
    target = [tuple(c) for c in plan(MISSION, base_world, parameters=PLAN_PARAMS).target_cells]
    fault_free: dict[str, float] = {}
    rows = []
    for i in range(scenarios):
        flags, faults = scenario(i, target, base_world.cells())
        world = default_world(robots=int(flags[1]))
        if flags[1] not in fault_free:
            clean, _, _ = _demo(flags, results / "adapt-runs" / "fault-free", _free_port())
            fault_free[flags[1]] = clean.get("executed_makespan_s") or 0.0
        args = flags + [x for f in faults for x in ("--fault", f)]
        out, wall, timed_out = _demo(args, results / "adapt-runs" / f"s{i:02d}", _free_port())
        outcome = "hung" if timed_out or "deadline" in out.get("message", "") else out.get("outcome", "error")
        right = outcome == "impossible" and _impossible_is_right(out, world, faults)
        rows.append({
            "scenario": i, "robots": int(flags[1]), "faults": faults, "outcome": outcome,
            "impossible_correct": right if outcome == "impossible" else None, "message": out.get("message", ""),
            "applied": [f["applied"] for f in out.get("faults", [])],
            "replans": [(r["reason"], r["decision"]) for r in out.get("replans", [])],
            "handled_in_s": [r["handled_in_s"] for r in out.get("replans", [])],
            "executed_makespan_s": out.get("executed_makespan_s"),
            "fault_free_makespan_s": fault_free[flags[1]], "wall_s": round(wall, 2),
        })
    n = len(rows)
    verified = [r for r in rows if r["outcome"] == "verified"]
    ratios = [r["executed_makespan_s"] / r["fault_free_makespan_s"] for r in verified
              if r["executed_makespan_s"] and r["fault_free_makespan_s"]]
    handled = [h for r in rows for h in r["handled_in_s"]]
    return {
        "scenarios": n,
        "verified_share": len(verified) / n if n else None,
        "impossible_correct_share": sum(1 for r in rows if r["impossible_correct"]) / n if n else None,
        "impossible_wrong": sum(1 for r in rows if r["outcome"] == "impossible" and not r["impossible_correct"]),
        "hung": sum(1 for r in rows if r["outcome"] == "hung"),
        "other": sum(1 for r in rows if r["outcome"] not in ("verified", "impossible", "hung")),
        "makespan_vs_fault_free": {"median": statistics.median(ratios) if ratios else None,
                                   "max": max(ratios, default=None), "min": min(ratios, default=None)},
        "fault_free_makespan_s": fault_free,
        "handled_in_s": {"p50": _percentile(handled, 0.5), "p99": _percentile(handled, 0.99), "n": len(handled)},
        "rows": rows,
    }


def bench_adapt(results: Path, *, scenarios: int = 30, latency_runs: int = 10, seed: int = 0) -> dict:
    return {"repair_parameters": REPAIR_PARAMS.model_dump(), "latency": latency(latency_runs, seed),
            "recovery": recovery(scenarios, results)}


def _ms(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x * 1000:.1f} ms" if x < 0.01 else f"{x * 1000:.0f} ms"


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f}%"


def markdown(r: dict) -> list[str]:
    p = r["repair_parameters"]
    lines = ["## Closed loop (`python -m bench adapt`)", "",
             f"Repairs: CP-SAT {p['time_limit_s']:g} s, {p['workers']} workers, seed {p['seed']}, warm-started from the "
             "plan in force, computed off the dispatcher's loop on a snapshot; greedy fallback. Latency is each "
             "repair's `handled_in_s`: from the deviation reaching the planner to the revision sent (in-process, "
             f"instant agents paced at {PACE:g} times real time, so the team works while a repair is solved; the "
             "faults: a placed block removed, a stray added, a person slowed 3x, a dropped grasp, an arm killed when "
             "there are two or more). *Blocked* is how long the loop was busy with one inbox item (an event, a pose, "
             "a repair's result to check and apply): the goal is p99 <= 50 ms at a load average up to 2.", "",
             "| world | runs | repairs | p50 | p99 | reallocations p50 / p99 | their solve p50 / p99 | shifts p50 / p99 | "
             "blocked per item p50 / p99 / max | refused by the checker | load (1 min) | outcomes |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, row in r["latency"].items():
        ra, sh = row["reallocate"], row["shift"]
        # Results written before the loop measured itself have no such figures.
        bl = row.get("blocked_per_item", {"p50_s": None, "p99_s": None, "max_s": None, "n": 0})
        load = row.get("load_average_1min", {"min": float("nan"), "max": float("nan")})
        lines.append(f"| {name} | {row['runs']} | {row['repairs']} | {_ms(row['p50_s'])} | {_ms(row['p99_s'])} | "
                     f"{_ms(ra['p50_s'])} / {_ms(ra['p99_s'])} ({ra['n']}) | {_ms(ra['solve_p50_s'])} / {_ms(ra['solve_p99_s'])} | "
                     f"{_ms(sh['p50_s'])} / {_ms(sh['p99_s'])} ({sh['n']}) | "
                     f"{_ms(bl['p50_s'])} / {_ms(bl['p99_s'])} / {_ms(bl['max_s'])} ({bl['n']}) | "
                     f"{row.get('revisions_failed_check', '-')} | {load['min']:.1f}-{load['max']:.1f} | {row['outcomes']} |")
    rec = r["recovery"]
    m = rec["makespan_vs_fault_free"]
    lines += ["", f"Recovery over {rec['scenarios']} seeded random fault scenarios (`tessera demo --speed max`, real "
              "workers; one or two faults each, every kind; odd scenarios with a second arm):", "",
              "| verified | correctly impossible | wrongly impossible | hung | other | makespan / fault-free (median, min-max) | handled p50 / p99 |",
              "|---|---|---|---|---|---|---|",
              f"| {_pct(rec['verified_share'])} | {_pct(rec['impossible_correct_share'])} | {rec['impossible_wrong']} | "
              f"{rec['hung']} | {rec['other']} | {m['median'] or 0:.2f} ({m['min'] or 0:.2f}-{m['max'] or 0:.2f}) | "
              f"{_ms(rec['handled_in_s']['p50'])} / {_ms(rec['handled_in_s']['p99'])} |", "",
              "| # | arms | faults | outcome | repairs | makespan / fault-free |", "|---|---|---|---|---|---|"]
    for row in rec["rows"]:
        ratio = (row["executed_makespan_s"] / row["fault_free_makespan_s"]
                 if row["outcome"] == "verified" and row["executed_makespan_s"] and row["fault_free_makespan_s"] else None)
        lines.append(f"| {row['scenario']} | {row['robots']} | {', '.join(row['faults'])} | {row['outcome']}"
                     f"{' (' + row['message'] + ')' if row['outcome'] != 'verified' else ''} | "
                     f"{', '.join(f'{a}/{b}' for a, b in row['replans']) or '-'} | {'-' if ratio is None else f'{ratio:.2f}'} |")
    lines.append("")
    return lines
