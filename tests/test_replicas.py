"""Several service replicas on one database (`tessera serve --replica`): any answers HTTP for any
mission; exactly one dispatches it, under its lease; when that one stops, another takes the lease
and carries the mission on, every task done once. In-process (FastAPI's TestClient, an in-memory
bus, paced instant agents in threads), on a real SQLite file and a real PostgreSQL database; the
kill -9 of a replica process is tests/test_replicas_failover.py."""

from __future__ import annotations

import contextlib
import json
import threading
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient
from scripted import ScriptedAgent
from test_store_service import wait_for

from agents.bus import InMemoryBus
from planner_service.domain.status import MissionStatus
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.service.store import open_store
from planner_service.settings import Settings


@pytest.fixture(params=["sqlite", "postgresql"])
def where(request, tmp_path) -> str:
    if request.param == "sqlite":
        return str(tmp_path / "tessera.db")
    return request.getfixturevalue("postgres_url")


def replica(where: str, hub, world) -> TestClient:
    return TestClient(create_app(Settings(db_path=where, time_limit_s=5, replica=True, lease_ttl_s=2.0), bus=InMemoryBus(hub), world=world))


@contextlib.contextmanager
def scripted_team(hub, world) -> Iterator[list[ScriptedAgent]]:
    """The world's agents, scripted, on the hub, until the block ends."""
    stop = threading.Event()
    team = [ScriptedAgent(InMemoryBus(hub), a.id, a.kind, speed=8.0) for a in world.agents]
    for agent in team:
        threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
    try:
        yield team
    finally:
        stop.set()


def test_a_replica_takes_over_the_mission_of_one_that_stops_and_every_task_is_done_once(where):
    hub, world = InMemoryBus.Hub(), default_world()
    with scripted_team(hub, world) as team:
        with replica(where, hub, world) as first:
            second = replica(where, hub, world).__enter__()
            try:
                wait_for(lambda: set(first.get("/readyz").json().get("agents", [])) >= {"r1", "h1"})
                r = first.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()
                mission = r["mission_id"]
                assert first.post(f"/v1/missions/{mission}/execute").status_code == 202
                wait_for(lambda: second.get(f"/v1/missions/{mission}").json()["progress"]["done"] >= 2)
                lease = open_store(where).lease(mission)
                holder = first if first.app.state.running.manager.holder == lease.holder else second
                other = second if holder is first else first
                assert lease.epoch == 1 and other.get(f"/v1/missions/{mission}").json()["status"] == "executing"
            except BaseException:
                second.__exit__(None, None, None)
                raise
        # The holder stops (here: the one entered first, or the second); the other carries on.
        if holder is second:
            second.__exit__(None, None, None)
            other = replica(where, hub, world).__enter__()  # the first has stopped too: a new one
        try:
            view = wait_for(
                lambda: (v := other.get(f"/v1/missions/{mission}").json())["status"] in ("done", "failed", "cancelled") and v, timeout_s=90
            )
            assert view["status"] == "done" and "verified" in view["message"], view["message"]
            events = [json.loads(line[5:]) for line in other.get(f"/v1/missions/{mission}/events").text.splitlines() if line.startswith("data:")]
        finally:
            other.__exit__(None, None, None)
    task_events = [(e["task_id"], e["event"]) for e in events if e.get("kind") == "task"]
    assert len(task_events) == len(set(task_events)), "every event is in the log once"
    assigned = {a["task_id"] for a in view["schedule"]["assignments"]}
    assert {t for t, e in task_events if e == "done"} == assigned
    done = [t for agent in team for t in agent.done]
    assert sorted(done) == sorted(assigned), "no task was executed twice, none was left out"
    epochs = {agent.epoch(mission) for agent in team} - {None}
    assert epochs and min(epochs) >= 2, "the agents heard the new holder's epoch (a later one if a loaded machine cost it its lease)"
    assert open_store(where).lease(mission).holder == "", "let go when it ended"


def test_replicas_need_no_service_lock(where):
    hub, world = InMemoryBus.Hub(), default_world()
    with replica(where, hub, world) as one, replica(where, hub, world) as two:
        assert one.get("/healthz").status_code == two.get("/healthz").status_code == 200
    assert open_store(where).missions(MissionStatus.EXECUTING) == []


