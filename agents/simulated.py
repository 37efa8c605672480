"""What the simulated workers share: a MuJoCo table of their own, mirrored moves, pacing, their
safety pose (tessera/agents/{agent}/pose, docs/safety.md), and the faults a test can inject
(tessera/sim/faults/{agent}).

MuJoCo data must only be touched by the thread that steps it, while bus callbacks arrive on
zenoh's threads; so block moves are queued here and applied between steps. A worker mirrors every
pose that differs from its own scene, whoever reports it (another agent, a person's tablet, the
table's sensing), so a pose reported in its own name but made by someone else is mirrored too.
"""

from __future__ import annotations

import logging
import math
import threading
from collections import deque

from sim.bodies import ArmBody, HandBody
from sim.scene import TableSim

from .client import AgentClient, Assignment, Outcome
from .pacing import Pacer
from .protocol import BlockPose, ClearAssignment, FailureCode, Keys, SimFault, StepBack, WorldLayout
from .safety.governor import SafetyGovernor
from .safety.pose_stream import ArmLimits, PoseStream
from .world_source import sim_world

__all__ = ["SimulatedAgent", "WorkerStopping"]

log = logging.getLogger("tessera.agent")


class WorkerStopping(Exception):
    """The worker was told to stop while its arm was held by the safety monitor: the task is given up."""

MIRROR_TOLERANCE_M = 0.001
IDLE_STEP_S = 0.01


