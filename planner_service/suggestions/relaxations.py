"""The relaxations of a mission that cannot be done: each one change to its spec, with how much it
changes, in the order the search tries them.

How much a change is (`cost`):
1. a number or a place: a limit raised to the least that works, a later deadline, a smaller
   separation, another size or font, another place on the grid;
2. a rule kept in a weaker form: a colour on part of the glyph with the rest in another (a mixed
   colour), another colour, a larger share, "mostly the robot" for "only the robot", the team
   the world has;
3. a rule given up, named.

Rules are relaxed only when the explanation blames them (`blamed`: the rules a conflict names, from
grounding's checks or from CP-SAT's assumption core, cp_models/explain.py): giving up a rule
outside a conflicting set leaves the set, so it cannot help. A refusal that blames no rule (too few
blocks of a colour, a cell nobody reaches) lets every rule be relaxed. The size, the place and the
team are the mission's own, never blamed by name, and always tried.

A relaxation that needs a number (the least limit, the deadline) asks the `Probe` for it: grounding
alone for limits (grounding checks them), a solve for the time the work takes. The search
(search.py) then plans each relaxed spec before it offers it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Protocol

from planner_service.domain.spec import (
    ALL,
    MAX_DEADLINE_S,
    AssignRule,
    BlockRule,
    DeadlineRule,
    GlyphGoal,
    MaxBlocksRule,
    MinBlocksRule,
    MissionSpec,
    MostRule,
    OrderRule,
    Rule,
    Selector,
    SelectorKind,
    SeparationRule,
    SequenceRule,
    ShareRule,
)
from planner_service.domain.targets import Target, select_cells
from planner_service.domain.world import AgentKind, World
from planner_service.grounding import Grounded

from .suggestion import SuggestionKind
from .wording import part_words, place_words

__all__ = ["Probe", "Relaxation", "blamed_rules", "later_deadline", "relaxations"]

# Parts a colour may be narrowed to, each a named selector the grammar reads.
_PARTS: tuple[SelectorKind, ...] = (
    "stem",
    "left_column",
    "right_column",
    "center_column",
    "top_row",
    "bottom_row",
    "middle_row",
    "vertical_strokes",
    "horizontal_strokes",
    "top_bar",
    "middle_bar",
    "bottom_bar",
    "corners",
    "top_half",
    "bottom_half",
    "left_half",
    "right_half",
)
# Shares the grammar says in words, smallest first (spec.ShareRule).
_SHARES = (1 / 4, 1 / 3, 1 / 2, 2 / 3, 3 / 4)
MIXED_PARTS = 2  # how many parts one colour may be narrowed to, largest first


class Probe(Protocol):
    """What a relaxation may ask before it says its number (search.py implements it)."""

    def grounded(self, spec: MissionSpec) -> Grounded | None:
        """The spec grounded on the world (every check grounding makes), or None if it fails."""
        ...

    def finish_s(self, spec: MissionSpec, selector: Selector) -> float | None:
        """When the selected cells are done in a plan of `spec`, or None if it has none in time."""
        ...

    def plans(self, spec: MissionSpec) -> bool:
        """Does `spec` have a plan (grounding and a schedule in time)?"""
        ...


@dataclass(frozen=True)
class Relaxation:
    """One change: `make` gives the relaxed spec and the change in words, or None when this change
    cannot help (no number works, say). `subject` names what it relaxes ("goal.size", "rule.2"):
    the search offers at most one change of a subject, the first that plans."""

    cost: int
    subject: str
    kind: SuggestionKind
    make: Made


def blamed_rules(spec: MissionSpec, conflicts: Iterable[str]) -> set[int] | None:
    """The rules and colours (indices into spec.rules, then len(rules) + index into spec.blocks) that
    a refusal's conflicts name, each conflict being a rule's own words (its `describe()`, a limit
    with its count after it); None when the refusal names none, so every one may be relaxed."""
    named = list(conflicts)
    if not named:
        return None
    words = [r.describe() for r in spec.rules] + [b.describe() for b in spec.blocks]
    found = {i for i, w in enumerate(words) if any(c == w or c.startswith(w + " (") for c in named)}
    return found or None


def later_deadline(finish_s: float, now_s: float) -> float:
    """A round deadline no earlier than the work takes: 5 s steps under a minute, 10 s under five,
    then whole minutes; always later than the one asked."""
    step = 5.0 if finish_s < 60 else 10.0 if finish_s < 300 else 60.0
    return min(max(math.ceil(finish_s / step) * step, math.floor(now_s / step) * step + step), MAX_DEADLINE_S)


Made = Callable[[Probe], "tuple[MissionSpec, str] | None"]


def _given(spec: MissionSpec, change: str) -> Made:
    """A relaxation that needs no number: the spec and its words, whatever the probe says."""

    def make(_: Probe) -> tuple[MissionSpec, str] | None:
        return spec, change

    return make


def _quoted(words: str) -> str:
    return f"'{words}'"


def _with_rules(spec: MissionSpec, rules: list[Rule]) -> MissionSpec:
    return spec.model_copy(update={"rules": rules})


def _without_rule(spec: MissionSpec, index: int) -> MissionSpec:
    return _with_rules(spec, [r for i, r in enumerate(spec.rules) if i != index])


def _replace_rule(spec: MissionSpec, index: int, rule: Rule) -> MissionSpec:
    return _with_rules(spec, [rule if i == index else r for i, r in enumerate(spec.rules)])


def _with_blocks(spec: MissionSpec, blocks: list[BlockRule]) -> MissionSpec:
    return spec.model_copy(update={"blocks": blocks})


def _size_words(goal: GlyphGoal) -> str:
    if goal.height_cells:
        return f"{goal.height_cells} cells tall"
    words = []
    if goal.scale:
        words.append(f"at scale {goal.scale}")
    elif goal.size == "smallest":
        words.append("as small as possible")
    if goal.font != "auto":
        words.append(f"in the {goal.font} font")
    return " ".join(words) or "the largest that fits"


def _size(spec: MissionSpec) -> Relaxation | None:
    """Another size or font: the one grounding picks when the mission leaves it free, said exactly."""
    goal = spec.goal
    if not isinstance(goal, GlyphGoal) or (goal.font == "auto" and not goal.scale and not goal.height_cells and goal.size == "largest"):
        return None

    def make(probe: Probe) -> tuple[MissionSpec, str] | None:
        free = goal.model_copy(update={"font": "auto", "scale": None, "height_cells": None, "size": "largest"})
        grounded = probe.grounded(spec.model_copy(update={"goal": free}))
        if grounded is None or grounded.target.font is None or grounded.target.scale is None:
            return None
        target = grounded.target
        sized = goal.model_copy(update={"font": target.font, "scale": target.scale, "height_cells": None, "size": "largest"})
        if sized == goal:
            return None
        return (spec.model_copy(update={"goal": sized}), f"{target.size[1]} cells tall ({_size_words(sized)}) instead of {_size_words(goal)}")

    return Relaxation(1, "goal.size", "size", make)


def _place(spec: MissionSpec) -> Relaxation | None:
    """Another place: wherever every cell can be placed under the rules (grounding's own search)."""
    goal = spec.goal
    if not isinstance(goal, GlyphGoal) or (goal.anchor is None and goal.offset is None):
        return None

    def make(probe: Probe) -> tuple[MissionSpec, str] | None:
        relaxed = spec.model_copy(update={"goal": goal.model_copy(update={"anchor": None, "offset": None})})
        grounded = probe.grounded(relaxed)
        if grounded is None:
            return None
        c, r = grounded.target.offset
        return relaxed, f"placed where every cell can be reached (its top left corner at [{c}, {r}]) instead of {place_words(goal)}"

    return Relaxation(1, "goal.place", "place", make)


def _team(spec: MissionSpec, world: World) -> Relaxation | None:
    if not spec.team or all(len(world.agents_of(k)) >= n for k, n in spec.team.items()):
        return None
    team = {k: min(n, len(world.agents_of(k))) for k, n in spec.team.items()}
    team = {k: n for k, n in team.items() if n}
    words = {"human": ("person", "people"), "manipulator": ("arm", "arms")}

    def said(t: Mapping[AgentKind, int]) -> str:
        return " and ".join(f"{n} {words[k][0] if n == 1 else words[k][1]}" for k, n in sorted(t.items())) or "the team there is"

    relaxed = spec.model_copy(update={"team": team or None})
    return Relaxation(2, "team", "team", _given(relaxed, f"with {said(team)} instead of {said(spec.team)}"))


def _parts_of(target: Target) -> list[tuple[int, Selector]]:
    """Each named part of the glyph with its cell count, distinct cell sets only, largest first."""
    seen: set[frozenset[tuple[int, int]]] = set()
    out = []
    for kind in _PARTS:
        selector = Selector(kind=kind)
        cells = frozenset(select_cells(selector, target))
        if cells and len(cells) < len(target.cells) and cells not in seen:
            seen.add(cells)
            out.append((len(cells), selector))
    return sorted(out, key=lambda p: -p[0])


def _colour(spec: MissionSpec, world: World, index: int) -> list[Relaxation]:
    """A colour narrowed to part of the glyph (the rest in another colour that has enough, or in any),
    another colour, or no colour."""
    rule = spec.blocks[index]
    others = [b for i, b in enumerate(spec.blocks) if i != index]
    have = {c: sum(1 for b in world.blocks if b.color == c) for c in sorted({b.color for b in world.blocks})}
    subject = f"blocks.{index}"
    out: list[Relaxation] = []
    whole = rule.selector == ALL
    what = "all of it" if whole else part_words(rule.selector) or rule.selector.describe()
    if whole:
        for rank in range(MIXED_PARTS):

            def mixed(probe: Probe, rank: int = rank) -> tuple[MissionSpec, str] | None:
                grounded = probe.grounded(_with_blocks(spec, others))
                if grounded is None:
                    return None
                fitting = [(n, sel) for n, sel in _parts_of(grounded.target) if n <= have.get(rule.color, 0)]
                if len(fitting) <= rank:
                    return None
                n, part = fitting[rank]
                rest = len(grounded.target.cells) - n
                second = next((c for c, k in sorted(have.items(), key=lambda ck: -ck[1]) if c != rule.color and k >= rest), None)
                blocks = [BlockRule(selector=part, color=rule.color)]
                if second is not None:
                    blocks.append(BlockRule(selector=part.model_copy(update={"negate": True}), color=second))
                name = part_words(part)
                rest_words = f"the rest in {second}" if second else "the rest in any colour"
                counts = f"{n} {rule.color} and {rest} {second} blocks" if second else f"{n} {rule.color} blocks and {rest} of any colour"
                return (
                    _with_blocks(spec, [*others, *blocks]),
                    f"{name} in {rule.color} and {rest_words} ({counts}) instead of all of it in {rule.color}",
                )

            out.append(Relaxation(2, subject, "colour", mixed))
    for colour in sorted(have, key=lambda c: -have[c]):
        if colour == rule.color:
            continue
        swapped = _with_blocks(spec, [b if i != index else b.model_copy(update={"color": colour}) for i, b in enumerate(spec.blocks)])
        out.append(Relaxation(2, subject, "colour", _given(swapped, f"{what} in {colour} instead of {rule.color}")))
    dropped = _with_blocks(spec, others)
    out.append(Relaxation(3, subject, "colour", _given(dropped, f"gives up {_quoted(rule.describe())}: blocks of any colour")))
    return out


def _least(low: int, high: int, works: Callable[[int], bool]) -> int | None:
    """The least n in [low, high] for which `works` holds, `works` being monotone; None if none."""
    if low > high or not works(high):
        return None
    while low < high:
        mid = (low + high) // 2
        if works(mid):
            high = mid
        else:
            low = mid + 1
    return low


def _rule(spec: MissionSpec, world: World, index: int) -> list[Relaxation]:
    rule = spec.rules[index]
    subject = f"rule.{index}"
    out: list[Relaxation] = []
    said = _quoted(rule.describe())

    def instead(new: Rule) -> str:
        return f"{_quoted(new.describe())} instead of {said}"

    if isinstance(rule, MaxBlocksRule):

        def loosen(probe: Probe) -> tuple[MissionSpec, str] | None:
            def with_n(n: int) -> MissionSpec:
                return _replace_rule(spec, index, rule.model_copy(update={"max_blocks": n}))

            n = _least(rule.max_blocks + 1, max(len(world.blocks), rule.max_blocks + 1), lambda k: probe.grounded(with_n(k)) is not None)
            if n is None:
                return None
            new = rule.model_copy(update={"max_blocks": n})
            return with_n(n), instead(new)

        out.append(Relaxation(1, subject, "limit", loosen))
    elif isinstance(rule, MinBlocksRule) and rule.min_blocks > 1:

        def fewer(probe: Probe) -> tuple[MissionSpec, str] | None:
            def with_n(n: int) -> MissionSpec:
                return _replace_rule(spec, index, rule.model_copy(update={"min_blocks": n}))

            # the largest least count that plans: the least of the counts taken off it
            k = _least(1, rule.min_blocks - 1, lambda d: probe.grounded(with_n(rule.min_blocks - d)) is not None)
            if k is None:
                return None
            new = rule.model_copy(update={"min_blocks": rule.min_blocks - k})
            return with_n(new.min_blocks), instead(new)

        out.append(Relaxation(1, subject, "limit", fewer))
    elif isinstance(rule, ShareRule):
        looser: list[ShareRule] = []
        if rule.strict:
            looser.append(rule.model_copy(update={"strict": False}))
        looser += [rule.model_copy(update={"max_share": s, "strict": False}) for s in _SHARES if s > rule.max_share + 1e-9]
        for new in looser:
            out.append(Relaxation(2, subject, "limit", _given(_replace_rule(spec, index, new), instead(new))))
    elif isinstance(rule, DeadlineRule):

        def later(probe: Probe) -> tuple[MissionSpec, str] | None:
            finish = probe.finish_s(_without_rule(spec, index), rule.selector)
            if finish is None:
                return None
            new = rule.model_copy(update={"within_s": later_deadline(finish, rule.within_s)})
            return _replace_rule(spec, index, new), instead(new)

        out.append(Relaxation(1, subject, "deadline", later))
    elif isinstance(rule, SeparationRule) and rule.min_cells > 1:

        def closer(probe: Probe) -> tuple[MissionSpec, str] | None:
            def with_n(n: int) -> MissionSpec:
                return _replace_rule(spec, index, rule.model_copy(update={"min_cells": n}))

            # the largest distance that plans: the least of the distances counted down from it
            k = _least(1, rule.min_cells - 1, lambda d: probe.plans(with_n(rule.min_cells - d)))
            if k is None:
                return None
            new = rule.model_copy(update={"min_cells": rule.min_cells - k})
            return with_n(new.min_cells), instead(new)

        out.append(Relaxation(1, subject, "separation", closer))
    elif isinstance(rule, AssignRule) and rule.mode == "only" and rule.selector == ALL:
        mostly = MostRule(agent=rule.agent, agent_kind=rule.agent_kind)
        out.append(Relaxation(2, subject, "rule", _given(_replace_rule(spec, index, mostly), instead(mostly))))
    if isinstance(rule, (AssignRule, OrderRule, SequenceRule, MaxBlocksRule, MinBlocksRule, ShareRule, MostRule, DeadlineRule,
                         SeparationRule)):
        dropped = _without_rule(spec, index)
        out.append(Relaxation(3, subject, "rule", _given(dropped, f"gives up {said}")))
    return out


def relaxations(spec: MissionSpec, world: World, blamed: set[int] | None) -> list[Relaxation]:
    """Every single change worth trying, least change first; among equals, the size, the place, then
    the colours and the rules in the spec's order."""
    out: list[Relaxation] = []
    for one in (_size(spec), _place(spec), _team(spec, world)):
        if one is not None:
            out.append(one)
    n_rules = len(spec.rules)
    for i in range(len(spec.blocks)):
        if blamed is None or n_rules + i in blamed:
            out += _colour(spec, world, i)
    for i in range(n_rules):
        if blamed is None or i in blamed:
            out += _rule(spec, world, i)
    order = {id(r): k for k, r in enumerate(out)}
    return sorted(out, key=lambda r: (r.cost, order[id(r)]))
