"""A person's preference as a rule that lasts: what they said in the chat ("I'd rather do the
corners"), the spec rule it stands for (a part assignment or avoidance, a limit, a separation) or
the objective's effort weight ("I'm tired": the grammar's "spare the human"), and its scope: one
mission, or until withdrawn.

A preference of scope `mission` holds for the mission it was said in, if one was planned or under
way in that conversation, else for the next mission planned; it lapses when that mission ends. One
of scope `standing` holds for every mission until the person withdraws it. Kept in the store
(service/store/, table `preferences`, schema version 5); applied to missions by service/preferences.py.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from .spec import Rule

__all__ = ["DEFAULT_SCOPE", "SOURCE_PREFIX", "TIRED_EFFORT", "Preference", "PreferenceKind", "Scope"]

PreferenceKind = Literal["part", "avoid", "fewer", "at_most", "distance", "tired"]
Scope = Literal["mission", "standing"]

# Tiredness passes; a wish about the work lasts until it is taken back.
DEFAULT_SCOPE: dict[str, Scope] = {
    "tired": "mission",
    "part": "standing",
    "avoid": "standing",
    "fewer": "standing",
    "at_most": "standing",
    "distance": "standing",
}
TIRED_EFFORT = 3.0  # the grammar's "spare the human" (looks.py): what "I'm tired" has always been read as
# A rule a preference put in a mission's spec says so in its `source`, so that a re-plan can take it out.
SOURCE_PREFIX = "preference #"


class Preference(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: int
    agent_id: str
    kind: PreferenceKind
    rule: Rule | None = Field(None, description="the spec rule it adds to a mission")
    effort: float | None = Field(None, description="tired: the objective's effort weight it asks for")
    words: str = Field(description="what the person said")
    scope: Scope
    mission_id: str | None = Field(None, description="scope mission: the mission it holds for (None: the next one)")
    conversation_id: str | None = None
    created: float

    def means(self) -> str:
        """The rule in words, as a plan's 'understood' has it."""
        if self.rule is not None:
            return self.rule.describe()
        return f"spare the human (effort weighs {self.effort:g})"

    def scope_words(self) -> str:
        if self.scope == "standing":
            return "until withdrawn"
        return f"for mission {self.mission_id}" if self.mission_id else "for the next mission"

    def source(self) -> str:
        """What a rule it put in a spec carries as its `source`."""
        return f"{SOURCE_PREFIX}{self.id} of {self.agent_id}: '{self.words}'"

    def to_json(self) -> dict[str, Any]:
        """What `GET /v1/agents/{id}` lists under `preferences` (docs/protocol.md)."""
        return {
            "id": self.id,
            "kind": self.kind,
            "means": self.means(),
            "words": self.words,
            "scope": self.scope,
            "scope_words": self.scope_words(),
            "mission_id": self.mission_id,
            "rule": self.rule.model_dump(mode="json", exclude_none=True) if self.rule is not None else None,
            "effort": self.effort,
            "created": self.created,
        }
