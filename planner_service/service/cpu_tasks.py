"""The service's CPU-bound work, as plain functions of picklable data, run in worker processes by
offload.py: reading a chat message (the offline interpreter) and planning a mission."""

from __future__ import annotations

import asyncio
import re
from dataclasses import dataclass, field

from pydantic import ValidationError

import cp_models as cp
from planner_service.domain.spec import MissionSpec
from planner_service.domain.table import TableState
from planner_service.domain.world import World
from planner_service.errors import InvalidMission, MissionError, NotUnderstood
from planner_service.grounding.consult import MAX_ROUNDS
from planner_service.grounding.estimates import EstimateQuery, EstimateTable
from planner_service.interpret.conversation import classify, merge_followup
from planner_service.interpret.grammar import parse_mission
from planner_service.interpret.llm import OfflineModel
from planner_service.interpret.llm.base import ChatModel, Completion, Message
from planner_service.pipeline import PlanResult, plan_async, suggestions_for
from planner_service.suggestions import Suggestion

__all__ = ["AnsweredModel", "EstimatesNeeded", "KnownEstimates", "Reading", "plan_mission", "read_message", "replay_turns",
           "starts_a_new_mission", "suggestions_of"]

_BUILD_VERB = re.compile(r"\b(build|make|spell|draw|assemble|create|write|construct|form)\b", re.IGNORECASE)


@dataclass(frozen=True)
class Reading:
    """What a chat message is: its intent ("mission" or a command), whether it starts a new mission
    rather than editing the current one, and the interpreter's answer when it could be made here
    (the offline grammar's MissionSpec, or the current spec with the follow-up merged), as JSON."""

    intent: str
    new_mission: bool
    answer: str | None = None
    deterministic: bool = False  # the offline grammar's answer: asking again would answer the same


def starts_a_new_mission(message: str) -> bool:
    if not _BUILD_VERB.search(message) or re.search(r"\bit\b", message, re.IGNORECASE):
        return False
    try:
        return parse_mission(message).goal is not None
    except NotUnderstood:
        return False


def read_message(message: str, current: MissionSpec | None, size: tuple[str, int] | None, offline: bool) -> Reading:
    """All the reading of a message that the grammar does, so that its time is this call's budget.
    `current` is the conversation's mission spec, if any; `offline`: the offline interpreter reads
    missions (a language model is asked later, on the event loop). A follow-up that cannot apply
    raises the MissionError that says why."""
    try:
        return _read(message, current, size, offline)
    except ValidationError as exc:
        raise _out_of_range(exc) from None


def _read(message: str, current: MissionSpec | None, size: tuple[str, int] | None, offline: bool) -> Reading:
    intent = classify(message)
    if intent != "mission":
        return Reading(intent, new_mission=True)
    if current is not None and not starts_a_new_mission(message):
        if not offline:  # a language model reads the whole request again
            return Reading(intent, new_mission=False)
        return Reading(intent, False, merge_followup(current, message, size).model_dump_json(exclude_none=True))
    if not offline:
        return Reading(intent, new_mission=True)
    completion = asyncio.run(OfflineModel().complete([Message("user", f"MISSION: {message}")]))
    return Reading(intent, True, completion.content, deterministic=True)


class AnsweredModel:
    """An adapter whose answer was made beforehand (a Reading's): the interpreter then validates and
    grounds it as it would any model's answer."""

    def __init__(self, answer: str, name: str, deterministic: bool):
        self.answer, self.name = answer, name
        if deterministic:
            self.deterministic = True

    async def complete(self, messages, *, response_schema=None) -> Completion:
        return Completion(content=self.answer, model=self.name)


class EstimatesNeeded(Exception):
    """Grounding has questions for the agents that a worker process cannot ask (the bus is the
    service's): the service asks them and plans again with the answers."""

    def __init__(self, queries: list[EstimateQuery]):
        super().__init__(f"{len(queries)} questions for the agents")
        self.queries = queries


@dataclass(frozen=True)
class KnownEstimates:
    """Grounding's Estimator in a worker process: the answers the service gathered so far. A
    question not asked yet goes back to the service (EstimatesNeeded), for MAX_ROUNDS rounds; after
    them, what is still unasked keeps the built-in model, as `ground_with_estimates` does."""

    table: EstimateTable = field(default_factory=EstimateTable)
    asked: frozenset = frozenset()
    rounds: int = 0

    def answered(self, queries: list[EstimateQuery], answers: EstimateTable) -> KnownEstimates:
        return KnownEstimates(self.table.merged(answers), self.asked | {q.key for q in queries}, self.rounds + 1)

    def with_kept(self, kept: EstimateTable) -> KnownEstimates:
        """With the answers the service keeps (from other missions, or this one's other rounds):
        they are known before grounding asks, so they cost no round."""
        return KnownEstimates(kept.merged(self.table), self.asked | frozenset(kept.answers), self.rounds)

    def __call__(self, queries: list[EstimateQuery]) -> EstimateTable:
        fresh = list({q.key: q for q in queries if q.key not in self.asked}.values())
        if fresh and self.rounds < MAX_ROUNDS:
            raise EstimatesNeeded(fresh)
        known = {q.key: answer for q in queries if (answer := self.table.get(q)) is not None}
        return EstimateTable(known, self.table.timeout_s)


def plan_mission(text: str, world: World, parameters: cp.SolveParameters, reading: Reading, adapter: str,
                 max_repairs: int, estimates: KnownEstimates | None = None,
                 table: TableState | None = None) -> tuple[PlanResult, dict]:
    """Plan from a Reading's answer: grounding and CP-SAT (within its time limit); the result and its
    JSON (made here, not on the service's event loop)."""
    model: ChatModel = AnsweredModel(reading.answer, adapter, reading.deterministic)
    try:
        result = asyncio.run(plan_async(text, world, model=model, parameters=parameters, max_repairs=max_repairs,
                                        estimator=estimates, table=table))
    except ValidationError as exc:
        raise _out_of_range(exc) from None
    return result, result.to_json()


def suggestions_of(error: MissionError, world: World, parameters: cp.SolveParameters,
                   table: TableState | None = None) -> list[Suggestion]:
    """A refusal's suggestions (pipeline.suggestions_for), for a mission a language model read: the
    search plans every suggested text with the offline grammar and CP-SAT, CPU work for a worker."""
    return asyncio.run(suggestions_for(error, world, parameters=parameters, table=table))


def _out_of_range(exc: ValidationError) -> InvalidMission:
    """What the user asked for fails a model's own bounds: the user's mistake, said as such."""
    where = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or 'value'}: {e['msg']}" for e in exc.errors()[:3])
    return InvalidMission(f"the mission asks for something out of range: {where}")


def replay_turns(history: list[str]) -> list[str]:
    """The turns of a history never seen that rebuild its state: its mission turns (commands such
    as "go" or "status" change no plan), from the last one that starts a new mission on."""
    missions = [turn for turn in history if classify(turn) == "mission"]
    starts = [i for i, turn in enumerate(missions) if starts_a_new_mission(turn)]
    return missions[starts[-1]:] if starts else missions
