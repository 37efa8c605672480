"""A person's preferences as rules that last (issue 24), through the real service in-process
(FastAPI's TestClient, instant agents on an in-memory bus, a real SQLite file): said in the chat,
kept with a scope the answer states, shown by `GET /v1/agents/{id}`, applied to the next mission
and stated in its plan's reply, kept across a restart, and withdrawn (in the chat, or by DELETE).
And the pieces on their own: what the chat recognises as a statement, how a preference meets the
mission's own rules. (The store's side, on both backends: tests/test_store_contract.py.)"""

from __future__ import annotations

import threading
import time

import pytest
from fastapi.testclient import TestClient

from agents.bus import InMemoryBus
from agents.instant import InstantAgent
from planner_service.domain.preferences import Preference
from planner_service.domain.spec import AssignRule, MissionSpec, Selector
from planner_service.domain.world import default_world
from planner_service.interpret.grammar import parse_mission
from planner_service.interpret.preferences import Identify, Said, Show, Withdraw, recognise
from planner_service.service.app import create_app
from planner_service.service.preferences import apply
from planner_service.service.store import SQLiteStore
from planner_service.settings import Settings

SPEED = 25.0


def client_on(db, hub, world) -> TestClient:
    return TestClient(create_app(Settings(db_path=db, time_limit_s=5, worker_speed=SPEED), bus=InMemoryBus(hub), world=world))


def start_team(hub, world, stop):
    for a in world.agents:
        threading.Thread(target=InstantAgent(InMemoryBus(hub), a.id, a.kind, speed=SPEED).run, args=(stop,), daemon=True).start()


def wait_ready(client, agents):
    for _ in range(200):
        if set(client.get("/readyz").json().get("agents", [])) >= set(agents):
            return
        time.sleep(0.05)
    raise AssertionError("agents never showed up")


def say(client, message, conversation=None, **extra):
    body = {"message": message, **({"conversation_id": conversation} if conversation else {}), **extra}
    response = client.post("/v1/chat", json=body)
    assert response.status_code == 200, response.text
    return response.json()


def corners_of(plan) -> set[tuple[int, int]]:
    cells = [tuple(c) for c in plan["target_cells"]]
    cols, rows = [c for c, _ in cells], [r for _, r in cells]
    box = {(min(cols), min(rows)), (max(cols), min(rows)), (min(cols), max(rows)), (max(cols), max(rows))}
    return box & set(cells)


