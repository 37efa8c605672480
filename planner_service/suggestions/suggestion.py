"""One suggestion: a change to the mission that Tessera has planned (with the mission text that
says it), or something the world lacks (a fact for the operator: no mission)."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from planner_service.domain.spec import MissionSpec

__all__ = ["Suggestion", "SuggestionKind"]

SuggestionKind = Literal[
    # relaxations of the mission
    "size",
    "place",
    "colour",
    "limit",
    "deadline",
    "separation",
    "team",
    "rule",
    # additions to the world
    "blocks",
    "agent",
    "grid",
]


class Suggestion(BaseModel):
    """`change` says what it changes, in words; `mission` is a text that plans as it stands (None
    for an addition to the world). The rest is for taking it: `spec` is what `mission` reads as (the
    offline grammar's reading, planned before it was offered), `blocks` and `makespan_s` what that
    plan came to, so that "the smaller one" can be told apart. `to_json` is the contract's object."""

    model_config = ConfigDict(extra="forbid")

    change: str
    mission: str | None = None
    kind: SuggestionKind
    spec: MissionSpec | None = None
    blocks: int | None = Field(None, ge=0, description="the blocks the suggested plan places")
    makespan_s: float | None = Field(None, ge=0, description="the suggested plan's makespan")

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"change": self.change}
        if self.mission is not None:
            out["mission"] = self.mission
        return out
