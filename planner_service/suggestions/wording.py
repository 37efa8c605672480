"""A MissionSpec said in the words the offline grammar reads: the mission text a suggestion offers.

Each clause is one the grammar documents (docs/grammar.md), most of them a rule's own `describe()`
words, which the grammar reads back as that rule: "only the robot places blocks", "the human
places at most 5 blocks", "everything done within 40 s". A spec with something the grammar has no
words for (explicit cells, objective weights of an LLM's own, a negated part that does not follow
its part) has no text: `mission_text` returns None. Nothing here is trusted: the search
(suggestions/search.py) reads every text again with the interpreter and offers it only if it reads
back as the spec it was made from.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from planner_service.domain.spec import (
    AssignRule,
    BlockRule,
    DeadlineRule,
    GlyphGoal,
    MissionSpec,
    ObjectiveWeights,
    OrderRule,
    Rule,
    Selector,
    SelectorPart,
    SeparationRule,
    SequenceRule,
)
from planner_service.domain.targets import glyph_name
from planner_service.domain.world import AgentKind

__all__ = ["goal_words", "mission_text", "part_words", "place_words", "reads_back"]

_ANCHORS = {
    "center": "in the middle of the grid",
    "top": "at the top of the grid",
    "bottom": "at the bottom of the grid",
    "left": "on the left of the grid",
    "right": "on the right of the grid",
    "top_left": "in the top left corner",
    "top_right": "in the top right corner",
    "bottom_left": "in the bottom left corner",
    "bottom_right": "in the bottom right corner",
}
_ORDINALS = ("first", "second", "third", "fourth", "fifth", "sixth", "seventh", "eighth")
_SWEEPS = {
    "top_to_bottom": "from top to bottom",
    "bottom_to_top": "from bottom to top",
    "left_to_right": "from left to right",
    "right_to_left": "from right to left",
}
# The objectives the grammar says in words (docs/grammar.md, "objective"); any other has none.
_OBJECTIVES = {
    (1.0, 0.5, 0.0): "",
    (1.0, 0.0, 0.0): "as fast as possible",
    (1.0, 3.0, 0.0): "spare the human",
    (1.0, 0.5, 1.0): "balance the work",
}


def _part(part: SelectorPart) -> str | None:
    if part.kind == "cells":
        return None
    if part.kind == "letter":
        index = part.index or 0
        return f"the {_ORDINALS[index]} letter" if index < len(_ORDINALS) else None
    return part.name()


def part_words(selector: Selector) -> str | None:
    """'the corners', 'the stem and the top bar'; None for a negated selector or explicit cells."""
    if selector.negate:
        return None
    names = [_part(p) for p in selector.parts()]
    if any(n is None for n in names):
        return None
    shown = [n for n in names if n is not None]
    return shown[0] if len(shown) == 1 else ", ".join(shown[:-1]) + " and " + shown[-1]


def _whole(selector: Selector) -> bool:
    return selector.kind == "all" and not selector.also and not selector.negate


def _rest_of(selector: Selector, before: Selector | None) -> bool:
    """Is `selector` everything but the part `before` names: what 'the rest' after it means?"""
    return selector.negate and before is not None and not before.negate and selector.model_copy(update={"negate": False}) == before


def place_words(goal: GlyphGoal) -> str:
    """'at the bottom of the grid', 'with its top left corner at [2, 1]'; '' when it is left free."""
    if goal.offset is not None:
        return f"with its top left corner at [{goal.offset[0]}, {goal.offset[1]}]"
    return _ANCHORS[goal.anchor] if goal.anchor is not None else ""


def goal_words(goal: GlyphGoal) -> str:
    """'Build the letter L 7 cells tall at the top of the grid': the goal with its size and place."""
    text = goal.text
    words = f"Spell '{text}'" if " " in text else f"Build {glyph_name(text)}"
    if goal.height_cells:
        words += f" {goal.height_cells} cells tall"
    elif goal.scale:
        words += f" at scale {goal.scale}"
    elif goal.size == "smallest":
        words += " as small as possible"
    if goal.font != "auto":
        words += f" in the {goal.font} font"
    if place := place_words(goal):
        words += f" {place}"
    return words


def _colours(blocks: list[BlockRule]) -> tuple[str, list[str]] | None:
    """The whole glyph's colour (said after the goal) and the parts' colours, as clauses."""
    whole = [b for b in blocks if _whole(b.selector)]
    if len(whole) > 1:
        return None
    clauses: list[str] = []
    before: Selector | None = None
    for block in blocks:
        if _whole(block.selector):
            continue
        if _rest_of(block.selector, before):
            clauses.append(f"the rest in {block.color}")
        elif (part := part_words(block.selector)) is not None:
            clauses.append(f"{part} in {block.color}")
        else:
            return None
        before = block.selector
    return (f" in {whole[0].color}" if whole else ""), clauses


def _step(selector: Selector, sweep: str | None) -> str | None:
    what = "everything" if _whole(selector) else part_words(selector)
    if what is None:
        return None
    return f"{what} {_SWEEPS[sweep]}" if sweep else what


def _rule(rule: Rule, before: Rule | None) -> str | None:
    if isinstance(rule, AssignRule):
        if rule.selector.negate:
            # 'the robot places the rest' after the clause that named the part: the only negated
            # part the grammar reads back ('everything but X' reads as X)
            previous = before.selector if isinstance(before, AssignRule) else None
            if rule.mode == "only" and _rest_of(rule.selector, previous):
                return f"{rule.who()} places the rest"
            if rule.mode == "never" and (part := part_words(rule.selector.model_copy(update={"negate": False}))):
                return f"{rule.who()} places nothing but {part}"
            return None
        if _whole(rule.selector):
            return rule.describe()
        part = part_words(rule.selector)
        if part is None:
            return None
        return f"{rule.who()} {'places' if rule.mode == 'only' else 'never places'} {part}"
    if isinstance(rule, OrderRule):
        first = part_words(rule.first)
        if rule.then is None or _rest_of(rule.then, rule.first):  # 'X first' is X before the rest
            return f"{first} first" if first else None
        then = part_words(rule.then)
        if rule.first.negate and rule.then == rule.first.model_copy(update={"negate": False}):
            return f"{then} last" if then else None
        return f"{first} before {then}" if first and then else None
    if isinstance(rule, SequenceRule):
        steps = [_step(s.selector, s.sweep) for s in rule.steps]
        if any(s is None for s in steps):
            return None
        return "first " + ", then ".join(s for s in steps if s is not None)
    if isinstance(rule, DeadlineRule):
        if _whole(rule.selector):
            return f"everything done within {rule.within_s:g} s"
        part = part_words(rule.selector)
        return f"{part} done within {rule.within_s:g} s" if part else None
    if isinstance(rule, SeparationRule):
        return f"keep {rule.min_cells} cell{'s' if rule.min_cells != 1 else ''} between the human and the robot"
    return rule.describe()  # limits: at most N, a share, most of the blocks


def _objective(objective: ObjectiveWeights) -> str | None:
    return _OBJECTIVES.get((objective.time, objective.effort, objective.balance))


def _team(team: Mapping[AgentKind, int]) -> str:
    words = {"human": ("person", "people"), "manipulator": ("arm", "arms")}
    parts = [f"{n} {words[k][0] if n == 1 else words[k][1]}" for k, n in sorted(team.items())]
    return "with " + " and ".join(parts)


def mission_text(spec: MissionSpec) -> str | None:
    """The spec as a mission the offline grammar reads, or None when it has no words for some of it."""
    if not isinstance(spec.goal, GlyphGoal):
        return None
    colours = _colours(spec.blocks)
    objective = _objective(spec.objective)
    if colours is None or objective is None:
        return None
    whole, clauses = colours
    before: Rule | None = None
    for rule in spec.rules:
        words = _rule(rule, before)
        if words is None:
            return None
        clauses.append(words)
        before = rule
    if objective:
        clauses.append(objective)
    if spec.team:
        clauses.append(_team(spec.team))
    return "; ".join([goal_words(spec.goal) + whole, *clauses])


def _canonical(spec: MissionSpec) -> dict[str, Any]:
    """The spec's meaning: no rule's source words, no reading notes, rules and colours in any
    order, and 'X before the rest' the same as 'X first'."""
    data = spec.model_dump(mode="json", exclude={"ignored", "read_as"})
    rules = []
    for rule, dumped in zip(spec.rules, data["rules"], strict=True):
        dumped.pop("source", None)
        if isinstance(rule, OrderRule) and rule.then is not None and _rest_of(rule.then, rule.first):
            dumped["then"] = None
        rules.append(json.dumps(dumped, sort_keys=True))
    data["rules"] = sorted(rules)
    data["blocks"] = sorted(json.dumps(b, sort_keys=True) for b in data["blocks"])
    return data


def reads_back(spec: MissionSpec, reread: MissionSpec) -> bool:
    """Did the text made from `spec` read back as it, every word read (nothing ignored or corrected)?"""
    return not reread.ignored and not reread.read_as and _canonical(reread) == _canonical(spec)
