"""`python -m bench estimates`: how good the agents' own estimates are, and what asking costs.

Accuracy: `tessera demo` runs the mission for real (one worker process per agent over a Zenoh
router on loopback, speed max), and every task's actual duration is read from its worker's events
(sim time at `done` minus sim time at `started`). Each is compared, for the same block and cell,
with the simulated arm's estimate (sim/estimate.py, on the same layout: the code the worker answers
with) and with the planner's kinematic model (domain/durations.py). For the person, the estimate is
the mean of the model it samples from, and the built-in figure the chance-constrained booking.

Gathering: worker processes are started on a fresh router, and the time to ask them about every
option of the mission is measured, cold (the first question the workers hear), warm (a second
mission asking again: the workers' caches are full, only the bus remains) and kept (a third
mission on the planner's gatherer, which keeps the answers: nothing is asked).
"""

from __future__ import annotations

import socket
import statistics
import tempfile
import threading
import time
from pathlib import Path

import cp_models as cp
from agents.bus import ZenohBus
from agents.protocol import Keys, encode
from agents.world_source import sim_world
from planner_service.cli.demo_run import run_demo
from planner_service.domain.durations import estimate_task
from planner_service.domain.world import World, default_world
from planner_service.execution.estimates import EstimateGatherer, EstimateScope
from planner_service.execution.world_layout import world_layout
from planner_service.grounding import ground_with_estimates
from planner_service.interpret.grammar import parse_mission
from planner_service.service.worker_pool import spawn_workers, stop_workers
from sim.arm import ArmController
from sim.estimate import ArmEstimator
from sim.scene import TableSim

__all__ = ["SCENARIOS", "bench_estimates"]

# (name, mission, world size): the L of the seeds, HI on the wider table; each with the mixed team
# and with the arm alone, for more arm tasks (alone, the arm needs more blocks in its reach for HI).
SCENARIOS = [
    ("L", "Build the letter L within the grid", (8, 8, 12)),
    ("L, arm only", "Build the letter L using only the robot", (8, 8, 12)),
    ("HI", "Spell HI", (12, 8, 30)),
    ("HI, arm only (44 blocks)", "Spell HI using only the robot", (12, 8, 44)),
]


def _endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def _errors(pairs: list[tuple[float, float]]) -> dict:
    """Median and p90 of |estimate - actual|, in seconds and relative to the actual."""
    if not pairs:
        return {}
    absolute = sorted(abs(e - a) for e, a in pairs)
    relative = sorted(abs(e - a) / a for e, a in pairs)
    def p90(xs: list[float]) -> float:
        return xs[0] if len(xs) == 1 else statistics.quantiles(xs, n=10, method="inclusive")[-1]

    return {"median_s": round(statistics.median(absolute), 3), "p90_s": round(p90(absolute), 3),
            "median_rel": round(statistics.median(relative), 4), "p90_rel": round(p90(relative), 4),
            "mean_signed_s": round(statistics.fmean(e - a for e, a in pairs), 3)}


def _actual_durations(report) -> dict[str, float]:
    started: dict[str, float] = {}
    actual: dict[str, float] = {}
    for event in report.event_log:
        if event.event == "started":
            started[event.task_id] = event.sim_time_s
        elif event.event == "done" and event.task_id in started:
            actual[event.task_id] = event.sim_time_s - started[event.task_id]
    return actual


def accuracy(name: str, mission: str, world: World, parameters: cp.SolveParameters) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-estimates-") as out:
        demo = run_demo(mission, world, out_dir=Path(out), speed=0, listen=_endpoint(), parameters=parameters,
                        quiet=True)
    if not demo.verified:
        raise SystemExit(f"bench estimates: {name} was not built: {demo.report.message}")
    actual = _actual_durations(demo.report)
    layout = sim_world(world_layout(world))
    estimators = {a.id: ArmEstimator(ArmController(TableSim(layout, a.id), a.id)) for a in world.agents
                  if a.kind == "manipulator"}
    position = {b.id: b.position_m for b in world.blocks}
    rows = []
    for a in demo.plan.schedule.assignments:
        agent = world.agent(a.agent_id)
        xy = world.grid.cell_center_m(tuple(a.cell))
        built_in = estimate_task(agent, position[a.block_id], xy)
        if agent.kind == "manipulator":
            estimate = estimators[agent.id].estimate(position[a.block_id], xy).duration_s
        else:
            estimate = built_in.mean_s  # what the simulated person answers: its model's mean
        rows.append({"task_id": a.task_id, "agent": agent.id, "kind": agent.kind, "block": a.block_id,
                     "cell": list(a.cell), "actual_s": round(actual[a.task_id], 3), "estimate_s": round(estimate, 3),
                     "built_in_s": round(built_in.duration_s, 3), "booked_s": round(a.end_s - a.start_s, 3)})
    out = {"scenario": name, "mission": mission, "notes": demo.plan.problem.notes, "tasks": rows}
    for kind in ("manipulator", "human"):
        mine = [r for r in rows if r["kind"] == kind]
        out[kind] = {"tasks": len(mine),
                     "estimate": _errors([(r["estimate_s"], r["actual_s"]) for r in mine]),
                     "built_in": _errors([(r["built_in_s"], r["actual_s"]) for r in mine])}
    return out


