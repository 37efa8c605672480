"""`POST /v1/chat`: one message of a conversation kept server-side.

A conversation belongs to the caller that started it: the API token it sent and the `user` it
named (deps.caller_of). Another caller gets 404 for it, as for one that does not exist. Mission
views name a conversation only to its owner, and only when the service has an API token: without
one, callers cannot be told apart, so the id (128 random bits) is the conversation's key, which
only the client that started it holds."""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, Depends, Request
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict, Field

from ..chat import ChatService
from ..deps import authorize, caller_of, chat_of, known_query, store_of
from ..disconnect import unless_disconnected
from ..http_errors import ERROR_RESPONSES, ApiError, error_responses
from ..route import ServiceRoute
from ..store import Store

__all__ = ["ChatRequest", "router"]

router = APIRouter(tags=["chat"], route_class=ServiceRoute,
                   dependencies=[Depends(authorize), Depends(known_query)], responses=ERROR_RESPONSES)


class ChatRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")
    message: str = Field(min_length=1)
    conversation_id: str | None = Field(None, max_length=64)
    user: str | None = Field(None, max_length=256, description="the end user, as OpenAI's `user`: a conversation "
                             "answers only the caller that started it (the API token and this name)")
    agent_id: str | None = Field(None, max_length=64, pattern=r"^[A-Za-z][A-Za-z0-9_-]*$",
                                 description="the person of the world who is speaking: the conversation speaks for them "
                                 "from now on ('I' in 'I'd rather do the corners'), as saying \"I'm h1\" does")


def _theirs(store: Store, conversation_id: str, caller: str) -> bool:
    """The conversation exists and is this caller's (or older than owners: anyone's with the id)."""
    owners = store.conversation_owners([conversation_id])
    return conversation_id in owners and owners[conversation_id] in (None, caller)


@router.post("/v1/chat", responses=error_responses(404, e404="no such conversation, or another caller's"))
async def chat(body: ChatRequest, request: Request, chat_service: ChatService = Depends(chat_of), store: Store = Depends(store_of)):
    caller = caller_of(request, body.user)
    # Another caller's conversation is as unknown as one that does not exist: the answer tells nothing.
    if body.conversation_id and not await asyncio.to_thread(_theirs, store, body.conversation_id, caller):
        raise ApiError(404, "not_found", f"no conversation {body.conversation_id}")
    reply = await unless_disconnected(request, chat_service.handle(body.message, body.conversation_id, owner=caller,
                                                                       agent_id=body.agent_id),
                                      "answering this message")
    # Straight to JSON: FastAPI's own encoder would walk the whole plan on the event loop.
    return JSONResponse(reply.to_json())
