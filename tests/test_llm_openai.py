"""The `openai` adapter's requests, checked against the official openai package's request types, and
its fallbacks where a server rejects structured output or a sampling parameter."""

from __future__ import annotations

import asyncio
import json

import httpx
import jsonschema_rs
import pytest
from llm_servers import GOOD_L, Answer, FakeServer, Status, fast_settings, openai_error
from openai.types.chat.completion_create_params import CompletionCreateParamsNonStreaming
from pydantic import TypeAdapter

import prompts
from planner_service.domain.spec import MissionSpec
from planner_service.domain.world import default_world
from planner_service.errors import AdapterConnectionError, AdapterProtocolError, AuthenticationFailed, RequestRejected
from planner_service.interpret.interpreter import interpret
from planner_service.interpret.llm import LLMSettings, make_model
from planner_service.interpret.llm.base import Message
from planner_service.interpret.llm.strict_schema import strict_schema
from planner_service.interpret.prompting import spec_schema

MISSION = "Build the letter L within the grid"


def run(server_or_model, mission=MISSION, **settings):
    model = server_or_model if not isinstance(server_or_model, FakeServer) else \
        make_model("openai", fast_settings(server_or_model, **settings))

    async def go():
        try:
            return await interpret(mission, default_world(), model)
        finally:
            await model.aclose()
    return asyncio.run(go())


def test_the_request_is_a_correct_chat_completion_with_strict_structured_output(monkeypatch):
    monkeypatch.setenv("TESSERA_LLM_API_KEY", "sk-test-123")
    with FakeServer("openai", [Answer(GOOD_L)]) as server:
        monkeypatch.setenv("TESSERA_LLM_BASE_URL", server.base_url)
        monkeypatch.setenv("TESSERA_LLM_MODEL", "m")
        run(make_model("openai", LLMSettings()))
    (request,) = server.chat_requests
    assert request.path == "/v1/chat/completions"
    assert request.headers["authorization"] == "Bearer sk-test-123"
    assert request.headers["content-type"] == "application/json"
    body = request.body
    # The official client's own type for this request accepts it (messages are validated lazily).
    params = TypeAdapter(CompletionCreateParamsNonStreaming).validate_python(body)
    assert [m["role"] for m in list(params["messages"])][:1] == ["system"]
    system, *_, mission = body["messages"]
    assert "8x8 grid, 12 blocks" in system["content"] and "Agent r1" in system["content"]
    assert mission == {"role": "user", "content": f"MISSION: {MISSION}"}
    assert body["model"] == "m" and body["temperature"] == 0 and body["seed"] == 0 and body["stream"] is False
    assert body["max_tokens"] == 2048
    assert body["response_format"] == {
        "type": "json_schema",
        "json_schema": {"name": "MissionSpec", "schema": strict_schema(spec_schema()), "strict": True},
    }


def reject(kinds: set[str], message: str = "response_format of type 'json_schema' is not supported"):
    def check(body: dict):
        kind = "tool" if "tools" in body else (body.get("response_format") or {}).get("type", "text")
        if kind in kinds:
            return openai_error(400, message.replace("json_schema", kind), "invalid_request_error", param="response_format")
        return None
    return check


@pytest.mark.parametrize("rejected,used", [
    ({"json_schema"}, "tool"),
    ({"json_schema", "tool"}, "json_object"),
    ({"json_schema", "tool", "json_object"}, "text"),
])
def test_a_server_that_rejects_structured_output_gets_the_next_form(rejected, used):
    answer = Answer(tool_arguments=GOOD_L) if used == "tool" else Answer(GOOD_L)
    with FakeServer("openai", [Answer("no json"), answer], reject=reject(rejected)) as server:
        result = run(server)
    assert result.spec.goal.text == "L"
    modes = ["tool" if "tools" in r.body else (r.body.get("response_format") or {}).get("type", "text")
             for r in server.chat_requests]
    # Each rejected form is tried once; the repair request goes straight to the form that worked.
    assert modes == sorted(rejected, key=["json_schema", "tool", "json_object"].index) + [used, used]
    if used == "tool":
        tool_request = server.chat_requests[len(rejected)].body
        assert tool_request["tool_choice"] == {"type": "function", "function": {"name": "MissionSpec"}}
        assert tool_request["tools"][0]["function"]["parameters"] == strict_schema(spec_schema())
        TypeAdapter(CompletionCreateParamsNonStreaming).validate_python(tool_request)


def test_a_server_that_rejects_every_form_reports_the_first_rejection():
    with FakeServer("openai", [Answer(GOOD_L)], reject=lambda body: openai_error(400, "bad request", "x")) as server, \
            pytest.raises(RequestRejected, match="HTTP 400"):
        run(server)
    assert len(server.chat_requests) == 4


def test_sampling_parameters_a_model_refuses_are_dropped_or_renamed():
    # What OpenAI's reasoning models answer to temperature 0 and to max_tokens.
    def o_series(body):
        if "temperature" in body:
            return openai_error(400, "Unsupported value: 'temperature' does not support 0 with this model. "
                                     "Only the default (1) value is supported.", "invalid_request_error",
                                "unsupported_value", "temperature")
        if "max_tokens" in body:
            return openai_error(400, "Unsupported parameter: 'max_tokens' is not supported with this model. "
                                     "Use 'max_completion_tokens' instead.", "invalid_request_error",
                                "unsupported_parameter", "max_tokens")
        return None
    with FakeServer("openai", [Answer(GOOD_L)], reject=o_series) as server:
        run(server)
    final = server.chat_requests[-1].body
    assert "temperature" not in final and "max_tokens" not in final and final["max_completion_tokens"] == 2048
    assert final["response_format"]["type"] == "json_schema"  # structured output was never the problem


