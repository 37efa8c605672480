"""The HTTP service in-process: FastAPI's TestClient, an in-memory bus, instant agents in threads
(real AgentClients), and a real SQLite file."""

from __future__ import annotations

import json
import re
import threading
import time

import openai
import pytest
from conftest import ROOT
from fastapi.testclient import TestClient
from scripted import ScriptedAgent

from agents.bus import InMemoryBus
from agents.instant import InstantAgent
from planner_service import package_version
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.settings import Settings


@pytest.fixture
def team():
    hub = InMemoryBus.Hub()
    world = default_world()
    stop = threading.Event()
    workers = [InstantAgent(InMemoryBus(hub), a.id, a.kind) for a in world.agents]
    for w in workers:
        threading.Thread(target=w.run, args=(stop,), daemon=True).start()
    yield hub, world, workers
    stop.set()


def make_client(tmp_path, hub, world, **settings) -> TestClient:
    s = Settings(db_path=tmp_path / "tessera.db", time_limit_s=5, **settings)
    return TestClient(create_app(s, bus=InMemoryBus(hub), world=world))


def wait_ready(client):
    for _ in range(100):
        if set(client.get("/readyz").json().get("agents", [])) >= {"r1", "h1"}:
            return
        time.sleep(0.05)
    raise AssertionError("agents never showed up")


def test_health_readiness_models(tmp_path, team):
    hub, world, _ = team
    with make_client(tmp_path, hub, world) as client:
        assert client.get("/healthz").json() == {"status": "ok"}
        wait_ready(client)
        assert client.get("/readyz").status_code == 200
        assert client.get("/v1/models").json()["data"][0]["id"] == "tessera"
        agents = client.get("/v1/agents").json()["agents"]
        assert {a["id"] for a in agents} == {"h1", "r1"} and all(a["profile"]["kind"] for a in agents)
        assert all(a["session"] and a["sessions_refused"] == 0 for a in agents), agents  # protocol 4 workers
        assert client.get("/docs").status_code == 200


def test_the_console_page_carries_the_package_version_and_a_favicon(tmp_path, team):
    hub, world, _ = team
    with make_client(tmp_path, hub, world) as client:
        page = client.get("/").text
        assert 'data-testid="version"' in page and f">v{package_version()}<" in page and "{{" not in page
        assert 'rel="icon" href="/console/favicon.svg"' in page
        icon = client.get("/console/favicon.svg")
        assert icon.status_code == 200 and icon.headers["content-type"].startswith("image/svg+xml")
        assert client.get("/openapi.json").json()["info"]["version"] == package_version()


def test_chat_plans_edits_and_executes(tmp_path, team):
    hub, world, _ = team
    with make_client(tmp_path, hub, world) as client:
        wait_ready(client)
        r = client.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()
        conv, mission = r["conversation_id"], r["mission_id"]
        assert r["reply"].startswith("I'll build the letter L") and "proven optimal" in r["reply"]
        assert set(r["plan"]) >= {"mission", "adapter", "spec", "world", "target_cells", "schedule", "problem"}

        def say(message):
            return client.post("/v1/chat", json={"message": message, "conversation_id": conv}).json()

        r = say("only the robot")
        assert {a["agent_id"] for a in r["plan"]["schedule"]["assignments"]} == {"r1"}
        assert r["mission_id"] == mission, "a planned mission is edited in place"
        r = say("now a T")
        assert r["plan"]["target"]["text"] == "T" and "only the robot places blocks" in r["reply"]
        r = say("the human should do the bottom row")
        kinds = {a["id"]: a["kind"] for a in r["plan"]["world"]["agents"]}
        bottom = max(c[1] for c in r["plan"]["target_cells"])
        assert all(kinds[a["agent_id"]] == "human" for a in r["plan"]["schedule"]["assignments"] if a["cell"][1] == bottom)
        r = say("make it bigger")
        assert "too big" in r["reply"] and "unchanged" in r["reply"]
        r = say("bake me a cake")
        assert "I can't understand" in r["reply"] and "I can build" in r["reply"]
        r = say("go")
        assert r["status"] in ("queued", "executing")
        for _ in range(200):
            view = client.get(f"/v1/missions/{mission}").json()
            if view["status"] in ("done", "failed"):
                break
            time.sleep(0.05)
        assert view["status"] == "done", view["message"]
        assert view["progress"]["done"] == view["progress"]["total"] == 11
        assert "verified" in view["message"]
        assert "done" in say("status")["reply"]
        events = client.get(f"/v1/missions/{mission}/events")
        lines = [json.loads(line[5:]) for line in events.text.splitlines() if line.startswith("data:")]
        assert lines[-1]["status"] == "done"
        task_events = [e for e in lines if e.get("kind") == "task"]
        assert len(task_events) == 3 * 11
        assert len({(e["task_id"], e["event"]) for e in task_events}) == len(task_events)


