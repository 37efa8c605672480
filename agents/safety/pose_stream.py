"""An agent's side of the safety monitor: its `safety_pose` on tessera/agents/{agent}/pose, at a
steady wall-clock rate, from a thread of its own (docs/safety.md).

The simulation's thread only leaves the latest sample of the body (`sample`, cheap: a few points);
this thread publishes it every `period_s`, whatever the simulation does, so the rate holds while
the worker waits for work and while it runs flat out. The measured speed is the fastest point's
between two samples, in the agent's own (sim) seconds; a body nobody stepped for IDLE_S has not
moved (speed 0).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from ..bus import Bus
from ..protocol import BodyCapsule, BodySphere, Keys, SafetyPose, encode

__all__ = ["POSE_PERIOD_S", "ArmLimits", "PoseStream"]

POSE_PERIOD_S = 0.010  # 100 Hz: the monitor's reaction time counts one period (ssm.SsmParameters.pose_period_s)
IDLE_S = 0.1  # wall s without a sample: the body is at rest
DIGITS = 4  # 0.1 mm: positions are rounded so a pose stays small

Point = tuple[float, float, float]


@dataclass(frozen=True)
class ArmLimits:
    """What an arm says of its speed in every pose: the most any point moves at full speed, and
    its time to rest from there."""

    max_speed_m_s: float
    stop_time_s: float


def _r(p: Sequence[float]) -> Point:
    return (round(float(p[0]), DIGITS), round(float(p[1]), DIGITS), round(float(p[2]), DIGITS))


class PoseStream:
    def __init__(
        self,
        bus: Bus,
        agent_id: str,
        kind: str,
        *,
        time_factor: float,
        period_s: float = POSE_PERIOD_S,
        limits: ArmLimits | None = None,
        governor_state: Callable[[], tuple[float, str, int | None]] | None = None,
        scale: Callable[[], float] | None = None,
    ):
        self.bus, self.agent_id, self.kind = bus, agent_id, kind
        self.time_factor, self.period_s = time_factor, period_s
        self.limits, self.governor_state, self.scale = limits, governor_state, scale
        self._lock = threading.Lock()
        self._latest: tuple[float, list, list, Point | None, float, float] | None = None  # sim t, caps, hands, tool, speed, wall
        self._points: dict[str, Point] = {}
        self._seq = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.published = 0

    def sample(self, sim_time_s: float, *, capsules=(), hands=(), tool: Sequence[float] | None = None) -> None:
        """The body now (the simulation's thread): capsules (name, a, b, radius), hands (name, centre, radius)."""
        points = {}
        for name, a, b, _ in capsules:
            points[f"{name}.a"], points[f"{name}.b"] = _r(a), _r(b)
        for name, centre, _ in hands:
            points[name] = _r(centre)
        with self._lock:
            speed = 0.0
            if self._latest is not None:
                dt = sim_time_s - self._latest[0]
                if dt <= 1e-9:
                    speed = self._latest[4]
                else:
                    speed = max((math.dist(p, self._points[k]) / dt for k, p in points.items() if k in self._points), default=0.0)
            self._points = points
            self._latest = (sim_time_s, list(capsules), list(hands), None if tool is None else _r(tool), speed, time.monotonic())

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, daemon=True, name=f"{self.agent_id}-pose")
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)

    def pose(self) -> SafetyPose | None:
        with self._lock:
            latest = self._latest
        if latest is None:
            return None
        sim_time_s, capsules, hands, tool, speed, sampled_at = latest
        if time.monotonic() - sampled_at > IDLE_S:
            speed = 0.0  # nothing steps the body: it is where it was
        self._seq += 1
        extra = {}
        if self.limits is not None:
            extra = {"max_speed_m_s": self.limits.max_speed_m_s, "stop_time_s": self.limits.stop_time_s}
        if self.governor_state is not None:
            _, obeying, seq = self.governor_state()
            extra.update(obeying=obeying, command_seq=seq)
        if self.scale is not None:
            extra["speed_scale"] = round(min(1.0, max(0.0, self.scale())), 4)
        return SafetyPose(
            agent_id=self.agent_id,
            kind=self.kind,
            seq=self._seq,
            wall_time_s=round(time.time(), 4),
            sim_time_s=round(sim_time_s, 4),
            time_factor=self.time_factor,
            tool_m=tool,
            speed_m_s=round(speed, 4),
            capsules=[BodyCapsule(name=n, a_m=_r(a), b_m=_r(b), radius_m=r) for n, a, b, r in capsules],
            hands=[BodySphere(name=n, center_m=_r(c), radius_m=r) for n, c, r in hands],
            **extra,
        )

    def _run(self) -> None:
        next_at = time.monotonic()
        while not self._stop.is_set():
            pose = self.pose()
            if pose is not None:
                self.bus.publish(Keys.pose(self.agent_id), encode(pose))
                self.published += 1
            next_at += self.period_s
            delay = next_at - time.monotonic()
            if delay < -self.period_s:  # fell behind (a stalled machine): keep the period from now on
                next_at, delay = time.monotonic(), 0.0
            self._stop.wait(max(0.0, delay))
