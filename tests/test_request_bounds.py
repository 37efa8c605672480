"""Bounded work per request (issue 23, finding 4), on a real service: uvicorn on 127.0.0.1 with its
own Zenoh router. A 7,991-byte OpenAI request with 197 user turns made 197 plans (105.7 s), and the
work went on for about 37 s after its client had given up. Now a history new to Tessera replays at
most TESSERA_MAX_REPLAYED_TURNS turns (422 in OpenAI's shape beyond), and a client that leaves
stops its planning: the worker process is stopped (Offload.stopped counts it) and free at once."""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from contextlib import contextmanager

import httpx
import pytest
from e2e import free_port, uvicorn_serving

from planner_service.cli.options import world_from_args
from planner_service.service.app import create_app
from planner_service.settings import Settings

# 80 blocks, 5 agents: "Spell HELLO" is not proven optimal within 30 s, so its plan runs for all of
# them (`tessera plan "Spell HELLO" --grid 24x8 --blocks 80 --robots 3 --humans 2` took 22 s at 20 s).
SLOW_WORLD = ["--grid", "24x8", "--blocks", "80", "--robots", "3", "--humans", "2"]
SLOW_MISSION = "Spell HELLO"


@contextmanager
def serving(tmp_path, world=None, **settings) -> Iterator[tuple[str, object]]:
    """The service under uvicorn in a thread, with its own router on loopback: its URL and app."""
    app = create_app(Settings(db_path=tmp_path / "tessera.db", zenoh_listen=f"tcp/127.0.0.1:{free_port()}",
                              zenoh_connect=None, **settings), world=world)
    with uvicorn_serving(app) as base:
        yield base, app


def test_a_long_history_new_to_tessera_is_refused_in_openais_shape_before_any_plan(tmp_path):
    # Finding 4's request: 197 user turns in under 8 kB, each a follow-up that would be planned.
    turns = ["Build the letter L"] + ["bigger" if i % 2 else "smaller" for i in range(196)]
    body = {"model": "tessera", "messages": [{"role": "user", "content": t} for t in turns]}
    with serving(tmp_path, time_limit_s=5) as (base, app):
        r = httpx.post(f"{base}/v1/chat/completions", json=body, timeout=30)
        assert r.status_code == 422, r.text
        assert len(r.request.content) < 8192
        error = r.json()["error"]
        assert set(error) == {"message", "type", "param", "code"}
        assert error["type"] == "invalid_request_error" and error["code"] == "context_length_exceeded"
        assert error["param"] == "messages"
        assert "196 mission turns" in error["message"] and "limit is 16" in error["message"]
        assert "TESSERA_MAX_REPLAYED_TURNS" in error["message"]
        assert httpx.get(f"{base}/v1/missions", timeout=10).json()["total"] == 0, "nothing was planned"
        # Within the cap, the same kind of history is rebuilt and answered.
        short = {"model": "tessera", "messages": body["messages"][:4]}
        assert httpx.post(f"{base}/v1/chat/completions", json=short, timeout=60).status_code == 200


def test_the_cap_is_a_setting(tmp_path):
    turns = ["Build the letter L", "bigger", "smaller", "bigger"]
    body = {"model": "tessera", "messages": [{"role": "user", "content": t} for t in turns]}
    with serving(tmp_path, time_limit_s=5, max_replayed_turns=2) as (base, _):
        r = httpx.post(f"{base}/v1/chat/completions", json=body, timeout=30)
        assert r.status_code == 422 and "limit is 2" in r.json()["error"]["message"], r.text


def test_a_history_seen_before_reuses_the_plans_of_its_turns(tmp_path):
    """A client that retries a history Tessera never answered (it gave up) gets the earlier plans
    of its turns from the plan memo: nothing is planned again."""
    turns = ["Build the letter L", "only the robot", "now a T"]
    body = {"model": "tessera", "messages": [{"role": "user", "content": t} for t in turns]}
    with serving(tmp_path, time_limit_s=5) as (base, app):
        assert httpx.post(f"{base}/v1/chat/completions", json=body, timeout=60).status_code == 200
        memo = app.state.manager._memo
        hits = memo.hits
        again = httpx.post(f"{base}/v1/chat/completions", json=body, timeout=60)
        assert again.status_code == 200
        assert memo.hits - hits == len(turns), "each turn's plan came from the memo"


REQUESTS = {
    "chat": ("/v1/chat", {"message": SLOW_MISSION}),
    "completions": ("/v1/chat/completions", {"model": "tessera", "messages": [{"role": "user", "content": SLOW_MISSION}]}),
    "stream": ("/v1/chat/completions", {"model": "tessera", "stream": True,
                                        "messages": [{"role": "user", "content": SLOW_MISSION}]}),
}


@pytest.mark.parametrize("kind", sorted(REQUESTS))
def test_a_client_that_leaves_mid_plan_stops_its_planning(kind, tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="tessera.service")
    path, body = REQUESTS[kind]
    # One worker process: while the abandoned plan ran, nothing else could be read or planned.
    with serving(tmp_path, world=world_from_args(SLOW_WORLD), time_limit_s=30, offload_workers=1) as (base, app):
        offload = app.state.running.offload
        with pytest.raises(httpx.ReadTimeout):
            httpx.post(f"{base}{path}", json=body, timeout=httpx.Timeout(30, read=3))  # the client gives up
        deadline = time.monotonic() + 10
        while offload.stopped == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert offload.stopped == 1, "the plan was not stopped when its client left"
        assert any("planning this mission: stopped" in r.getMessage() for r in caplog.records)
        assert any("left after" in r.getMessage() for r in caplog.records)
        # The worker is free again: a message is read and answered at once, not after the 30 s plan.
        r = httpx.post(f"{base}/v1/chat", json={"message": "status"}, timeout=10)
        assert r.status_code == 200 and "no mission" in r.json()["reply"]
        assert httpx.get(f"{base}/v1/missions", timeout=10).json()["total"] == 0, "nothing was kept for nobody"