def test_a_preference_said_in_the_chat_is_kept_applied_stated_and_withdrawn(tmp_path):
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    start_team(hub, world, stop)
    db = tmp_path / "tessera.db"
    try:
        with client_on(db, hub, world) as client:
            wait_ready(client, {"r1", "h1"})
            # Between missions: the world's only person is "I"; a wish about the work lasts until withdrawn.
            noted = say(client, "I'd rather do the corners")
            assert noted["reply"].startswith("Noted as h1's preference: h1 places the corners, until you withdraw it"), noted
            assert "It applies to the next mission planned" in noted["reply"] and "mission_id" not in noted
            shown = client.get("/v1/agents/h1").json()["preferences"]
            assert [(p["kind"], p["means"], p["scope"]) for p in shown] == [("part", "h1 places the corners", "standing")]
            assert shown[0]["rule"]["selector"]["kind"] == "corners" and shown[0]["words"] == "I'd rather do the corners"
            assert client.get("/v1/agents/r1").json()["preferences"] == []

            # The next mission, in another conversation, is planned with it and says so.
            planned = say(client, "Build the letter L")
            assert "Preferences applied: h1 places the corners (h1's preference, until withdrawn)" in planned["reply"]
            assert "h1 places the corners" in planned["plan"]["understood"]
            rules = [c for c in planned["plan"]["problem"]["constraints"] if c.get("description") == "h1 places the corners"]
            assert rules and rules[0]["agent_ids"] == ["h1"]
            by_cell = {tuple(a["cell"]): a["agent_id"] for a in planned["plan"]["schedule"]["assignments"]}
            assert corners_of(planned["plan"]) and all(by_cell[c] == "h1" for c in corners_of(planned["plan"]))
            conversation = planned["conversation_id"]

        with client_on(db, hub, world) as client:  # a restart keeps it
            wait_ready(client, {"r1", "h1"})
            assert [p["means"] for p in client.get("/v1/agents/h1").json()["preferences"]] == ["h1 places the corners"]
            # Withdrawn in the chat: the conversation's mission is planned again without it.
            withdrawn = say(client, "I'm fine doing the corners again", conversation)
            assert withdrawn["reply"].startswith("Withdrawn, h1's preference: h1 places the corners"), withdrawn["reply"]
            assert withdrawn["mission_id"] == planned["mission_id"] and "h1 places the corners" not in withdrawn["plan"]["understood"]
            assert "Preferences applied" not in withdrawn["reply"]
            assert client.get("/v1/agents/h1").json()["preferences"] == []

            # Tiredness holds for this mission: said while it is planned, it re-plans it, and lapses when it ends.
            tired = say(client, "I'm tired", conversation)
            assert tired["reply"].startswith(
                f"Noted as h1's preference: spare the human (effort weighs 3), for this mission ({planned['mission_id']})"
            ), tired["reply"]
            assert "spare the human (effort weighs 3)" in tired["plan"]["understood"]
            assert client.get("/v1/agents/h1").json()["preferences"][0]["scope_words"] == f"for mission {planned['mission_id']}"
            assert client.post(f"/v1/missions/{planned['mission_id']}/execute").status_code == 202
            for _ in range(600):
                if client.get(f"/v1/missions/{planned['mission_id']}").json()["status"] in ("done", "failed", "cancelled"):
                    break
                time.sleep(0.05)
            assert client.get(f"/v1/missions/{planned['mission_id']}").json()["status"] == "done"
            assert client.get("/v1/agents/h1").json()["preferences"] == []  # lapsed with its mission
            again = say(client, "Build the letter T")
            assert "Preferences applied" not in again["reply"] and "spare the human" not in again["plan"]["understood"]

            # Said with agent_id, withdrawn by DELETE.
            limit = say(client, "give me at most 2 blocks", agent_id="h1")
            assert "h1 places at most 2 blocks, until you withdraw it" in limit["reply"], limit["reply"]
            pref = client.get("/v1/agents/h1").json()["preferences"][0]
            assert client.delete(f"/v1/agents/h1/preferences/{pref['id'] + 100}").status_code == 404
            gone = client.delete("/v1/agents/h1/preferences").json()
            assert [p["id"] for p in gone["withdrawn"]] == [pref["id"]] and gone["agent"]["preferences"] == []
            assert client.delete("/v1/agents/r1/preferences").status_code == 404
            assert client.delete(f"/v1/agents/h1/preferences/{pref['id']}").status_code == 404  # withdrawn already
    finally:
        stop.set()
    store = SQLiteStore(db)
    try:  # withdrawn ones are kept, with when; the lapsed one is not withdrawn, its mission ended
        rows = store.preferences(withdrawn=True)
        assert [(r.kind, r.withdrawn is not None) for r in rows] == [("part", True), ("tired", False), ("at_most", True)]
        assert [r.mission_id for r in store.preferences()] == [planned["mission_id"]]
    finally:
        store.close()


def test_with_several_people_the_chat_asks_who_is_speaking(tmp_path):
    hub, world, stop = InMemoryBus.Hub(), default_world(humans=2), threading.Event()
    start_team(hub, world, stop)
    try:
        with client_on(tmp_path / "t.db", hub, world) as client:
            wait_ready(client, {"r1", "h1", "h2"})
            asked = say(client, "not so close to me")
            assert asked["reply"].startswith("Who is speaking? This world has 2 people (h1, h2)"), asked["reply"]
            conversation = asked["conversation_id"]
            assert client.get("/v1/agents/h1").json()["preferences"] == client.get("/v1/agents/h2").json()["preferences"] == []
            bound = say(client, "I'm h2", conversation)
            assert bound["reply"].startswith("Noted: you are h2 in this conversation"), bound["reply"]
            noted = say(client, "not so close to me", conversation)
            assert noted["reply"].startswith("Noted as h2's preference: a person and an arm never work within 2 cells"), noted
            assert [p["kind"] for p in client.get("/v1/agents/h2").json()["preferences"]] == ["distance"]
            assert client.get("/v1/agents/h1").json()["preferences"] == []
            # Named in the request, for one message and the conversation from then on.
            other = say(client, "I'm tired today", agent_id="h1")
            assert other["reply"].startswith("Noted as h1's preference: spare the human (effort weighs 3), for the next mission")
            assert say(client, "what are my preferences?", other["conversation_id"])["reply"].startswith("h1's preferences: spare")
            refused = say(client, "I'm tired", agent_id="r1")
            assert refused["error"]["kind"] == "invalid_mission" and "r1 is not a person" in refused["reply"]
            # The next mission applies both people's, and binds the one for the next mission to it.
            planned = say(client, "Build the letter T")
            assert "a person and an arm never work within 2 cells of each other (h2's preference, until withdrawn)" in planned["reply"]
            assert "spare the human (effort weighs 3) (h1's preference, for this mission)" in planned["reply"]
            assert client.get("/v1/agents/h1").json()["preferences"][0]["mission_id"] == planned["mission_id"]
    finally:
        stop.set()


