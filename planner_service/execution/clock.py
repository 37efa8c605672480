"""The mission's clock, and how an event's arrival becomes a time of the plan.

Plan seconds are the schedule's clock. With paced workers (`speed` > 0: the simulation runs `speed`
times faster than the wall clock, 1 for real agents) plan seconds are the mission clock: wall
seconds since the start times `speed`, and a task starts and ends when its `started` and `done`
*arrived* (not when the loop got round to them, so a busy planner never makes a task look late).
Flat out (`speed` 0) the wall clock means nothing to the plan: a task then lasts what the agent's
own clock says, and plan time is the latest real end or start (PlanState.now_s).

A paced mission picked up again (a restarted planner, a replica that took over its lease) goes on
from the latest plan time its log holds (`go_on_from`), not from 0: its tasks done before the
restart keep their plan times, and a task started after it must not start before them, or its
agent would be doing two things at once in the plan (and the checker refuse every revision).
"""

from __future__ import annotations

import time

__all__ = ["PlanClock"]


class PlanClock:
    def __init__(self, speed: float):
        self.paced = speed > 0
        self.speed = speed if speed > 0 else 1.0
        self.t0 = time.monotonic()
        self.origin_s = 0.0  # plan seconds at the start: 0, or where a resumed mission's log left off

    def go_on_from(self, plan_s: float) -> None:
        """The clock starts at `plan_s` plan seconds, not 0 (a resumed mission; never backwards)."""
        self.origin_s = max(self.origin_s, plan_s)

    def start(self) -> None:
        self.t0 = time.monotonic()

    def mission_s(self, at: float | None = None) -> float:
        """The mission clock at wall time `at` (time.monotonic(); default now)."""
        return self.origin_s + ((time.monotonic() if at is None else at) - self.t0) * self.speed

    def wall_s(self) -> float:
        return time.monotonic() - self.t0
