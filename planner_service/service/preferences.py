"""People's preferences through the service: kept in the store, read back as domain Preferences,
applied to the missions they hold for, and withdrawn.

- **Said**: a chat statement (interpret/preferences.py) becomes the spec rule it stands for,
  read by the grammar on the statement said of the person ("I'd rather do the corners" -> "h1
  places the corners"); "give me fewer blocks" at most one block fewer than they place in the
  current plan (fewer than half of the blocks without one); "not so close to me" one cell more separation than the
  mission has; "I'm tired" the grammar's own reading, the objective's effort weight 3.
- **Who**: the person the conversation speaks for (the chat request's `agent_id`, or "I'm h1" said
  once), else the world's only person; with several and none named, the chat asks who is speaking.
- **Holding**: a standing preference holds until withdrawn; one of scope mission holds for the
  mission it names (bound when said during it, or when the next mission is planned) and lapses
  when that mission ends.
- **Applied**: to every mission planned, the preferences of every person of the world that hold for
  it, each rule marked in its `source` as a preference. The mission's own words win over a
  preference said before it (the preference is kept out, and the reply says why); a preference said
  during a mission wins over what the mission said, as any later word does.
- **Withdrawn**: by the person in the chat, by `DELETE /v1/agents/{id}/preferences[/{pref}]` or
  `tessera agents forget`; a withdrawn preference is kept in the store with when.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from agents.task_ref import TaskRef
from planner_service.domain.preferences import DEFAULT_SCOPE, TIRED_EFFORT, Preference, Scope
from planner_service.domain.spec import (
    AssignRule,
    MaxBlocksRule,
    MissionSpec,
    ObjectiveWeights,
    Rule,
    SeparationRule,
    ShareRule,
)
from planner_service.domain.world import World
from planner_service.errors import MissionError, NotUnderstood
from planner_service.interpret.conversation import _superseded
from planner_service.interpret.grammar import parse_fragment
from planner_service.interpret.preferences import Said, Withdraw

from .store import PreferenceRow, Store

__all__ = ["Applied", "apply", "holding", "of_person", "person_of", "preference", "preferences_words", "withdraw"]


@dataclass(frozen=True)
class Applied:
    """A spec with the preferences that hold put in, which were, and which were kept out and why."""

    spec: MissionSpec
    applied: tuple[Preference, ...] = ()
    kept_out: tuple[tuple[Preference, str], ...] = field(default_factory=tuple)


def _read(row: PreferenceRow) -> Preference:
    return Preference.model_validate(
        {
            "id": row.id,
            "agent_id": row.agent_id,
            "kind": row.kind,
            "rule": row.rule,
            "effort": row.effort,
            "words": row.words,
            "scope": row.scope,
            "mission_id": row.mission_id,
            "conversation_id": row.conversation_id,
            "created": row.created,
        }
    )


def _lapsed(store: Store, preference: Preference) -> bool:
    """A preference of scope mission whose mission ended (or is no longer kept)."""
    if preference.scope != "mission" or preference.mission_id is None:
        return False
    row = store.mission(preference.mission_id)
    return row is None or row.status.terminal


def of_person(store: Store, agent_id: str) -> list[Preference]:
    """This person's preferences that hold (for a mission, or the next one, or until withdrawn)."""
    return [p for p in map(_read, store.preferences(agent_id)) if not _lapsed(store, p)]


def holding(store: Store, world: World, mission_id: str | None = None) -> list[Preference]:
    """The preferences of the world's people that hold for planning this mission again (None: a new
    one): standing ones, those for the next mission, and those said for this one."""
    people = {a.id for a in world.agents if a.kind == "human"}
    out = []
    for p in map(_read, store.preferences()):
        if p.agent_id not in people or _lapsed(store, p):
            continue
        if p.scope == "standing" or p.mission_id is None or p.mission_id == mission_id:
            out.append(p)
    return out


def person_of(world: World, bound: str | None) -> str | None:
    """Who "I" is: the person the conversation is bound to, else the world's only person."""
    people = [a.id for a in world.agents if a.kind == "human"]
    if bound is not None and bound in people:
        return bound
    return people[0] if len(people) == 1 else None


