"""A router that goes away and comes back: the planner waits it out and catches up, it does not
fail the mission with "agent r1 disappeared". Real zenoh routers and sessions on loopback."""

from __future__ import annotations

import socket
import threading
import time

import cp_models as cp
from agents.bus import ZenohBus
from agents.client import Outcome
from agents.instant import InstantAgent
from agents.protocol import TaskAssignment
from planner_service.domain.status import ExecutionOutcome, TaskStatus
from planner_service.domain.world import default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.link_watch import Link, LinkWatch
from planner_service.pipeline import plan

PARAMS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)


def free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def wait_for(predicate, timeout_s=20.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_a_dropped_token_is_an_agent_lost_only_while_the_router_is_there():
    clock, link = Clock(), {"up": True}
    watch = LinkWatch(lambda: link["up"], settle_s=1.0, outage_wait_s=30.0, clock=clock)
    watch.agent_down("r1")
    assert watch.poll().state is Link.STEADY and watch.poll().lost == []   # not yet settled
    clock.t += 1.0
    assert watch.poll().lost == ["r1"]                                      # connected: r1 is gone
    watch.agent_up("r1")
    assert watch.poll().lost == []

    watch.agent_down("r1"), watch.agent_down("h1")
    link["up"] = False                                                      # the router went with them
    clock.t += 5
    assert watch.poll({"r1", "h1"}).state is Link.OUTAGE
    link["up"] = True
    assert watch.poll({"r1", "h1"}).state is Link.OUTAGE                    # back, the agents not yet
    watch.agent_up("r1"), watch.agent_up("h1")
    assert watch.poll().state is Link.RECONNECTED
    assert watch.recovered() == 5 and watch.poll().state is Link.STEADY and watch.outages == 1

    link["up"] = False
    assert watch.poll({"r1"}).state is Link.OUTAGE
    clock.t += 31
    verdict = watch.poll({"r1"})
    assert verdict.state is Link.GAVE_UP and "the router did not come back within 30 s" in verdict.message
    link["up"] = True
    assert "agents r1 did not come back" in watch.poll({"r1"}).message


def test_the_whole_team_dropping_with_the_router_still_here_is_their_router_waited_out():
    """A mesh: the agents' router restarted (their cell's), the planner's still there. Every agent
    of the team dropping at once is waited out and caught up on, as an outage of one's own router
    is; one agent dropping while another of the team is there is that agent gone, as before."""
    clock = Clock()
    watch = LinkWatch(lambda: True, settle_s=1.0, outage_wait_s=30.0, clock=clock)
    watch.agent_down("r1")
    clock.t += 1.0
    assert watch.poll({"r1"}, anyone_left=True).lost == ["r1"]          # h1 still there: r1 is gone
    watch.agent_up("r1")

    watch.agent_down("r1"), watch.agent_down("h1")
    assert watch.poll({"r1", "h1"}, anyone_left=False).state is Link.STEADY  # not yet settled
    clock.t += 1.0
    assert watch.poll({"r1", "h1"}, anyone_left=False).state is Link.OUTAGE  # nobody judged lost
    clock.t += 2.0
    watch.agent_up("r1")
    assert watch.poll({"h1"}, anyone_left=True).state is Link.OUTAGE     # back one by one
    watch.agent_up("h1")
    assert watch.poll(set(), anyone_left=True).state is Link.RECONNECTED
    assert watch.recovered() == 3.0 and watch.outages == 1

    watch.agent_down("r1"), watch.agent_down("h1")
    clock.t += 1.0
    assert watch.poll({"r1", "h1"}, anyone_left=False).state is Link.OUTAGE
    clock.t += 31
    verdict = watch.poll({"r1", "h1"}, anyone_left=False)
    assert verdict.state is Link.GAVE_UP and verdict.message == (
        "every agent of the team dropped 32 s ago (their router, or all of them?) and agents h1, r1 did not come back within 30 s")


def test_a_client_knows_when_it_has_lost_its_router():
    endpoint = free_endpoint()
    router = ZenohBus(listen=endpoint)
    with ZenohBus(connect=endpoint) as client:
        assert client.connected() and router.connected()
        router.close()
        assert wait_for(lambda: not client.connected(), 5)
        router = ZenohBus(listen=endpoint)
        try:
            assert wait_for(client.connected, 20), "a client reconnects by itself"
        finally:
            router.close()


class SteadyAgent(InstantAgent):
    """Takes a moment per task, so that a router outage falls in the middle of the run."""

    def execute(self, task: TaskAssignment) -> Outcome:
        time.sleep(0.4)
        return super().execute(task)


def test_the_dispatcher_waits_out_a_router_outage_and_catches_up():
    """Before link_watch this failed at once: "agent r1 disappeared (its liveliness token dropped)"."""
    world = default_world()
    result = plan("Build the letter L within the grid", world, parameters=PARAMS)
    endpoint = free_endpoint()
    router = ZenohBus(listen=endpoint)
    stop = threading.Event()
    buses = {a.id: ZenohBus(connect=endpoint) for a in world.agents}
    agents = [SteadyAgent(buses[a.id], a.id, a.kind) for a in world.agents]
    threads = [threading.Thread(target=a.run, args=(stop,), daemon=True) for a in agents]
    for t in threads:
        t.start()
    outage = {}

    def blip(dispatcher: Dispatcher) -> None:
        nonlocal router
        assert wait_for(lambda: sum(r.status == TaskStatus.DONE for r in dispatcher.records.values()) >= 3, 60)
        router.close()
        outage["done_before"] = sum(r.status == TaskStatus.DONE for r in dispatcher.records.values())
        time.sleep(3)
        router = ZenohBus(listen=endpoint)

    try:
        with ZenohBus(connect=endpoint) as planner_bus:
            dispatcher = Dispatcher(planner_bus, result, speed=0, deadline_s=120)
            threading.Thread(target=blip, args=(dispatcher,), daemon=True).start()
            report = dispatcher.run(wait_for_agents_s=10)
    finally:
        stop.set()
        for t in threads:
            t.join(timeout=5)
        for bus in buses.values():
            bus.close()
        router.close()
    assert report.outcome == ExecutionOutcome.VERIFIED, report.message
    assert dispatcher.link.outages == 1 and outage["done_before"] < len(result.schedule.assignments)
    executed = [task for a in agents for task in a.done]
    assert sorted(executed) == sorted(a.task_id for a in result.schedule.assignments), "each task ran once"
