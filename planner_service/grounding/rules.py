"""The mission's rules read against a target: which cells each rule binds, who a rule allows, the
orders between parts, the limits on how many blocks an agent places, the colour of every cell.

Pure functions of a MissionSpec and a placed Target; grounding's checks (ground.py) and the
problem it builds (problem.py) both read the rules through these, so they can never disagree.
"""

from __future__ import annotations

from collections import defaultdict

from agents.task_ref import TaskRef
from planner_service.domain.spec import (
    AssignRule,
    DeadlineRule,
    MaxBlocksRule,
    MinBlocksRule,
    MissionSpec,
    MostRule,
    OrderRule,
    Selector,
    SequenceRule,
    ShareRule,
)
from planner_service.domain.targets import Target, select_cells
from planner_service.domain.world import Agent, Cell, World

__all__ = ["KIND_WORDS", "LIMIT_RULES", "agent_name", "allowed_agents", "assigned_cells", "cells_phrase",
           "colour_of_cells", "fmt_cell", "limit_words", "limits", "limits_hold", "matches", "order_cells",
           "order_pairs", "rule_cap", "rule_selectors", "runs_through", "sequence_groups", "task_id", "task_ids"]


KIND_WORDS = {"human": ("person", "people"), "manipulator": ("arm", "arms")}


def task_ids(cells: set[Cell]) -> list[str]:
    return [task_id(c) for c in sorted(cells, key=lambda c: (c[1], c[0]))]


def task_id(cell: Cell) -> str:
    return TaskRef.place(cell).task_id


def fmt_cell(cell: Cell) -> str:
    return f"[{cell[0]}, {cell[1]}]"


def cells_phrase(cells: set[Cell]) -> str:
    ordered = sorted(cells, key=lambda c: (c[1], c[0]))
    shown = ", ".join(fmt_cell(c) for c in ordered[:4])
    return f"cell{'s' if len(ordered) > 1 else ''} {shown}{' and more' if len(ordered) > 4 else ''}"


def matches(rule, agent: Agent) -> bool:
    return agent.id == rule.agent if rule.agent is not None else agent.kind == rule.agent_kind


def agent_name(agent: Agent) -> str:
    word = "the human" if agent.kind == "human" else "the robot"
    return f"{word} {agent.id}"


def colour_of_cells(spec: MissionSpec, target: Target) -> dict[Cell, str | None]:
    colour: dict[Cell, str | None] = {c: None for c in target.cells}
    # The whole-target colour first, then the specific ones: "in red with blue corners".
    ordered = sorted(spec.blocks, key=lambda r: r.selector.kind != "all" or r.selector.negate)
    through: set[Cell] = set()  # cells a coloured part runs through: one that ends there does not recolour them
    for rule in ordered:
        cells = select_cells(rule.selector, target)
        named = not (rule.selector.kind == "all" and not rule.selector.also) and not rule.selector.negate
        for cell in cells:
            if not (named and cell in through and not runs_through(cell, cells)):
                colour[cell] = rule.color
        if named:
            through |= {c for c in cells if runs_through(c, cells)}
    return colour

# How precisely a selector names its cells: corners and cells, then rows, columns and halves, then
# strokes, then letters and everything.
_SPECIFIC = {"corners": 3, "top_left_corner": 3, "top_right_corner": 3, "bottom_left_corner": 3,
             "bottom_right_corner": 3, "cells": 3, "top_row": 2, "bottom_row": 2, "middle_row": 2, "left_column": 2,
             "right_column": 2, "center_column": 2, "row": 2, "column": 2, "top_half": 2, "bottom_half": 2,
             "left_half": 2, "right_half": 2, "letter": 0, "all": 0}


def _specificity(selector: Selector) -> int:
    return -1 if selector.negate else min(_SPECIFIC.get(p.kind, 1) for p in selector.parts())


def runs_through(cell: Cell, cells: set[Cell]) -> bool:
    """Does the part run through the cell (it has neighbours on both sides in a row or a column),
    rather than end at it?"""
    c, r = cell
    return ((c - 1, r) in cells and (c + 1, r) in cells) or ((c, r - 1) in cells and (c, r + 1) in cells)


