"""The replay adapter: committed cassettes of both providers play through the real adapter code with
no network, every entry of every cassette is played, and hand-made fixtures say that they are."""

from __future__ import annotations

import asyncio
import json
import socket
from pathlib import Path

import pytest

import cp_models as cp
from planner_service.domain.world import default_world
from planner_service.errors import CassetteError
from planner_service.interpret.llm import LLMSettings, make_model
from planner_service.interpret.llm.cassette import Cassette, load_cassettes
from planner_service.interpret.llm.replay import CassettePool, ReplayModel
from planner_service.pipeline import plan_async

CASSETTES = sorted((Path(__file__).parent / "cassettes").glob("*.json"))
FAST = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)


@pytest.fixture
def no_network(monkeypatch):
    """Replay must not open a single socket, not even on loopback."""
    def refuse(self, address):
        raise AssertionError(f"replay tried to connect to {address!r}")
    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket.socket, "connect_ex", refuse)


def replay(path: Path, mission: str | None = None) -> tuple[ReplayModel, object]:
    model = make_model("replay", LLMSettings(cassettes=path))
    mission = mission or Cassette.load(path).mission

    async def go():
        try:
            return await plan_async(mission, default_world(), model=model, parameters=FAST)
        finally:
            await model.aclose()
    return model, asyncio.run(go())


def test_there_are_committed_cassettes_for_both_providers():
    assert {Cassette.load(p).provider for p in CASSETTES} == {"openai", "ollama"}


@pytest.mark.parametrize("path", CASSETTES, ids=[p.stem for p in CASSETTES])
def test_every_committed_cassette_replays_completely_offline(path, no_network):
    # If this fails after a change to the repair wording: .venv/bin/python tests/llm_servers.py
    model, result = replay(path)
    assert result.interpretation.adapter == "replay" and result.target.text == "L"
    assert result.interpretation.attempts == 2  # the cassettes hold a repair round
    assert model.unplayed() == [], f"{path.name} has entries nothing asked for: {model.unplayed()}"


@pytest.mark.parametrize("path", CASSETTES, ids=[p.stem for p in CASSETTES])
def test_committed_cassettes_say_where_they_come_from_and_hold_no_secrets(path):
    cassette = Cassette.load(path)
    assert cassette.origin in ("recorded", "hand-made")
    if cassette.origin == "hand-made":
        assert "hand-made fixture" in cassette.note and "wire format" in cassette.note
    for interaction in cassette.interactions:
        for headers in (interaction.request.headers, interaction.response.headers):
            for name in ("authorization", "api-key", "x-api-key", "cookie", "set-cookie"):
                assert headers.get(name, "<scrubbed>") == "<scrubbed>"
    assert "sk-" not in path.read_text()


def test_a_cassette_with_unplayed_entries_is_caught(tmp_path, no_network):
    cassette = Cassette.load(next(p for p in CASSETTES if "openai" in p.name))
    extra = cassette.interactions[-1].model_copy(deep=True)
    extra.request.body["messages"][-1]["content"] = "MISSION: Build the letter Q"
    cassette.interactions.append(extra)
    cassette.save(tmp_path / "extra.json")
    model, _ = replay(tmp_path / "extra.json", cassette.mission)
    assert model.unplayed() == ["extra.json #4: 'MISSION: Build the letter Q'"]


def test_a_request_the_cassette_does_not_hold_fails_with_a_clear_error(tmp_path, no_network):
    with pytest.raises(CassetteError, match="no recorded answer .* asking 'MISSION: Build the letter T'"):
        replay(CASSETTES[0], "Build the letter T")


def test_bad_cassette_paths_and_files_are_cassette_errors(tmp_path):
    with pytest.raises(CassetteError, match="no cassette file or folder"):
        load_cassettes(tmp_path / "nope")
    with pytest.raises(CassetteError, match=r"no cassettes \(\*\.json\)"):
        load_cassettes(tmp_path)
    (tmp_path / "x.json").write_text(json.dumps({"provider": "anthropic"}))
    with pytest.raises(CassetteError, match="is not a Tessera cassette"):
        load_cassettes(tmp_path)
    mixed = [(p, Cassette.load(p)) for p in CASSETTES]
    with pytest.raises(CassetteError, match="mix providers"):
        CassettePool(mixed)


# The real model's answers (tests/cassettes/local/: SmolLM2-135M-Instruct on llama.cpp, recorded by
# `tessera eval --adapter local --record tests/cassettes/local --case ...`), and what that run planned
# (tests/fixtures/local_llm_recorded.json): replayed, the same answers must give the same results.
LOCAL_CASSETTES = Path(__file__).parent / "cassettes" / "local"
LOCAL_RECORDED = Path(__file__).parent / "fixtures" / "local_llm_recorded.json"


def test_the_local_cassettes_are_recordings_of_the_real_model():
    cassettes = load_cassettes(LOCAL_CASSETTES)
    assert len(cassettes) == len(json.loads(LOCAL_RECORDED.read_text())["cases"])
    for path, cassette in cassettes:
        assert cassette.provider == "local" and cassette.origin == "recorded", path.name
        assert cassette.model == "SmolLM2-135M-Instruct.Q4_1" and cassette.note.startswith("recorded from the real model")
        for interaction in cassette.interactions:
            body = interaction.request.body
            assert body["max_tokens"] == 384 and body["response_format"]["type"] == "json_object"
            assert "schema" in body["response_format"] and interaction.response.status_code == 200


def test_the_real_models_answers_replay_to_what_it_planned(capsys, tmp_path, no_network):
    from planner_service.cli import main

    recorded = json.loads(LOCAL_RECORDED.read_text())["cases"]
    cases = [arg for case in recorded for arg in ("--case", case["id"])]
    code = main(["eval", "--adapter", "replay", "--cassettes", str(LOCAL_CASSETTES), *cases, "--time-limit", "5",
                 "--workers", "2", "--json", "--output", str(tmp_path / "replayed.json")])
    captured = capsys.readouterr()
    assert code == 0 and "never asked for" not in captured.err, captured.err
    replayed = {c["id"]: c for c in json.loads(captured.out)["cases"]}
    for want in recorded:
        got = replayed[want["id"]]
        assert {k: got[k] for k in want} == want, want["id"]