def test_any_replicas_stream_is_live_with_what_the_dispatching_one_logs(where):
    """The stream of a replica that does not dispatch the mission: fed by PostgreSQL's
    notifications of the other's writes, or on SQLite by reading the log every second."""
    hub, world = InMemoryBus.Hub(), default_world()
    with scripted_team(hub, world):
        with replica(where, hub, world) as one, replica(where, hub, world) as two:
            wait_for(lambda: set(one.get("/readyz").json().get("agents", [])) >= {"r1", "h1"})
            mission = one.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()["mission_id"]
            streams = {"one": one, "two": two}
            assert one.post(f"/v1/missions/{mission}/execute").status_code == 202
            wait_for(lambda: open_store(where).lease(mission) is not None)
            holder = open_store(where).lease(mission).holder
            watcher = next(c for c in streams.values() if c.app.state.running.manager.holder != holder)
            assert watcher.app.state.running.manager.streams_poll == (not where.startswith("postgresql"))
            seen: list[dict] = []
            with watcher.stream("GET", f"/v1/missions/{mission}/events") as r:
                for line in r.iter_lines():
                    if line.startswith("data:"):
                        seen.append(json.loads(line[5:]))
                        if "status" in seen[-1] and "kind" not in seen[-1]:
                            break
            view = watcher.get(f"/v1/missions/{mission}").json()
    assert seen[-1]["status"] == "done", seen[-1]
    done = {e["task_id"] for e in seen if e.get("kind") == "task" and e["event"] == "done"}
    assert done == {a["task_id"] for a in view["schedule"]["assignments"]}, "every task's done, live, from the other replica"


def test_a_replica_that_did_not_dispatch_the_last_mission_plans_the_next_on_the_table_it_left(where):
    """While one replica dispatches, the other hears no pose (the dispatcher keeps the table and
    stores it): the next mission, planned on the other, starts from the stored table, not from the
    blocks as they were before (the replica running it would find the cells changed and re-plan, as
    6 of 20 runs of `python -m bench failover` did)."""
    hub, world = InMemoryBus.Hub(), default_world()
    with scripted_team(hub, world):
        with replica(where, hub, world) as one, replica(where, hub, world) as two:
            wait_for(lambda: set(one.get("/readyz").json().get("agents", [])) >= {"r1", "h1"})
            mission = one.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()["mission_id"]
            assert one.post(f"/v1/missions/{mission}/execute").status_code == 202
            view = wait_for(lambda: (v := one.get(f"/v1/missions/{mission}").json())["status"] in ("done", "failed") and v, timeout_s=90)
            assert view["status"] == "done", view["message"]
            plans = {name: c.post("/v1/chat", json={"message": "Build the letter T"}).json()["plan"]["schedule"]["assignments"]
                     for name, c in (("one", one), ("two", two))}  # fmt: skip
    tasks = {name: sorted(a["task_id"] for a in assignments) for name, assignments in plans.items()}
    assert tasks["one"] == tasks["two"], tasks
    assert any(t.startswith("clear_") for t in tasks["one"]), "the L's blocks off the T's cells first"


class EndsItsTaskOnceAsked(ScriptedAgent):
    """h1, paced: its first task takes its time, then ends only once a planner has asked its
    progress (only a new lease holder does): its answer says the task is in hand, and goes back
    only once the task's `done` is sent (the in-memory bus answers on the asker's thread), so the
    `done` is always sent after the answer was made and before the asker has it."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.asked, self.reported, self.held = threading.Event(), threading.Event(), None

    def execute(self, task):
        outcome = super().execute(task)
        if self.held is None:
            self.held = task.task_id
            self.asked.wait(60)
        return outcome

    def event(self, task, kind, reason="", code=None):
        super().event(task, kind, reason, code)
        if kind == "done" and task.task_id == self.held:
            self.reported.set()

    def progress(self):
        answer = super().progress()
        if answer.current is not None and not self.asked.is_set():
            self.asked.set()
            self.reported.wait(10)
        return answer


def test_a_task_in_hand_at_the_takeover_that_ends_right_after_the_agent_answers_is_heard(tmp_path):
    """Issue 26, the flake of the test above (two CI runs): the new holder asked h1 its progress
    while h1 had place_2_6 in hand, and h1's `done` came before the new dispatcher heard the
    mission; nobody logged it and the mission waited for a task that had ended. Here h1 ends its
    task right after it answers, every time: the mission must end verified, the task done once."""
    where = str(tmp_path / "tessera.db")
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    team = [(EndsItsTaskOnceAsked if a.id == "h1" else ScriptedAgent)(InMemoryBus(hub), a.id, a.kind, speed=8.0) for a in world.agents]
    for agent in team:
        threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
    h1 = next(a for a in team if isinstance(a, EndsItsTaskOnceAsked))
    try:
        with replica(where, hub, world) as first:
            wait_for(lambda: set(first.get("/readyz").json().get("agents", [])) >= {"r1", "h1"})
            mission = first.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()["mission_id"]
            assert first.post(f"/v1/missions/{mission}/execute").status_code == 202
            wait_for(lambda: h1.held is not None and first.get(f"/v1/missions/{mission}").json()["progress"]["done"] >= 1)
        assert not h1.asked.is_set(), "the holder stopped while h1 had its task in hand"
        with replica(where, hub, world) as other:
            wait_for(h1.asked.is_set, timeout_s=30)
            view = wait_for(
                lambda: (v := other.get(f"/v1/missions/{mission}").json())["status"] in ("done", "failed", "cancelled") and v, timeout_s=45
            )
        assert view["status"] == "done" and "verified" in view["message"], view["message"]
        done = [t for agent in team for t in agent.done]
        assert h1.held in h1.done and len(done) == len(set(done)), "no task was executed twice"
    finally:
        stop.set()