def test_bigger_on_a_roomy_grid(tmp_path):
    hub = InMemoryBus.Hub()
    world = default_world(cols=16, rows=16, blocks=120)
    with make_client(tmp_path, hub, world) as client:
        r = client.post("/v1/chat", json={"message": "Build a small T"}).json()
        before = r["plan"]["target"]["size"]
        r = client.post("/v1/chat", json={"message": "make it bigger", "conversation_id": r["conversation_id"]}).json()
        assert r["plan"]["target"]["size"][1] > before[1]


def test_smaller_than_the_smallest_says_so(tmp_path):
    # issue 22: the same plan again, with no word, read as if "smaller" had been ignored
    hub = InMemoryBus.Hub()
    with make_client(tmp_path, hub, default_world()) as client:
        r = client.post("/v1/chat", json={"message": "Build a small T"}).json()
        assert (r["plan"]["target"]["font"], r["plan"]["target"]["scale"]) == ("3x5", 1)
        conversation, mission = r["conversation_id"], r["mission_id"]
        r = client.post("/v1/chat", json={"message": "make it smaller", "conversation_id": conversation}).json()
        assert "already the smallest there is (the 3x5 font at scale 1)" in r["reply"], r["reply"]
        assert f"The current mission ({mission}) is unchanged" in r["reply"] and r["error"]["kind"] == "invalid"


def test_execute_needs_the_agents_and_queued_missions_cancel(tmp_path):
    hub = InMemoryBus.Hub()
    with make_client(tmp_path, hub, default_world(), zenoh_listen="tcp/0.0.0.0:7461", worker_speed=2) as client:
        r = client.post("/v1/chat", json={"message": "Build the letter L"}).json()
        assert "no agent of the world is connected" in r["reply"]
        response = client.post(f"/v1/missions/{r['mission_id']}/execute")
        assert response.status_code == 409
        assert "not connected" in response.json()["error"]["message"]
        # issue 22: the exact command for this service, its router and speed, not the default 7447
        for kind, agent in (("human", "h1"), ("manipulator", "r1")):
            command = f"tessera worker {kind} --id {agent} --zenoh-connect tcp/127.0.0.1:7461 --speed 2"
            assert command in response.json()["error"]["message"], response.json()
        assert client.post(f"/v1/missions/{r['mission_id']}/cancel").json()["message"] == "cancelled"
        assert client.get(f"/v1/missions/{r['mission_id']}").json()["status"] == "cancelled"
        assert client.get("/v1/missions/m-nope").status_code == 404


