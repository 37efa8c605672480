"""The CLI with network adapters: flags and TESSERA_LLM_* settings, clean failures (JSON error, exit
2, no traceback) within the timeout and retry bounds, and --record followed by an offline replay."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from llm_servers import GOOD_L, SERVER_ERROR, Answer, FakeServer, Hang

from planner_service.cli import main

MISSION = "Build the letter L within the grid"
FAST = ["--time-limit", "5", "--workers", "2", "--seed", "0"]
TESSERA = str(Path(sys.executable).with_name("tessera"))


@pytest.fixture(autouse=True)
def quick_retries(monkeypatch):
    monkeypatch.setenv("TESSERA_LLM_MAX_RETRIES", "1")
    monkeypatch.setenv("TESSERA_LLM_BACKOFF_S", "0.05")


def run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def llm(server: FakeServer, *more) -> list[str]:
    return ["--adapter", server.wire, "--llm-base-url", server.base_url, "--llm-model", "m", *more]


@pytest.mark.exclusive  # the command's wall time, with 1.5 s of slack
def test_a_hanging_server_fails_cleanly_within_timeout_plus_retries(capsys):
    with FakeServer("openai", [Hang(30)]) as server:
        started = time.monotonic()
        code, out, err = run(capsys, "plan", MISSION, *llm(server, "--llm-timeout", "0.4"), "--json")
        elapsed = time.monotonic() - started
    assert code == 2 and "Traceback" not in out + err
    error = json.loads(out)["error"]
    assert error["kind"] == "adapter" and "did not answer within 0.4 s (2 attempts)" in error["message"]
    assert len(server.chat_requests) == 2
    assert elapsed < 2 * 0.4 + 0.05 + 1.5


@pytest.mark.parametrize("wire", ["openai", "ollama"])
def test_500_forever_is_a_json_error_with_exit_2(capsys, wire):
    with FakeServer(wire, [SERVER_ERROR[wire]]) as server:
        code, out, err = run(capsys, "plan", MISSION, *llm(server), *FAST, "--json")
    assert code == 2 and "Traceback" not in out + err
    assert json.loads(out) == {"error": {"kind": "adapter", "status_code": 500, "message": json.loads(out)["error"]["message"]}}
    assert "HTTP 500, 2 attempts" in json.loads(out)["error"]["message"]


def test_the_installed_command_prints_no_traceback(tmp_path):
    with FakeServer("ollama", [SERVER_ERROR["ollama"]]) as server:
        env = {**os.environ, "TESSERA_LLM_MAX_RETRIES": "0"}
        done = subprocess.run([TESSERA, "plan", MISSION, *llm(server)], capture_output=True, text=True, env=env,
                              timeout=60)
    assert done.returncode == 2
    assert "Traceback" not in done.stdout + done.stderr
    assert "Cannot plan:" in done.stdout and "HTTP 500" in done.stdout


def test_settings_come_from_the_environment(capsys, monkeypatch):
    with FakeServer("ollama", [Answer(GOOD_L)]) as server:
        monkeypatch.setenv("TESSERA_ADAPTER", "ollama")
        monkeypatch.setenv("TESSERA_LLM_BASE_URL", server.base_url)
        monkeypatch.setenv("TESSERA_LLM_MODEL", "qwen2.5:7b")
        code, out, _ = run(capsys, "plan", MISSION, *FAST, "--json")
    assert code == 0 and json.loads(out)["adapter"] == "ollama"
    assert server.chat_requests[0].body["model"] == "qwen2.5:7b"


def test_a_missing_model_name_is_an_adapter_error(capsys, monkeypatch):
    monkeypatch.delenv("TESSERA_LLM_MODEL", raising=False)
    code, out, _ = run(capsys, "plan", MISSION, "--adapter", "openai", "--json")
    assert code == 2 and json.loads(out)["error"]["kind"] == "adapter"
    assert "--llm-model NAME" in json.loads(out)["error"]["message"]


def test_record_then_replay_offline(capsys, tmp_path, monkeypatch):
    key = "sk-record-me-not"
    monkeypatch.setenv("TESSERA_LLM_API_KEY", key)
    cassettes = tmp_path / "cassettes"
    with FakeServer("openai", [Answer("Let me think about it."), Answer(GOOD_L)]) as server:
        code, recorded, err = run(capsys, "plan", MISSION, *llm(server), "--record", str(cassettes), *FAST, "--json")
    assert code == 0 and "recorded 2 exchanges" in err
    (path,) = cassettes.glob("*.json")
    text = path.read_text()
    assert key not in text and '"authorization": "<scrubbed>"' in text
    cassette = json.loads(text)
    assert cassette["provider"] == "openai" and cassette["origin"] == "recorded" and cassette["mission"] == MISSION
    assert [i["response"]["status_code"] for i in cassette["interactions"]] == [200, 200]

    # The server is gone; the replay adapter serves the recording through the same adapter code.
    monkeypatch.delenv("TESSERA_LLM_API_KEY")
    code, replayed, _ = run(capsys, "plan", MISSION, "--adapter", "replay", "--cassettes", str(cassettes), *FAST, "--json")
    assert code == 0
    recorded, replayed = json.loads(recorded), json.loads(replayed)
    assert replayed["adapter"] == "replay" and replayed["spec"] == recorded["spec"]
    assert replayed["target_cells"] == recorded["target_cells"]


def test_plan_recovers_from_an_answer_without_json_with_one_repair(capsys, monkeypatch):
    """Through `tessera plan --adapter openai`: the mission gets prose without JSON, the repair request
    (which carries the feedback) gets the spec, and the plan comes from exactly that one repair round."""
    monkeypatch.setenv("TESSERA_LLM_API_KEY", "sk-fake-key")
    prose = "Sure! I would be glad to help you build an L."
    with FakeServer("openai", [Answer(prose), Answer(f"```json\n{GOOD_L}\n```")]) as server:
        code, out, _ = run(capsys, "plan", MISSION, *llm(server), *FAST, "--json")
        requests = server.chat_requests
    plan = json.loads(out)
    assert code == 0 and plan["adapter"] == "openai" and plan["target"]["text"] == "L", plan
    first, repair = requests
    for request in (first, repair):
        assert request.path == "/v1/chat/completions" and request.headers["authorization"] == "Bearer sk-fake-key"
        assert request.body["model"] == "m" and request.body["temperature"] == 0
        assert request.body["response_format"]["type"] == "json_schema"
        assert request.body["response_format"]["json_schema"]["strict"] is True
        assert request.body["messages"][0]["role"] == "system"
    assert first.body["messages"][-1] == {"role": "user", "content": f"MISSION: {MISSION}"}
    assert repair.body["messages"][-2] == {"role": "assistant", "content": prose}
    feedback = repair.body["messages"][-1]["content"]
    assert "cannot be used" in feedback and "holds no JSON object" in feedback


def test_replay_of_a_different_conversation_fails_loudly(capsys, tmp_path):
    with FakeServer("openai", [Answer(GOOD_L)]) as server:
        run(capsys, "interpret", MISSION, *llm(server), "--record", str(tmp_path))
    code, out, _ = run(capsys, "plan", "Build the letter T", "--adapter", "replay", "--cassettes", str(tmp_path), "--json")
    assert code == 2
    error = json.loads(out)["error"]
    assert error["kind"] == "adapter" and "no recorded answer" in error["message"] and "Build the letter T" in error["message"]


def test_record_needs_a_network_adapter(capsys, tmp_path):
    code, out, _ = run(capsys, "plan", MISSION, "--record", str(tmp_path), "--json")
    assert code == 2 and "--record saves what an openai, ollama or local server answers" in json.loads(out)["error"]["message"]


def test_eval_runs_unchanged_against_an_endpoint(capsys, tmp_path):
    corpus = tmp_path / "corpus.jsonl"
    corpus.write_text(
        json.dumps({"id": "L", "mission": MISSION, "expect": {"glyph": "L"}}) + "\n"
        + json.dumps({"id": "T-robot", "mission": "Build a T using only the robot", "expect": {"glyph": "T", "only_kind": "manipulator"}}) + "\n"
    )
    output = tmp_path / "results.json"
    with FakeServer("openai", [Answer("Hmm."), Answer(GOOD_L)]) as server:
        code, out, _ = run(capsys, "eval", "--corpus", str(corpus), *llm(server), "--output", str(output), *FAST,
                           "--record", str(tmp_path / "rec"), "--fail-under", "50")
    assert code == 0, out
    assert "accuracy 50.0% (1/2)" in out and "FAIL" in out and "repair rounds" in out
    report = json.loads(output.read_text())
    assert report["adapter"] == "openai" and report["model"] == "m" and report["base_url"] == server.base_url
    l_case, t_case = report["cases"]
    assert l_case["passed"] and l_case["llm_calls"] == 2 and l_case["repairs"] == 1 and l_case["input_tokens"] > 0
    assert not t_case["passed"] and t_case["problems"]  # the fake answers L to everything
    s = report["summary"]
    assert s["accuracy"] == 0.5 and s["llm_calls"] == 3 and s["repairs"] == 1 and s["cases_repaired"] == 1
    assert 0 <= s["llm_latency_s"]["median"] <= s["llm_latency_s"]["p90"]
    assert sorted(p.name for p in (tmp_path / "rec").iterdir()) == ["L.json", "T-robot.json"]

    # The recorded run, replayed with no server, scores the same.
    code, out, err = run(capsys, "eval", "--corpus", str(corpus), "--adapter", "replay", "--cassettes",
                         str(tmp_path / "rec"), "--output", str(tmp_path / "replayed.json"), *FAST, "--json")
    assert code == 0 and "never asked for" not in err
    replayed = json.loads(out)
    assert [c["passed"] for c in replayed["cases"]] == [True, False] and replayed["summary"]["repairs"] == 1


def test_eval_fail_under_exits_2(capsys, tmp_path):
    corpus = tmp_path / "corpus.jsonl"
    corpus.write_text(json.dumps({"id": "x", "mission": "Build an H", "expect": {"glyph": "L"}}) + "\n")
    code, out, _ = run(capsys, "eval", "--corpus", str(corpus), "--output", str(tmp_path / "r.json"), *FAST,
                       "--fail-under", "100")
    assert code == 2 and "accuracy 0.0%" in out


def test_eval_errors_are_clean(capsys, tmp_path):
    code, out, _ = run(capsys, "eval", "--corpus", str(tmp_path / "missing.jsonl"), "--json")
    assert code == 2 and "cannot read the corpus" in json.loads(out)["error"]["message"]
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"id": "a", "mission": "x"}\n')
    code, out, _ = run(capsys, "eval", "--corpus", str(bad), "--json")
    assert code == 2 and "line 1 is not a corpus case: expect: Field required" in json.loads(out)["error"]["message"]
    code, out, _ = run(capsys, "eval", "--case", "nope", "--json")
    assert code == 2 and "no case nope" in json.loads(out)["error"]["message"]


def test_bad_environment_settings_are_clean_errors(capsys, monkeypatch):
    monkeypatch.setenv("TESSERA_LLM_TIMEOUT_S", "soon")
    code, out, _ = run(capsys, "plan", MISSION, "--json")
    assert code == 2 and "TESSERA_LLM_TIMEOUT_S='soon'" in json.loads(out)["error"]["message"]
    monkeypatch.delenv("TESSERA_LLM_TIMEOUT_S")
    monkeypatch.setenv("TESSERA_ADAPTER", "gpt-9")
    code, out, _ = run(capsys, "plan", MISSION, "--json")
    assert code == 2 and json.loads(out)["error"] == {"kind": "adapter", "message": (
        "unknown adapter 'gpt-9'; available: offline, openai, ollama, replay, local")}
