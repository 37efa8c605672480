"""LLM adapters behind one Protocol. `offline` is the default and needs no network.

- `offline`: the deterministic grammar (no network);
- `openai`: any OpenAI-compatible chat-completions server (OpenAI, vLLM, llama.cpp, LM Studio, Ollama's /v1);
- `ollama`: Ollama's native /api/chat;
- `replay`: recorded cassettes of either, served with no network;
- `local`: the model the `local-llm` extra ships, on a llama.cpp server this process starts on loopback.

The adapters are loaded on first use (PEP 562): reading the settings (`tessera --help` does) costs
no httpx and no grammar, and `make_model("offline")` no httpx.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner_service.errors import AdapterConfigError

from .settings import ADAPTERS, DEFAULT_BASE_URLS, LLMSettings

if TYPE_CHECKING:
    import httpx

    from .base import ChatModel

__all__ = [
    "ADAPTERS",
    "ChatModel",
    "Completion",
    "HTTPProvider",
    "LLMSettings",
    "LocalModel",
    "Message",
    "OfflineModel",
    "OllamaChatModel",
    "OpenAIChatModel",
    "aclose",
    "make_model",
]

# Each name loaded on first use, and the module of this package that defines it.
_WHERE = {
    "ChatModel": "base", "Completion": "base", "Message": "base",
    "OfflineModel": "offline",
    "OllamaChatModel": "ollama_chat",
    "OpenAIChatModel": "openai_chat",
    "HTTPProvider": "provider",
    "LocalModel": "local",
}


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    # __import__, not importlib.import_module: `python -X importtime` lists only the former.
    value = getattr(__import__(f"{__name__}.{module}", fromlist=[name]), name)
    globals()[name] = value
    return value


def make_model(
    name: str = "offline",
    settings: LLMSettings | None = None,
    *,
    http_client: httpx.AsyncClient | None = None,
    transport: httpx.AsyncBaseTransport | None = None,
) -> ChatModel:
    """The adapter called `name`, configured from `settings` (by default the TESSERA_LLM_* environment)."""
    if name not in ADAPTERS:
        raise ValueError(f"unknown adapter {name!r}; available: {', '.join(ADAPTERS)}")
    if name == "offline":
        from .offline import OfflineModel

        return OfflineModel()
    settings = settings if settings is not None else LLMSettings()
    if name == "replay":
        from .replay import CassettePool, ReplayModel

        if settings.cassettes is None:
            raise AdapterConfigError(
                "the replay adapter needs cassettes: give --cassettes PATH or set TESSERA_LLM_CASSETTES")
        return ReplayModel(CassettePool.load(settings.cassettes), max_retries=settings.max_retries,
                           max_tokens=settings.max_tokens, temperature=settings.temperature, seed=settings.seed)
    if name == "local":
        from .local import LocalModel
        from .local_server import local_server

        server = local_server(base_url=settings.base_url, context_tokens=settings.context_tokens,
                              threads=settings.local_threads, start_timeout_s=settings.local_start_timeout_s)
        return LocalModel(server, max_tokens=settings.local_max_tokens, temperature=settings.temperature,
                          seed=settings.seed, timeout_s=settings.timeout_s, transport=transport)
    if not settings.model:
        raise AdapterConfigError(f"the {name} adapter needs a model name: give --llm-model NAME or set TESSERA_LLM_MODEL")
    import httpx

    from .ollama_chat import OllamaChatModel
    from .openai_chat import OpenAIChatModel
    from .provider import HTTPProvider

    base_url = settings.base_url or DEFAULT_BASE_URLS[name]
    try:
        url = httpx.URL(base_url)
    except httpx.InvalidURL:
        url = httpx.URL()
    if url.scheme not in ("http", "https") or not url.host:
        raise AdapterConfigError(f"the base URL {base_url!r} is not an http(s) URL, e.g. http://127.0.0.1:8000/v1")
    provider = HTTPProvider(
        base_url,
        api_key=settings.api_key,
        timeout_s=settings.timeout_s,
        connect_timeout_s=settings.connect_timeout_s,
        max_retries=settings.max_retries,
        backoff_s=settings.backoff_s,
        max_backoff_s=settings.max_backoff_s,
        http_client=http_client,
        transport=transport,
        label=name,
    )
    adapter = OpenAIChatModel if name == "openai" else OllamaChatModel
    return adapter(settings.model, provider, max_tokens=settings.max_tokens, temperature=settings.temperature,
                   seed=settings.seed)


async def aclose(model: ChatModel) -> None:
    """Close the model's connections, if it holds any."""
    close = getattr(model, "aclose", None)
    if close is not None:
        await close()
