"""The interpreter: mission text -> validated MissionSpec, grounded on the world.

Every adapter's answer goes through the same checks: JSON (code fences and prose around it are
tolerated), the MissionSpec schema, then grounding on the world. Checks that fail are fed back to
the model in a bounded repair loop (3 rounds by default). When the model runs out of rounds or
repeats itself, the error names the last problems in plain words. Deterministic adapters (the
offline grammar) get no repair rounds: they would only repeat themselves.

A spec that grounds but cannot be planned (rules that conflict) gets one round too: the model sees
why, and either corrects a misreading or stands by its spec, which makes the mission infeasible.
`revise` runs that round for the pipeline when CP-SAT finds the conflict.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from pydantic import ValidationError

import prompts
from planner_service.domain.spec import MAX_MISSION_CHARS, MissionSpec
from planner_service.domain.table import TableState
from planner_service.domain.world import World
from planner_service.errors import ClarificationNeeded, InfeasibleMission, InvalidMission, MissionError, NotUnderstood
from planner_service.grounding import Grounded, ground

from .grammar import too_long
from .llm.answers import AnswerError, drop_nulls, extract_json
from .llm.base import ChatModel, Completion, Message
from .prompting import infeasible_message, mission_messages, repair_message, spec_schema

__all__ = ["MAX_REPAIRS", "Interpretation", "interpret", "revise"]

MAX_REPAIRS = 3


@dataclass(frozen=True)
class Interpretation:
    mission: str
    spec: MissionSpec
    grounded: Grounded
    adapter: str
    prompt_version: str
    attempts: int
    messages: tuple[Message, ...] = ()  # the conversation, ending with the accepted answer
    infeasibility_rounds: int = 0


def _schema_errors(exc: ValidationError) -> list[str]:
    """pydantic's errors as short sentences that name the field, what is wrong and what was given."""
    problems = []
    for e in exc.errors()[:8]:
        where = ".".join(str(p) for p in e["loc"]) or "the spec"
        if e["type"] == "extra_forbidden":
            parent = ".".join(str(p) for p in e["loc"][:-1]) or "the spec"
            problems.append(f"{parent}: unknown field '{e['loc'][-1]}'")
            continue
        given = e.get("input")
        plain = e["type"] != "missing" and not isinstance(given, (dict, list))
        shown = f" (got {json.dumps(given, default=str)[:60]})" if plain else ""
        problems.append(f"{where}: {e['msg'][0].lower() + e['msg'][1:]}{shown}")
    return problems


def _read(completion: Completion) -> tuple[MissionSpec | None, list[str]]:
    """The answer's spec, or the problems that keep it from being one."""
    cut = ["the answer was cut off at the token limit; answer shorter (leave out fields you do not need)"] \
        if completion.finish_reason == "length" else []
    try:
        data = extract_json(completion.content)
    except AnswerError as exc:
        return None, cut + [str(exc)]
    try:
        return MissionSpec.model_validate(drop_nulls(data)), []
    except ValidationError as exc:
        return None, cut + _schema_errors(exc)


async def interpret(mission: str, world: World, model: ChatModel, *, max_repairs: int = MAX_REPAIRS,
                    table: TableState | None = None) -> Interpretation:
    """The mission read by `model` and grounded for `world` (with `table`, where its blocks are now)."""
    if not mission or not mission.strip():
        raise NotUnderstood("The mission is empty; tell me what to build, for example 'Build the letter L'.")
    if len(mission) > MAX_MISSION_CHARS:
        raise too_long(mission)
    return await _converse(mission, world, model, mission_messages(mission, world), max_repairs=max_repairs,
                           table=table)


async def revise(
    interpretation: Interpretation,
    world: World,
    model: ChatModel,
    infeasible: InfeasibleMission,
    *,
    max_repairs: int = MAX_REPAIRS,
    table: TableState | None = None,
) -> Interpretation:
    """The infeasibility round: the model sees why its spec cannot be planned and answers again.
    Raises `infeasible` itself when the model stands by its spec."""
    feedback = infeasible_message(infeasible.message, infeasible.details.get("conflicts") or [])
    messages = [*interpretation.messages, feedback]
    return await _converse(
        interpretation.mission, world, model, messages, max_repairs=max_repairs, attempts=interpretation.attempts,
        standing=(interpretation.spec, infeasible), infeasibility_rounds=interpretation.infeasibility_rounds + 1,
        table=table,
    )


async def _converse(
    mission: str,
    world: World,
    model: ChatModel,
    messages: list[Message],
    *,
    max_repairs: int,
    attempts: int = 0,
    standing: tuple[MissionSpec, InfeasibleMission] | None = None,
    infeasibility_rounds: int = 0,
    table: TableState | None = None,
) -> Interpretation:
    schema = spec_schema()
    deterministic = getattr(model, "deterministic", False)
    previous: str | None = None
    problems: list[str] = []
    semantic: MissionError | None = None  # the world's verdict on the last well-formed answer
    for _ in range((0 if deterministic else max_repairs) + 1):
        completion = await model.complete(messages, response_schema=schema)
        attempts += 1
        if completion.refusal:
            raise NotUnderstood(f"the {model.name} model declined the mission: {completion.refusal}")
        if completion.content == previous:
            break  # the model repeats itself: repairing again would not help
        previous = completion.content
        spec, problems = _read(completion)
        semantic = None
        if spec is not None:
            if standing is not None and spec == standing[0]:
                raise standing[1]  # it stands by a spec that cannot be planned: the mission is infeasible
            standing = None
            if spec.goal is None and spec.unsupported:
                raise NotUnderstood(spec.unsupported)
            if spec.goal is None and spec.clarification:
                raise ClarificationNeeded(spec.clarification)
            try:
                grounded = ground(spec, world, table=table)
            except InvalidMission as exc:
                exc.spec = spec  # what the world refuses, for the suggestions (planner_service/suggestions)
                problems, semantic = [exc.message], exc
            except InfeasibleMission as exc:
                exc.spec = spec
                if deterministic or infeasibility_rounds >= 1:
                    raise
                infeasibility_rounds += 1
                standing = (spec, exc)
                messages = [*messages, Message("assistant", completion.content),
                            infeasible_message(exc.message, exc.details.get("conflicts") or [])]
                continue
            else:
                messages = [*messages, Message("assistant", completion.content)]
                return Interpretation(mission, spec, grounded, model.name, prompts.PROMPT_VERSION, attempts,
                                      tuple(messages), infeasibility_rounds)
        messages = [*messages, Message("assistant", completion.content), repair_message(problems)]
    if standing is not None:
        raise standing[1]
    if semantic is not None:
        raise semantic  # already the mission's problem in words, e.g. "the letter M needs 13 blocks"
    raise InvalidMission(
        f"after {_answers(attempts)}, the {model.name} model's answer is still not a valid mission spec; "
        f"the last problems: {'; '.join(problems)}"
    )


def _answers(n: int) -> str:
    return "1 answer" if n == 1 else f"{n} answers"
