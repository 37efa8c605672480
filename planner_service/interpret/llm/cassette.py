"""Cassettes: request/response pairs of a network adapter, saved as JSON in the provider's wire format.

`--record DIR` writes one cassette per run; the `replay` adapter serves them with no network.
Auth headers are scrubbed before anything is stored, and so is the API key wherever it appears.
`origin` says where the answers came from: "recorded" from a real server, or "hand-made", a
fixture written (or recorded from a loopback fake) in the provider's wire format by hand.
"""

from __future__ import annotations

import hashlib
import json
import re
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from planner_service.errors import CassetteError

__all__ = [
    "FORMAT",
    "Cassette",
    "Interaction",
    "RecordedRequest",
    "RecordedResponse",
    "cassette_name",
    "load_cassettes",
    "scrub_body",
    "scrub_headers",
    "scrub_text",
]

FORMAT = "tessera-cassette/1"
SCRUBBED = "<scrubbed>"
_SECRET_HEADERS = {"authorization", "proxy-authorization", "api-key", "x-api-key", "cookie", "set-cookie",
                   "openai-organization", "openai-project"}
# Transport details that would only confuse a replayed response.
_DROPPED_RESPONSE_HEADERS = {"content-length", "content-encoding", "transfer-encoding", "connection", "date"}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RecordedRequest(_Model):
    method: str
    url: str
    headers: dict[str, str] = {}
    body: Any = None


class RecordedResponse(_Model):
    status_code: int
    headers: dict[str, str] = {}
    body: Any = None


class Interaction(_Model):
    request: RecordedRequest
    response: RecordedResponse
    duration_s: float = Field(0.0, ge=0, description="how long the server took, as recorded")


class Cassette(_Model):
    format: Literal["tessera-cassette/1"] = FORMAT
    # "local": the local adapter's llama.cpp server, in the OpenAI wire format with its own output form.
    provider: Literal["openai", "ollama", "local"]
    origin: Literal["recorded", "hand-made"] = "recorded"
    note: str = ""
    base_url: str
    model: str
    recorded_at: str = Field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))
    prompt_version: str = ""
    mission: str = ""
    interactions: list[Interaction] = []

    def save(self, path: Path) -> Path:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(self.model_dump(mode="json"), indent=2, ensure_ascii=False) + "\n")
        except OSError as exc:
            raise CassetteError(f"cannot write cassette {path}: {exc.strerror or exc}") from None
        return path

    @classmethod
    def load(cls, path: Path) -> Cassette:
        try:
            return cls.model_validate_json(path.read_text())
        except OSError as exc:
            raise CassetteError(f"cannot read cassette {path}: {exc.strerror or exc}") from None
        except ValidationError as exc:
            problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'cassette'}: {e['msg']}" for e in exc.errors()[:3])
            raise CassetteError(f"{path} is not a Tessera cassette: {problems}") from None


def scrub_headers(headers: dict[str, str], secret: str | None = None) -> dict[str, str]:
    out = {}
    for name, value in headers.items():
        if name.lower() in _SECRET_HEADERS:
            out[name.lower()] = SCRUBBED
        elif name.lower() not in _DROPPED_RESPONSE_HEADERS:
            out[name.lower()] = scrub_text(value, secret)
    return out


def scrub_text(text: str, secret: str | None) -> str:
    return text.replace(secret, SCRUBBED) if secret else text


def scrub_body(body: Any, secret: str | None) -> Any:
    if not secret:
        return body
    return json.loads(json.dumps(body).replace(json.dumps(secret)[1:-1], SCRUBBED))


def cassette_name(text: str, suffix: str = "") -> str:
    """A file name from a mission: readable, stable, and distinct for distinct missions and worlds."""
    slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")[:48] or "mission"
    digest = hashlib.sha256((text + "\0" + suffix).encode()).hexdigest()[:8]
    return f"{slug}-{digest}.json"


def load_cassettes(path: Path) -> list[tuple[Path, Cassette]]:
    """One cassette file, or every *.json cassette in a folder, in name order."""
    if path.is_dir():
        files = sorted(path.glob("*.json"))
        if not files:
            raise CassetteError(f"no cassettes (*.json) in {path}")
    elif path.is_file():
        files = [path]
    else:
        raise CassetteError(f"no cassette file or folder at {path}; record one with --record DIR")
    return [(f, Cassette.load(f)) for f in files]