def _conflicts(a: Rule, b: Rule) -> bool:
    return _superseded(a, b) or _superseded(b, a)


def apply(spec: MissionSpec, preferences: Iterable[Preference], *, winning: frozenset[int] = frozenset()) -> Applied:
    """`spec` with these preferences put in: each rule once (one already there, by its source, is
    kept), the effort weight raised for tiredness. A preference in `winning` (said during this
    mission) replaces the rules it conflicts with; any other is kept out by them."""
    if spec.goal is None:  # a question back, or a refusal: nothing to plan, nothing to apply
        return Applied(spec)
    rules: list[Rule] = list(spec.rules)
    objective = spec.objective
    applied: list[Preference] = []
    kept_out: list[tuple[Preference, str]] = []
    for p in preferences:
        if p.rule is None:  # tired: the objective's effort weight
            if objective.effort < (p.effort or TIRED_EFFORT):
                objective = objective.model_copy(update={"effort": p.effort or TIRED_EFFORT})
            applied.append(p)
            continue
        if any(r.source == p.source() for r in rules):
            applied.append(p)
            continue
        clash = [r for r in rules if _conflicts(r, p.rule)]
        if clash and p.id not in winning:
            kept_out.append((p, f"the mission says {clash[0].describe()}"))
            continue
        rules = [r for r in rules if r not in clash]
        rules.append(p.rule.model_copy(update={"source": p.source()}))
        applied.append(p)
    changed = spec.model_copy(update={"rules": rules, "objective": ObjectiveWeights(**objective.model_dump())})
    return Applied(MissionSpec.model_validate(changed.model_dump()), tuple(applied), tuple(kept_out))


def without(spec: MissionSpec, gone: Iterable[Preference]) -> MissionSpec:
    """`spec` without what these (withdrawn) preferences put in it: their rules, by their source,
    and tiredness's effort weight, back to the default (what was asked before it is not kept)."""
    gone = list(gone)
    sources = {p.source() for p in gone}
    rules = [r for r in spec.rules if r.source not in sources]
    objective = spec.objective
    if any(p.rule is None for p in gone) and objective.effort == TIRED_EFFORT:
        objective = objective.model_copy(update={"effort": ObjectiveWeights().effort})
    return MissionSpec.model_validate(spec.model_copy(update={"rules": rules, "objective": objective}).model_dump())


def _share(plan: dict | None, agent_id: str) -> tuple[int, int] | None:
    """(blocks this person places, blocks placed) in a plan, if there is one."""
    if not plan or not plan.get("schedule"):
        return None
    places = [a for a in plan["schedule"].get("assignments", []) if (ref := TaskRef.parse_or_none(a["task_id"])) is None or ref.kind != "clear"]
    return sum(1 for a in places if a["agent_id"] == agent_id), len(places)


def _part_rule(agent_id: str, part: str, never: bool, context: str | None) -> Rule:
    """The grammar's rule for the statement said of the person: it must read the whole of it."""
    words = f"{agent_id} {'never places' if never else 'places'} {part}"
    try:
        rules = parse_fragment(words, context).rules
    except MissionError as exc:
        raise NotUnderstood(f"I can't tell which part '{part}' is: {exc.message}") from None
    rule = rules[0] if len(rules) == 1 else None
    if not isinstance(rule, AssignRule) or rule.agent != agent_id or rule.source != words:
        raise NotUnderstood(
            f"I can't tell which part '{part}' is; name it as the grammar does, for example "
            "'the corners', 'the top row', 'the stem' or 'the left column'"
        )
    return rule


