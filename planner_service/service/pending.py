"""What a conversation's last answer asked and waits on: the one question pending, kept in the store
(`conversations.pending`).

Every answer replaces it: a refusal with suggestions leaves them pending (numbered from 1, only those
with a mission), a question back leaves the question, and any other answer leaves nothing. So one
"yes" never means two things: it answers the last question asked, or nothing. A message that answers
the pending offer (interpret/choice.py: "yes", "do the second", "the smaller one") plans that
suggestion's mission as it was planned before it was offered (its spec, the offline grammar's
reading of its text); any other message is read as it would be with nothing pending.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict

from planner_service.errors import MissionError
from planner_service.suggestions import Suggestion

__all__ = ["Pending"]


class Pending(BaseModel):
    """`offers`: the suggestions with a mission, in the order the answer numbered them; `refused`: the
    words of the mission refused; `follow_up_of`: the conversation's mission the refused message was
    a follow-up to, which a suggestion taken re-plans like that follow-up would have."""

    model_config = ConfigDict(extra="forbid")

    kind: Literal["suggestions", "question"]
    question: str = ""
    refused: str = ""
    offers: list[Suggestion] = []
    follow_up_of: str | None = None

    @classmethod
    def after(cls, error: MissionError, refused: str, follow_up_of: str | None) -> Pending | None:
        """What a refusal leaves pending: its suggestions with a mission, or its question back."""
        if error.kind == "clarification":
            return cls(kind="question", question=error.message, refused=refused)
        offers = [s for s in error.suggestions if isinstance(s, Suggestion) and s.mission is not None and s.spec]
        if not offers:
            return None
        return cls(kind="suggestions", refused=refused, offers=offers, follow_up_of=follow_up_of)
