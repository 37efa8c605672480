"""Refusals that offer a way forward (issue 27): every refusal that says a mission cannot be done in
this world comes with suggestions, every suggested mission plans as offered, and a "yes" takes the
first, in the chat, in the OpenAI protocol and in `tessera plan --accept N`.

The sweep over every refused case of the corpora is `python -m bench.suggestions` (bench/results/
suggestions.json); here a sample that holds one case of every kind of refusal it meets, and the
public corpus's refused cases, all of them."""

from __future__ import annotations

import asyncio
import json
import time

import pytest
from fastapi.testclient import TestClient

import cp_models as cp
from agents.bus import InMemoryBus
from bench.suggestions import refused_cases, sweep_case
from planner_service.cli import main
from planner_service.domain.world import default_world
from planner_service.errors import MissionError
from planner_service.evaluation.harness import DEFAULT_CORPUS, load_corpus
from planner_service.interpret.choice import Choice, read_choice
from planner_service.interpret.grammar import parse_mission
from planner_service.pipeline import plan_async
from planner_service.service.app import create_app
from planner_service.settings import Settings
from planner_service.suggestions import Suggestion, mission_text, reads_back
from planner_service.suggestions.relaxations import later_deadline

PARAMS = cp.SolveParameters(time_limit_s=2, workers=2, seed=0)

# One refused case of each kind the corpora hold (the bench sweep runs them all): too few blocks,
# too big for the grid, a rule for a kind the world lacks, too few blocks of a colour, a colour the
# world lacks, reach against "only", an anchor out of reach, a deadline too short, limits that
# cannot all hold, a limit against an assignment, shares, "most" twice, nobody reaching a place,
# a size too big, a deadline against "only", two "only" rules.
SAMPLE = [
    "too-few-blocks",
    "too-big",
    "robot-only-no-robot",
    "h10-physical-1",
    "h13-unknown_span-5",
    "h10-physical-2",
    "h12-physical-3",
    "h10-physical-9",
    "h11-limits-12",
    "h8-refusals-9",
    "h17-comparison-10",
    "h16-comparison-11",
    "h15-control_world-8",
    "h12-size-7",
    "h4-physical-2",
    "h14-unavailable-9",
    "h7-physical-7",
]


def _cases(ids):
    by_id = {case.id: case for _, case in refused_cases()}
    return [by_id[i] for i in ids]


def test_the_sample_holds_every_refused_case_of_the_public_corpus():
    public = [c.id for c in load_corpus(DEFAULT_CORPUS) if c.expect.get("feasible") is False]
    rows = [asyncio.run(sweep_case(c, PARAMS)) for c in load_corpus(DEFAULT_CORPUS) if c.id in public]
    assert {r["id"] for r in rows if r["in_scope"]} <= set(SAMPLE)
    # The others are not about the world: not understood, or empty. They get no suggestion.
    assert {r["id"]: r["kind"] for r in rows if not r["in_scope"]} == {"nonsense": "not_understood", "empty": "not_understood"}
    assert all(not r["suggestions"] for r in rows if not r["in_scope"])


@pytest.mark.parametrize("case", _cases(SAMPLE), ids=SAMPLE)
def test_a_refusal_gets_suggestions_and_each_mission_plans_as_offered(case):
    started = time.perf_counter()
    row = asyncio.run(sweep_case(case, PARAMS))
    assert row["in_scope"], row
    assert row["suggestions"], f"{case.id}: {row['message']} got no suggestion"
    assert row["search_s"] <= PARAMS.time_limit_s + 1.0 + 0.5, row["search_s"]  # the budget, with the clock's slack
    for s in row["suggestions"]:
        assert s["change"] and set(s) <= {"change", "mission", "plans", "blocks", "refused"}
        if "mission" in s:
            assert s["plans"], f"{case.id}: {s} does not plan as offered ({s.get('refused')})"
    assert time.perf_counter() - started < 20


