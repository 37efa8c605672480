"""The simulated person: a kinematic hand that takes human-like, sampled time for each step.

Durations are drawn, with a seeded generator, from the same normal model per therblig that the
planner books against (carried in each task assignment), so the person is sometimes faster and
sometimes slower than planned, as people are. In interactive mode a real person confirms each
step in the terminal instead.

With a fatigue rate (`--fatigue RATE`), every step also takes (1 + RATE x the minutes of recent
work) as long: the person tires as they work and recovers at rest (agents/fatigue.py).

Asked for an estimate, the person answers the mean of that model for the task (the world's timing
model of this person: transports take `base + distance / hand speed`); the planner adds its chance
margin on top, as for any person.
"""

from __future__ import annotations

import math
import random
import sys
from collections.abc import Callable, Mapping
from typing import Any

from sim.hand import HandController

from .bus import Bus
from .client import Assignment, Outcome
from .fatigue import Tiring
from .protocol import AgentProfile, EstimateReply, EstimateRequest, StepBack, Therblig, WorldLayout
from .simulated import SimulatedAgent

__all__ = ["HumanWorker", "mean_durations_s", "sample_durations"]

PHASES = ("transport_empty", "grasp", "transport_loaded", "release", "return")


def sample_durations(therbligs: list[Therblig], rng: random.Random) -> dict[str, float]:
    """One draw per therblig from N(mean, sigma), kept above a tenth of the mean: no one is instant."""
    out = {}
    for t in therbligs:
        out[t.name] = max(0.1 * t.mean_s, rng.gauss(t.mean_s, t.sigma_s)) if t.sigma_s > 0 else t.mean_s
    for phase in PHASES:
        out.setdefault(phase, 0.5)
    return out


def mean_durations_s(model: Mapping[str, Any], home, block, cell) -> dict[str, float] | None:
    """The mean of each therblig for one task under a person's timing model (the `model` of the
    world's entry for that person), or None when the model does not say."""
    try:
        speed = float(model["hand_speed_m_s"])
        base = float(model["transport_base"]["mean_s"])
        grasp, release = float(model["grasp"]["mean_s"]), float(model["release"]["mean_s"])
    except (KeyError, TypeError, ValueError):
        return None
    if speed <= 0:
        return None
    return {"transport_empty": base + math.dist(home, block) / speed, "grasp": grasp,
            "transport_loaded": base + math.dist(block, cell) / speed, "release": release,
            "return": base + math.dist(cell, home) / speed}


class HumanWorker(SimulatedAgent):
    def __init__(
        self,
        bus: Bus,
        layout: WorldLayout,
        agent_id: str,
        *,
        speed: float = 1.0,
        seed: int = 0,
        confirm: Callable[[str], None] | None = None,
        fatigue_per_min: float = 0.0,
    ):
        agent = next((a for a in layout.agents if a.id == agent_id and a.kind == "human"), None)
        if agent is None:
            raise ValueError(f"the world has no person {agent_id!r}")
        profile = AgentProfile(agent_id=agent_id, kind="human", name=f"simulated person {agent_id}",
                               base_m=agent.base_m, reach_m=agent.reach_m, payload_kg=agent.payload_kg,
                               speed=speed, simulated=confirm is None)
        super().__init__(bus, profile)
        self.rng = random.Random(seed)
        self.confirm = confirm
        self.setup_sim(layout, speed)
        self.hand = HandController(self.sim, agent_id)
        self.timing_model, self.home_m = dict(agent.model), tuple(agent.home_m)
        self.samples: list[dict[str, float]] = []
        # --fatigue RATE: slower by RATE per minute of work, recovering at rest (agents/fatigue.py).
        self.tiring = Tiring(fatigue_per_min, speed=speed) if fatigue_per_min > 0 else None

    def hand_position(self) -> tuple[float, float, float]:
        return tuple(self.hand.ee_position_m)

    def estimate(self, request: EstimateRequest) -> EstimateReply:
        reach = super().estimate(request)
        means = mean_durations_s(self.timing_model, self.home_m, request.block_position_m, request.cell_position_m)
        if not reach.feasible or means is None:
            return reach
        return EstimateReply(agent_id=self.agent_id, feasible=True, duration_s=round(sum(means.values()), 6),
                             reason="the mean of the person's therblig model")

    def intrude(self, cell: tuple[int, int], hold_s: float | None = None) -> None:
        """The `intrude` fault: this person's hand reaches into `cell` and back (sim/hand.py); one
        left there (`hold_s`) is taken back early when work comes or the planner asks it to step back."""
        if hold_s is None:
            self.hand.reach_into(self.sim.world.cell_center_m(cell), on_step=self.on_step)
        else:
            self.hand.reach_into(self.sim.world.cell_center_m(cell), on_step=self.on_step, hold_s=hold_s,
                                 until=self.called_away)

    def step_back(self, ask: StepBack) -> None:
        """Asked to step back from an arm (a lasting protective stop): the hand draws back off the
        table and rests there (sim/hand.py); the next task starts from there."""
        self.hand.step_back(on_step=self.on_step)

    def execute(self, task: Assignment) -> Outcome:
        tired = self.tiring.start() if self.tiring is not None else 1.0
        durations = {phase: t * self.slow_factor * tired
                     for phase, t in sample_durations(task.therbligs, self.rng).items()}
        self.samples.append(durations)
        if self.tiring is not None:
            self.tiring.worked(sum(durations.values()))
        clear = self.is_clear(task)
        if self.confirm is not None:
            where = "back to the stock" if clear else f"on cell [{task.cell[0]}, {task.cell[1]}]"
            self.confirm(f"{self.agent_id}: put block {task.block_id} {where}")
        self.apply_mirrors()
        self.pacer.start(self.sim.time_s)
        drop = self.take_drop()
        if clear:
            result = self.hand.pick_and_put(task.block_id, tuple(task.destination_m), durations, on_step=self.on_step,
                                            drop=drop)
        else:
            result = self.hand.pick_and_place(task.block_id, tuple(task.cell), durations, on_step=self.on_step, drop=drop)
        self.report_what_blocks(task, result)
        return self.outcome(result, self.sim.time_s)


def terminal_confirm(prompt: str) -> None:
    """Interactive mode: a real person does the step and presses Enter."""
    sys.stdout.write(f"{prompt} -- press Enter when done ")
    sys.stdout.flush()
    sys.stdin.readline()
