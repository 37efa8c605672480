"""The benches' team on a real router: one client session and one agent thread per agent of the
world, stopped and closed after (bench/zenoh_security.py, bench/pose_attacks.py)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from agents.bus import Bus, ZenohBus
from agents.client import AgentClient
from planner_service.domain.status import TaskStatus
from planner_service.domain.world import World
from planner_service.execution.dispatcher import Dispatcher

__all__ = ["after_done", "running_team"]


@contextmanager
def running_team(endpoint: str, world: World, make: Callable[[Bus, str, str], AgentClient]) -> Iterator[list]:
    """`make(bus, agent_id, kind)` for each agent, each running on its own thread until the block ends."""
    stop = threading.Event()
    buses = [ZenohBus(connect=endpoint) for _ in world.agents]
    agents = [make(bus, a.id, a.kind) for bus, a in zip(buses, world.agents)]
    threads = [threading.Thread(target=a.run, args=(stop,), daemon=True) for a in agents]
    for t in threads:
        t.start()
    try:
        yield agents
    finally:
        stop.set()
        for t in threads:
            t.join(timeout=5)
        for b in buses:
            b.close()


def after_done(dispatcher: Dispatcher, tasks: int, then: Callable[[], None]) -> None:
    """On a thread of its own: `then()` once `tasks` of the run's tasks are done (where the benches strike)."""
    def wait() -> None:
        while sum(r.status == TaskStatus.DONE for r in dispatcher.records.values()) < tasks:
            time.sleep(0.02)
        then()

    threading.Thread(target=wait, daemon=True).start()
