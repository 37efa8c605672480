"""The simulated arm: executes pick-and-place (and clear) tasks in its own MuJoCo scene, and
answers estimates from the same model (FlexHRC's simulation in the loop: sim/estimate.py). Its
speed follows the safety monitor's command (agents/safety/governor.py: it stops by itself when the
monitor falls silent), unless it was started without one (`safety=False`, `--no-safety`)."""

from __future__ import annotations

import threading
import time

from sim.arm import ARM_TIMING, STOP_TIME_S, ArmController
from sim.estimate import ArmEstimator

from .bus import Bus
from .client import Assignment, Outcome
from .protocol import AgentProfile, EstimateReply, EstimateRequest, WorldLayout
from .safety.governor import SafetyGovernor
from .safety.pose_stream import ArmLimits
from .simulated import SimulatedAgent

__all__ = ["POINT_SPEED_FACTOR", "ManipulatorWorker"]

# The arm's paths bound its grip point's speed (max_speed_m_s); the other points of its capsules
# (the finger tips, the wrist) can be a little faster while it turns. Measured on the default world's
# tasks at full speed (tests/test_safety.py): the fastest point stays under this times the limit.
POINT_SPEED_FACTOR = 1.65


class ManipulatorWorker(SimulatedAgent):
    def __init__(self, bus: Bus, layout: WorldLayout, agent_id: str, *, speed: float = 1.0, safety: bool = True):
        agent = next((a for a in layout.agents if a.id == agent_id and a.kind == "manipulator"), None)
        if agent is None:
            raise ValueError(f"the world has no arm {agent_id!r}")
        profile = AgentProfile(agent_id=agent_id, kind="manipulator", name=f"simulated arm {agent_id}",
                               base_m=agent.base_m, reach_m=agent.reach_m, payload_kg=agent.payload_kg, speed=speed)
        super().__init__(bus, profile)
        self.setup_sim(layout, speed)
        # The world's motion model of this arm drives the simulated one (the keys the sim knows).
        timing = {k: v for k, v in agent.model.items() if k in ARM_TIMING}
        self.governor = SafetyGovernor(bus, agent_id, enabled=safety)
        self.arm = ArmController(self.sim, agent_id, timing=timing, governor=self.governor.target, stop_time_s=STOP_TIME_S)
        self.pose_limits = ArmLimits(max_speed_m_s=round(self.arm.timing["max_speed_m_s"] * POINT_SPEED_FACTOR, 4),
                                     stop_time_s=STOP_TIME_S)
        # Estimates arrive on the bus's threads, possibly several at once; the estimator has its
        # own MjData, and the lock keeps its caches whole.
        self.estimator = ArmEstimator(self.arm)
        self._estimating = threading.Lock()
        self._asking = 0  # questions waiting for the estimator
        self._asking_lock = threading.Lock()

    def start(self) -> None:
        super().start()
        threading.Thread(target=self._warm_up, daemon=True, name=f"{self.agent_id}-estimates").start()

    def _warm_up(self) -> None:
        """Solve the lines every task shares while nobody asks; a question always goes first."""
        for _ in self._steps():
            while self._asking:
                time.sleep(0.005)

    def _steps(self):
        items = self.estimator.warm_up_items()
        while True:
            with self._estimating:
                if next(items, None) is None:
                    return
            yield

    def hand_position(self) -> tuple[float, float, float]:
        return tuple(self.arm.ee_position_m)

    def estimate(self, request: EstimateRequest) -> EstimateReply:
        with self._asking_lock:
            self._asking += 1
        try:
            with self._estimating:
                e = self.estimator.estimate(request.block_position_m, request.cell_position_m)
        finally:
            with self._asking_lock:
                self._asking -= 1
        return EstimateReply(agent_id=self.agent_id, feasible=e.feasible, duration_s=e.duration_s, reason=e.reason)

    def execute(self, task: Assignment) -> Outcome:
        self.apply_mirrors()
        self.pacer.start(self.sim.time_s)
        drop = self.take_drop()
        if self.is_clear(task):
            result = self.arm.pick_and_put(task.block_id, tuple(task.destination_m), on_step=self.on_step, drop=drop)
        else:
            result = self.arm.pick_and_place(task.block_id, tuple(task.cell), on_step=self.on_step, drop=drop)
        self.report_what_blocks(task, result)
        if self.slow_factor > 1.0:  # a slowed arm (a reduced-speed mode, say) loses the time at home
            self.idle((self.slow_factor - 1.0) * result.duration_s)
        return self.outcome(result, self.sim.time_s)
