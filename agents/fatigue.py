"""A simulated person who tires as they work and recovers at rest (`--fatigue RATE`).

RATE is the fractional slow-down per minute of work: after one minute of steady work each task takes
(1 + RATE) times as long. Work and rest move a dose of recent work, in seconds, as the planner's
model of fatigue does (planner_service/domain/fatigue.py: the shoulder's linearised three-compartment
model with rest recovery; the constants are repeated here, since agents do not import the planner,
and tests/test_fatigue.py holds the two to the same numbers):

    working w seconds:  D <- D e^{-R w} + (1 - e^{-R w}) / R,    R = 0.00168 /s
    resting s seconds:  D <- D e^{-15 R s}

and a task started with dose D takes (1 + RATE * D / 60) times its time. Rest is the time between
one task's end and the next one's start on the worker's clock as the planner paces it (wall seconds
times the speed); a worker that runs flat out has no such clock, and rests not at all.
"""

from __future__ import annotations

import math
import time

__all__ = ["RECOVERY_PER_S", "REST_MULTIPLIER", "Tiring"]

RECOVERY_PER_S = 0.00168
REST_MULTIPLIER = 15.0


class Tiring:
    def __init__(self, rate_per_min: float, *, speed: float = 0.0, clock=time.monotonic):
        if not (rate_per_min >= 0 and math.isfinite(rate_per_min)):
            raise ValueError(f"a fatigue rate is a slow-down per minute of work, 0 or more, not {rate_per_min}")
        self.rate_per_min, self.speed, self.clock = rate_per_min, speed, clock
        self.dose_s = 0.0
        self._ended_at: float | None = None  # wall clock of the last task's end (paced workers only)

    def start(self) -> float:
        """A task starts: the rest since the last one recovers the dose; the factor its times take."""
        if self.speed > 0 and self._ended_at is not None:
            rest_s = max(0.0, (self.clock() - self._ended_at) * self.speed)
            self.dose_s *= math.exp(-REST_MULTIPLIER * RECOVERY_PER_S * rest_s)
        return 1.0 + self.rate_per_min * self.dose_s / 60

    def worked(self, seconds: float) -> None:
        """A task ended after `seconds` of the person's time."""
        decay = math.exp(-RECOVERY_PER_S * max(0.0, seconds))
        self.dose_s = self.dose_s * decay + (1 - decay) / RECOVERY_PER_S
        self._ended_at = self.clock()

    def rest(self, seconds: float) -> None:
        """A rest the worker knows of (between missions, say)."""
        self.dose_s *= math.exp(-REST_MULTIPLIER * RECOVERY_PER_S * max(0.0, seconds))