def assigned_cells(spec: MissionSpec, target: Target) -> list[tuple[AssignRule, set[Cell]]]:
    """Each assign rule with the cells it binds. Parts given to different agents may share cells
    (a T's stem and its top row share the junction; an L's vertical and horizontal parts the
    corner): a shared cell belongs to the part that names it more precisely (the top row rather than
    the stem, the corners rather than a row); between equals, to the part that runs through it
    rather than one that ends there (an H's legs rather than its crossbar, a T's top bar rather
    than its stem), and then to the part named first. A rule for the whole glyph, or one left with
    no cell of its own, keeps all its cells, so a real contradiction is still one."""
    rules = [r for r in spec.rules if isinstance(r, AssignRule)]
    cells_of = {id(r): select_cells(r.selector, target) for r in rules}
    ranked = [r for r in rules if r.mode == "only" and r.selector != Selector()]
    owner: dict[Cell, tuple] = {}
    for cell in target.cells:
        claimants = [(-_specificity(r.selector), not runs_through(cell, cells_of[id(r)]), k)
                     for k, r in enumerate(ranked) if cell in cells_of[id(r)]]
        if claimants:
            best = ranked[min(claimants)[2]]
            owner[cell] = (best.agent, best.agent_kind)
    for rule in ranked:
        who = (rule.agent, rule.agent_kind)
        own = {c for c in cells_of[id(rule)] if owner[c] == who}
        if own:
            cells_of[id(rule)] = own
    return [(r, cells_of[id(r)]) for r in rules]


def allowed_agents(spec: MissionSpec, target: Target, agents: list[Agent], world: World):
    """Per cell: the assign rules that bind it, and the agents they allow."""
    rules: dict[Cell, list[AssignRule]] = defaultdict(list)
    allowed: dict[Cell, set[str]] = {c: {a.id for a in agents} for c in target.cells}
    for rule, cells in assigned_cells(spec, target):
        ok = {a.id for a in agents if matches(rule, a) == (rule.mode == "only")}
        for cell in cells:
            allowed[cell] &= ok
            rules[cell].append(rule)
    for a in agents:
        for cell in a.preferences.avoid_cells:
            if tuple(cell) in allowed:
                allowed[tuple(cell)].discard(a.id)
    return rules, allowed


LIMIT_RULES = (MaxBlocksRule, MinBlocksRule, ShareRule, MostRule)
LimitRule = MaxBlocksRule | MinBlocksRule | ShareRule | MostRule


def rule_cap(rule: LimitRule, agents: list[Agent], target: Target) -> tuple[list[str], int]:
    """The agents a limit rule caps, and how many blocks they may place together: a share is counted
    on this glyph's blocks, 'most of the blocks' caps the others below half, and 'at least N' caps the
    others at the rest (every block is placed by someone, so that is the same count; below 0 when the glyph
    has fewer than N blocks, which no plan meets)."""
    if isinstance(rule, MostRule):
        return [a.id for a in agents if not matches(rule, a)], (len(target.cells) - 1) // 2
    if isinstance(rule, MinBlocksRule):
        return [a.id for a in agents if not matches(rule, a)], len(target.cells) - rule.min_blocks
    n = rule.max_blocks if isinstance(rule, MaxBlocksRule) else rule.max_blocks(len(target.cells))
    return [a.id for a in agents if matches(rule, a)], n


def limits(spec: MissionSpec, agents: list[Agent], target: Target) -> list[tuple[frozenset[str], int]]:
    """Every cap on how many blocks a group of agents places: the rules' limits ('at most N', 'at
    most half of the blocks', the others' share under 'most of the blocks') and the agents' own
    preferences."""
    caps = [(frozenset(ids), n) for ids, n in (rule_cap(r, agents, target) for r in spec.rules
                                               if isinstance(r, LIMIT_RULES))]
    caps += [(frozenset({a.id}), a.preferences.max_tasks) for a in agents if a.preferences.max_tasks is not None]
    # A cap on nobody binds nothing, unless it is below 0: 'the human places at least 12' of 11 blocks, all people
    return [(ids, n) for ids, n in caps if ids or n < 0]


def limits_hold(spec: MissionSpec, agents: list[Agent], target: Target, can: dict[Cell, set[str]]) -> bool:
    """Can the limits hold at this position, `can` saying who can place each cell? Not when more
    cells than a group may place can be placed by that group alone (the arm that reaches only the
    bottom rows, limited to 4 blocks), nor when the cells only limited agents can place outnumber all
    their limits together (disjoint groups)."""
    caps = limits(spec, agents, target)
    if not caps:
        return True
    if any(sum(1 for who in can.values() if who <= ids) > n for ids, n in caps):
        return False
    groups = [ids for ids, _ in caps]
    disjoint = all(not (a & b) for k, a in enumerate(groups) for b in groups[k + 1:])
    limited = frozenset().union(*groups)
    return not disjoint or sum(1 for who in can.values() if who <= limited) <= sum(n for _, n in caps)