def test_a_refused_key_says_so_and_never_shows_the_key(monkeypatch):
    key = "sk-very-secret-key"
    monkeypatch.setenv("TESSERA_LLM_API_KEY", key)
    echo = openai_error(401, f"Incorrect API key provided: {key}.", "invalid_request_error", "invalid_api_key")
    with FakeServer("openai", [echo]) as server, pytest.raises(AuthenticationFailed) as error:
        run(make_model("openai", fast_settings(server)))
    assert error.value.status_code == 401 and len(server.chat_requests) == 1
    assert "check TESSERA_LLM_API_KEY" in error.value.message
    assert key not in error.value.message and key not in error.value.body and key not in repr(error.value.args)


def test_a_base_url_without_v1_gets_a_hint():
    with FakeServer("openai", [Answer(GOOD_L)]) as server:
        model = make_model("openai", fast_settings(server.base_url.removesuffix("/v1")))
        with pytest.raises(RequestRejected, match=r"HTTP 404.*end in /v1"):
            run(model)
    assert len(server.requests) == 1


def test_an_answer_that_is_not_a_chat_completion_is_a_protocol_error():
    with FakeServer("openai", [Status(200, "<html>proxy login</html>")]) as server, \
            pytest.raises(AdapterProtocolError, match="not a JSON object"):
        run(server)
    with FakeServer("openai", [Status(200, {"object": "list", "data": []})]) as server, \
            pytest.raises(AdapterProtocolError, match="has no choices"):
        run(server)


def test_a_closed_port_is_a_connection_error_after_the_retries():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    model = make_model("openai", fast_settings(f"http://127.0.0.1:{port}/v1", max_retries=1))
    with pytest.raises(AdapterConnectionError, match=r"cannot reach .* \(2 attempts\)"):
        run(model)


def test_content_as_a_list_of_parts_and_think_tags_are_read():
    def handler(request: httpx.Request) -> httpx.Response:
        return httpx.Response(200, json={"model": "m", "choices": [{"index": 0, "finish_reason": "stop", "message": {
            "role": "assistant", "content": [{"type": "text", "text": "<think>an {L} it is</think>"},
                                             {"type": "text", "text": GOOD_L}]}}]})
    model = make_model("openai", LLMSettings(base_url="http://llm.test/v1", model="m"),
                       transport=httpx.MockTransport(handler))
    assert run(model).spec.goal.text == "L"


def test_provider_settings_are_used_and_the_key_is_not_in_reprs():
    settings = LLMSettings(base_url="http://x.test/v1", model="m", api_key="sk-hidden", timeout_s=7,
                           connect_timeout_s=3, max_retries=1, max_tokens=99)
    model = make_model("openai", settings)
    assert model.provider.timeout_s == 7 and model.provider.connect_timeout_s == 3 and model.provider.max_retries == 1
    assert model.request_body([Message("user", "x")], None)["max_tokens"] == 99
    assert "sk-hidden" not in repr(model) + repr(model.provider) + repr(settings) + settings.model_dump_json()


def test_retry_after_is_honoured_up_to_the_cap():
    from planner_service.interpret.llm.provider import HTTPProvider

    provider = HTTPProvider("http://x.test", backoff_s=0.5, max_backoff_s=8)
    response = httpx.Response(429, headers={"retry-after": "3"})
    assert provider._delay_s(0, response) == 3
    assert provider._delay_s(0, httpx.Response(429, headers={"retry-after": "120"})) == 8
    assert provider._delay_s(2, None) == 2.0
    assert provider._delay_s(0, httpx.Response(503, headers={"retry-after": "Wed, 21 Oct 2015 07:28:00 GMT"})) == 0.5


def test_bad_adapter_settings_are_adapter_errors():
    from planner_service.errors import AdapterConfigError

    with pytest.raises(AdapterConfigError, match="needs a model name"):
        make_model("openai", LLMSettings(_env_file=None, model=None))
    with pytest.raises(AdapterConfigError, match="not an http"):
        make_model("openai", LLMSettings(base_url="localhost:8000", model="m"))
    with pytest.raises(AdapterConfigError, match="needs cassettes"):
        make_model("replay", LLMSettings(cassettes=None))


def test_the_strict_schema_sent_accepts_every_example_in_strict_form_and_only_that():
    # What goes over the wire is JSON; a JSON Schema validator (not ours) reads it back.
    validator = jsonschema_rs.validator_for(json.loads(json.dumps(strict_schema(spec_schema()))))
    for example in prompts.examples():
        # every field, nulls too; strict mode has no open objects, so `read_as` (the grammar's record of how it
        # read a span, no rule) cannot be said in it and is left empty
        strict_form = MissionSpec.model_validate(example["spec"]).model_copy(update={"read_as": {}}).model_dump(mode="json")
        assert validator.is_valid(strict_form), (example["mission"], [str(e) for e in validator.iter_errors(strict_form)])
    # The few-shot form leaves optional fields out; strict mode requires every one, so it is refused.
    assert not validator.is_valid(prompts.examples()[0]["spec"])
    assert not validator.is_valid({**prompts.examples()[0]["spec"], "unknown_field": 1})