def test_auth_limits_and_errors(tmp_path):
    hub = InMemoryBus.Hub()
    with make_client(tmp_path, hub, default_world(), api_token="s3cret", max_message_bytes=1024) as client:
        assert client.get("/healthz").status_code == 200
        # /readyz answers anyone, with the count of agents alive; their ids only with the token
        assert client.get("/readyz").json() == {"status": "ready", "agents_alive": 0}
        assert client.get("/readyz", headers={"Authorization": "Bearer s3cret"}).json()["agents"] == []
        for headers in ({}, {"Authorization": "Bearer wrong"}):
            response = client.post("/v1/chat", json={"message": "Build an L"}, headers=headers)
            assert response.status_code == 401 and response.json()["error"]["kind"] == "unauthorized"
        auth = {"Authorization": "Bearer s3cret"}
        assert client.post("/v1/chat", json={"message": "Build an L"}, headers=auth).status_code == 200
        big = client.post("/v1/chat", json={"message": "x" * 5000}, headers=auth)
        assert big.status_code == 413 and "limit" in big.json()["error"]["message"]
        bad = client.post("/v1/chat", content=b"{not json", headers={**auth, "content-type": "application/json"})
        assert bad.status_code == 422 and bad.json()["error"]["kind"] == "invalid_request"
        missing = client.post("/v1/chat", json={"msg": "hi"}, headers=auth)
        assert missing.status_code == 422 and "message" in missing.json()["error"]["message"]
        unauth = client.post("/v1/chat/completions", json={"model": "tessera", "messages": [{"role": "user", "content": "hi"}]})
        assert unauth.status_code == 401 and unauth.json()["error"]["code"] == "invalid_api_key"
        for r in (big, bad, missing, unauth):
            assert "Traceback" not in r.text


def test_the_official_openai_client(tmp_path):
    hub = InMemoryBus.Hub()
    with make_client(tmp_path, hub, default_world(), api_token="k") as client:
        oa = openai.OpenAI(base_url="http://testserver/v1", api_key="k", http_client=client)
        assert [m.id for m in oa.models.list()] == ["tessera"]
        r = oa.chat.completions.create(model="tessera", messages=[{"role": "user", "content": "Build the letter L within the grid"}])
        text = r.choices[0].message.content
        assert text.startswith("I'll build the letter L") and "/v1/missions/m-" in text
        chunks = list(oa.chat.completions.create(model="tessera", stream=True,
                                                 messages=[{"role": "user", "content": "Build the letter L within the grid"}]))
        assert len(chunks) > 3
        assert "".join(c.choices[0].delta.content or "" for c in chunks).startswith("I'll build the letter L")
        follow = oa.chat.completions.create(model="tessera", messages=[
            {"role": "user", "content": "Build the letter L within the grid"},
            {"role": "assistant", "content": text},
            {"role": "user", "content": "only the robot"},
        ])
        assert "only the robot places blocks" in follow.choices[0].message.content
        bad = openai.OpenAI(base_url="http://testserver/v1", api_key="wrong", http_client=client)
        with pytest.raises(openai.AuthenticationError):
            bad.models.list()


def test_nothing_is_lost_across_a_restart(tmp_path):
    hub = InMemoryBus.Hub()
    with make_client(tmp_path, hub, default_world()) as client:
        r = client.post("/v1/chat", json={"message": "Build the letter T"}).json()
        conversation, mission = r["conversation_id"], r["mission_id"]
    with make_client(tmp_path, hub, default_world()) as client:
        assert client.get(f"/v1/missions/{mission}").json()["status"] == "planned"
        r = client.post("/v1/chat", json={"message": "only the robot", "conversation_id": conversation}).json()
        assert r["mission_id"] == mission and r["plan"]["target"]["text"] == "T"


def sse(text: str) -> list[tuple[str, dict]]:
    """(event name, data) of each event of an SSE body."""
    out, name = [], "message"
    for line in text.splitlines():
        if line.startswith("event:"):
            name = line[6:].strip()
        elif line.startswith("data:"):
            out.append((name, json.loads(line[5:])))
            name = "message"
    return out


