"""Conversations belong to their caller on `/v1/chat` too (issue 23, finding 7): another caller
drove someone's conversation by its id, which GET /v1/missions listed. Now a conversation answers
only the caller that started it (the API token and the `user` it named), mission views name it only
to that caller, and without an API token, where callers cannot be told apart, its id is never
listed and so is a key only its creator holds. A real service on 127.0.0.1."""

from __future__ import annotations

import httpx
from test_request_bounds import serving

TOKEN = "s3cret-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


def chat(base, message, conversation=None, user=None, headers=None):
    body = {"message": message, **({"conversation_id": conversation} if conversation else {}),
            **({"user": user} if user else {})}
    return httpx.post(f"{base}/v1/chat", json=body, headers=headers or {}, timeout=60)


def test_another_callers_conversation_is_not_theirs_to_drive(tmp_path):
    with serving(tmp_path, api_token=TOKEN, time_limit_s=5) as (base, _):
        alice = chat(base, "Build the letter L", user="alice", headers=AUTH).json()
        conversation, mission = alice["conversation_id"], alice["mission_id"]
        # The missions list no longer hands the id to whoever asks.
        listed = httpx.get(f"{base}/v1/missions", headers=AUTH, timeout=10).json()["missions"]
        assert [m["conversation_id"] for m in listed if m["id"] == mission] == [None]
        assert httpx.get(f"{base}/v1/missions/{mission}", headers=AUTH, timeout=10).json()["conversation_id"] is None
        # Bob, with the same token and the id (say from an old listing), cannot drive it: 404, as for no conversation.
        for intruder in ("bob", None):
            stolen = chat(base, "go", conversation, user=intruder, headers=AUTH)
            assert stolen.status_code == 404, stolen.text
            assert stolen.json() == {"error": {"kind": "not_found", "message": f"no conversation {conversation}"}}
        assert chat(base, "no such", "c-0123456789", user="bob", headers=AUTH).json() == {
            "error": {"kind": "not_found", "message": "no conversation c-0123456789"}}, "the same answer"
        # Alice goes on.
        again = chat(base, "only the robot", conversation, user="alice", headers=AUTH)
        assert again.status_code == 200 and again.json()["mission_id"] == mission, again.text
        # A token holder's own conversation (no `user`) is listed to that caller.
        own = chat(base, "Build the letter T", headers=AUTH).json()
        listed = httpx.get(f"{base}/v1/missions", headers=AUTH, timeout=10).json()["missions"]
        assert [m["conversation_id"] for m in listed if m["id"] == own["mission_id"]] == [own["conversation_id"]]


def test_an_openai_conversation_is_its_callers_on_v1_chat_too(tmp_path):
    with serving(tmp_path, api_token=TOKEN, time_limit_s=5) as (base, _):
        answer = httpx.post(f"{base}/v1/chat/completions", headers=AUTH, timeout=60, json={
            "model": "tessera", "user": "alice", "messages": [{"role": "user", "content": "Build the letter L"}]}).json()
        conversation = answer["tessera"]["conversation_id"]
        assert chat(base, "go", conversation, user="bob", headers=AUTH).status_code == 404
        assert chat(base, "status", conversation, user="alice", headers=AUTH).status_code == 200


def test_without_a_token_the_conversation_id_is_a_key_that_is_never_listed(tmp_path):
    with serving(tmp_path, time_limit_s=5) as (base, _):
        first = chat(base, "Build the letter L").json()
        conversation = first["conversation_id"]
        assert conversation.startswith("c-") and len(conversation) == 2 + 32, "128 random bits"
        listed = httpx.get(f"{base}/v1/missions", timeout=10).json()["missions"]
        assert [m["conversation_id"] for m in listed] == [None]
        assert httpx.get(f"{base}/v1/missions/{first['mission_id']}", timeout=10).json()["conversation_id"] is None
        assert chat(base, "status", conversation, user="mallory").status_code == 404, "another named caller"
        # Its creator, who holds the id, goes on as before: the contract of a well-behaved client.
        go_on = chat(base, "only the robot", conversation)
        assert go_on.status_code == 200 and go_on.json()["mission_id"] == first["mission_id"]