@pytest.mark.parametrize(
    "message, expected",
    [
        ("I'd rather do the corners", Said("part", "the corners")),
        ("I prefer the top row from now on", Said("part", "the top row", scope="standing")),
        ("I'd rather not do the stem today", Said("avoid", "the stem", scope="mission")),
        ("please give me fewer blocks", Said("fewer")),
        ("give me at most three blocks", Said("at_most", count=3)),
        ("Not so close to me!", Said("distance")),
        ("keep the robot away from me", Said("distance")),
        ("I'm getting tired", Said("tired")),
        ("I'm h1, I'd rather do the stem", Said("part", "the stem", speaker="h1")),
        ("I'm h1", Identify("h1")),
        ("forget my preferences", Withdraw("all")),
        ("I'm fine doing the corners again", Withdraw("part", "the corners")),
        ("I'm not tired any more", Withdraw("tired")),
        ("you can come closer again", Withdraw("distance")),
        ("What are my preferences?", Show()),
        # Missions, follow-ups and commands stay the grammar's.
        ("Build an L, I'm tired", None),
        ("the human places the corners", None),
        ("go", None),
        ("I'm h9", None),
        ("Build the letter L", None),
        ("I'm happy", None),
    ],
)
def test_what_the_chat_recognises_as_a_persons_statement(message, expected):
    assert recognise(message, {"h1", "h2"}) == expected


def _preference(id_: int, rule, created: float = 0.0) -> Preference:
    return Preference(id=id_, agent_id="h1", kind="part", rule=rule, words="w", scope="standing", created=created)


def test_a_mission_keeps_out_a_preference_that_contradicts_it_and_a_later_one_wins():
    corners = AssignRule(agent="h1", selector=Selector(kind="corners"))
    spec = parse_mission("Build the letter L, the robot places the corners")
    kept_out = apply(spec, [_preference(1, corners)])
    assert not kept_out.applied and kept_out.kept_out[0][1] == "the mission says the robot places the corners"
    assert kept_out.spec.rules == spec.rules
    wins = apply(spec, [_preference(1, corners)], winning=frozenset({1}))
    assert [r.describe() for r in wins.spec.rules] == ["h1 places the corners"]
    assert wins.spec.rules[0].source == "preference #1 of h1: 'w'"
    twice = apply(wins.spec, [_preference(1, corners)])  # a re-plan: the rule once
    assert twice.spec == wins.spec and len(twice.applied) == 1
    assert apply(MissionSpec(clarification="which letter?"), [_preference(1, corners)]).applied == ()


# The store's preference operations and schema 5 (from every older version), on both backends:
# tests/test_store_contract.py.


