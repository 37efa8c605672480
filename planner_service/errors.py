"""Exceptions of planner_service.

TesseraError
 +-- WorldError             a world file or world size that cannot be used
 +-- CorpusError            a mission corpus (tessera eval) that cannot be read
 +-- MissionError           a mission that cannot be planned; `kind` is the contract's error kind
      +-- NotUnderstood       kind "not_understood": words the interpreter cannot read
      +-- InvalidMission      kind "invalid": understood, but wrong for this world
      +-- InfeasibleMission   kind "infeasible": valid rules that cannot all hold together
      +-- ClarificationNeeded kind "clarification": too vague; `message` is the question back
      +-- PlanningTimeout     kind "timeout": no schedule found within the time limit
 +-- GlyphError             (glyphs.py) a text the fonts cannot draw, or a bad scale
 +-- AnswerError            (llm/answers.py) an LLM answer that holds no usable JSON
 +-- DemoError              (demo.py) the demo could not start (router port taken, say)
 +-- AdapterError           an LLM adapter failed to answer; kind "adapter"; `status_code`, `body`
      +-- AdapterConfigError     settings that cannot work (no model name, bad URL, --record offline)
      +-- AdapterConnectionError the server could not be reached (after the retries)
      +-- AdapterTimeout         no answer within the timeout (after the retries)
      +-- AdapterHTTPError       the server answered with an error status
      |    +-- AuthenticationFailed  401 / 403: the API key was refused
      |    +-- RateLimited           429, still after the retries
      |    +-- ServerError           5xx, still after the retries
      |    +-- RequestRejected       any other 4xx: a request this server or model does not take
      +-- AdapterProtocolError   a 2xx answer that is not in the provider's wire format
      +-- CassetteError          record/replay: no recorded answer, an unreadable or unplayed cassette

Adapter errors never carry the API key: messages and bodies are scrubbed of it.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "AdapterConfigError",
    "AdapterConnectionError",
    "AdapterError",
    "AdapterHTTPError",
    "AdapterProtocolError",
    "AdapterTimeout",
    "AuthenticationFailed",
    "CassetteError",
    "RateLimited",
    "RequestRejected",
    "ServerError",
    "ClarificationNeeded",
    "CorpusError",
    "InfeasibleMission",
    "InvalidMission",
    "MissionError",
    "NotUnderstood",
    "PlanningTimeout",
    "TesseraError",
    "WorldError",
]


class TesseraError(Exception):
    """Root of every error Tessera raises on purpose."""


class WorldError(TesseraError):
    pass


class CorpusError(TesseraError):
    pass


class AdapterError(TesseraError):
    """The LLM adapter could not get a usable answer from its server (or cassette)."""

    kind = "adapter"

    def __init__(self, message: str, *, status_code: int | None = None, body: str | None = None):
        super().__init__(message)
        self.message = message
        self.status_code = status_code
        self.body = body

    def to_json(self) -> dict[str, Any]:
        error: dict[str, Any] = {"kind": self.kind, "message": self.message}
        if self.status_code is not None:
            error["status_code"] = self.status_code
        return {"error": error}


class AdapterConfigError(AdapterError):
    pass


class AdapterConnectionError(AdapterError):
    pass


class AdapterTimeout(AdapterError):
    pass


class AdapterHTTPError(AdapterError):
    pass


class AuthenticationFailed(AdapterHTTPError):
    pass


class RateLimited(AdapterHTTPError):
    pass


class ServerError(AdapterHTTPError):
    pass


class RequestRejected(AdapterHTTPError):
    pass


class AdapterProtocolError(AdapterError):
    pass


class CassetteError(AdapterError):
    pass


class MissionError(TesseraError):
    """`spec`: the MissionSpec the mission was read as, when it failed after it was read (grounding
    or scheduling found it impossible in this world); None when it failed before. `suggestions`:
    what would make it possible (planner_service/suggestions), best first, each with `to_json()`;
    set by the pipeline on the refusals that say the mission cannot be done in this world."""

    kind = "invalid"

    def __init__(self, message: str, **details: Any):
        super().__init__(message)
        self.message = message
        self.details = details
        self.spec: Any = None
        self.suggestions: list[Any] = []

    def to_json(self) -> dict[str, Any]:
        error = {"kind": self.kind, "message": self.message, **self.details}
        if self.suggestions:
            error["suggestions"] = [s.to_json() for s in self.suggestions]
        return {"error": error}


class NotUnderstood(MissionError):
    kind = "not_understood"


class InvalidMission(MissionError):
    kind = "invalid"


class InfeasibleMission(MissionError):
    kind = "infeasible"


class ClarificationNeeded(MissionError):
    kind = "clarification"


class PlanningTimeout(MissionError):
    kind = "timeout"
