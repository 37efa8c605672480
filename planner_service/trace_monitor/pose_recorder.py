"""The bodies of a run, kept for the trace (poses.py judges them): each agent's `safety_pose` on
tessera/agents/*/pose, thinned to RATE_HZ per agent (the agents send 100 Hz; the trace need not
be that large), as PoseSamples on the mission clock; `with_bodies` puts them in a trace with the
monitor's parameters the judge needs (the only thing read of agents/safety: the judge's formula
and geometry are its own)."""

from __future__ import annotations

import threading

from agents.bus import Bus
from agents.inbound import DropLog, receive
from agents.protocol import Keys, SafetyPose
from agents.safety.ssm import SsmParameters

from .trace import PersonApproach, PoseSample, Trace

__all__ = ["MAX_SAMPLES", "RATE_HZ", "PoseRecorder", "with_bodies"]

RATE_HZ = 20.0  # per agent, wall clock
MAX_SAMPLES = 40_000  # about half an hour of two agents at RATE_HZ; later poses are not kept


class PoseRecorder:
    def __init__(self, bus: Bus, drops: DropLog, *, rate_hz: float = RATE_HZ):
        self.bus, self.drops, self.period_s = bus, drops, 1.0 / rate_hz
        self._kept: list[SafetyPose] = []
        self._last: dict[str, float] = {}  # agent -> wall time of its last pose kept
        self._lock = threading.Lock()
        self._handle = None

    def start(self) -> None:
        self._handle = self.bus.subscribe(Keys.POSES_ALL, self._on_pose)

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def _on_pose(self, key: str, payload: bytes) -> None:
        pose = receive(key, payload, SafetyPose, self.drops)
        if pose is None or pose.agent_id != Keys.agent_of(key):
            return
        with self._lock:
            if pose.wall_time_s - self._last.get(pose.agent_id, -1e18) < self.period_s or len(self._kept) >= MAX_SAMPLES:
                return
            self._last[pose.agent_id] = pose.wall_time_s
            self._kept.append(pose)

    def samples(self, started_wall_s: float, speed: float) -> list[PoseSample]:
        """What was kept since the mission started, its times on the mission clock (wall seconds
        times the simulation's speed)."""
        with self._lock:
            kept = list(self._kept)
        return [
            PoseSample(
                t_s=round((p.wall_time_s - started_wall_s) * speed, 4),
                agent_id=p.agent_id,
                kind=p.kind,
                speed_m_s=p.speed_m_s,
                max_speed_m_s=p.max_speed_m_s,
                stop_time_s=p.stop_time_s,
                capsules=[(tuple(c.a_m), tuple(c.b_m), c.radius_m) for c in p.capsules],
                hands=[(tuple(h.center_m), h.radius_m) for h in p.hands],
            )
            for p in kept
            if p.wall_time_s >= started_wall_s
        ]


def with_bodies(trace: Trace, bodies: PoseRecorder, started_wall_s: float, speed: float,
                parameters: SsmParameters | None = None) -> Trace:
    """`trace` with the bodies kept since the mission started and what the judge needs of the
    monitor's parameters (its defaults unless given: `tessera demo` and `serve --spawn-workers`
    start it with no parameters file): the floor, C + Z_d + Z_r, and the person's approach speed."""
    p = parameters or SsmParameters()
    return trace.model_copy(update={
        "poses": bodies.samples(started_wall_s, speed),
        "pose_floor_m": p.intrusion_distance_m + p.person_uncertainty_m + p.arm_uncertainty_m,
        "pose_approach": PersonApproach(near_m_s=p.human_speed_near_m_s, far_m_s=p.human_speed_far_m_s,
                                        switch_m=p.human_speed_switch_m),
    })