def test_a_stream_opened_before_execution_gets_every_event_once_then_the_end(tmp_path, team):
    hub, world, _ = team
    with make_client(tmp_path, hub, world) as client:
        wait_ready(client)
        mission = client.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()["mission_id"]
        bodies = []
        reader = threading.Thread(target=lambda: bodies.append(client.get(f"/v1/missions/{mission}/events").text))
        reader.start()
        time.sleep(0.5)  # the stream is open and waiting: nothing to send yet
        assert client.post(f"/v1/missions/{mission}/execute").status_code == 202
        reader.join(timeout=60)
        assert bodies, "the stream did not end with the mission"
        events = sse(bodies[0])
        assert events[-1] == ("status", {"status": "done", "message": events[-1][1]["message"]})
        tasks = [(d["task_id"], d["event"]) for name, d in events if name == "task"]
        assert len(tasks) == len(set(tasks)) == 3 * 11
        seqs = [d["seq"] for name, d in events if name == "task"]
        assert seqs == sorted(seqs)
        placed = {d["block_id"] for name, d in events if name == "pose"}
        assert len(placed) == 11, "each placed block's pose is streamed live"
        # Opened afterwards, the same log comes back from history, with the blocks' last poses.
        again = sse(client.get(f"/v1/missions/{mission}/events").text)
        assert [(d["task_id"], d["event"]) for name, d in again if name == "task"] == tasks
        assert {d["block_id"] for name, d in again if name == "pose"} == placed
        # A client that reconnects with Last-Event-ID goes on from there: nothing twice.
        resumed = sse(client.get(f"/v1/missions/{mission}/events", headers={"Last-Event-ID": str(seqs[9])}).text)
        assert [d["seq"] for name, d in resumed if name == "task"] == seqs[10:]
        assert resumed[-1][0] == "status"


def test_the_manager_keeps_nothing_per_planned_mission(tmp_path):
    hub = InMemoryBus.Hub()
    with make_client(tmp_path, hub, default_world()) as client:
        for _ in range(4):
            assert client.post("/v1/chat", json={"message": "Build the letter T"}).json()["mission_id"]
        manager = client.app.state.manager
        held = {name: len(value) for name, value in vars(manager).items() if isinstance(value, (dict, list, set))}
        assert all(n < 4 for n in held.values()), f"state that grows with every plan: {held}"
        assert len(client.get("/v1/missions").json()["missions"]) == 4, "the store has them all"


def test_the_service_uses_the_llm_repair_setting(tmp_path):
    from llm_servers import Answer, FakeServer, fast_settings

    for repairs in (0, 2):
        garbage = [Answer(f"I think you want a letter, attempt {i}") for i in range(5)]
        with FakeServer("openai", garbage) as server:
            settings = {"adapter": "openai", "llm": fast_settings(server, max_repairs=repairs)}
            with make_client(tmp_path / str(repairs), InMemoryBus.Hub(), default_world(), **settings) as client:
                r = client.post("/v1/chat", json={"message": "Build the letter L"})
                assert r.status_code == 200 and "error" in r.json()
            assert len(server.chat_requests) == 1 + repairs


def test_an_llm_server_that_fails_is_a_reply_saying_so_not_a_500(tmp_path):
    from llm_servers import SERVER_ERROR, FakeServer, fast_settings

    with FakeServer("openai", [SERVER_ERROR["openai"]]) as server:
        settings = {"adapter": "openai", "llm": fast_settings(server, max_retries=1)}
        with make_client(tmp_path, InMemoryBus.Hub(), default_world(), **settings) as client:
            r = client.post("/v1/chat", json={"message": "Build the letter L"})
    assert r.status_code == 200 and r.json()["error"]["kind"] == "adapter"
    assert r.json()["error"]["status_code"] == 500 and "2 attempts" in r.json()["reply"]


def start_team(hub, world, stop, **kwargs):
    workers = [ScriptedAgent(InMemoryBus(hub), a.id, a.kind, **kwargs) for a in world.agents]
    for w in workers:
        threading.Thread(target=w.run, args=(stop,), daemon=True).start()
    return workers


def run_to_end(client, conversation, message, replies=None):
    r = client.post("/v1/chat", json={"message": message, "conversation_id": conversation}).json()
    if replies is not None:
        replies.append(r)
    mission = r["mission_id"]
    client.post("/v1/chat", json={"message": "go", "conversation_id": conversation})
    for _ in range(400):
        view = client.get(f"/v1/missions/{mission}").json()
        if view["status"] in ("done", "failed", "cancelled"):
            return view
        time.sleep(0.05)
    raise AssertionError(f"mission {mission} never ended: {view['status']}")