def limit_words(rule: LimitRule, target: Target) -> str:
    """A share said with the count it comes to for this glyph: 'the human places at most half of the
    blocks (5 of 11)'."""
    if isinstance(rule, ShareRule):
        n = len(target.cells)
        return f"{rule.describe()} ({rule.max_blocks(n)} of {n})"
    return rule.describe()


def sequence_groups(rule: SequenceRule, target: Target) -> list[set[Cell]]:
    """The cells of each step, in order; a cell in several steps belongs to the first. A step with
    a sweep is a group per row (or column) in the sweep's direction."""
    claimed: set[Cell] = set()
    groups: list[set[Cell]] = []
    for step in rule.steps:
        cells = select_cells(step.selector, target) - claimed
        claimed |= cells
        if step.sweep is None:
            groups.append(cells)
            continue
        axis = 1 if step.sweep in ("top_to_bottom", "bottom_to_top") else 0
        keys = sorted({c[axis] for c in cells}, reverse=step.sweep in ("bottom_to_top", "right_to_left"))
        groups += [{c for c in cells if c[axis] == k} for k in keys]
    return [g for g in groups if g]


_STROKES = {"horizontal_strokes": 1, "vertical_strokes": 0}  # the axis that tells one stroke from the next


def _each_part(selector: Selector, target: Target) -> list[set[Cell]]:
    """The cells of each part a selector names ("the top and bottom bars", "the two arms": the strokes
    one by one); a negated selector whole."""
    if selector.negate:
        return [select_cells(selector, target)]
    out: list[set[Cell]] = []
    for part in selector.parts():
        cells = select_cells(Selector(kind=part.kind, index=part.index, cells=part.cells), target)
        axis = _STROKES.get(part.kind)
        if axis is None:
            out.append(cells)
        else:
            out += [{c for c in cells if c[axis] == k} for k in sorted({c[axis] for c in cells})]
    return out


def order_cells(rule: OrderRule, target: Target) -> list[tuple[set[Cell], set[Cell]]]:
    """The cells an order puts before which, one pair per part named on each side: "the stem, then the
    top and bottom bars" is the stem before the top bar and the stem before the bottom bar, so an E's
    bottom left corner (the stem's and the bottom bar's) still goes before the top bar. Taken as one
    union, the corners would be on both sides and ordered against nothing."""
    firsts = list({frozenset(a): a for a in _each_part(rule.first, target)}.values())  # a part named twice once
    thens = list({frozenset(b): b for b in _each_part(rule.then_selector(), target)}.values())
    # A cell both sides share goes with the side whose part runs through it, as in assignment: "the
    # legs first, then the bar" puts an H's junctions with the legs. Where both end there (an L's
    # corner), it is ordered against neither.
    shared = set().union(*firsts) & set().union(*thens)
    to_first = {c for c in shared if any(runs_through(c, a) for a in firsts) and not any(runs_through(c, b) for b in thens)}
    to_then = {c for c in shared if any(runs_through(c, b) for b in thens) and not any(runs_through(c, a) for a in firsts)}
    return [((a - b - to_then) | (a & b & to_first), (b - a - to_first) | (a & b & to_then))
            for a in firsts for b in thens]


def order_pairs(spec: MissionSpec, target: Target):
    """(cells before, cells after, the rule in words) for every order and every step of a sequence."""
    for rule in spec.rules:
        if isinstance(rule, OrderRule):
            for first, then in order_cells(rule, target):
                yield first - then, then - first, rule
        elif isinstance(rule, SequenceRule):
            groups = sequence_groups(rule, target)
            for a, b in zip(groups, groups[1:]):
                yield a, b, rule


def rule_selectors(rule) -> list[Selector]:
    return {
        AssignRule: lambda r: [r.selector],
        OrderRule: lambda r: [r.first, r.then_selector()],
        DeadlineRule: lambda r: [r.selector],
        SequenceRule: lambda r: [s.selector for s in r.steps],
    }.get(type(rule), lambda r: [])(rule)
