"""`python -m bench people`: a slow person over a sequence of missions, planned three ways.

One simulated person (h1) works PACE times slower than the world's model of people, each task's
time log-normal around that (median PACE x the world model's mean, log-sigma SIGMA), and tires
within each mission: a task started carrying D seconds of dose of recent work takes
(1 + FATIGUE x D / 60) times as long (agents/fatigue.py, `--fatigue FATIGUE`; rested at each
mission's start). The arm is as modelled. Each seed runs MISSIONS missions in a row, each planned
and executed (in-process: instant agents on an in-memory bus, flat out, the dispatcher's repairs
live), by three planners:

- `fixed`: the world's model, as before issue 24 (no store);
- `learned`: a real SQLite store keeps every task h1 finishes; each plan books its posterior, its
  fatigue included (docs/people.md);
- `oracle`: a model that knows the true pace, spread and fatigue rate (a prior concentrated on them).

Per mission: the planned-against-executed makespan error, the `late` repairs, the share of h1's
tasks that finished within their booking (the goal is p_min), and the executed makespan.
Flat out, the person never rests between tasks (their clock runs only while they work), while the
planner counts the plan's gaps as rest: its predicted fatigue is a little low, for every planner.
"""

from __future__ import annotations

import math
import random
import statistics
import tempfile
import threading
import time
from pathlib import Path

import cp_models as cp
from agents.bus import InMemoryBus
from agents.instant import InstantAgent
from planner_service.domain.duration_model import DurationModel, NormalInverseGamma, Observation
from planner_service.domain.world import World, default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.pipeline import plan
from planner_service.service.people import keep_observation, learned_world
from planner_service.service.store import SQLiteStore, Store

__all__ = ["bench_people", "markdown"]

PACE, SIGMA = 1.4, 0.15
FATIGUE = 0.1  # slower by 10 % per minute of dose of work
# Two letters on a 12 x 8 grid: 22 to 28 blocks, about 12 of them the person's with the world's model.
MISSIONS = ("Build the word LT", "Build the word IT", "Build the word TU", "Build the word HI", "Build the word IH")
PLANNERS = ("fixed", "learned", "oracle")
WORLD_KW = {"cols": 12, "rows": 8, "blocks": 40}


class NoisyPerson(InstantAgent):
    """An instant agent whose every task takes the world model's mean x PACE x a log-normal draw,
    times its fatigue (the InstantAgent's own, `fatigue_per_min`)."""

    def __init__(self, *args, rng: random.Random, **kwargs):
        super().__init__(*args, **kwargs)
        self.rng = rng

    def execute(self, task):
        self.slow_factor = PACE * math.exp(self.rng.gauss(0.0, SIGMA))
        return super().execute(task)


def _oracle(world: World) -> World:
    person = world.agent("h1")
    big = 1e5  # a prior worth 100 000 tasks at the true parameters
    prior = NormalInverseGamma(mu=math.log(PACE), kappa=big, alpha=big, beta=SIGMA**2 * (big - 1))
    # log(1 + FATIGUE d) ~ FATIGUE d for the doses of a mission (a minute or two): the true rate in the filter's terms.
    model = DurationModel(prior, person.timing.p_min, (Observation(PACE, 1.0),), rate_prior=(FATIGUE, 1e-6))
    return world.with_duration_models({"h1": model})


