"""The `replay` adapter: recorded cassettes served through the real adapter code, with no network.

A ReplayTransport answers each request with the first unplayed recorded exchange that matches it:
same method and endpoint, same last message (the mission or the repair request), same output
mode. The system prompt is left out of the match, so a prompt edit does not invalidate every
cassette, while a conversation that takes a different turn finds no answer and fails loudly.
`unplayed()` lists what was recorded but never asked for; tests fail on it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import httpx

from planner_service.errors import CassetteError

from .base import Completion, Message
from .cassette import Cassette, Interaction, load_cassettes
from .http_model import HTTPChatModel
from .ollama_chat import OllamaChatModel
from .openai_chat import OpenAIChatModel
from .provider import HTTPProvider

__all__ = ["CassettePool", "ReplayModel", "ReplayTransport"]


def _key(method: str, url: str, body: Any) -> tuple[str, ...]:
    path = "/".join(httpx.URL(url).path.rstrip("/").split("/")[-2:])
    if not isinstance(body, dict):
        return (method, path, json.dumps(body, sort_keys=True))
    messages = body.get("messages") or [{}]
    last = messages[-1].get("content", "") if isinstance(messages[-1], dict) else ""
    response_format, output = body.get("response_format"), body.get("format")
    if "tools" in body:
        mode = "tool"
    elif isinstance(response_format, dict) and response_format.get("type"):
        mode = str(response_format["type"])
    elif isinstance(output, dict):
        mode = "schema"
    else:
        mode = str(output or "text")
    return (method, path, str(last), mode)


class CassettePool:
    """Every exchange of a set of cassettes, each played at most once."""

    def __init__(self, cassettes: Sequence[tuple[Path, Cassette]]):
        if not cassettes:
            raise CassetteError("no cassettes to replay")
        providers = {c.provider for _, c in cassettes}
        if len(providers) > 1:
            mixed = ", ".join(sorted(providers))
            raise CassetteError(f"the cassettes mix providers ({mixed}); replay one provider's at a time")
        self.provider = providers.pop()
        self.cassettes = list(cassettes)
        self.base_url = self.cassettes[0][1].base_url
        self.model = self.cassettes[0][1].model
        self._entries: list[tuple[Path, int, Interaction, tuple[str, ...]]] = [
            (path, i, it, _key(it.request.method, it.request.url, it.request.body))
            for path, cassette in self.cassettes
            for i, it in enumerate(cassette.interactions)
        ]
        self._played: set[tuple[Path, int]] = set()

    @classmethod
    def load(cls, path: Path) -> CassettePool:
        return cls(load_cassettes(path))

    def play(self, method: str, url: str, body: Any) -> Interaction:
        key = _key(method, url, body)
        for path, index, interaction, entry_key in self._entries:
            if entry_key == key and (path, index) not in self._played:
                self._played.add((path, index))
                return interaction
        asked = key[2] if len(key) > 2 else ""
        raise CassetteError(
            f"no recorded answer in {self._where()} for {method} {key[1]} asking {_excerpt(asked)}; "
            "the conversation differs from the recording: record it again with --record DIR"
        )

    def unplayed(self) -> list[str]:
        return [
            f"{path.name} #{index + 1}: {_excerpt(entry_key[2] if len(entry_key) > 2 else '')}"
            for path, index, _, entry_key in self._entries
            if (path, index) not in self._played
        ]

    def _where(self) -> str:
        names = [p.name for p, _ in self.cassettes]
        return names[0] if len(names) == 1 else f"{len(names)} cassettes ({names[0]}, ...)"


def _excerpt(text: str, limit: int = 80) -> str:
    text = " ".join(text.split())
    return repr(text if len(text) <= limit else text[:limit] + "...")


class ReplayTransport(httpx.AsyncBaseTransport):
    def __init__(self, pool: CassettePool):
        self.pool = pool

    async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
        content = await request.aread()
        try:
            body = json.loads(content) if content else None
        except ValueError:
            body = content.decode("utf-8", errors="replace")
        recorded = self.pool.play(request.method, str(request.url), body).response
        payload = recorded.body if isinstance(recorded.body, str) else json.dumps(recorded.body)
        return httpx.Response(recorded.status_code, headers=recorded.headers, content=payload.encode())


class ReplayModel:
    """Replays cassettes of either provider through that provider's adapter."""

    name = "replay"
    deterministic = False  # it answers what the recorded model answered, repair rounds included

    def __init__(self, pool: CassettePool, *, max_retries: int = 2, max_tokens: int = 2048, temperature: float = 0.0,
                 seed: int | None = 0):
        self.pool = pool
        # No backoff: a recorded 429 or 500 is replayed at once. The retries themselves still happen,
        # so replay with the max_retries of the recording (the default, 2, unless you changed it).
        provider = HTTPProvider(pool.base_url, transport=ReplayTransport(pool), max_retries=max_retries, backoff_s=0.0,
                                label=f"{pool.provider} (replayed)")
        adapter: type[HTTPChatModel]
        if pool.provider == "local":
            from .local import LocalChat

            adapter = LocalChat
        else:
            adapter = OpenAIChatModel if pool.provider == "openai" else OllamaChatModel
        self.inner = adapter(pool.model, provider, max_tokens=max_tokens, temperature=temperature, seed=seed,
                             name=pool.provider)

    @property
    def model(self) -> str:
        return self.pool.model

    def unplayed(self) -> list[str]:
        return self.pool.unplayed()

    async def aclose(self) -> None:
        await self.inner.aclose()

    async def complete(self, messages: Sequence[Message], *, response_schema: dict[str, Any] | None = None) -> Completion:
        return await self.inner.complete(messages, response_schema=response_schema)