def gathering(name: str, mission: str, world: World) -> dict:
    """Seconds to ask every option of the mission, cold and warm, with real worker processes."""
    spec = parse_mission(mission)
    endpoint = _endpoint()
    procs = {}
    with tempfile.TemporaryDirectory(prefix="bench-gather-") as logs, ZenohBus(listen=endpoint) as bus:
        layout = world_layout(world)
        bus.serve(Keys.LAYOUT, lambda _: encode(layout))
        bus.declare_token(Keys.PLANNER_ALIVE)
        alive: set[str] = set()
        ready = threading.Event()

        def on_alive(key: str, up: bool) -> None:
            (alive.add if up else alive.discard)(Keys.agent_of(key))
            if {a.id for a in world.agents} <= alive:
                ready.set()

        bus.watch_liveliness(Keys.ALIVE_ALL, on_alive)
        try:
            procs = spawn_workers(world.agents, endpoint, 0, 0, Path(logs))
            if not ready.wait(60):
                raise SystemExit(f"bench estimates: the workers never came alive ({sorted(alive)})")
            runs = []
            scope = EstimateScope.of(world)
            # cold: the workers' first questions; warm: a new gatherer (nothing kept), the workers'
            # own caches full; kept: another mission on the warm gatherer, which keeps the answers.
            gatherers = {"cold": EstimateGatherer(bus), "warm": EstimateGatherer(bus)}
            gatherers["kept"] = gatherers["warm"]
            for when, gatherer in gatherers.items():
                rounds = []

                def asking(queries, gatherer=gatherer, rounds=rounds, scope=scope):
                    gathered = gatherer.gather(scope, queries)
                    rounds.append({"asked": gathered.asked, "answered": gathered.answered,
                                   "seconds": round(gathered.seconds, 3)})
                    return gathered.table

                t0 = time.perf_counter()
                grounded = ground_with_estimates(spec, world, asking)
                runs.append({"when": when, "total_s": round(time.perf_counter() - t0, 3),
                             "gather_s": round(sum(r["seconds"] for r in rounds), 3), "rounds": rounds,
                             "options": sum(len(t.options) for t in grounded.problem.tasks),
                             "answered": sum(r["answered"] for r in rounds), "asked": sum(r["asked"] for r in rounds)})
        finally:
            stop_workers(procs)
    return {"scenario": name, "mission": mission, "runs": runs}


def bench_estimates(time_limit_s: float = 5.0, workers: int = 2, seed: int = 0) -> dict:
    parameters = cp.SolveParameters(time_limit_s=time_limit_s, workers=workers, seed=seed)
    results = {"parameters": parameters.model_dump(), "accuracy": [], "gathering": []}
    for name, mission, (cols, rows, blocks) in SCENARIOS:
        world = default_world(cols, rows, blocks)
        results["accuracy"].append(accuracy(name, mission, world, parameters))
        if "arm only" not in name:
            results["gathering"].append(gathering(name, mission, world))
    arm = [r for a in results["accuracy"] for r in a["tasks"] if r["kind"] == "manipulator"]
    results["arm_overall"] = {"tasks": len(arm),
                              "estimate": _errors([(r["estimate_s"], r["actual_s"]) for r in arm]),
                              "built_in": _errors([(r["built_in_s"], r["actual_s"]) for r in arm])}
    return results


def markdown(r: dict) -> list[str]:
    p = r["parameters"]
    lines = [
        "## Agents' estimates (`python -m bench estimates`)", "",
        "Every task of each mission built by `tessera demo` (worker processes over Zenoh, speed max); the actual "
        "duration is the worker's sim time from `started` to `done`. *Sim estimate*: the arm's answer "
        "(sim/estimate.py) for the same block and cell; for the person, the mean of its model. *Built-in*: the "
        "planner's kinematic model (arm) or chance-constrained booking mean + 1.28 sigma (person). Errors are "
        f"|estimate - actual|. CP-SAT {p['time_limit_s']:g} s, {p['workers']} workers, seed {p['seed']}.", "",
        "| mission | agent | tasks | sim estimate median / p90 | built-in median / p90 | built-in mean signed error |",
        "|---|---|---|---|---|---|",
    ]
    for a in r["accuracy"]:
        for kind, who in (("manipulator", "arm"), ("human", "person")):
            s = a[kind]
            if not s["tasks"]:
                continue
            e, b = s["estimate"], s["built_in"]
            lines.append(f"| {a['scenario']} | {who} | {s['tasks']} | {e['median_s']:.3f} s / {e['p90_s']:.3f} s "
                         f"({100 * e['median_rel']:.1f}% / {100 * e['p90_rel']:.1f}%) | {b['median_s']:.3f} s / "
                         f"{b['p90_s']:.3f} s ({100 * b['median_rel']:.1f}% / {100 * b['p90_rel']:.1f}%) | "
                         f"{b['mean_signed_s']:+.3f} s |")
    o = r["arm_overall"]
    lines += ["", f"All arm tasks ({o['tasks']}): sim estimate median {o['estimate']['median_s']:.3f} s, p90 "
              f"{o['estimate']['p90_s']:.3f} s; kinematic model median {o['built_in']['median_s']:.3f} s, p90 "
              f"{o['built_in']['p90_s']:.3f} s (it underestimates by {-o['built_in']['mean_signed_s']:.3f} s on average).",
              "", "Gathering every option's estimate from live worker processes (one `estimate_request` per "
              "(agent, source, cell), all at once, 0.5 s time-out for the round; *kept*: a second mission, the answers kept):", "",
              "| mission | when | options | asked | answered | rounds | gather s | grounding + gather s |",
              "|---|---|---|---|---|---|---|---|"]
    for g in r["gathering"]:
        for run in g["runs"]:
            lines.append(f"| {g['scenario']} | {run['when']} | {run['options']} | {run['asked']} | {run['answered']} | "
                         f"{len(run['rounds'])} | {run['gather_s']:.3f} | {run['total_s']:.3f} |")
    return lines + [""]