def test_suggestions_come_least_change_first_and_say_what_they_change():
    world = default_world()
    with pytest.raises(MissionError) as refused:
        asyncio.run(plan_async("Build an E, robot at most 2 blocks and human at most 2 blocks", world, parameters=PARAMS))
    error = refused.value
    assert error.kind == "infeasible" and error.spec is not None
    first, second = error.suggestions[:2]
    # a limit raised to the least that works, said as the rule it replaces; the other limit the same
    assert first.kind == second.kind == "limit"
    assert first.change == "'the robot places at most 9 blocks' instead of 'the robot places at most 2 blocks'"
    assert first.mission == "Build the letter E; the robot places at most 9 blocks; the human places at most 2 blocks"
    with pytest.raises(MissionError):  # 8 would not do: 9 is the least
        asyncio.run(plan_async(first.mission.replace("9", "8"), world, parameters=PARAMS, suggest=False))
    # the contract: change and mission only
    assert error.to_json()["error"]["suggestions"][0] == {"change": first.change, "mission": first.mission}


def test_a_place_out_of_reach_offers_another_place_and_the_agent_it_lacks():
    with pytest.raises(MissionError) as refused:
        asyncio.run(plan_async("Build an L at the bottom of the grid using only the robot", default_world(), parameters=PARAMS))
    kinds = [s.kind for s in refused.value.suggestions]
    assert kinds[0] == "place" and "agent" in kinds
    place = refused.value.suggestions[0]
    assert place.mission == "Build the letter L; only the robot places blocks"
    assert place.change.endswith("instead of at the bottom of the grid")
    agent = next(s for s in refused.value.suggestions if s.kind == "agent")
    assert agent.change == "an arm that reaches row 7" and agent.mission is None
    assert "mission" not in agent.to_json()


def test_a_refusal_not_about_the_world_gets_none():
    for mission in ("Bake a chocolate cake", "Build something nice", "Build an L within 0 seconds"):
        with pytest.raises(MissionError) as refused:
            asyncio.run(plan_async(mission, default_world(), parameters=PARAMS))
        assert refused.value.suggestions == [] and "suggestions" not in refused.value.to_json()["error"]


def test_a_later_deadline_is_round_and_later():
    assert later_deadline(28.1, 10) == 30 and later_deadline(61, 10) == 70 and later_deadline(301, 5) == 360
    assert later_deadline(3, 10) == 15  # never the one asked or earlier


def test_mission_texts_read_back_on_the_corpora():
    """The words a suggestion offers are the grammar's: a spec said by mission_text reads back as
    itself, on the specs of the public corpus and a held-out corpus."""
    from bench.suggestions import CORPORA

    cases = [c for path in CORPORA if path.name in ("public.jsonl", "heldout18.jsonl", "heldout11.jsonl") for c in load_corpus(path)]
    said = back = 0
    misses = []
    for case in cases:
        try:
            spec = parse_mission(case.mission)
        except MissionError:
            continue
        if spec.goal is None:
            continue
        said += 1
        text = mission_text(spec)
        if text is not None and reads_back(spec, parse_mission(text)):
            back += 1
        else:
            misses.append((case.mission, text))
    assert said > 250 and back / said >= 0.98, misses[:5]


@pytest.mark.parametrize(
    "message,expected",
    [
        ("yes", 0),
        ("Yes please", 0),
        ("ok", 0),
        ("sure!", 0),
        ("do that", 0),
        ("the first one", 0),
        ("do the second", 1),
        ("the second one please", 1),
        ("number 2", 1),
        ("option 2", 1),
        ("2", 1),
        ("#2", 1),
        ("let's go with the last one", 1),
        ("the smaller one", 1),
        ("the faster one", 0),
    ],
)
def test_reading_an_answer_to_an_offer(message, expected):
    offers = [
        Suggestion(change="a", mission="Build the letter L", kind="size", blocks=11, makespan_s=20.0),
        Suggestion(change="b", mission="Build the letter T", kind="size", blocks=7, makespan_s=25.0),
    ]
    assert read_choice(message, offers) == Choice(expected)


