"""A person's learned durations through the service, in-process (FastAPI's TestClient, instant
agents on an in-memory bus, a real SQLite file): a slow person's executed tasks are kept, shown by
`GET /v1/agents/{id}`, booked by the next plan (which changes: the reply says why), kept across a
restart, and forgotten by a reset."""

from __future__ import annotations

import math
import threading
import time

from fastapi.testclient import TestClient

from agents.bus import InMemoryBus
from agents.instant import InstantAgent
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.service.store import SQLiteStore
from planner_service.settings import Settings

SLOW = 1.5  # h1 takes 1.5x the world model's mean for every task
SPEED = 25.0  # the agents take their times / SPEED of wall time, the service's clock runs at SPEED


def client_on(db, hub, world) -> TestClient:
    settings = Settings(db_path=db, time_limit_s=5, worker_speed=SPEED)
    return TestClient(create_app(settings, bus=InMemoryBus(hub), world=world))


def wait_ready(client):
    for _ in range(200):
        if set(client.get("/readyz").json().get("agents", [])) >= {"r1", "h1"}:
            return
        time.sleep(0.05)
    raise AssertionError("agents never showed up")


def run(client, message):
    r = client.post("/v1/chat", json={"message": message}).json()
    mission = r["mission_id"]
    assert client.post(f"/v1/missions/{mission}/execute").status_code == 202
    for _ in range(600):
        view = client.get(f"/v1/missions/{mission}").json()
        if view["status"] in ("done", "failed", "cancelled"):
            return r, view
        time.sleep(0.05)
    raise AssertionError(f"mission {mission} never ended")


def h1_share(plan) -> tuple[int, float]:
    """h1's tasks in a plan, and the mean of its booked durations over all its options."""
    mine = [a for a in plan["schedule"]["assignments"] if a["agent_id"] == "h1"]
    options = [o["duration_ms"] for t in plan["problem"]["tasks"] for o in t["options"] if o["agent_id"] == "h1"]
    return len(mine), sum(options) / len(options) / 1000


def test_a_slow_persons_tasks_are_learned_booked_next_time_kept_and_reset(tmp_path):
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    workers = {a.id: InstantAgent(InMemoryBus(hub), a.id, a.kind, speed=SPEED) for a in world.agents}
    workers["h1"].slow_factor = SLOW
    for w in workers.values():
        threading.Thread(target=w.run, args=(stop,), daemon=True).start()
    db = tmp_path / "tessera.db"
    try:
        with client_on(db, hub, world) as client:
            wait_ready(client)
            before = client.get("/v1/agents/h1").json()
            assert before["id"] == "h1" and before["kind"] == "human" and before["preferences"] == []
            assert before["model"]["observations"] == 0 and before["model"]["prior"] == before["model"]["posterior"]
            assert client.get("/v1/agents/nobody").status_code == 404

            first, view = run(client, "Build the letter L within the grid")
            assert view["status"] == "done", view["message"]
            done_by_h1 = view["progress"]["agents"]["h1"]["done"]
            assert done_by_h1 >= 2
            learned = client.get("/v1/agents/h1").json()["model"]
            assert learned["observations"] == done_by_h1  # each task once, from its 'done'
            # The posterior moved to the observed pace: the instant agent takes 1.5x the model's mean (its events' arrivals, paced).
            assert math.exp(learned["posterior"]["mu"]) > 1.3 and learned["pace"] > 1.3
            assert learned["booked_factor"] > SLOW
            assert client.get("/v1/agents/r1").json()["model"]["observations"] == 0  # arms are not learned

            # The next plan books the learned times, says so, and changes against the priors'.
            learned_reply = client.post("/v1/chat", json={"message": "Build the letter T"}).json()
            assert "h1's tasks are booked from" in learned_reply["reply"], learned_reply["reply"]
        # A restart on the same file keeps it.
        with client_on(db, hub, world) as client:
            again = client.get("/v1/agents/h1").json()["model"]
            assert again["observations"] == done_by_h1 and again["posterior"] == learned["posterior"]
        store = SQLiteStore(db)
        assert store.reset_durations("h1") == done_by_h1
        store.close()
        with client_on(db, hub, world) as client:
            wait_ready(client)
            assert client.get("/v1/agents/h1").json()["model"]["observations"] == 0
            prior_reply = client.post("/v1/chat", json={"message": "Build the letter T"}).json()
            assert "booked from" not in prior_reply["reply"]
        (n_learned, booked_learned), (n_prior, booked_prior) = h1_share(learned_reply["plan"]), h1_share(prior_reply["plan"])
        assert booked_learned > 1.3 * booked_prior, (booked_learned, booked_prior)
        assert n_learned < n_prior, (n_learned, n_prior)  # the slow person is given less of the same mission
    finally:
        stop.set()


def test_a_tiring_persons_rate_is_learned_and_the_next_plan_books_their_later_tasks_longer(tmp_path):
    """h1 (an instant agent, paced) slows by 60 % per minute of work: after one mission of h1's alone
    the model's fatigue rate has moved from the literature's prior (0.005) a good part of the way to it
    (the prior still weighs: docs/people.md), and
    the next plan books h1's later tasks longer than their first (the problem's notes say so)."""
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    workers = {a.id: InstantAgent(InMemoryBus(hub), a.id, a.kind, speed=SPEED,
                                  fatigue_per_min=0.6 if a.kind == "human" else 0.0) for a in world.agents}
    for w in workers.values():
        threading.Thread(target=w.run, args=(stop,), daemon=True).start()
    try:
        with client_on(tmp_path / "tessera.db", hub, world) as client:
            wait_ready(client)
            prior = client.get("/v1/agents/h1").json()["model"]["fatigue"]
            # A minute of h1's work: enough for the fatigue to show (docs/people.md, the prior on the rate).
            _, view = run(client, "Build the letter E, only the human")
            assert view["status"] == "done", view["message"]
            model = client.get("/v1/agents/h1").json()["model"]
            assert model["observations"] >= 10
            doses = [o["dose_min"] for o in model["recent"]]
            assert doses == sorted(doses) and doses[-1] > 0.5, doses  # the dose of the work before each task
            assert prior["rate_per_min"] < 0.01, prior  # the literature's prior: 0.005 per minute
            assert model["fatigue"]["rate_per_min"] > 0.1, (model["fatigue"], model["recent"])
            plan = client.post("/v1/chat", json={"message": "Build the letter T"}).json()["plan"]  # the E stands
            assert any("h1's bookings grow with the fatigue predicted" in n for n in plan["problem"]["notes"]), \
                plan["problem"]["notes"]
    finally:
        stop.set()