def _mission(text: str, world: World, planner: str, store: Store | None, rng: random.Random, parameters: cp.SolveParameters) -> dict:
    planned_world = {"fixed": lambda: world, "oracle": lambda: _oracle(world), "learned": lambda: learned_world(world, store)}[planner]()
    result = plan(text, planned_world, parameters=parameters)
    hub, stop = InMemoryBus.Hub(), threading.Event()
    agents = [
        NoisyPerson(InMemoryBus(hub), a.id, a.kind, rng=rng, fatigue_per_min=FATIGUE) if a.kind == "human"
        else InstantAgent(InMemoryBus(hub), a.id, a.kind)
        for a in world.agents
    ]
    for agent in agents:
        threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
    mission_id = f"m-{rng.getrandbits(32):08x}"
    on_done = (lambda record, took_s: keep_observation(store, world, mission_id, record, took_s)) if store else None
    try:
        report = Dispatcher(
            InMemoryBus(hub),
            result,
            mission_id=mission_id,
            speed=0,
            deadline_s=600,
            on_done=on_done,
            repair_parameters=cp.SolveParameters(time_limit_s=1.0, workers=2, seed=0),
        ).run(wait_for_agents_s=10)
    finally:
        stop.set()
    person = [r for r in report.tasks if r.agent_id == "h1" and r.done_took_s is not None]
    planned, executed = result.schedule.makespan_s, report.executed_makespan_s
    return {
        "ok": report.ok,
        "planned_s": planned,
        "executed_s": executed,
        "error": abs(executed - planned) / planned if planned else 0.0,
        "late": sum(1 for r in report.replans if r.reason == "late"),
        "person_tasks": len(person),
        "within": sum(1 for r in person if r.done_took_s <= r.booked_s + 1e-6) / len(person) if person else None,
    }


def bench_people(seeds: int = 5, time_limit_s: float = 2.0) -> dict:
    parameters = cp.SolveParameters(time_limit_s=time_limit_s, workers=2, seed=0)
    world = default_world(**WORLD_KW)
    runs: dict[str, list[list[dict]]] = {p: [] for p in PLANNERS}
    started = time.perf_counter()
    for seed in range(seeds):
        for planner in PLANNERS:
            rng = random.Random(seed)  # the same person's draws for every planner
            with tempfile.TemporaryDirectory() as folder:
                store = SQLiteStore(Path(folder) / "people.db") if planner == "learned" else None
                try:
                    runs[planner].append([_mission(text, world, planner, store, rng, parameters) for text in MISSIONS])
                finally:
                    if store is not None:
                        store.close()
    table = {}
    for planner in PLANNERS:
        rows = []
        for i, text in enumerate(MISSIONS):
            column = [seq[i] for seq in runs[planner]]
            within = [m["within"] for m in column if m["within"] is not None]
            rows.append(
                {
                    "mission": i + 1,
                    "text": text,
                    "error": statistics.mean(m["error"] for m in column),
                    "late": statistics.mean(m["late"] for m in column),
                    "within": statistics.mean(within) if within else None,
                    "makespan_s": statistics.mean(m["executed_s"] for m in column),
                    "person_tasks": statistics.mean(m["person_tasks"] for m in column),
                    "verified": sum(m["ok"] for m in column),
                }
            )
        table[planner] = rows
    return {
        "seeds": seeds,
        "pace": PACE,
        "sigma": SIGMA,
        "fatigue_per_min": FATIGUE,
        "p_min": world.agent("h1").timing.p_min,
        "world": WORLD_KW,
        "time_limit_s": time_limit_s,
        "missions": list(MISSIONS),
        "table": table,
        "wall_s": time.perf_counter() - started,
        "command": f"python -m bench people --seeds {seeds} --time-limit {time_limit_s:g}",
    }


def markdown(r: dict) -> list[str]:
    lines = [
        f"## People: a person {r['pace']}x slower than modelled (log-sigma {r['sigma']}) who tires "
        f"{r.get('fatigue_per_min', 0):g} per minute of work, {r['seeds']} seeds x {len(r['missions'])} missions",
        "",
        f"`{r['command']}`; means over the seeds; p_min {r['p_min']:g}.",
        "",
        "| mission | planner | makespan error | late repairs | h1 within booking | h1 tasks | executed makespan (s) | verified |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for i in range(len(r["missions"])):
        for planner in PLANNERS:
            row = r["table"][planner][i]
            within = "-" if row["within"] is None else f"{row['within']:.0%}"
            lines.append(
                f"| {row['mission']} | {planner} | {row['error']:.1%} | {row['late']:.1f} | {within} | "
                f"{row['person_tasks']:.1f} | {row['makespan_s']:.1f} | {row['verified']}/{r['seeds']} |"
            )
    return lines
