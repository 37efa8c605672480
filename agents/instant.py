"""`InstantAgent`: an agent with no body that does every task at once.

It speaks the whole protocol through `AgentClient` (liveliness, profile, progress, events, block
poses) but moves nothing: each task ends at once, the block reported exactly where the task puts
it. Its own clock (the `sim_time_s` of its events) advances by each task's planned duration, times
an injected slow factor (and, for a person who tires, their fatigue: agents/fatigue.py), so the
planner sees the durations it would see from a real worker. It is
what the dispatcher and the service are tested against without MuJoCo, and a dry run of a plan's
dispatch. It takes the simulated faults (slow, drop) like the MuJoCo workers; subclass it and
override `execute` to script other failures.
"""

from __future__ import annotations

import time

from .bus import Bus
from .client import AgentClient, Assignment, Outcome
from .fatigue import Tiring
from .protocol import AgentProfile, ClearAssignment, FailureCode, SimFault

__all__ = ["InstantAgent"]


class InstantAgent(AgentClient):
    def __init__(self, bus: Bus, agent_id: str, kind: str, *, block_size_m: float = 0.04, speed: float = 0.0,
                 fatigue_per_min: float = 0.0):
        super().__init__(bus, AgentProfile(agent_id=agent_id, kind=kind, name=f"instant {agent_id}",
                                           base_m=(0.0, 0.0), reach_m=10.0, payload_kg=10.0, speed=speed))
        self.block_size_m = block_size_m
        self.speed = speed  # > 0: each task also takes its duration / speed of wall time, as a paced worker
        self.done: list[str] = []  # task ids, in the order they were executed
        self.clock_s = 0.0
        self.slow_factor = 1.0
        self.drop_next = False
        # A person who tires (agents/fatigue.py): rests are measured on the wall clock, when paced.
        self.tiring = Tiring(fatigue_per_min, speed=speed) if fatigue_per_min > 0 else None

    def sim_time_s(self) -> float:
        return self.clock_s

    def on_fault(self, fault: SimFault) -> None:
        if fault.kind == "slow":
            self.slow_factor = fault.factor
        elif fault.kind == "drop":
            self.drop_next = True

    def execute(self, task: Assignment) -> Outcome:
        # The planner's model of the task (its therbligs), not the time the plan gives it: a plan that
        # already allows for a slow agent must not make the agent slower still.
        took = (sum(t.mean_s for t in task.therbligs) or task.planned_duration_s) * self.slow_factor
        if self.tiring is not None:
            took *= self.tiring.start()
        self.clock_s += took
        if self.speed > 0:
            time.sleep(took / self.speed)
        if self.tiring is not None:
            self.tiring.worked(took)
        if self.drop_next:  # the block falls back where it lay
            self.drop_next = False
            x, y = task.block_position_m
            return Outcome(ok=False, reason=f"block {task.block_id} slipped (injected fault)", code=FailureCode.GRASP_FAILED,
                           block_position_m=(x, y, self.block_size_m / 2), sim_time_s=self.clock_s)
        self.done.append(task.task_id)
        if isinstance(task, ClearAssignment):
            x, y = task.destination_m
            return Outcome(ok=True, reason=f"put block {task.block_id} back instantly",
                           block_position_m=(x, y, self.block_size_m / 2), sim_time_s=self.clock_s)
        x, y = task.cell_position_m
        return Outcome(ok=True, reason=f"placed block {task.block_id} instantly",
                       block_position_m=(x, y, self.block_size_m / 2), cell=tuple(task.cell), sim_time_s=self.clock_s)
