"""The service's worker processes under load (planner_service/service/offload.py): calls wait for a
free worker in the event loop, start by priority, get their arguments when they start, and learn
their share of the cores."""

from __future__ import annotations

import asyncio
import os
import time

from planner_service.service.offload import Offload, Priority


def test_waiting_calls_start_by_priority_with_arguments_made_when_they_start():
    async def scenario():
        offload = Offload(1)
        started: list[str] = []

        def arguments(name: str):
            def make() -> tuple:
                started.append(name)
                return (0.01,)
            return make

        try:
            busy = asyncio.create_task(offload.run(10.0, "sleeping", time.sleep, 0.5))
            await asyncio.sleep(0.1)
            reading = asyncio.create_task(offload.run_when_free(10.0, "reading", time.sleep, arguments("read"),
                                                                priority=Priority.READING))
            await asyncio.sleep(0.02)
            planning = asyncio.create_task(offload.run_when_free(10.0, "planning", time.sleep, arguments("plan"),
                                                                 priority=Priority.PLANNING))
            gone = asyncio.create_task(offload.run_when_free(10.0, "gone", time.sleep, arguments("gone"),
                                                             priority=Priority.PLANNING))
            await asyncio.sleep(0.02)
            gone.cancel()  # a client that left while waiting: skipped, its arguments never made
            assert started == []  # nothing waiting has its arguments made yet
            await asyncio.gather(busy, reading, planning)
            return started
        finally:
            offload.close()

    # Planning arrived last, but a request half done goes first.
    assert asyncio.run(scenario()) == ["plan", "read"]


def test_a_call_alone_may_use_every_core_and_calls_side_by_side_share_them():
    cores = os.cpu_count() or 1

    async def scenario():
        offload = Offload(2)
        try:
            alone = offload.threads_per_call()
            calls = [asyncio.create_task(offload.run(10.0, "sleeping", time.sleep, 0.3)) for _ in range(3)]
            await asyncio.sleep(0.1)
            shared = offload.threads_per_call()
            await asyncio.gather(*calls)
            return alone, shared, offload.threads_per_call()
        finally:
            offload.close()

    alone, shared, after = asyncio.run(scenario())
    assert alone == after == cores
    assert shared == max(1, cores // 2)  # two worker processes busy, whatever waits behind them