def test_what_is_not_an_answer_to_an_offer():
    offers = [Suggestion(change="a", mission="m", kind="size", blocks=7, makespan_s=20.0)] * 2
    for message in ("go", "do it", "status", "Build the letter T", "the first and the second", "please"):
        assert read_choice(message, offers) is None, message
    assert read_choice("no thanks", offers) == Choice(declined=True)
    assert "I offered 2 suggestions" in (read_choice("the third", offers).question or "")
    assert "the same" in (read_choice("the smaller one", offers).question or "")  # equals: asked which


# --- the chat and the OpenAI protocol, on the real app -------------------------------------------


def _client(tmp_path) -> TestClient:
    settings = Settings(db_path=tmp_path / "tessera.db", time_limit_s=2)
    return TestClient(create_app(settings, bus=InMemoryBus(InMemoryBus.Hub()), world=default_world()))


RED_L = "Build an L using only red blocks"


def test_yes_after_a_refusal_in_the_chat_plans_the_first_suggestion(tmp_path):
    with _client(tmp_path) as client:
        r = client.post("/v1/chat", json={"message": RED_L}).json()
        conversation = r["conversation_id"]
        assert r["error"]["kind"] == "invalid" and "mission_id" not in r
        first = r["error"]["suggestions"][0]
        assert first["mission"] == "Build the letter L; the bottom row in red; the rest in blue"
        assert "1. " in r["reply"] and first["mission"] in r["reply"] and "Say 'yes' to plan it." in r["reply"]
        assert any("mission" not in s and "more red block" in s["change"] for s in r["error"]["suggestions"])
        r = client.post("/v1/chat", json={"message": "yes", "conversation_id": conversation}).json()
        assert r["reply"].startswith("Taking suggestion 1 ("), r["reply"]
        assert r["status"] == "planned" and r["plan"]["mission"] == first["mission"]
        assert "the bottom row in red" in r["plan"]["understood"]
        mission = client.get(f"/v1/missions/{r['mission_id']}").json()
        assert mission["mission"] == first["mission"]
        # The offer was answered: a second "yes" takes nothing (read as a mission, it asks what to build).
        again = client.post("/v1/chat", json={"message": "yes", "conversation_id": conversation}).json()
        assert "plan" not in again and not again["reply"].startswith("Taking"), again


def test_one_yes_never_means_two_things(tmp_path):
    with _client(tmp_path) as client:
        r = client.post("/v1/chat", json={"message": "Build an E, robot at most 2 blocks and human at most 2 blocks"}).json()
        conversation = r["conversation_id"]
        assert len([s for s in r["error"]["suggestions"] if "mission" in s]) == 2
        assert "Say 'yes' for the first, or 'the second'." in r["reply"]
        # a question back replaces the offer: 'yes' now answers nothing
        r = client.post("/v1/chat", json={"message": "Build something nice", "conversation_id": conversation}).json()
        assert r["error"]["kind"] == "clarification"
        r = client.post("/v1/chat", json={"message": "yes", "conversation_id": conversation}).json()
        assert "plan" not in r and not r["reply"].startswith("Taking"), r
        # a new refusal, then 'the third' of two: asked which, and the offer stays
        r = client.post(
            "/v1/chat", json={"message": "Build an E, robot at most 2 blocks and human at most 2 blocks", "conversation_id": conversation}
        ).json()
        second = r["error"]["suggestions"][1]["mission"]
        r = client.post("/v1/chat", json={"message": "the third", "conversation_id": conversation}).json()
        assert r["reply"].startswith("I offered 2 suggestions") and "plan" not in r
        r = client.post("/v1/chat", json={"message": "do the second", "conversation_id": conversation}).json()
        assert r["reply"].startswith("Taking suggestion 2") and r["plan"]["mission"] == second
        assert "the human places at most 9 blocks" in r["plan"]["understood"]


def test_no_declines_the_offer(tmp_path):
    with _client(tmp_path) as client:
        r = client.post("/v1/chat", json={"message": RED_L}).json()
        conversation = r["conversation_id"]
        r = client.post("/v1/chat", json={"message": "no thanks", "conversation_id": conversation}).json()
        assert r["reply"].startswith("Nothing planned") and "plan" not in r
        r = client.post("/v1/chat", json={"message": "yes", "conversation_id": conversation}).json()
        assert "plan" not in r