def test_tessera_agents_shows_and_forgets_a_persons_preferences(tmp_path):
    import json
    import subprocess

    from conftest import ROOT
    from e2e import ENV, TESSERA

    db = tmp_path / "tessera.db"
    store = SQLiteStore(db)
    kept = [
        store.add_preference(
            "h1", "part", "I'd rather do the corners", "standing", rule={"type": "assign", "agent": "h1", "selector": {"kind": "corners"}}
        ),
        store.add_preference("h1", "tired", "I'm tired", "mission", effort=3.0),
    ]
    store.close()

    def agents(*args: str) -> dict:
        proc = subprocess.run([*TESSERA, "agents", *args, "--db", str(db), "--json"], capture_output=True, text=True, env=ENV, cwd=ROOT, timeout=60)
        assert proc.returncode == 0, proc.stderr
        return json.loads(proc.stdout)

    shown = agents("show", "h1")["preferences"]
    assert [p["means"] for p in shown] == ["h1 places the corners", "spare the human (effort weighs 3)"]
    one = agents("forget", "h1", "--preference", str(kept[1].id))
    assert [p["id"] for p in one["withdrawn"]] == [kept[1].id] and len(one["agent"]["preferences"]) == 1
    rest = agents("forget", "h1")
    assert [p["id"] for p in rest["withdrawn"]] == [kept[0].id] and rest["agent"]["preferences"] == []
    refused = subprocess.run([*TESSERA, "agents", "forget", "r1", "--db", str(db)], capture_output=True, text=True, env=ENV, cwd=ROOT, timeout=60)
    assert refused.returncode != 0 and "only people have preferences" in refused.stderr + refused.stdout


def test_a_preference_said_twice_is_kept_once(tmp_path):
    from planner_service.service.preferences import add, of_person

    store = SQLiteStore(tmp_path / "t.db")
    try:
        rule = AssignRule(agent="h1", selector=Selector(kind="corners"))
        said = Said("part", "the corners")
        one = add(store, "h1", said, "I'd rather do the corners", rule, None, "standing", mission_id=None, conversation_id="c")
        two = add(store, "h1", said, "I prefer the corners", rule.model_copy(update={"source": "x"}), None, "standing",
                  mission_id=None, conversation_id="d")
        assert one == two and len(of_person(store, "h1")) == 1
        other = add(store, "h1", said, "for today", rule, None, "mission", mission_id=None, conversation_id="c")
        assert other.id != one.id and len(of_person(store, "h1")) == 2
    finally:
        store.close()


def test_a_yes_to_an_offer_plans_it_with_the_preferences_and_a_preference_said_replaces_the_offer(tmp_path):
    """Issue 24's preferences beside issue 27's pending offers (service/chat.py): the pending offer is
    read first, a suggestion taken is planned with the preferences that hold, and a person's statement
    is an answer of its own, which leaves nothing pending: one "yes" never means two things."""
    with client_on(tmp_path / "tessera.db", InMemoryBus.Hub(), default_world()) as client:
        noted = say(client, "I'd rather do the corners", agent_id="h1")
        assert noted["reply"].startswith("Noted as h1's preference: h1 places the corners"), noted["reply"]
        refused = say(client, "Build an L using only red blocks")
        conversation = refused["conversation_id"]
        assert refused["error"]["suggestions"] and "Say 'yes' to plan it." in refused["reply"], refused["reply"]
        taken = say(client, "yes", conversation)
        assert taken["reply"].startswith("Taking suggestion 1 ("), taken["reply"]
        assert taken["status"] == "planned" and "the bottom row in red" in taken["plan"]["understood"]
        assert "Preferences applied: h1 places the corners (h1's preference, until withdrawn)" in taken["reply"], taken["reply"]
        assert "h1 places the corners" in taken["plan"]["understood"]
        # A new refusal offers again; "I'm tired" is the person's preference (the live mission planned
        # again with it), and it replaces the offer: the "yes" after it takes no suggestion.
        again = say(client, "Build an L using only red blocks", conversation)
        assert again["error"]["suggestions"] and again["mission_id"] == taken["mission_id"]
        tired = say(client, "I'm tired", conversation)
        assert tired["reply"].startswith(f"Noted as h1's preference: spare the human (effort weighs 3), for this mission ({taken['mission_id']})")
        assert tired["mission_id"] == taken["mission_id"] and "spare the human (effort weighs 3)" in tired["plan"]["understood"]
        after = say(client, "yes", conversation)
        assert not after["reply"].startswith("Taking suggestion"), after["reply"]
        # A wrong agent_id is the request's fault, not an answer: what was pending stays pending.
        third = say(client, "Build an L using only red blocks", conversation)
        assert third["error"]["suggestions"]
        wrong = say(client, "yes", conversation, agent_id="r1")
        assert wrong["error"]["kind"] == "invalid_mission" and "r1 is not a person" in wrong["reply"]
        assert say(client, "yes", conversation)["reply"].startswith("Taking suggestion 1 (")
