"""The `local` adapter: the model the `local-llm` extra ships, on a llama.cpp server on loopback.

It is the `openai` adapter pointed at that server (local_server.py), with two things a small local
model needs:

- the answer is decoded under the MissionSpec JSON schema (llama-cpp-python's `response_format`
  {"type": "json_object", "schema": ...}, which compiles the schema into a grammar), so it cannot
  leave the schema, and is always bounded by `max_tokens` (a constrained request without it once ran
  past 120 s: a grammar admits endless whitespace);
- the conversation is fitted to the server's context window before each request (prompt_fit.py),
  counted with the server's own tokenizer.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import httpx

from planner_service.errors import AdapterProtocolError

from ..prompt_fit import Fitted, fit
from .base import Completion, Message
from .decoding_schema import decoding_schema
from .local_server import LocalServer
from .openai_chat import OpenAIChatModel
from .provider import HTTPProvider

__all__ = ["CHAT_TOKENS_PER_MESSAGE", "LocalChat", "LocalModel"]

# ChatML (SmolLM2's template): <|im_start|>role\n ... <|im_end|>\n around each message, and
# <|im_start|>assistant\n to open the answer. Measured against the server's prompt_tokens
# (tests/test_local_llm.py), with a margin: a text's tokens at a boundary may merge differently.
CHAT_TOKENS_PER_MESSAGE = 5
_ANSWER_OPENING = 3
_MARGIN = 8


class LocalChat(OpenAIChatModel):
    """The openai adapter, asking llama-cpp-python for its own schema-constrained form."""

    MODES: tuple[str, ...] = ("json_schema_llama", "json_object", "text")

    def request_body(self, messages: Sequence[Message], response_schema: dict[str, Any] | None) -> dict[str, Any]:
        if self.mode != "json_schema_llama" or response_schema is None:
            return super().request_body(messages, response_schema)
        body = super().request_body(messages, None)
        body["response_format"] = {"type": "json_object", "schema": decoding_schema(response_schema)}
        return body


class LocalModel:
    name = "local"
    deterministic = False

    def __init__(self, server: LocalServer, *, max_tokens: int, temperature: float = 0.0, seed: int | None = 0,
                 timeout_s: float = 120.0, max_retries: int = 0, transport: httpx.AsyncBaseTransport | None = None):
        self.server = server
        self.model = server.model_id()
        self.max_tokens = max_tokens
        # No retries by default: a local server that fails once fails again, and a retry of a slow
        # answer doubles the wait.
        provider = HTTPProvider(server.base_url, timeout_s=timeout_s, max_retries=max_retries, backoff_s=0.1,
                                transport=transport, label="local llama.cpp")
        self.inner = LocalChat(self.model, provider, max_tokens=max_tokens, temperature=temperature, seed=seed,
                                name="local")
        # Token counts are not part of a conversation: never recorded in a cassette.
        self._tokenizer = HTTPProvider(server.root_url, timeout_s=30.0, max_retries=0, label="local llama.cpp")
        self._tokens: dict[str, int] = {}
        self.fits: list[Fitted] = []  # each request's fitting, for the bench

    @property
    def context_tokens(self) -> int:
        return self.server.context_tokens

    async def count(self, messages: Sequence[Message]) -> int:
        """The prompt's tokens as the server's chat template makes them."""
        missing = list(dict.fromkeys(m.content for m in messages if m.content not in self._tokens))
        for text in missing:
            self._tokens[text] = await self.tokenize(text)
        return sum(self._tokens[m.content] + CHAT_TOKENS_PER_MESSAGE for m in messages) + _ANSWER_OPENING + _MARGIN

    async def tokenize(self, text: str) -> int:
        data = await self._tokenizer.post_json("extras/tokenize", {"input": text})
        tokens = data.get("tokens")
        if not isinstance(tokens, list):
            raise AdapterProtocolError(f"the local server's /extras/tokenize answered without tokens: {json.dumps(data)[:200]}")
        return len(tokens)

    async def complete(self, messages: Sequence[Message], *, response_schema: dict[str, Any] | None = None) -> Completion:
        fitted = await fit(messages, self.count, self.context_tokens, self.max_tokens)
        self.fits.append(fitted)
        completion = await self.inner.complete(fitted.messages, response_schema=response_schema)
        # The server's name for its model (its alias), whatever the answer carries (llama-cpp-python
        # may put the file's path there).
        return replace(completion, model=self.model)

    async def aclose(self) -> None:
        await self.inner.aclose()
        await self._tokenizer.aclose()
