"""Identical requests planned once.

A plan is a function of its inputs: the interpreter's answer, the live world (the connected agents
and the reach and payload they report), the table, the solver's parameters and the agents'
answers to the estimates asked. A reproducible solve makes the same schedule from the same
inputs (cp_models/solver.py), so a request identical in all of them to one being planned now
waits for that plan rather than planning it again beside it, and one identical to a request
planned a moment ago gets its plan at once.

The key says everything the plan depends on (MissionManager builds it): the agents' answers are
covered by their sessions and scopes (execution/estimates.py), so an agent that reconnects or
reports another profile changes the key. What is kept for later requests is only what a new
planning could not better: a schedule proven optimal by a reproducible solve (not one the wall
clock stopped), planned while every agent it asked answered (an agent silent then may answer now). Requests
that arrive while the first is being planned share its outcome whatever it
is, a refusal included (they would have been planned at the same moment, with the same inputs);
if that planning is cancelled (its client left), the next of them plans in its place.
"""

from __future__ import annotations

import asyncio
from collections import OrderedDict
from collections.abc import Awaitable, Callable
from typing import Generic, TypeVar

from planner_service.errors import MissionError

__all__ = ["PlanMemo"]

T = TypeVar("T")


class PlanMemo(Generic[T]):
    """Used from one event loop."""

    def __init__(self, size: int = 256):
        self.size = size
        self._kept: OrderedDict[str, T] = OrderedDict()
        self._running: dict[str, asyncio.Future] = {}
        self.hits = 0  # requests answered with another request's plan: for the bench and for notes

    async def plan(self, key: str, compute: Callable[[], Awaitable[tuple[T, bool]]]) -> T:
        """The plan for `key`: kept, being made, or made now by `compute()`, which returns the plan
        and whether it may be kept for later requests."""
        while True:
            if key in self._kept:
                self._kept.move_to_end(key)
                self.hits += 1
                return self._kept[key]
            running = self._running.get(key)
            if running is None:
                break
            try:
                value = await asyncio.shield(running)
            except asyncio.CancelledError:
                if running.cancelled():  # that planning was called off, not this request: plan it here
                    continue
                raise
            self.hits += 1
            return value
        return await self._make(key, compute)

    async def _make(self, key: str, compute: Callable[[], Awaitable[tuple[T, bool]]]) -> T:
        running = self._running[key] = asyncio.get_running_loop().create_future()
        try:
            value, keep = await compute()
        except MissionError as exc:  # the mission's own verdict: the same for the same inputs
            running.set_exception(exc)
            running.exception()  # retrieved: nobody may be waiting
            raise
        except BaseException:  # cancelled, or the service's failure: whoever waits plans again
            running.cancel()
            raise
        finally:
            self._running.pop(key, None)
        running.set_result(value)
        if keep:
            self._kept[key] = value
            while len(self._kept) > self.size:
                self._kept.popitem(last=False)
        return value