def preference(said: Said, agent_id: str, current: MissionSpec | None, plan: dict | None) -> tuple[Rule | None, float | None, Scope]:
    """The rule (or effort weight) and scope of a statement, said by this person, given the
    conversation's current mission and plan (for 'fewer': one block fewer than they have in it, or
    fewer than half without one; for 'not so close': one cell more than it keeps). NotUnderstood or
    InvalidMission says why there is none."""
    scope: Scope = said.scope or DEFAULT_SCOPE[said.kind]
    context = current.goal.text if current is not None and current.goal is not None and current.goal.type == "glyph" else None
    if said.kind == "tired":
        return None, TIRED_EFFORT, scope
    if said.kind in ("part", "avoid"):
        assert said.part is not None
        return _part_rule(agent_id, said.part, said.kind == "avoid", context), None, scope
    if said.kind == "at_most":
        n = said.count or 0
        return MaxBlocksRule(agent=agent_id, max_blocks=n, source=f"{agent_id} places at most {n} blocks"), None, scope
    if said.kind == "fewer":
        share = _share(plan, agent_id)
        if share is None or share[1] == 0:
            return ShareRule(agent=agent_id, max_share=0.5, strict=True), None, scope
        mine = share[0]
        if mine == 0:
            raise NotUnderstood(f"{agent_id} places no blocks in the current plan already")
        return MaxBlocksRule(agent=agent_id, max_blocks=mine - 1), None, scope
    # distance: one cell more than the mission keeps (the default is 1: never on adjacent cells)
    rules = current.rules if current is not None else []
    now = next((r.min_cells for r in reversed(rules) if isinstance(r, SeparationRule)), 1)
    return SeparationRule(min_cells=min(now + 1, 16)), None, scope


def add(
    store: Store,
    agent_id: str,
    said: Said,
    words: str,
    rule: Rule | None,
    effort: float | None,
    scope: Scope,
    *,
    mission_id: str | None,
    conversation_id: str | None,
) -> Preference:
    """Keep a preference; one that holds already for the same person, rule and scope is kept once
    (said again, or an OpenAI history replayed): that one is the answer."""
    bound = mission_id if scope == "mission" else None
    for held in of_person(store, agent_id):
        same_rule = (held.rule is None and rule is None) or (
            held.rule is not None and rule is not None and held.rule.model_copy(update={"source": None}) == rule.model_copy(update={"source": None})
        )
        if held.kind == said.kind and same_rule and held.effort == effort and held.scope == scope and held.mission_id == bound:
            return held
    return _read(
        store.add_preference(
            agent_id,
            said.kind,
            words,
            scope,
            rule=rule.model_dump(mode="json", exclude_none=True) if rule is not None else None,
            effort=effort,
            mission_id=mission_id if scope == "mission" else None,
            conversation_id=conversation_id,
        )
    )


def withdraw(
    store: Store, agent_id: str, what: Withdraw | None = None, *, ids: Iterable[int] | None = None, context: str | None = None
) -> list[Preference]:
    """Withdraw this person's preferences that hold: all, those `ids`, or those a chat statement
    names (a kind; for a part, the preferences about that part). The ones withdrawn."""
    mine = of_person(store, agent_id)
    if ids is not None:
        wanted = set(ids)
        chosen = [p for p in mine if p.id in wanted]
    elif what is None or what.what == "all":
        chosen = mine
    elif what.what == "part":
        assert what.part is not None
        selector = _part_rule(agent_id, what.part, False, context).selector
        chosen = [p for p in mine if isinstance(p.rule, AssignRule) and p.rule.selector == selector]
    elif what.what == "fewer":
        chosen = [p for p in mine if p.kind in ("fewer", "at_most")]
    else:
        chosen = [p for p in mine if p.kind == what.what]
    store.withdraw_preferences([p.id for p in chosen])
    return chosen


def preferences_words(applied: Applied) -> str:
    """What a plan's reply says of the preferences it applied and kept out."""
    text = ""
    if applied.applied:
        shown = "; ".join(
            f"{p.means()} ({p.agent_id}'s preference, {'until withdrawn' if p.scope == 'standing' else 'for this mission'})" for p in applied.applied
        )
        text += f" Preferences applied: {shown}."
    if applied.kept_out:
        shown = "; ".join(f"{p.means()} ({p.agent_id}'s preference: {why})" for p, why in applied.kept_out)
        text += f" Preferences not applied: {shown}."
    return text


def view(store: Store | None, agent_id: str) -> list[dict[str, Any]]:
    """The `preferences` of `GET /v1/agents/{id}`."""
    return [p.to_json() for p in of_person(store, agent_id)] if store is not None else []