def test_three_missions_in_a_row_on_the_same_workers_each_end_verified(tmp_path, team):
    """Each mission is planned for the table the one before left: the blocks on its cells stay, the
    others are cleared first, the reply says so, and no execution starts with a repair."""
    hub, world, _ = team
    with make_client(tmp_path, hub, world) as client:
        wait_ready(client)
        conversation = client.post("/v1/chat", json={"message": "status"}).json()["conversation_id"]
        manager = client.app.state.manager
        on_grid: set = set()
        for mission in ("Build the letter L within the grid", "Build the letter T", "Build the letter I"):
            replies = []
            view = run_to_end(client, conversation, mission, replies)
            assert view["status"] == "done" and view["message"].startswith("verified"), (mission, view["message"])
            plan, reply = replies[0]["plan"], replies[0]["reply"]
            target = set(map(tuple, plan["target_cells"]))
            assert set(map(tuple, plan["kept_cells"])) == target & on_grid
            assert {tuple(c["cell"]) for c in plan["clears"]} == on_grid - target
            if plan["kept_cells"]:
                assert f"{len(plan['kept_cells'])} blocks already stand where" in reply, reply
            assert not any(r["reason"] == "cell_changed" for r in view["replans"]), view["replans"]
            assert sorted(manager.table.occupied()) == sorted(map(tuple, view["target_cells"]))
            on_grid = set(manager.table.occupied())
        assert {t["kind"] for t in view["tasks"]} == {"place", "clear"}  # the I cleared what the T had extra
        # issue 22: the status counts the blocks placed and the blocks cleared apart
        places = sum(t["kind"] == "place" for t in view["tasks"])
        clears = sum(t["kind"] == "clear" for t in view["tasks"])
        assert view["progress"]["places"] == {"done": places, "total": places}
        assert view["progress"]["clears"] == {"done": clears, "total": clears}
        status = client.post("/v1/chat", json={"message": "status", "conversation_id": conversation}).json()["reply"]
        assert f"{places} of {places} blocks placed, {clears} of {clears} cleared" in status, status


def test_a_repair_is_stored_streamed_and_shown(tmp_path):
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    start_team(hub, world, stop, fail=["place_1_0"])
    try:
        with make_client(tmp_path, hub, world) as client:
            wait_ready(client)
            conversation = client.post("/v1/chat", json={"message": "status"}).json()["conversation_id"]
            view = run_to_end(client, conversation, "Build the letter L within the grid")
            assert view["status"] == "done", view["message"]
            assert [(r["reason"], r["decision"]) for r in view["replans"]] == [("task_failed", "shift")], [r["detail"] for r in view["replans"]]
            task = next(t for t in view["tasks"] if t["task_id"] == "place_1_0")
            assert task["status"] == "done" and task["attempt"] == 2
            assert all(t["status"] == "done" for t in view["tasks"]) and len(view["tasks"]) == 11
            events = client.get(f"/v1/missions/{view['id']}/events")
            kinds = [line[7:] for line in events.text.splitlines() if line.startswith("event:")]
            assert "plan_update" in kinds
            # issue 22: the README's `curl .../events | grep -m1 PATTERN` printed a whole plan_update (its
            # tasks have a "status"); its pattern now finds the end of the mission
            pattern = re.search(r"/events \| grep -m1 '([^']+)'", (ROOT / "README.md").read_text())[1]
            first = next(line for line in events.text.splitlines() if re.search(pattern, line))
            assert json.loads(first[5:]) == {"status": "done", "message": view["message"]}
            assert any('"status"' in line for line in events.text.splitlines()[:events.text.splitlines().index(first)])
    finally:
        stop.set()


