"""Both network adapters against a loopback server speaking their real wire format: the cases of
issue 5 (a good answer, code fences, invalid JSON then good, schema-violating then good, garbage
forever, 429 then success, 500 forever, a hang, a refusal), through the interpreter and the planner."""

from __future__ import annotations

import asyncio
import json
import time

import pytest
from llm_servers import GOOD_L, RATE_LIMITED, SERVER_ERROR, Answer, FakeServer, Hang, Status, fast_settings

import cp_models as cp
from planner_service.domain.world import default_world
from planner_service.errors import AdapterTimeout, InvalidMission, NotUnderstood, RateLimited, ServerError
from planner_service.interpret.interpreter import interpret
from planner_service.interpret.llm import make_model
from planner_service.pipeline import plan_async

WIRES = ["openai", "ollama"]
FAST = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
MISSION = "Build the letter L within the grid"


def plan_with(server: FakeServer, **settings):
    model = make_model(server.wire, fast_settings(server, **settings))

    async def go():
        try:
            return await plan_async(MISSION, default_world(), model=model, parameters=FAST)
        finally:
            await model.aclose()
    return asyncio.run(go())


def last_user_message(request) -> str:
    return request.body["messages"][-1]["content"]


@pytest.mark.parametrize("wire", WIRES)
def test_a_good_answer_plans_in_one_request(wire):
    with FakeServer(wire, [Answer(GOOD_L)]) as server:
        result = plan_with(server)
    assert len(server.chat_requests) == 1
    assert result.interpretation.adapter == wire and result.interpretation.attempts == 1
    assert result.target.text == "L" and result.schedule.status in (cp.SolveStatus.OPTIMAL, cp.SolveStatus.FEASIBLE)
    assert cp.check_schedule(result.problem.model_dump(mode="json"), result.schedule.model_dump(mode="json")) == []


@pytest.mark.parametrize("wire", WIRES)
def test_an_answer_in_code_fences_is_read(wire):
    fenced = f"Here is the mission spec:\n```json\n{GOOD_L}\n```\nLet me know if you need more."
    with FakeServer(wire, [Answer(fenced)]) as server:
        result = plan_with(server)
    assert len(server.chat_requests) == 1 and result.interpretation.spec.goal.text == "L"


@pytest.mark.parametrize("wire", WIRES)
def test_invalid_json_then_a_good_answer(wire):
    with FakeServer(wire, [Answer('{"goal": {"type": "glyph", "text": "L"'), Answer(GOOD_L)]) as server:
        result = plan_with(server)
    first, repair = server.chat_requests
    assert result.interpretation.attempts == 2
    feedback = last_user_message(repair)
    assert "not valid JSON" in feedback and "line 1 column" in feedback
    # The repair request is the first conversation, plus the bad answer, plus the feedback.
    assert repair.body["messages"][:-2] == first.body["messages"]
    assert repair.body["messages"][-2] == {"role": "assistant", "content": '{"goal": {"type": "glyph", "text": "L"'}


@pytest.mark.parametrize("wire", WIRES)
def test_a_schema_violating_answer_then_a_good_one(wire):
    bad = json.dumps({"goal": {"type": "glyph", "text": "L", "colour": "red"},
                      "rules": [{"type": "assign", "selector": {"kind": "all"}, "agent_kind": "robot"}]})
    with FakeServer(wire, [Answer(bad), Answer(GOOD_L)]) as server:
        result = plan_with(server)
    assert result.interpretation.spec.goal.text == "L" and len(server.chat_requests) == 2
    feedback = last_user_message(server.chat_requests[1])
    assert "goal.glyph: unknown field 'colour'" in feedback
    assert "rules.0.assign.agent_kind" in feedback and '"robot"' in feedback


@pytest.mark.parametrize("wire", WIRES)
def test_garbage_forever_stops_after_the_repair_bound_and_says_why(wire):
    garbage = [Answer(f"I think you want a letter, attempt {i}") for i in range(10)]
    with FakeServer(wire, garbage) as server, pytest.raises(InvalidMission) as error:
        plan_with(server)
    assert len(server.chat_requests) == 1 + 3  # the first answer and 3 repair rounds
    message = error.value.message
    assert "after 4 answers" in message and "not a valid mission spec" in message
    assert "holds no JSON object" in message and "attempt 3" in message  # the last problem, in words


@pytest.mark.parametrize("wire", WIRES)
def test_a_model_that_repeats_its_garbage_is_not_asked_again(wire):
    with FakeServer(wire, [Answer("no idea")]) as server, pytest.raises(InvalidMission, match="holds no JSON object"):
        plan_with(server)
    assert len(server.chat_requests) == 2


