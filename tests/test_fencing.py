"""Fencing on the agents (protocol 6): an assignment or a cancel carries its dispatcher's lease
epoch, and an agent ignores one whose epoch is below the highest it has seen for that mission: the
word of a replica that lost the lease. Real zenoh sessions on loopback: a router, an instant agent
and two "replicas" publishing on the agent's tasks key, as the dispatcher does."""

from __future__ import annotations

import threading
import time

from test_protocol_bus import free_endpoint, wait_for

from agents.bus import ZenohBus
from agents.instant import InstantAgent
from agents.protocol import Keys, TaskAssignment, TaskCancel, TaskEvent, encode, read


def assignment(task_id: str, epoch: int | None, mission_id: str = "m-fence") -> TaskAssignment:
    return TaskAssignment(
        mission_id=mission_id,
        task_id=task_id,
        agent_id="r1",
        block_id="b01",
        block_position_m=(0.1, 0.2),
        cell=(1, 0),
        cell_position_m=(0.0, 0.3),
        planned_start_s=0.0,
        planned_duration_s=1.0,
        epoch=epoch,
    )


def test_an_agent_ignores_the_word_of_a_lower_epoch_and_takes_one_without_an_epoch_as_before():
    endpoint = free_endpoint()
    stop = threading.Event()
    with (
        ZenohBus(listen=endpoint) as router,
        ZenohBus(connect=endpoint) as agent_bus,
        ZenohBus(connect=endpoint) as old,
        ZenohBus(connect=endpoint) as new,
    ):
        agent = InstantAgent(agent_bus, "r1", "manipulator")
        heard: list[tuple[str, str]] = []
        events = router.subscribe("tessera/missions/*/events/*", lambda k, p: heard.append((read(TaskEvent, p).task_id, read(TaskEvent, p).event)))
        worker = threading.Thread(target=agent.run, args=(stop,), daemon=True)
        worker.start()
        try:
            assert wait_for(lambda: agent.bus.session_id and agent._handles, 10)
            key = Keys.tasks("r1", agent.session)
            time.sleep(0.5)  # the subscriptions reach the router

            def send(bus, message) -> None:
                bus.publish(key, encode(message))

            send(new, assignment("place_1_0", 2))
            assert wait_for(lambda: ("place_1_0", "done") in heard), heard
            assert agent.epoch("m-fence") == 2
            # The replica that lost the lease (epoch 1) still sends: a new task, and a cancel of the next one.
            send(old, assignment("place_2_0", 1))
            send(old, TaskCancel(mission_id="m-fence", task_id="place_3_0", agent_id="r1", reason="re-planned", epoch=1))
            time.sleep(0.3)
            send(new, assignment("place_3_0", 2))
            assert wait_for(lambda: ("place_3_0", "done") in heard), "the stale cancel did not withdraw it"
            time.sleep(0.3)
            assert "place_2_0" not in agent.done and not any(t == "place_2_0" for t, _ in heard), "the stale assignment was ignored"
            assert agent.drops.dropped == 2
            # A planner of protocol 5 (no epoch) is heard as before; another mission has its own epochs.
            send(old, assignment("place_4_0", None))
            send(old, assignment("place_1_1", 1, mission_id="m-other"))
            assert wait_for(lambda: {("place_4_0", "done"), ("place_1_1", "done")} <= set(heard)), heard
            # A later epoch raises the bar: the holder before it is ignored from then on.
            send(old, assignment("place_5_0", 3))
            assert wait_for(lambda: ("place_5_0", "done") in heard)
            send(new, assignment("place_6_0", 2))
            time.sleep(0.5)
            assert "place_6_0" not in agent.done and agent.epoch("m-fence") == 3
            assert agent.done == ["place_1_0", "place_3_0", "place_4_0", "place_1_1", "place_5_0"]
        finally:
            stop.set()
            worker.join(timeout=5)
            events.close()


def test_a_version_5_agent_is_sent_no_epoch():
    message = assignment("place_1_0", 4)
    assert b'"epoch":4' in encode(message) and b"epoch" not in encode(message, "5")
    assert b"epoch" not in encode(TaskCancel(mission_id="m1", task_id="t", agent_id="r1", epoch=4), "5")


class Lease:
    """The Fence a replica's dispatcher runs under (execution/fence.py), dropped by the test."""

    def __init__(self, epoch: int):
        self.epoch, self.up = epoch, True

    def held(self) -> bool:
        return self.up


def test_a_dispatcher_whose_lease_is_gone_sends_nothing_more_and_withdraws_nothing():
    from scripted import ScriptedAgent

    import cp_models as cp
    from agents.bus import InMemoryBus
    from agents.protocol import decode
    from planner_service.domain.status import ExecutionOutcome
    from planner_service.domain.world import default_world
    from planner_service.execution.dispatcher import Dispatcher
    from planner_service.pipeline import plan

    world = default_world()
    result = plan("Build the letter L within the grid", world, parameters=cp.SolveParameters(time_limit_s=5, workers=2, seed=0))
    hub, stop = InMemoryBus.Hub(), threading.Event()
    team = [ScriptedAgent(InMemoryBus(hub), a.id, a.kind) for a in world.agents]
    for agent in team:
        threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
    sent: list[object] = []
    lease = Lease(7)
    watcher = InMemoryBus(hub)
    watcher.subscribe(Keys.TASKS_ALL, lambda k, p: sent.append(decode(p)))
    done: list[str] = []
    sends_when_dropped: list[int] = []

    def drop_after_two(d) -> None:
        if len(done) >= 2 and lease.up:
            lease.up = False
            sends_when_dropped.append(sum(r.sends for r in d.records.values()))  # every send so far, resends too

    dispatcher = Dispatcher(InMemoryBus(hub), result, on_done=lambda r, took: done.append(r.task_id), hooks=[drop_after_two], fence=lease)
    try:
        report = dispatcher.run(wait_for_agents_s=5)
    finally:
        stop.set()
        hub.drain()
    assert report.outcome == ExecutionOutcome.LEASE_LOST, report.message
    assert sent and len(sent) == sends_when_dropped[0], "nothing went out once the lease was gone"
    assert all(m.epoch == 7 for m in sent) and not any(isinstance(m, TaskCancel) for m in sent), "nothing withdrawn"
    assert len({t for a in team for t in a.done}) < len(result.schedule.assignments), "the rest is left to the new holder"
