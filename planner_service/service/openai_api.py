"""The OpenAI chat-completions protocol on top of the chat, so ordinary chat clients work.

The protocol is stateless: each request carries the whole history. Tessera keeps the state a
conversation has reached server-side, per caller, and finds it again from the history itself: our
earlier answers name their mission, and the mission names its conversation. A caller is the API
token plus the request's `user` field, so two clients that send the same first message get two
conversations, and one never continues another's.

- A history whose last answer names a mission of this caller's: that conversation goes on with the
  new message only. History turns already stored are never planned again.
- A history never seen (no such answer): a new conversation, rebuilt once from the history's
  mission turns, starting from the last one that starts a new mission (the earlier ones it
  supersedes are not planned at all).
"""

from __future__ import annotations

import asyncio
import json
import re
import time
import uuid
from collections.abc import AsyncIterator
from typing import Any, Literal

from fastapi import APIRouter, Depends, Request
from pydantic import BaseModel, ConfigDict, Field, field_validator
from sse_starlette.sse import EventSourceResponse

from planner_service.settings import Settings

from .chat import ChatService
from .cpu_tasks import replay_turns
from .deps import authorize, caller_of, chat_of, known_query, settings_of
from .disconnect import unless_disconnected
from .http_errors import ApiError, error_responses, openai_error
from .route import ServiceRoute
from .store import Store

__all__ = ["MODEL_ID", "OpenAIRoute", "router"]

MODEL_ID = "tessera"
_MISSION_ID = re.compile(r"\bm-[0-9a-f]{8}\b")


class TextPart(BaseModel):
    model_config = ConfigDict(extra="allow")
    type: Literal["text"]
    text: str


class OtherPart(BaseModel):
    """An image or audio part, say: accepted, and not read."""

    model_config = ConfigDict(extra="allow")
    type: str

    @field_validator("type")
    @classmethod
    def _not_text(cls, value: str) -> str:
        if value == "text":
            raise ValueError("a text part needs a 'text' string")
        return value


class ChatMessage(BaseModel):
    # Clients send more than we read (name, tool_calls, ...): accept and ignore it.
    model_config = ConfigDict(extra="allow")
    role: str
    content: str | list[TextPart | OtherPart] | None = None

    def text(self) -> str:
        if isinstance(self.content, list):
            return " ".join(part.text for part in self.content if isinstance(part, TextPart))
        return self.content or ""


class CompletionRequest(BaseModel):
    model_config = ConfigDict(extra="allow")
    model: str
    messages: list[ChatMessage] = Field(min_length=1)
    stream: bool = False
    user: str | None = Field(None, max_length=256, description="the end user, as OpenAI's `user`: conversations are kept per caller")


def _tokens(text: str) -> int:
    return max(1, len(text.split()))


def _continued(store: Store, messages: list[ChatMessage], caller: str) -> str | None:
    """The caller's conversation that the history's last answer belongs to, if any."""
    for message in reversed(messages):
        if message.role != "assistant":
            continue
        for mission_id in reversed(_MISSION_ID.findall(message.text())):
            row = store.mission(mission_id)
            if row and row.conversation_id and row.conversation_id.startswith(f"oa-{caller}-"):
                return row.conversation_id
        return None  # only the last answer counts: an older one may belong to a conversation left since
    return None