def test_the_openai_protocol_takes_the_first_suggestion_on_yes(tmp_path):
    with _client(tmp_path) as client:

        def ask(messages):
            r = client.post("/v1/chat/completions", json={"model": "tessera", "messages": messages})
            assert r.status_code == 200, r.text
            return r.json()

        first = ask([{"role": "user", "content": RED_L}])
        text = first["choices"][0]["message"]["content"]
        error = first["tessera"]["error"]
        assert error["kind"] == "invalid" and error["suggestions"][0]["mission"] in text
        # stateless: the history carries the refusal; "yes" plans its first suggestion
        yes = ask([{"role": "user", "content": RED_L}, {"role": "assistant", "content": text}, {"role": "user", "content": "yes"}])
        answer = yes["choices"][0]["message"]["content"]
        assert answer.startswith("Taking suggestion 1 (") and yes["tessera"]["status"] == "planned", answer
        mission = client.get(yes["tessera"]["mission_url"]).json()
        assert mission["mission"] == error["suggestions"][0]["mission"]
        # streamed, the last chunk carries the same extra
        r = client.post("/v1/chat/completions", json={"model": "tessera", "stream": True, "messages": [{"role": "user", "content": RED_L}]})
        chunks = [json.loads(line[6:]) for line in r.text.splitlines() if line.startswith("data: {")]
        assert chunks[-1]["tessera"]["error"]["suggestions"] == error["suggestions"]


# --- the command line ----------------------------------------------------------------------------


def test_plan_json_lists_the_suggestions_and_accept_plans_one(capsys):
    assert main(["plan", RED_L, "--json", "--time-limit", "2"]) == 2
    error = json.loads(capsys.readouterr().out)["error"]
    first = error["suggestions"][0]
    assert error["kind"] == "invalid" and first["mission"]
    assert main(["plan", RED_L, "--json", "--time-limit", "2", "--accept", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mission"] == first["mission"] and out["schedule"]["status"] in ("OPTIMAL", "FEASIBLE")
    assert out["accepted"] == {"suggestion": 1, "change": first["change"], "refused": RED_L, "error": error}
    assert main(["plan", RED_L, "--json", "--time-limit", "2", "--accept", "3"]) == 2
    message = json.loads(capsys.readouterr().out)["error"]["message"]
    assert message.endswith("--accept 3 takes none: the refusal offers 1 suggestion with a mission")


def test_plan_prints_the_suggestions_under_the_refusal(capsys):
    assert main(["plan", RED_L, "--time-limit", "2"]) == 2
    out = capsys.readouterr().out
    assert "Cannot plan: the plan needs 7 red blocks; the world has 6" in out
    assert "1. the bottom row in red" in out and '"Build the letter L; the bottom row in red; the rest in blue"' in out
    assert "- 1 more red block" in out and "--accept N" in out


def test_a_language_models_refusal_gets_suggestions_and_yes_asks_it_nothing(tmp_path):
    from llm_servers import Answer, FakeServer, fast_settings

    red_l = json.dumps({"goal": {"type": "glyph", "text": "L"}, "blocks": [{"color": "red"}]})
    with FakeServer("openai", [Answer(red_l)]) as server:
        settings = Settings(db_path=tmp_path / "tessera.db", time_limit_s=2, adapter="openai", llm=fast_settings(server, max_repairs=0))
        with TestClient(create_app(settings, bus=InMemoryBus(InMemoryBus.Hub()), world=default_world())) as client:
            r = client.post("/v1/chat", json={"message": "an L, red please"}).json()
            assert r["error"]["kind"] == "invalid" and r["error"]["suggestions"], r
            first = r["error"]["suggestions"][0]
            r = client.post("/v1/chat", json={"message": "yes", "conversation_id": r["conversation_id"]}).json()
            assert r["reply"].startswith("Taking suggestion 1") and r["plan"]["mission"] == first["mission"]
        assert len(server.chat_requests) == 1  # the suggestion was planned as it was offered, not read again
