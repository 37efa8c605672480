"""Settings of the network adapters, from TESSERA_LLM_* environment variables (and CLI flags).

The API key is a SecretStr: it prints as '**********', never goes into a plan, a log or a
cassette, and is only read from the environment (a flag would leave it in shell history).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field, SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict

__all__ = ["ADAPTERS", "DEFAULT_BASE_URLS", "LLMSettings"]

ADAPTERS = ("offline", "openai", "ollama", "replay")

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
