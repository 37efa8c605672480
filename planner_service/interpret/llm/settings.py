"""Settings of the network adapters, from TESSERA_LLM_* environment variables (and CLI flags).

The API key is a SecretStr: it prints as '**********', never goes into a plan, a log or a
cassette, and is only read from the environment (a flag would leave it in shell history).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["ADAPTERS", "DEFAULT_BASE_URLS", "LLMSettings"]

ADAPTERS = ("offline", "openai", "ollama", "replay", "local")

# Used when no base URL is given. Everything else (vLLM, llama.cpp, LM Studio, Ollama's /v1) is
# the same `openai` adapter with its own base URL.
DEFAULT_BASE_URLS = {
    "openai": "https://api.openai.com/v1",
    "ollama": "http://127.0.0.1:11434",
}


class LLMSettings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="TESSERA_LLM_", extra="forbid")

    base_url: str | None = Field(None, description="server base URL; None: the adapter's default")
    model: str | None = Field(None, description="model name as the server knows it")
    api_key: SecretStr | None = Field(None, description="sent as 'Authorization: Bearer'; env only")
    timeout_s: float = Field(60.0, gt=0, description="per request: the longest wait for the answer")
    connect_timeout_s: float = Field(5.0, gt=0, description="per request: the longest wait to connect")
    max_retries: int = Field(2, ge=0, le=5, description="retries after a 429, a 5xx, a timeout or a refused connection")
    backoff_s: float = Field(0.5, ge=0, le=30, description="first retry delay; doubles each retry")
    max_backoff_s: float = Field(8.0, ge=0, le=120, description="cap on one retry delay, also on Retry-After")
    max_tokens: int = Field(2048, ge=16, description="longest answer, in tokens")
    temperature: float = Field(0.0, ge=0, le=2)
    seed: int | None = Field(0, description="sampling seed where the server supports one")
    max_repairs: int = Field(3, ge=0, le=10, description="repair rounds after an unusable answer")
    record_dir: Path | None = Field(None, description="save request/response cassettes here")
    cassettes: Path | None = Field(None, description="the replay adapter's cassette file or folder")
    # The local adapter (the `local-llm` extra: the shipped SmolLM2 on a llama.cpp server on loopback).
    context_tokens: int = Field(2048, ge=512, le=8192, description="the local adapter's context window (its server's "
                                "n_ctx; SmolLM2 was trained to 8192): prompt and answer must fit in it")
    local_max_tokens: int = Field(384, ge=16, description="the local adapter's longest answer, in tokens (always sent)")
    local_threads: int | None = Field(None, ge=1, description="the local server's CPU threads (default: the cores, at most 4)")
    local_start_timeout_s: float = Field(120.0, gt=0, description="the longest wait for the local server to load its model")
