"""CPU-bound work off the event loop, in worker processes, each call bounded by a time budget.

Reading a message (the offline interpreter) and planning are pure Python and CP-SAT. In a thread
they would still hold the GIL for as long as a regular expression or a parser runs, and stall every
other request, `/healthz` included. In a worker process they cannot: the event loop only waits for
an answer. A call that outruns its budget has its worker process killed (pebble replaces it), and
the caller gets WorkTimedOut. The budget counts running time: waiting for a free worker under load
is not held against a request.

Calls wait for a free worker here, not in the pool's queue: a call's arguments are made when it
starts (`run_when_free`), so a plan queued behind others starts with what they learnt meanwhile
(the agents' estimates), and waiting calls start in order of `priority` (lower first), then of
arrival, so that a request half done (planning after reading) finishes before new ones start.

Workers come from a fork server that has already imported the planner, so a new worker (at start,
or after one was killed) is ready in milliseconds, and the fork happens in a process with no
threads (the service's own process has Zenoh's).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import heapq
import itertools
import logging
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures.process import BrokenProcessPool
from enum import IntEnum
from typing import Any, TypeVar

from pebble import ProcessPool

from planner_service.errors import PlanningTimeout

__all__ = ["Offload", "Priority", "WorkTimedOut"]

T = TypeVar("T")
log = logging.getLogger("tessera.service")
_PRELOAD = ["planner_service.service.cpu_tasks"]


class Priority(IntEnum):
    """Who starts first when calls wait for a worker: planning a message already read goes before
    reading a new one, so that under load requests finish rather than all start."""

    PLANNING = 0
    READING = 1


class WorkTimedOut(PlanningTimeout):
    """The work did not finish within its budget (kind "timeout"); its worker was stopped."""


class _Gate:
    """At most `size` holders at once; waiters are let in by priority (lower first), then arrival.
    Used from one event loop."""

    def __init__(self, size: int):
        self.size, self._free = size, size
        self._waiters: list[tuple[int, int, asyncio.Future]] = []
        self._order = itertools.count()

    def wanted(self) -> int:
        """Holders now, and waiters: how many calls want a worker."""
        return self.size - self._free + sum(not granted.done() for _, _, granted in self._waiters)

    async def acquire(self, priority: int) -> None:
        if self._free > 0 and not self._waiters:
            self._free -= 1
            return
        granted = asyncio.get_running_loop().create_future()
        heapq.heappush(self._waiters, (priority, next(self._order), granted))
        try:
            await granted
        except asyncio.CancelledError:
            if granted.done() and not granted.cancelled():  # let in, then cancelled: pass the place on
                self.release()
            raise

    def release(self) -> None:
        while self._waiters:
            _, _, granted = heapq.heappop(self._waiters)
            if not granted.done():  # a waiter cancelled meanwhile is skipped
                granted.set_result(None)
                return
        self._free += 1


class Offload:
    def __init__(self, workers: int = 2):
        self._context = multiprocessing.get_context("forkserver")
        self._context.set_forkserver_preload(_PRELOAD)
        self._workers = workers
        self._pool = self._new_pool()
        self._gate = _Gate(workers)
        self.stopped = 0  # calls cancelled while scheduled or running (their clients left): the worker stopped

    def threads_per_call(self) -> int:
        """The CPU threads a call starting now may use without oversubscribing the machine: the
        cores shared by the calls that want a worker now (this one included), at least 1."""
        running = max(1, min(self._workers, self._gate.wanted()))
        return max(1, (os.cpu_count() or 1) // running)

    def _new_pool(self) -> ProcessPool:
        pool = ProcessPool(max_workers=self._workers, context=self._context)
        pool.schedule(sum, args=([],))  # starts the workers now, not at the first request
        return pool

    async def run(self, budget_s: float, what: str, function: Callable[..., T], *args: Any,
                  priority: Priority = Priority.READING) -> T:
        """`function(*args)` in a worker process, stopped after `budget_s` seconds of running
        (WorkTimedOut); its own exceptions come back as they are. `what` says what was being done."""
        return await self.run_when_free(budget_s, what, function, lambda: args, priority=priority)

    async def run_when_free(self, budget_s: float, what: str, function: Callable[..., T],
                            make_args: Callable[[], tuple], *, priority: Priority = Priority.READING) -> T:
        """As `run`, with the arguments made by `make_args()` once a worker is free for the call."""
        await self._gate.acquire(priority)
        try:
            return await self._schedule(budget_s, what, function, make_args())
        finally:
            self._gate.release()

    async def _schedule(self, budget_s: float, what: str, function: Callable[..., T], args: tuple) -> T:
        for attempt in (1, 2):
            try:
                future = self._pool.schedule(function, args=args, timeout=budget_s)
                try:
                    return await asyncio.wrap_future(future)
                except asyncio.CancelledError:
                    # Cancelling the wrapper (a client gone) cancels the task, which stops its worker.
                    if future.cancelled():
                        self.stopped += 1
                        log.info("%s: stopped, its request was cancelled (the worker process is replaced)", what)
                    raise
            except (TimeoutError, concurrent.futures.TimeoutError):
                raise WorkTimedOut(f"{what} took longer than its {budget_s:g} s budget and was stopped; "
                                   "try a shorter or simpler message") from None
            except (BrokenProcessPool, RuntimeError) as exc:
                # The pool itself failed (its workers could not start, say): a fresh one, once.
                if attempt == 2 or self._pool.active:
                    raise
                log.error("the worker pool failed (%s); starting a new one", exc)
                self._pool.stop()
                self._pool = self._new_pool()
        raise AssertionError("unreachable")

    def close(self) -> None:
        self._pool.stop()
        try:
            self._pool.join(timeout=5)
        except TimeoutError:  # a worker that will not stop is killed with its fork server at exit
            log.warning("the worker pool did not stop within 5 s")