async def _reply(chat: ChatService, body: CompletionRequest, caller: str, max_turns: int) -> tuple[str, dict[str, Any]]:
    users = [m.text() for m in body.messages if m.role == "user"]
    if not users:
        return "Send a user message with a mission, for example 'Build the letter L within the grid'.", {}
    conversation = await asyncio.to_thread(_continued, chat.store, body.messages, caller)
    if conversation is None:
        turns = await chat.offload.run(chat.read_budget_s, "reading the history", replay_turns, users[:-1])
        if len(turns) > max_turns:  # each turn is a plan: refused before the first
            raise ApiError(422, "context_length_exceeded", (
                f"this history is new to Tessera and rebuilding it would replay {len(turns)} mission turns; the "
                f"limit is {max_turns} (TESSERA_MAX_REPLAYED_TURNS). Keep Tessera's answers in the history (they "
                "name their mission, and the conversation then goes on from the last message alone), or start "
                "from the mission's last new request"))
        conversation = f"oa-{caller}-{uuid.uuid4().hex[:10]}"
        for text in turns:
            await chat.handle(text, conversation, owner=caller)
    reply = await chat.handle(users[-1], conversation, owner=caller)
    extra: dict[str, Any] = {"conversation_id": conversation}
    text = reply.reply
    if reply.mission_id:
        extra |= {"mission_id": reply.mission_id, "mission_url": f"/v1/missions/{reply.mission_id}",
                  "status": reply.status}
        text += f"\n\nMission {reply.mission_id}: GET /v1/missions/{reply.mission_id} for the full plan."
    if reply.error is not None:  # a refusal: its kind, words and suggestions, as /v1/chat gives them
        extra["error"] = reply.error
    return text, extra


class OpenAIRoute(ServiceRoute):
    """Errors in OpenAI's shape, so OpenAI clients raise their own exceptions for them."""

    shape = staticmethod(openai_error)


router = APIRouter(tags=["openai"], route_class=OpenAIRoute,
                   dependencies=[Depends(authorize), Depends(known_query)], responses=error_responses(openai=True))


@router.get("/v1/models")
async def models():
    return {"object": "list", "data": [{"id": MODEL_ID, "object": "model", "created": 0, "owned_by": "tessera"}]}


@router.post("/v1/chat/completions", responses=error_responses(
    404, openai=True, e404="no such model", e422="the request is not valid, or (`context_length_exceeded`) a history "
    "new to Tessera would replay more mission turns than TESSERA_MAX_REPLAYED_TURNS"))
async def completions(body: CompletionRequest, request: Request, chat: ChatService = Depends(chat_of),
                      settings: Settings = Depends(settings_of)):
    if body.model != MODEL_ID:
        raise ApiError(404, "model_not_found", f"the model '{body.model}' does not exist; use '{MODEL_ID}'")
    # Streamed or not, the answer is made before the first byte goes out: a client that leaves
    # meanwhile stops its planning (disconnect.py).
    text, extra = await unless_disconnected(
        request, _reply(chat, body, caller_of(request, body.user), settings.max_replayed_turns), "answering this request")
    completion_id = "chatcmpl-" + uuid.uuid4().hex[:24]
    created = int(time.time())
    prompt_tokens = sum(_tokens(m.text()) for m in body.messages)
    if not body.stream:
        return {
            "id": completion_id, "object": "chat.completion", "created": created, "model": MODEL_ID,
            "choices": [{"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop",
                         "logprobs": None}],
            "usage": {"prompt_tokens": prompt_tokens, "completion_tokens": _tokens(text),
                      "total_tokens": prompt_tokens + _tokens(text)},
            "tessera": extra,
        }
    return EventSourceResponse(_chunks(text, extra, completion_id, created), ping=15)


async def _chunks(text: str, extra: dict[str, Any], completion_id: str, created: int) -> AsyncIterator[dict]:
    """The answer as chat.completion.chunk events, a few words each, then OpenAI's [DONE]."""

    def chunk(delta: dict, finish: str | None = None) -> dict:
        data = {"id": completion_id, "object": "chat.completion.chunk", "created": created, "model": MODEL_ID,
                "choices": [{"index": 0, "delta": delta, "finish_reason": finish, "logprobs": None}]}
        if finish:
            data["tessera"] = extra
        return {"data": json.dumps(data)}

    yield chunk({"role": "assistant", "content": ""})
    words = text.split(" ")
    for i in range(0, len(words), 6):
        yield chunk({"content": " ".join(words[i:i + 6]) + (" " if i + 6 < len(words) else "")})
    yield chunk({}, finish="stop")
    yield {"data": "[DONE]"}
