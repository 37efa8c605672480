"""The chat's answers to a person's statements about themselves (interpret/preferences.py): who is
speaking, a preference said (kept, with its scope said back, and the conversation's mission planned
again with it when one is planned or under way), a withdrawal (the same, without), and the list.

"I" is the person the conversation speaks for (service/preferences.py: `person_of`); with several
people in the world and none named, the answer asks who is speaking and keeps nothing."""

from __future__ import annotations

import asyncio
from typing import TYPE_CHECKING

from planner_service.domain.preferences import Preference
from planner_service.domain.spec import MissionSpec
from planner_service.domain.status import MissionStatus
from planner_service.errors import AdapterError, MissionError
from planner_service.interpret.preferences import Identify, Said, Show, Statement, Withdraw

from .chat_reply import ChatReply
from .cpu_tasks import Reading
from .preferences import add, of_person, person_of, preference, withdraw, without
from .store import MissionRow

if TYPE_CHECKING:
    from .chat import ChatService

__all__ = ["PreferenceDesk"]

WITHDRAW_HINT = "say 'forget my preferences'"


def _listed(preferences: list[Preference]) -> str:
    return "; ".join(f"{p.means()} ({p.scope_words()}, #{p.id})" for p in preferences)


class PreferenceDesk:
    def __init__(self, chat: ChatService):
        self.chat = chat

    async def answer(self, conversation: str, message: str, statement: Statement) -> ChatReply:

        store, world = self.chat.store, self.chat.manager.world
        if isinstance(statement, Identify):
            await asyncio.to_thread(store.set_conversation_agent, conversation, statement.agent_id)
            mine = await asyncio.to_thread(of_person, store, statement.agent_id)
            held = f" Your preferences: {_listed(mine)}." if mine else " You have no preferences kept."
            return ChatReply(
                conversation,
                f"Noted: you are {statement.agent_id} in this conversation, and what you say you prefer is kept as {statement.agent_id}'s.{held}",
            )
        if statement.speaker is not None:
            await asyncio.to_thread(store.set_conversation_agent, conversation, statement.speaker)
        bound = statement.speaker or await asyncio.to_thread(store.conversation_agent, conversation)
        agent = person_of(world, bound)
        if agent is None:
            people = [a.id for a in world.agents if a.kind == "human"]
            if not people:
                return ChatReply(conversation, "This world has no people, so there is no one whose preference to keep.")
            return ChatReply(
                conversation,
                f"Who is speaking? This world has {len(people)} people ({', '.join(people)}): "
                f"say 'I'm {people[0]}' once, or send agent_id with the message, then say it again.",
            )
        if isinstance(statement, Show):
            mine = await asyncio.to_thread(of_person, store, agent)
            return ChatReply(conversation, f"{agent}'s preferences: {_listed(mine)}." if mine else f"{agent} has no preferences kept.")
        current = await asyncio.to_thread(store.current_mission, conversation)
        row = await asyncio.to_thread(store.mission, current) if current else None
        live = row if row is not None and row.spec and row.status in (MissionStatus.PLANNED, MissionStatus.EXECUTING) else None
        spec = MissionSpec.model_validate(live.spec) if live is not None and live.spec else None
        context = spec.goal.text if spec is not None and spec.goal is not None and spec.goal.type == "glyph" else None
        try:
            if isinstance(statement, Withdraw):
                return await self._withdraw(conversation, message, statement, agent, live, spec, context)
            assert isinstance(statement, Said)
            return await self._said(conversation, message, statement, agent, live, spec)
        except (MissionError, AdapterError) as exc:
            # its suggestions left pending like any refusal's: a "yes" re-plans the mission with one
            return self.chat.refusal(conversation, exc, current, said=message, follow_up_of=live.id if live is not None else None)

    async def _said(self, conversation: str, message: str, said: Said, agent: str, live: MissionRow | None, spec: MissionSpec | None) -> ChatReply:

        store = self.chat.store
        rule, effort, scope = preference(said, agent, spec, live.plan if live is not None else None)
        kept = await asyncio.to_thread(
            add,
            store,
            agent,
            said,
            message.strip(),
            rule,
            effort,
            scope,
            mission_id=live.id if live is not None else None,
            conversation_id=conversation,
        )
        if scope == "standing":
            held = f"until you withdraw it ({WITHDRAW_HINT})"
        else:
            held = f"for this mission ({live.id})" if live is not None else "for the next mission"
        words = f"Noted as {agent}'s preference: {kept.means()}, {held}."
        if live is None or spec is None:
            return ChatReply(conversation, f"{words} It applies to the next mission planned.")
        reading = Reading("mission", False, spec.model_dump_json(exclude_none=True), deterministic=True)
        try:
            return await self.chat.plan_with_preferences(
                conversation, f"{live.text}. {message}", reading, live, message, winning=frozenset({kept.id}), first=f"{words} "
            )
        except (MissionError, AdapterError) as exc:
            reply = self.chat.refusal(conversation, exc, live.id, said=message, follow_up_of=live.id)
            reply.reply = f"{words} It applies from the next mission: {reply.reply}"
            return reply

    async def _withdraw(
        self, conversation: str, message: str, what: Withdraw, agent: str, live: MissionRow | None, spec: MissionSpec | None, context: str | None
    ) -> ChatReply:

        gone = await asyncio.to_thread(withdraw, self.chat.store, agent, what, context=context)
        if not gone:
            mine = await asyncio.to_thread(of_person, self.chat.store, agent)
            return ChatReply(conversation, f"{agent} has no such preference to withdraw" + (f" (kept: {_listed(mine)})." if mine else "."))
        words = f"Withdrawn, {agent}'s preference{'s' if len(gone) != 1 else ''}: " + "; ".join(f"{p.means()} (#{p.id})" for p in gone) + "."
        if live is None or spec is None:
            return ChatReply(conversation, f"{words} The missions planned from now on do without it.")
        bare = without(spec, gone)
        if bare == spec:  # nothing of it was in this mission
            return ChatReply(
                conversation, f"{words} The current mission ({live.id}) had none of it; the missions planned from now on do without it.", live.id
            )
        reading = Reading("mission", False, bare.model_dump_json(exclude_none=True), deterministic=True)
        return await self.chat.plan_with_preferences(conversation, f"{live.text}. {message}", reading, live, message, first=f"{words} ")
