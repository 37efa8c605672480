"""The chat: one message in, a reply in plain words out, with the structured plan attached. A
refusal says what would make the mission possible, and a "yes" to it plans the first suggestion
(pending.py). A person's statement about themselves ("I'm h1", "I'd rather do the corners") is the
preference desk's (preference_desk.py), and every plan is made with the preferences that hold for it
(preferences.py). The pending offer is read first: one "yes" answers the last question, nothing else.

Shared by `POST /v1/chat` (conversations kept server-side) and the OpenAI-compatible
`/v1/chat/completions` (the conversation is the message history each request carries).
"""

from __future__ import annotations

import asyncio
import dataclasses
import secrets
from typing import TYPE_CHECKING

from pydantic import ValidationError

from planner_service.domain.spec import MissionSpec
from planner_service.domain.status import MissionStatus
from planner_service.errors import AdapterError, MissionError
from planner_service.interpret.choice import Choice, read_choice
from planner_service.interpret.preferences import recognise
from planner_service.render import describe_plan, suggestion_words

from .chat_reply import ChatReply
from .cpu_tasks import Reading, read_message
from .missions import FollowUpRepair, MissionManager, MissionStateError
from .offload import Offload
from .pending import Pending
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
        await asyncio.to_thread(self._note, conversation, "assistant", reply.reply, reply.mission_id, owner, reply)
        return reply

    def _note(self, conversation: str, role: str, text: str, mission_id: str | None, owner: str | None,
              answer: ChatReply | None = None) -> None:
        self.store.ensure_conversation(conversation, owner)
        self.store.add_message(conversation, role, text, mission_id)
        if answer is not None:  # every answer replaces what is pending: only the last question counts
            self.store.set_pending(conversation, answer.pending.model_dump(mode="json") if answer.pending else None)

    def _pending(self, conversation: str) -> Pending | None:
        data = self.store.pending(conversation)
        try:
            return Pending.model_validate(data) if data else None
        except ValidationError:  # kept by another version of Tessera: as good as nothing pending
            return None

    async def _answer(self, conversation: str, message: str, agent_id: str | None = None) -> ChatReply:
        people = frozenset(a.id for a in self.manager.world.agents if a.kind == "human")
        pending = await asyncio.to_thread(self._pending, conversation)
        if agent_id is not None:
            if agent_id not in people:  # the request is wrong, not the message: what was pending stays
                text = f"{agent_id} is not a person of the world (its people: {', '.join(sorted(people)) or 'none'})."
                return ChatReply(conversation, text, error={"kind": "invalid_mission", "message": text}, pending=pending)
            await asyncio.to_thread(self.store.set_conversation_agent, conversation, agent_id)
        current = await asyncio.to_thread(self.store.current_mission, conversation)
        # The answer to the last question first: a "yes" to an offer takes it and is nothing else (no
        # preference statement reads as an answer: read_choice takes only yes, no and ordinals).
        if pending is not None and pending.offers and (choice := read_choice(message, pending.offers)) is not None:
            return await self._take(conversation, current, pending, choice)
        statement = recognise(message, people)
        if statement is not None:  # a person's preference, its withdrawal, or who is speaking
            return await self.preferences.answer(conversation, message, statement)
        row = await asyncio.to_thread(self.store.mission, current) if current else None
        try:
            reading: Reading = await self.offload.run(
                self.read_budget_s, "reading the message", read_message, message,
                MissionSpec.model_validate(row.spec) if row and row.spec else None, _size(row.plan) if row else None,
                self.adapter == "offline")
        except (MissionError, AdapterError) as exc:  # a follow-up that cannot apply, said in words
            return self.refusal(conversation, exc, current, said=message, follow_up_of=current)
        if reading.intent != "mission":
            if current is None:
                return ChatReply(conversation, NO_MISSION)
            return await asyncio.to_thread(self._command, conversation, reading.intent, current)
        if row is None or reading.new_mission:
            return await self._planned(conversation, current, message, reading, None, message)
        # a follow-up: the offline grammar merged it; a language model reads it all again
        return await self._planned(conversation, current, f"{row.text}. {message}", reading, row, message,
                                   follow_up_of=current)

    async def _planned(self, conversation: str, current: str | None, text: str, reading: Reading,
                       row: MissionRow | None, said: str, *, follow_up_of: str | None = None,
                       first: str = "") -> ChatReply:
        """Plan `text` as `reading` read it (a new mission, or `row` again), with the preferences that
        hold for it, and answer with the plan, or with the refusal and what would make it possible."""
        try:
            return await self.plan_with_preferences(conversation, text, reading, row, said, first=first)
        except (MissionError, AdapterError) as exc:  # the mission's problem, or the LLM server's: said in words
            return self.refusal(conversation, exc, current, said=said, follow_up_of=follow_up_of)

    def refusal(self, conversation: str, exc: MissionError | AdapterError, current: str | None, *, said: str = "",
                follow_up_of: str | None = None) -> ChatReply:
        """The refusal in words, with its suggestions (numbered, left pending for 'yes') or its question
        back (pending too: the next answer replaces it). `said`: the words refused; `follow_up_of`: the
        mission they were a follow-up to, which a suggestion taken re-plans."""
        kept = f" The current mission ({current}) is unchanged." if current else ""
        text = exc.message if exc.message.endswith((".", "?", "!")) else exc.message + "."
        pending = None
        if isinstance(exc, MissionError):
            if words := suggestion_words(exc.suggestions):
                text += f" {words}"
            pending = Pending.after(exc, said, follow_up_of)
        return ChatReply(conversation, text + kept, current, error=exc.to_json()["error"], pending=pending)

    async def _take(self, conversation: str, current: str | None, pending: Pending, choice: Choice) -> ChatReply:
        """The answer to an offer: plan the suggestion it takes (its spec, as planned before it was
        offered, with the preferences that hold), or say which ones there are, or leave them."""
        kept = f" The current mission ({current}) is unchanged." if current else ""
        if choice.declined:
            return ChatReply(conversation, f"Nothing planned. Tell me what to build instead.{kept}", current)
        if choice.index is None:
            return ChatReply(conversation, choice.question or "", current, pending=pending)
        offer = pending.offers[choice.index]
        assert offer.spec is not None and offer.mission is not None  # Pending keeps only such offers
        reading = Reading("mission", True, offer.spec.model_dump_json(exclude_none=True), deterministic=True)
        row = None
        if pending.follow_up_of is not None:
            of = await asyncio.to_thread(self.store.mission, pending.follow_up_of)
            if of is not None and of.status in (MissionStatus.PLANNED, MissionStatus.EXECUTING):
                row = of  # re-planned as the refused follow-up would have re-planned it
        return await self._planned(conversation, current, offer.mission, reading, row, offer.mission,
                                   follow_up_of=pending.follow_up_of,
                                   first=f"Taking suggestion {choice.index + 1} ({offer.change}). ")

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