def test_feedback_while_executing_replans_what_is_left(tmp_path):
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    start_team(hub, world, stop, speed=8.0)  # a task takes about 0.7 s of wall time
    try:
        with make_client(tmp_path, hub, world) as client:
            wait_ready(client)
            r = client.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()
            conversation, mission = r["conversation_id"], r["mission_id"]
            client.post("/v1/chat", json={"message": "go", "conversation_id": conversation})
            for _ in range(200):
                if client.get(f"/v1/missions/{mission}").json()["progress"]["done"] >= 1:
                    break
                time.sleep(0.05)
            r = client.post("/v1/chat", json={"message": "the robot should do the rest", "conversation_id": conversation}).json()
            assert r["mission_id"] == mission and r["status"] == "executing", r["reply"]
            for _ in range(600):
                view = client.get(f"/v1/missions/{mission}").json()
                if view["status"] in ("done", "failed"):
                    break
                time.sleep(0.05)
            assert view["status"] == "done", view["message"]
            feedback = [p for p in view["replans"] if p["reason"] == "feedback"]
            assert feedback and feedback[0]["decision"] == "reallocate"
            events = client.get(f"/v1/missions/{mission}/events").text.splitlines()
            updates = [json.loads(line[5:]) for line in events if line.startswith("data:") and '"plan_update"' in line]
            repaired = next(u for u in updates if u["replan"]["reason"] == "feedback")
            waiting = [t for t in repaired["tasks"] if t["status"] == "waiting"]
            assert waiting and all(t["agent_id"] == "r1" for t in waiting)  # the rest went to the robot
    finally:
        stop.set()


# Load-sensitive: on a loaded machine (a neighbouring test, or another job's busy loops) the plan
# before the repair is one already stretched by late tasks, and its makespan comes out longer than
# the repaired plan's (seen: 28.1 -> 18.6 s), so `after > before` fails; on a quiet machine it holds.
@pytest.mark.exclusive
def test_im_tired_while_executing_says_what_changed_and_why(tmp_path):
    """The reply and the repair's detail say who lost and gained how many of the tasks left, and
    the makespan before and after, from the plans themselves; not the mission's text again."""
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    start_team(hub, world, stop, speed=8.0)
    try:
        with make_client(tmp_path, hub, world) as client:
            wait_ready(client)
            r = client.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()
            conversation, mission = r["conversation_id"], r["mission_id"]
            client.post("/v1/chat", json={"message": "go", "conversation_id": conversation})
            for _ in range(200):
                if client.get(f"/v1/missions/{mission}").json()["progress"]["done"] >= 2:
                    break
                time.sleep(0.05)
            reply = client.post("/v1/chat", json={"message": "I'm tired", "conversation_id": conversation}).json()
            assert reply["status"] == "executing", reply["reply"]
            for _ in range(600):
                view = client.get(f"/v1/missions/{mission}").json()
                if view["status"] in ("done", "failed"):
                    break
                time.sleep(0.05)
            assert view["status"] == "done", view["message"]
            repair = next(p for p in view["replans"] if p["reason"] == "feedback")
            detail = repair["detail"]
            assert detail.startswith("'I'm tired', read as spare the human"), detail
            assert "Build the letter" not in detail
            makespan = f"makespan {repair['makespan_before_s']:.1f} → {repair['makespan_after_s']:.1f} s"
            assert detail.endswith(makespan) and repair["makespan_after_s"] > repair["makespan_before_s"]
            # The plan the repair published: everything not yet started is the arm's now.
            events = client.get(f"/v1/missions/{mission}/events").text.splitlines()
            updates = [json.loads(line[5:]) for line in events if line.startswith("data:") and '"plan_update"' in line]
            published = next(u for u in updates if u["replan"]["reason"] == "feedback")
            left = [t for t in published["tasks"] if t["status"] in ("waiting", "released", "accepted")]
            assert left and {t["agent_id"] for t in left} == {"r1"}
            assert "h1 places no more blocks" in detail and f"(all {len(left)} left)" in detail
            # A person's tiredness is their preference for this mission (service/preferences.py), said first.
            assert reply["reply"] == (f"Noted as h1's preference: spare the human (effort weighs 3), for this mission "
                                      f"({mission}). Mission {mission} is under way. {detail[0].upper()}{detail[1:]}. "
                                      "Preferences applied: spare the human (effort weighs 3) (h1's preference, for this "
                                      f"mission). Follow it at /v1/missions/{mission}/events.")
    finally:
        stop.set()
