"""The simulation's speed and the demo's wall time (moved here unchanged from bench/__main__.py)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from planner_service.domain.world import default_world

__all__ = ["bench_demo", "bench_sim"]

ROOT = Path(__file__).resolve().parent.parent
MISSION = "Build the letter L within the grid"


def bench_sim() -> dict:
    """Real-time factor of the simulation: sim seconds per wall second while the agents work."""
    from agents.world_source import sim_world
    from planner_service.execution.world_layout import world_layout
    from sim.arm import ArmController
    from sim.hand import HandController
    from sim.scene import TableSim

    world = default_world()
    layout = sim_world(world_layout(world))
    rows = []
    jobs = {
        "arm r1": ("r1", [("b01", (1, 0)), ("b03", (3, 2)), ("b05", (6, 4)), ("b07", (2, 6)), ("b09", (5, 1))]),
        "person h1": ("h1", [("b02", (5, 6)), ("b04", (3, 7)), ("b06", (1, 5)), ("b08", (6, 3)), ("b10", (4, 1))]),
    }
    for name, (agent, moves) in jobs.items():
        sim = TableSim(layout, agent)
        controller = ArmController(sim, agent) if agent.startswith("r") else HandController(sim, agent)
        durations = {"transport_empty": 1.2, "grasp": 0.8, "transport_loaded": 1.1, "release": 0.5, "return": 1.1}
        t0, s0, ok = time.perf_counter(), sim.time_s, 0
        for block, cell in moves:
            result = (controller.pick_and_place(block, cell) if agent.startswith("r")
                      else controller.pick_and_place(block, cell, durations))
            ok += result.ok
        wall, simulated = time.perf_counter() - t0, sim.time_s - s0
        rows.append({"agent": name, "tasks": len(moves), "succeeded": ok, "sim_s": round(simulated, 2),
                     "wall_s": round(wall, 3), "real_time_factor": round(simulated / wall, 1),
                     "sim_s_per_task": round(simulated / len(moves), 2)})
    return {"rows": rows}


def bench_demo(folder: Path) -> dict:
    """Wall time of `tessera demo` for the default L: as `make demo` runs it (speed 2) and flat out."""
    import subprocess
    import sys

    rows = []
    for speed in ("2", "max"):
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "planner_service.cli", "demo", MISSION, "--speed", speed, "--json",
             "--out", str(folder / "demo-run"), "--zenoh-listen", "tcp/127.0.0.1:17999"],
            capture_output=True, text=True, cwd=ROOT, timeout=600,
        )
        wall = time.perf_counter() - t0
        out = json.loads(proc.stdout) if proc.stdout.strip().startswith("{") else {}
        if proc.returncode != 0:
            raise SystemExit(f"tessera demo --speed {speed} failed ({proc.returncode}): {out.get('message') or proc.stderr[-500:]}")
        rows.append({"speed": speed, "wall_s": round(wall, 2), "verified": out.get("verified"),
                     "planned_makespan_s": out.get("planned_makespan_s"), "actual_makespan_s": out.get("actual_makespan_s"),
                     "time_unit": out.get("time_unit"), "events": out.get("events")})
    return {"mission": MISSION, "rows": rows}
