"""The chat: one message in, a reply in plain words out, with the structured plan attached.

Shared by `POST /v1/chat` (conversations kept server-side) and the OpenAI-compatible
`/v1/chat/completions` (the conversation is the message history each request carries).
"""

from __future__ import annotations

import asyncio
import dataclasses
import secrets
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from planner_service.domain.spec import MissionSpec
from planner_service.domain.status import MissionStatus
from planner_service.errors import AdapterError, MissionError
from planner_service.interpret.preferences import recognise
from planner_service.render import describe_plan

from .cpu_tasks import Reading, read_message
from .missions import FollowUpRepair, MissionManager, MissionStateError
from .offload import Offload
from .preference_desk import PreferenceDesk
from .preferences import Applied, apply, holding, preferences_words
from .store import MissionRow, Store

if TYPE_CHECKING:
    from planner_service.pipeline import PlanResult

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


class _Adjust:
    """A spec with the preferences put in (service/preferences.py), and what the last one applied."""

    def __init__(self, held: list, winning: frozenset[int]):
        self.held, self.winning = held, winning
        self.last = Applied(MissionSpec(clarification="nothing read yet"))

    def __call__(self, what):
        if isinstance(what, Reading):  # the offline grammar's answer, made already: adjusted here
            if what.answer is None:
                return what
            return dataclasses.replace(what, answer=self(MissionSpec.model_validate_json(what.answer)).model_dump_json(
                exclude_none=True))
        self.last = apply(what, self.held, winning=self.winning)
        return self.last.spec


class ChatService:
    """One turn of a conversation. Everything that blocks (SQLite, the mission manager) runs in a
    thread, and reading the message (the grammar) in a worker process within `read_budget_s`."""

    def __init__(self, manager: MissionManager, store: Store, offload: Offload, *, adapter: str = "offline",
                 read_budget_s: float = 2.0):
        self.manager, self.store, self.offload, self.adapter = manager, store, offload, adapter
        self.read_budget_s = read_budget_s
        self.preferences = PreferenceDesk(self)

    async def handle(self, message: str, conversation_id: str | None = None, *, owner: str | None = None,
                     agent_id: str | None = None) -> ChatReply:
        """One turn; a new conversation belongs to `owner` (the caller, deps.caller_of). `agent_id`: the
        person speaking, whom the conversation then speaks for (their preferences: service/preferences.py)."""
        conversation = conversation_id or new_conversation_id()
        await asyncio.to_thread(self._note, conversation, "user", message, None, owner)
        reply = await self._answer(conversation, message, agent_id)
        await asyncio.to_thread(self._note, conversation, "assistant", reply.reply, reply.mission_id, owner)
        return reply

    def _note(self, conversation: str, role: str, text: str, mission_id: str | None, owner: str | None) -> None:
        self.store.ensure_conversation(conversation, owner)
        self.store.add_message(conversation, role, text, mission_id)

    async def _answer(self, conversation: str, message: str, agent_id: str | None = None) -> ChatReply:
        people = frozenset(a.id for a in self.manager.world.agents if a.kind == "human")
        if agent_id is not None:
            if agent_id not in people:
                text = f"{agent_id} is not a person of the world (its people: {', '.join(sorted(people)) or 'none'})."
                return ChatReply(conversation, text, error={"kind": "invalid_mission", "message": text})
            await asyncio.to_thread(self.store.set_conversation_agent, conversation, agent_id)
        statement = recognise(message, people)
        if statement is not None:  # a person's preference, its withdrawal, or who is speaking
            return await self.preferences.answer(conversation, message, statement)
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
                return await self.plan_with_preferences(conversation, message, reading, None, message)
            # a follow-up: the offline grammar merged it; a language model reads it all again
            return await self.plan_with_preferences(conversation, f"{row.text}. {message}", reading, row, message)
        except (MissionError, AdapterError) as exc:  # the mission's problem, or the LLM server's: said in words
            return self.refusal(conversation, exc, current)

    def refusal(self, conversation: str, exc: MissionError | AdapterError, current: str | None) -> ChatReply:
        kept = f" The current mission ({current}) is unchanged." if current else ""
        text = exc.message if exc.message.endswith((".", "?", "!")) else exc.message + "."
        return ChatReply(conversation, text + kept, current, error=exc.to_json()["error"])

    async def plan_with_preferences(self, conversation: str, text: str, reading: Reading, row: MissionRow | None,
                                    said: str, *, winning: frozenset[int] = frozenset(), first: str = "") -> ChatReply:
        """Plan a new mission (`row` None) or the conversation's mission again, with the preferences
        of the world's people that hold for it; if they make it impossible, without them, saying why.
        `winning`: preferences said just now, which replace what the mission said against them;
        `first`: words the reply starts with. Raises MissionError, AdapterError."""
        world = self.manager.world
        held = await asyncio.to_thread(holding, self.store, world, row.id if row else None)
        adjust = _Adjust(held, winning)
        try:
            planned = await self._plan(text, conversation, adjust(reading), row, said, adjust)
        except MissionError as exc:
            if not adjust.last.applied:
                raise
            bare = _Adjust([], frozenset())
            planned = await self._plan(text, conversation, bare(reading), row, said, bare)
            people = sorted({p.agent_id for p in adjust.last.applied})
            first += (f"{' and '.join(people)}'s preferences could not be applied to this mission, so it was planned "
                      f"without them: {exc.message.rstrip('.')}. ")
            adjust = bare
        mission_id, result, note, plan_json = planned
        await asyncio.to_thread(self._after_plan, conversation, mission_id, adjust.last)
        if isinstance(note, FollowUpRepair):
            return ChatReply(conversation, f"{first}Mission {mission_id} is under way. {repair_words(note)}"
                             f"{preferences_words(adjust.last)} Follow it at /v1/missions/{mission_id}/events.",
                             mission_id, status="executing")
        text = f"{first}{describe_plan(result)} I understood: {'; '.join(result.interpretation.spec.understood())}."
        text += preferences_words(adjust.last)
        if note.startswith("no agent"):
            text += f" Note: {note}."
        text += " Say 'go' to build it."
        return ChatReply(conversation, text, mission_id, plan=plan_json, status=MissionStatus.PLANNED)

    async def _plan(self, text: str, conversation: str, reading: Reading, row: MissionRow | None, said: str,
                    adjust: _Adjust) -> tuple[str, PlanResult, str | FollowUpRepair, dict]:
        if row is None:
            return await self.manager.plan(text, conversation_id=conversation, reading=reading, adjust=adjust)
        replace = row.id if row.status in (MissionStatus.PLANNED, MissionStatus.EXECUTING) else None
        return await self.manager.plan(text, conversation_id=conversation, reading=reading, replace=replace,
                                       follow_up=said, adjust=adjust)

    def _after_plan(self, conversation: str, mission_id: str, applied: Applied) -> None:
        self.store.set_current_mission(conversation, mission_id)
        # Preferences for 'the next mission' hold for this one now, and lapse when it ends.
        self.store.bind_preferences([p.id for p in applied.applied if p.scope == "mission" and p.mission_id is None],
                                    mission_id)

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