class SimulatedAgent(AgentClient):
    def setup_sim(self, layout: WorldLayout, speed: float) -> None:
        self.sim = TableSim(sim_world(layout), self.agent_id)
        self.planner_versions = list(layout.protocol_versions)
        for pose in layout.table:  # a worker that joins late starts from where the blocks are now
            if pose.block_id in self.sim.block_ids and self.sim.holds(pose.block_id, pose.position_m):
                self.sim.set_block_pose(pose.block_id, pose.position_m, pose.quaternion_wxyz)
        self._mirrors: deque[BlockPose] = deque()
        self._mirror_lock = threading.Lock()
        self.pacer = Pacer(speed, tick=lambda: self.publish_state(tuple(self.hand_position())))
        self.slow_factor = 1.0   # injected: every task takes this many times as long
        self._drop_next = False  # injected: the next grasp fails
        # injected: cells a person is to reach into, with how long the hand is left there (None: a moment)
        self._intrusions: deque[tuple[tuple[int, int], float | None]] = deque()
        self._intruding = False
        self._step_back: StepBack | None = None  # asked by the planner: made when next idle (a person's)
        self.speed = speed
        self.governor: SafetyGovernor | None = None  # an arm's: the safety monitor's command it obeys
        self.pose_limits: ArmLimits | None = None    # an arm's: its full speed and stopping time, in its poses
        self.poses: PoseStream | None = None
        self._stop_event: threading.Event | None = None

    # --- the safety pose ----------------------------------------------------------------------

    def start(self) -> None:
        if self.profile.kind == "manipulator":
            body = ArmBody(self.sim, self.agent_id)
            self._sample = lambda t: self.poses.sample(t, capsules=body.capsules(), tool=body.tool_m())
        else:
            hand = HandBody(self.sim, self.agent_id)
            self._sample = lambda t: self.poses.sample(t, hands=hand.hands())
        arm = getattr(self, "arm", None)
        self.poses = PoseStream(self.bus, self.agent_id, self.profile.kind, time_factor=self.speed,
                                limits=self.pose_limits,
                                governor_state=None if self.governor is None else self.governor.state,
                                scale=None if arm is None else arm.scale_now)
        self._sample(self.sim.time_s)
        if self.governor is not None:
            self.governor.start()
        self.poses.start()
        super().start()

    def close(self) -> None:
        if self.poses is not None:
            self.poses.close()  # before the bus goes: its thread publishes
        if self.governor is not None:
            self.governor.close()
        super().close()

    def run(self, stop: threading.Event) -> None:
        self._stop_event = stop
        super().run(stop)

    def hand_position(self) -> tuple[float, float, float]:
        raise NotImplementedError

    def sim_time_s(self) -> float:
        return self.sim.time_s

    def on_block_pose(self, pose: BlockPose) -> None:
        if pose.block_id not in self.sim.block_ids:
            # Mirroring it would fail the task in hand: a block the table does not have is not a move.
            self.drops.drop(Keys.block(pose.block_id), f"block {pose.block_id} is not on this table")
            return
        if not self.sim.holds(pose.block_id, pose.position_m):
            # Teleporting a block to 1e308, or under the table, would wreck this scene's physics.
            self.drops.drop(Keys.block(pose.block_id), "a pose off this table (docs/protocol.md: what the planner believes)",
                            f"block {pose.block_id} at {list(pose.position_m)}")
            return
        if pose.block_id == self.current_block:
            # The block in this agent's hand: only its hand moves it (a forged pose would pull it out
            # of the grasp); where it ends up, this agent reports.
            self.drops.drop(Keys.block(pose.block_id), "a pose of the block in this agent's hand")
            return
        with self._mirror_lock:
            self._mirrors.append(pose)

    def on_fault(self, fault: SimFault) -> None:
        with self._mirror_lock:
            if fault.kind == "slow":
                self.slow_factor = fault.factor
            elif fault.kind == "drop":
                self._drop_next = True
            elif fault.kind == "intrude" and fault.cell is not None:
                self._intrusions.append(((int(fault.cell[0]), int(fault.cell[1])), fault.hold_s))

    def on_step_back(self, ask: StepBack) -> None:
        super().on_step_back(ask)
        with self._mirror_lock:
            self._step_back = ask

    def step_back(self, ask: StepBack) -> None:
        """Draw back from `ask.arm_id` (HumanWorker); an arm is never asked."""
        log.warning("agent %s: a step back is for a person, not a %s", self.agent_id, self.profile.kind)

    def intrude(self, cell: tuple[int, int], hold_s: float | None = None) -> None:
        """The `intrude` fault: a person reaches into `cell` (HumanWorker); nothing else can."""
        log.warning("agent %s: an intrusion into %s is for a person, not a %s", self.agent_id, list(cell), self.profile.kind)

    def _intrude_if_asked(self, idle: bool = False) -> None:
        """Make the next intrusion asked for; a hand left over a cell (`hold_s`) only when idle: a
        person leans in between tasks, not in the middle of one."""
        if self._intruding:
            return  # the reach itself steps the scene: no reach within a reach
        with self._mirror_lock:
            ready = bool(self._intrusions) and (idle or self._intrusions[0][1] is None)
            cell, hold_s = self._intrusions.popleft() if ready else (None, None)
        if cell is None:
            return
        self._intruding = True
        try:
            self.intrude(cell, hold_s)
        finally:
            self._intruding = False

    def called_away(self) -> bool:
        """Whether a hand left over a cell is taken back now: work came, or the planner asked the
        person to step back."""
        with self._mirror_lock:
            return self._step_back is not None or self.has_work()

    def on_idle(self) -> None:
        """Between tasks: an intrusion asked for is made now, and a step back the planner asked for
        (both paced like work). The person is idle when asked (docs/safety.md, "A lasting stop"); one
        asked while at work steps back once the task is done."""
        if self._intrusions:
            self.pacer.start(self.sim.time_s)
            self._intrude_if_asked(idle=True)
        with self._mirror_lock:
            ask, self._step_back = self._step_back, None
        if ask is not None:
            self.pacer.start(self.sim.time_s)
            self.step_back(ask)

    def take_drop(self) -> bool:
        """Whether this task's grasp is to fail (once per injected drop)."""
        with self._mirror_lock:
            drop, self._drop_next = self._drop_next, False
        return drop

    def apply_mirrors(self) -> None:
        with self._mirror_lock:
            pending, self._mirrors = list(self._mirrors), deque()
        for pose in pending:
            if pose.block_id in self.sim.block_ids and self._differs(pose):
                self.sim.set_block_pose(pose.block_id, pose.position_m, pose.quaternion_wxyz)

    def _differs(self, pose: BlockPose) -> bool:
        position, quaternion = self.sim.block_pose(pose.block_id)
        turned = 1.0 - abs(sum(a * b for a, b in zip(quaternion, pose.quaternion_wxyz)))
        return math.dist(position, pose.position_m) > MIRROR_TOLERANCE_M or turned > 1e-6

    def on_step(self, sim_time_s: float) -> None:
        self.apply_mirrors()
        if self.poses is not None:
            self._sample(sim_time_s)
        self.pacer(sim_time_s)
        self._intrude_if_asked()
        arm = getattr(self, "arm", None)
        if self._stop_event is not None and self._stop_event.is_set() and arm is not None and arm.speed_scale == 0.0:
            # Held by the safety monitor (or stopped by its silence), it might wait for ever: give the task up.
            raise WorkerStopping(f"{self.agent_id} was stopped while the safety monitor held it")

    def idle(self, seconds: float) -> None:
        """Stand still for `seconds` of sim time (paced like work): how a slowed arm loses time."""
        end = self.sim.time_s + seconds
        while self.sim.time_s < end - 1e-9:
            self.sim.step(max(1, round(IDLE_STEP_S / self.sim.model.opt.timestep)))
            self.on_step(self.sim.time_s)

    def report_what_blocks(self, task: Assignment, result) -> None:
        """A place this agent found taken: it says by which block, as its own scene has it (its
        sensing). The planner may not know: a block that came to rest there without a task moving
        it (one that fell off another, say) has no pose on the bus yet."""
        if result.failure is None or result.failure.value != "blocked" or self.is_clear(task):
            return
        for block_id in self.sim.block_ids:
            (x, y, z), quaternion = self.sim.block_pose(block_id)
            if block_id != task.block_id and self.sim.world.cell_of((x, y)) == tuple(task.cell):
                self.publish_block(block_id, Outcome(ok=True, block_position_m=(x, y, z), block_quaternion_wxyz=quaternion,
                                                     cell=tuple(task.cell), sim_time_s=self.sim.time_s))

    @staticmethod
    def outcome(result, sim_time_s: float) -> Outcome:
        return Outcome(
            ok=result.ok, reason=result.reason, code=None if result.failure is None else FailureCode(result.failure.value),
            block_position_m=tuple(result.position),
            block_quaternion_wxyz=tuple(result.quaternion), cell=result.cell, duration_s=result.duration_s,
            sim_time_s=sim_time_s,
        )

    @staticmethod
    def is_clear(task: Assignment) -> bool:
        return isinstance(task, ClearAssignment)
