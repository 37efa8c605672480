"""What the chat answers: the reply in words, and the mission, plan or error it is about. Its own
module because both the chat (chat.py) and the preference desk (preference_desk.py) answer with it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from planner_service.domain.status import MissionStatus

from .pending import Pending


@dataclass
class ChatReply:
    conversation_id: str
    reply: str
    mission_id: str | None = None
    plan: dict[str, Any] | None = None
    error: dict[str, Any] | None = None
    status: MissionStatus | None = None
    pending: Pending | None = None  # what this answer asks and waits on (pending.py); kept, not sent

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"conversation_id": self.conversation_id, "reply": self.reply}
        if self.mission_id:
            out["mission_id"] = self.mission_id
        if self.plan is not None:
            out["plan"] = self.plan
        if self.error is not None:
            out["error"] = self.error
        if self.status is not None:
            out["status"] = self.status
        return out
