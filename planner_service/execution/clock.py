"""The mission's clock, and how an event's arrival becomes a time of the plan.

Plan seconds are the schedule's clock. With paced workers (`speed` > 0: the simulation runs `speed`
times faster than the wall clock, 1 for real agents) plan seconds are the mission clock: wall
seconds since the start times `speed`, and a task starts and ends when its `started` and `done`
*arrived* (not when the loop got round to them, so a busy planner never makes a task look late).
Flat out (`speed` 0) the wall clock means nothing to the plan: a task then lasts what the agent's
own clock says, and plan time is the latest real end or start (PlanState.now_s).
"""

from __future__ import annotations

import time

__all__ = ["PlanClock"]


class PlanClock:
    def __init__(self, speed: float):
        self.paced = speed > 0
        self.speed = speed if speed > 0 else 1.0
        self.t0 = time.monotonic()

    def start(self, began_wall_s: float | None = None) -> None:
        """From now; or, for a mission that began elsewhere (taken over from another replica), from
        when it began there, by the wall clock (`time.time()`), so that the plan's times of the tasks
        done or in hand stay in the same frame as the repairs of the work left."""
        self.t0 = time.monotonic()
        if began_wall_s is not None:
            self.t0 -= max(0.0, time.time() - began_wall_s)

    def mission_s(self, at: float | None = None) -> float:
        """The mission clock at wall time `at` (time.monotonic(); default now)."""
        return ((time.monotonic() if at is None else at) - self.t0) * self.speed

    def wall_s(self) -> float:
        return time.monotonic() - self.t0