@pytest.mark.parametrize("wire", WIRES)
def test_429_then_success_is_retried(wire):
    limited = Status(429, RATE_LIMITED[wire].body, {"retry-after": "0"})
    with FakeServer(wire, [limited, Answer(GOOD_L)]) as server:
        result = plan_with(server)
    assert len(server.chat_requests) == 2 and result.interpretation.attempts == 1


@pytest.mark.parametrize("wire", WIRES)
def test_429_forever_is_a_rate_limit_error(wire):
    with FakeServer(wire, [RATE_LIMITED[wire]]) as server, pytest.raises(RateLimited) as error:
        plan_with(server, max_retries=1)
    assert error.value.status_code == 429 and len(server.chat_requests) == 2


@pytest.mark.parametrize("wire", WIRES)
def test_500_forever_fails_after_bounded_retries_with_status_and_body(wire):
    with FakeServer(wire, [SERVER_ERROR[wire]]) as server, pytest.raises(ServerError) as error:
        plan_with(server, max_retries=2)
    assert len(server.chat_requests) == 3
    assert error.value.status_code == 500 and error.value.kind == "adapter"
    said = SERVER_ERROR[wire].body["error"]
    said = said["message"] if isinstance(said, dict) else said
    assert said in error.value.body and said in error.value.message and "3 attempts" in error.value.message


@pytest.mark.exclusive  # the wall time of the timeouts and the backoff, with 1 s of slack
@pytest.mark.parametrize("wire", WIRES)
def test_a_server_that_hangs_times_out_within_the_bound(wire):
    with FakeServer(wire, [Hang(30)]) as server:
        started = time.monotonic()
        with pytest.raises(AdapterTimeout, match="did not answer within 0.3 s"):
            plan_with(server, timeout_s=0.3, max_retries=1)
        elapsed = time.monotonic() - started
    assert len(server.chat_requests) == 2
    assert elapsed < 2 * 0.3 + 0.05 + 1.0  # (1 + retries) x timeout + backoff, and some slack


def test_an_openai_refusal_is_not_understood_and_not_repaired():
    refusal = "I'm sorry, but I can't help with that request."
    with FakeServer("openai", [Answer(content=None, refusal=refusal)]) as server, \
            pytest.raises(NotUnderstood, match="declined the mission: I'm sorry"):
        plan_with(server)
    assert len(server.chat_requests) == 1


def test_an_ollama_refusal_in_prose_is_repaired_then_reported():
    refusal = "I'm sorry, but I can't help with building things."
    with FakeServer("ollama", [Answer(refusal)]) as server, pytest.raises(InvalidMission) as error:
        plan_with(server)
    assert len(server.chat_requests) == 2  # one repair round; then it repeats itself
    assert "holds no JSON object" in error.value.message and "I'm sorry" in error.value.message


@pytest.mark.parametrize("wire", WIRES)
def test_semantic_errors_go_back_to_the_model(wire):
    outside = json.dumps({"goal": {"type": "cells", "cells": [[99, 0]]}})
    with FakeServer(wire, [Answer(outside), Answer(GOOD_L)]) as server:
        result = plan_with(server)
    assert result.interpretation.spec.goal.text == "L"
    assert "[99, 0] is outside the 8x8 grid" in last_user_message(server.chat_requests[1])


@pytest.mark.parametrize("wire", WIRES)
def test_a_mission_the_world_cannot_take_is_reported_in_the_worlds_words(wire):
    m = json.dumps({"goal": {"type": "glyph", "text": "M"}})
    with FakeServer(wire, [Answer(m)]) as server:
        model = make_model(wire, fast_settings(server))
        with pytest.raises(InvalidMission, match="^the letter M needs at least 13 blocks; the world has 4$"):
            asyncio.run(interpret("Build the letter M", default_world(blocks=4), model))
    assert len(server.chat_requests) == 2  # told once; it stood by the letter M


@pytest.mark.parametrize("wire", WIRES)
def test_a_cut_off_answer_is_named_as_such(wire):
    cut = Answer('{"goal": {"type": "glyph", "te', finish_reason="length")
    with FakeServer(wire, [cut, Answer(GOOD_L)]) as server:
        plan_with(server)
    assert "cut off at the token limit" in last_user_message(server.chat_requests[1])


@pytest.mark.parametrize("wire", WIRES)
def test_tokens_and_model_name_are_read_from_the_answer(wire):
    from planner_service.interpret.llm.base import Message

    with FakeServer(wire, [Answer(GOOD_L)]) as server:
        model = make_model(wire, fast_settings(server))
        completion = asyncio.run(model.complete([Message("user", "MISSION: Build an L now")], response_schema=None))
    assert completion.content == GOOD_L and completion.model == "m"
    assert completion.input_tokens == 5 and completion.output_tokens == len(GOOD_L.split())
