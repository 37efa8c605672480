"""The chat: one message in, a reply in plain words out, with the structured plan attached.

Shared by `POST /v1/chat` (conversations kept server-side) and the OpenAI-compatible
`/v1/chat/completions` (the conversation is the message history each request carries).
"""

from __future__ import annotations

import asyncio
import secrets
from dataclasses import dataclass
from typing import Any

from planner_service.domain.spec import MissionSpec
from planner_service.domain.status import MissionStatus
from planner_service.errors import AdapterError, MissionError
from planner_service.render import describe_plan

from .cpu_tasks import Reading, read_message
from .missions import FollowUpRepair, MissionManager, MissionStateError
from .offload import Offload
from .store import Store

__all__ = ["ChatReply", "ChatService", "new_conversation_id"]

NO_MISSION = "There is no mission in this conversation yet; tell me what to build, for example 'Build the letter L'."


def new_conversation_id() -> str:
    """128 random bits: without an API token the id is the conversation's key (routes/chat.py)."""
    return "c-" + secrets.token_hex(16)


@dataclass
class ChatReply:
    conversation_id: str
    reply: str
    mission_id: str | None = None
    plan: dict[str, Any] | None = None
    error: dict[str, Any] | None = None
    status: MissionStatus | None = None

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


class ChatService:
    """One turn of a conversation. Everything that blocks (SQLite, the mission manager) runs in a
    thread, and reading the message (the grammar) in a worker process within `read_budget_s`."""

    def __init__(self, manager: MissionManager, store: Store, offload: Offload, *, adapter: str = "offline",
                 read_budget_s: float = 2.0):
        self.manager, self.store, self.offload, self.adapter = manager, store, offload, adapter
        self.read_budget_s = read_budget_s

    async def handle(self, message: str, conversation_id: str | None = None, *, owner: str | None = None) -> ChatReply:
        """One turn; a new conversation belongs to `owner` (the caller, deps.caller_of)."""
        conversation = conversation_id or new_conversation_id()
        await asyncio.to_thread(self._note, conversation, "user", message, None, owner)
        reply = await self._answer(conversation, message)
        await asyncio.to_thread(self._note, conversation, "assistant", reply.reply, reply.mission_id, owner)
        return reply

    def _note(self, conversation: str, role: str, text: str, mission_id: str | None, owner: str | None) -> None:
        self.store.ensure_conversation(conversation, owner)
        self.store.add_message(conversation, role, text, mission_id)

    async def _answer(self, conversation: str, message: str) -> ChatReply:
        current = await asyncio.to_thread(self.store.current_mission, conversation)
        row = await asyncio.to_thread(self.store.mission, current) if current else None
        try:
            reading: Reading = await self.offload.run(
                self.read_budget_s, "reading the message", read_message, message,
                MissionSpec.model_validate(row.spec) if row and row.spec else None, _size(row.plan) if row else None,
                self.adapter == "offline")
            if reading.intent != "mission":
                if current is None:
                    return ChatReply(conversation, NO_MISSION)
                return await asyncio.to_thread(self._command, conversation, reading.intent, current)
            if row is None or reading.new_mission:
                mission_id, result, note, plan_json = await self.manager.plan(
                    message, conversation_id=conversation, reading=reading)
            else:  # a follow-up: the offline grammar merged it; a language model reads it all again
                replace = current if row.status in (MissionStatus.PLANNED, MissionStatus.EXECUTING) else None
                mission_id, result, note, plan_json = await self.manager.plan(
                    f"{row.text}. {message}", conversation_id=conversation, reading=reading, replace=replace,
                    follow_up=message)
        except (MissionError, AdapterError) as exc:  # the mission's problem, or the LLM server's: said in words
            kept = f" The current mission ({current}) is unchanged." if current else ""
            text = exc.message if exc.message.endswith((".", "?", "!")) else exc.message + "."
            return ChatReply(conversation, text + kept, current, error=exc.to_json()["error"])
        await asyncio.to_thread(self.store.set_current_mission, conversation, mission_id)
        if isinstance(note, FollowUpRepair):
            return ChatReply(conversation, f"Mission {mission_id} is under way. {repair_words(note)} "
                             f"Follow it at /v1/missions/{mission_id}/events.", mission_id, status="executing")
        text = f"{describe_plan(result)} I understood: {'; '.join(result.interpretation.spec.understood())}."
        if note.startswith("no agent"):
            text += f" Note: {note}."
        text += " Say 'go' to build it."
        return ChatReply(conversation, text, mission_id, plan=plan_json, status=MissionStatus.PLANNED)

    def _command(self, conversation: str, intent: str, mission_id: str) -> ChatReply:
        try:
            if intent == "execute":
                state = self.manager.execute(mission_id)
                view = self.manager.view(mission_id)
                text = (f"Building mission {mission_id} ({state}): {_work(view['progress'], done=False)}. "
                        f"Follow it at /v1/missions/{mission_id}/events, or ask 'status'.")
            elif intent == "cancel":
                text = f"Mission {mission_id}: {self.manager.cancel(mission_id)}."
            else:
                text = self.status_text(mission_id)
        except MissionStateError as exc:
            return ChatReply(conversation, str(exc), mission_id, error={"kind": "conflict", "message": str(exc)})
        return ChatReply(conversation, text, mission_id, status=self.manager.view(mission_id)["status"])

    def status_text(self, mission_id: str) -> str:
        view = self.manager.view(mission_id)
        p = view["progress"]
        agents = ", ".join(f"{a} {v['done']}/{v['total']} tasks" for a, v in sorted(p["agents"].items()))
        text = f"Mission {mission_id} is {view['status']}: {_work(p, done=True)} ({agents})."
        if view["message"]:
            text += f" {view['message']}"
        return text


def repair_words(repair: FollowUpRepair) -> str:
    """What a follow-up to a running mission changed, and why: the repair's own detail."""
    answer = repair.answer
    if answer is None:
        return f"Re-planning what is left after {repair.said}; the repair is still being computed."
    if isinstance(answer, str):
        return f"After {repair.said}, nothing was re-planned: {answer}."
    return f"{answer.detail[0].upper()}{answer.detail[1:]}."


def _work(progress: dict, *, done: bool) -> str:
    """The blocks to place and the blocks to clear, apart: "3 of 9 blocks placed, 1 of 5 cleared"
    (done), "9 blocks to place and 5 to clear" (not yet)."""
    places, clears = progress["places"], progress["clears"]
    plural = "" if places["total"] == 1 else "s"
    if not done:
        text = f"{places['total']} block{plural} to place"
        return text + (f" and {clears['total']} to clear first" if clears["total"] else "")
    text = f"{places['done']} of {places['total']} block{plural} placed"
    return text + (f", {clears['done']} of {clears['total']} cleared" if clears["total"] else "")


def _size(plan: dict | None) -> tuple[str, int] | None:
    target = (plan or {}).get("target") or {}
    return (target["font"], target["scale"]) if target.get("font") else None
