"""Grounding: MissionSpec + World -> SchedulingProblem, with every check that needs the world.

Capability matching follows the VOTS idea: an agent is suitable for a task only if it meets every
requirement, here the pick-and-place skill, reach to the block and to the cell, and payload.
Blocks in one stock area, of one colour and within reach of the same agents are interchangeable,
so they form one source; an option books the duration of the source's farthest block, which
every block of the source meets. Failures are MissionErrors with the precise reason.

Given an `EstimateTable` (what the live agents answered, estimates.py), an option an agent declined
is dropped, and a cell it declined for every block it could use is not its cell (so a glyph moves
where its cells can be served, and explanations quote the agent); answered durations are booked,
and the problem's notes say whose durations they are. Grounded.estimate_queries then lists the
questions the options raise, for whoever asks the agents.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

from ortools.graph.python import max_flow

import cp_models as cp
from planner_service.domain.durations import TaskEstimate, estimate_task
from planner_service.domain.spec import (
    AssignRule,
    DeadlineRule,
    GlyphGoal,
    MaxBlocksRule,
    MissionSpec,
    MostRule,
    ShareRule,
    OrderRule,
    Selector,
    SeparationRule,
    SequenceRule,
)
from planner_service.domain.targets import Target, place_goal, select_cells
from planner_service.domain.world import PICK_AND_PLACE, Agent, Block, Cell, World
from planner_service.errors import ClarificationNeeded, InfeasibleMission, InvalidMission, NotUnderstood

from .estimates import EstimateQuery, EstimateTable, booked_duration_s, duration_notes
from .supply import Supply, shortfall

__all__ = ["Grounded", "ground", "task_id"]

KIND_WORDS = {"human": ("person", "people"), "manipulator": ("arm", "arms")}


@dataclass(frozen=True)
class Grounded:
    target: Target
    problem: cp.SchedulingProblem
    agents: tuple[Agent, ...]
    estimate_queries: tuple[EstimateQuery, ...] = ()  # only when grounded with an EstimateTable


def _task_ids(cells: set[Cell]) -> list[str]:
    return [task_id(c) for c in sorted(cells, key=lambda c: (c[1], c[0]))]


def task_id(cell: Cell) -> str:
    return f"place_{cell[0]}_{cell[1]}"


def _fmt(cell: Cell) -> str:
    return f"[{cell[0]}, {cell[1]}]"


def _cells_phrase(cells: set[Cell]) -> str:
    ordered = sorted(cells, key=lambda c: (c[1], c[0]))
    shown = ", ".join(_fmt(c) for c in ordered[:4])
    return f"cell{'s' if len(ordered) > 1 else ''} {shown}{' and more' if len(ordered) > 4 else ''}"


def _matches(rule, agent: Agent) -> bool:
    return agent.id == rule.agent if rule.agent is not None else agent.kind == rule.agent_kind


def _team(spec: MissionSpec, world: World) -> list[Agent]:
    agents = list(world.agents)
    for kind, wanted in (spec.team or {}).items():
        have = world.agents_of(kind)
        if len(have) < wanted:
            one, many = KIND_WORDS[kind]
            flag = "--robots" if kind == "manipulator" else "--humans"
            raise InvalidMission(
                f"the mission asks for {wanted} {one if wanted == 1 else many}; the world has {len(have)} "
                f"(generate a bigger team with {flag} {wanted})"
            )
        drop = {a.id for a in have[wanted:]}
        agents = [a for a in agents if a.id not in drop]
    return agents


def _describe_team(agents: list[Agent]) -> str:
    parts = []
    for kind in ("human", "manipulator"):
        n = sum(a.kind == kind for a in agents)
        if n:
            one, many = KIND_WORDS[kind]
            parts.append(f"{n} {one if n == 1 else many}")
    return " and ".join(parts) or "no agents"


def _check_references(spec: MissionSpec, world: World, agents: list[Agent]) -> None:
    ids = {a.id for a in agents}
    for rule in spec.rules:
        agent = getattr(rule, "agent", None)
        if agent is not None and agent not in ids:
            raise InvalidMission(f"unknown agent {agent!r}; the world has {', '.join(sorted(ids))}")
        kind = getattr(rule, "agent_kind", None)
        if ((isinstance(rule, AssignRule) and rule.mode == "only") or isinstance(rule, MostRule)) and kind is not None:
            if not any(a.kind == kind for a in agents):
                one = KIND_WORDS[kind][0]
                raise InvalidMission(
                    f"'{rule.describe()}' needs {'an' if one[0] in 'aeiou' else 'a'} {one}, but the world has none "
                    f"(it has {_describe_team(agents)})"
                )
    colours = sorted({b.color for b in world.blocks})
    for block_rule in spec.blocks:
        if block_rule.color not in colours:
            raise InvalidMission(
                f"there are no {block_rule.color} blocks; the world has {', '.join(colours) or 'no blocks'}"
            )


def _check_colour_clash(spec: MissionSpec, target: Target) -> None:
    """Two parts given different colours that share cells ("red corners and a blue bottom row": the
    bottom corners): which colour those cells get is the person's call, so it is asked back, unless one
    part runs through the cell and the other ends there (a T's top bar and its stem: the top bar's). The
    whole glyph's colour and 'the rest' give way to a part by design; they never clash."""
    named = [(b, select_cells(b.selector, target)) for b in spec.blocks
             if not (b.selector.kind == "all" and not b.selector.also) and not b.selector.negate]
    for k, (a, cells_a) in enumerate(named):
        for b, cells_b in named[k + 1:]:
            # a cell one part runs through and the other ends at is the first's, as in assignment
            shared = {c for c in cells_a & cells_b if _through(c, cells_a) == _through(c, cells_b)}
            if shared and a.color != b.color:
                them = "they" if len(shared) > 1 else "it"
                raise ClarificationNeeded(
                    f"{a.selector.describe().capitalize()} in {a.color} and {b.selector.describe()} in {b.color} "
                    f"share {_cells_phrase(shared)}: which colour should {them} be?")


def _colour_of_cells(spec: MissionSpec, target: Target) -> dict[Cell, str | None]:
    colour: dict[Cell, str | None] = {c: None for c in target.cells}
    # The whole-target colour first, then the specific ones: "in red with blue corners".
    ordered = sorted(spec.blocks, key=lambda r: r.selector.kind != "all" or r.selector.negate)
    through: set[Cell] = set()  # cells a coloured part runs through: one that ends there does not recolour them
    for rule in ordered:
        cells = select_cells(rule.selector, target)
        named = not (rule.selector.kind == "all" and not rule.selector.also) and not rule.selector.negate
        for cell in cells:
            if not (named and cell in through and not _through(cell, cells)):
                colour[cell] = rule.color
        if named:
            through |= {c for c in cells if _through(c, cells)}
    return colour


class _Capability:
    """VOTS-style matching of agents to tasks: skill, reach to the cell, reach to a liftable block."""

    def __init__(self, world: World, estimates: EstimateTable | None = None):
        self.world = world
        self.estimates = estimates
        self._block_reason: dict[tuple[str, str | None], str | None] = {}
        self._colour_at = {(round(b.position_m[0], 4), round(b.position_m[1], 4)): b.color for b in world.blocks}

    def _blocks(self, agent: Agent, colour: str | None) -> str | None:
        key = (agent.id, colour)
        if key not in self._block_reason:
            blocks = [b for b in self.world.blocks if colour is None or b.color == colour]
            liftable = [b for b in blocks if b.mass_kg <= agent.payload_kg]
            reason = None
            if blocks and not liftable:
                reason = f"cannot lift the {colour + ' ' if colour else ''}blocks (payload {agent.payload_kg:g} kg)"
            elif not any(agent.reaches(b.position_m) for b in liftable):
                reason = f"cannot reach any {colour + ' ' if colour else ''}block"
            self._block_reason[key] = reason
        return self._block_reason[key]

    def why_not(self, agent: Agent, cell: Cell, colour: str | None) -> str | None:
        """Why this agent cannot place a block at this cell, or None if it can."""
        if PICK_AND_PLACE not in agent.skills:
            return "has no pick-and-place skill"
        if not agent.reaches(self.world.grid.cell_center_m(cell)):
            return f"cannot reach {_fmt(cell)}"
        return self._blocks(agent, colour) or self._declined(agent, cell, colour)

    def _declined(self, agent: Agent, cell: Cell, colour: str | None) -> str | None:
        """The agent's own word: it declined this cell for every block it was asked about."""
        if self.estimates is None:
            return None
        answers = [a for xy, a in self.estimates.for_cell(agent.id, self.world.grid.cell_center_m(cell))
                   if colour is None or self._colour_at.get(xy) == colour]
        if answers and not any(a.feasible for a in answers):
            return f"declined {_fmt(cell)}: {sorted(a.reason for a in answers)[0] or 'no reason given'}"
        return None


# How precisely a selector names its cells: corners and cells, then rows, columns and halves, then
# strokes, then letters and everything.
_SPECIFIC = {"corners": 3, "top_left_corner": 3, "top_right_corner": 3, "bottom_left_corner": 3,
             "bottom_right_corner": 3, "cells": 3, "top_row": 2, "bottom_row": 2, "middle_row": 2, "left_column": 2,
             "right_column": 2, "center_column": 2, "row": 2, "column": 2, "top_half": 2, "bottom_half": 2,
             "left_half": 2, "right_half": 2, "letter": 0, "all": 0}


def _specificity(selector: Selector) -> int:
    return -1 if selector.negate else min(_SPECIFIC.get(p.kind, 1) for p in selector.parts())


def _through(cell: Cell, cells: set[Cell]) -> bool:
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
        claimants = [(-_specificity(r.selector), not _through(cell, cells_of[id(r)]), k)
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


def _allowed(spec: MissionSpec, target: Target, agents: list[Agent], world: World):
    """Per cell: the assign rules that bind it, and the agents they allow."""
    rules: dict[Cell, list[AssignRule]] = defaultdict(list)
    allowed: dict[Cell, set[str]] = {c: {a.id for a in agents} for c in target.cells}
    for rule, cells in assigned_cells(spec, target):
        ok = {a.id for a in agents if _matches(rule, a) == (rule.mode == "only")}
        for cell in cells:
            allowed[cell] &= ok
            rules[cell].append(rule)
    for a in agents:
        for cell in a.preferences.avoid_cells:
            if tuple(cell) in allowed:
                allowed[tuple(cell)].discard(a.id)
    return rules, allowed


def _placers(spec: MissionSpec, cap: _Capability, agents: list[Agent], target: Target):
    colour = _colour_of_cells(spec, target)
    _, allowed = _allowed(spec, target, agents, cap.world)
    by_id = {a.id: a for a in agents}

    def placers(cell: Cell) -> set[str]:
        return {a for a in allowed[cell] if cap.why_not(by_id[a], cell, colour[cell]) is None}

    return placers, colour


def _servable(spec: MissionSpec, cap: _Capability, agents: list[Agent], target: Target) -> bool:
    placers, _ = _placers(spec, cap, agents, target)
    return all(placers(cell) for cell in target.cells)


_LIMIT_RULES = (MaxBlocksRule, ShareRule, MostRule)


def _rule_cap(rule: MaxBlocksRule | ShareRule | MostRule, agents: list[Agent], target: Target) -> tuple[list[str], int]:
    """The agents a limit rule caps, and how many blocks they may place together: a share is counted
    on this glyph's blocks, and 'most of the blocks' caps the others below half."""
    if isinstance(rule, MostRule):
        return [a.id for a in agents if not _matches(rule, a)], (len(target.cells) - 1) // 2
    n = rule.max_blocks if isinstance(rule, MaxBlocksRule) else rule.max_blocks(len(target.cells))
    return [a.id for a in agents if _matches(rule, a)], n


def _limits(spec: MissionSpec, agents: list[Agent], target: Target) -> list[tuple[frozenset[str], int]]:
    """Every cap on how many blocks a group of agents places: the rules' limits ('at most N', 'at
    most half of the blocks', the others' share under 'most of the blocks') and the agents' own
    preferences."""
    caps = [(frozenset(ids), n) for ids, n in (_rule_cap(r, agents, target) for r in spec.rules
                                               if isinstance(r, _LIMIT_RULES))]
    caps += [(frozenset({a.id}), a.preferences.max_tasks) for a in agents if a.preferences.max_tasks is not None]
    return [(ids, n) for ids, n in caps if ids]


def _limits_hold(spec: MissionSpec, agents: list[Agent], target: Target, can: dict[Cell, set[str]]) -> bool:
    """Can the limits hold at this position, `can` saying who can place each cell? Not when more
    cells than a group may place can be placed by that group alone (the arm that reaches only the
    bottom rows, limited to 4 blocks), nor when the cells only limited agents can place outnumber all
    their limits together (disjoint groups)."""
    caps = _limits(spec, agents, target)
    if not caps:
        return True
    if any(sum(1 for who in can.values() if who <= ids) > n for ids, n in caps):
        return False
    groups = [ids for ids, _ in caps]
    disjoint = all(not (a & b) for k, a in enumerate(groups) for b in groups[k + 1:])
    limited = frozenset().union(*groups)
    return not disjoint or sum(1 for who in can.values() if who <= limited) <= sum(n for _, n in caps)


def _limit_words(rule: MaxBlocksRule | ShareRule | MostRule, target: Target) -> str:
    """A share said with the count it comes to for this glyph: 'the human places at most half of the
    blocks (5 of 11)'."""
    if isinstance(rule, ShareRule):
        n = len(target.cells)
        return f"{rule.describe()} ({rule.max_blocks(n)} of {n})"
    return rule.describe()


def _check_limits(spec: MissionSpec, cap: _Capability, agents: list[Agent], target: Target) -> None:
    """Limits that cannot hold wherever the glyph goes, said with the count: 'the T needs 11 blocks;
    the limits let the agents place at most 6'."""
    placers, _ = _placers(spec, cap, agents, target)
    can = {cell: placers(cell) for cell in target.cells}
    if _limits_hold(spec, agents, target, can):
        return
    rules = [_limit_words(r, target) for r in spec.rules if isinstance(r, _LIMIT_RULES)]
    caps = _limits(spec, agents, target)
    what = target.describe().split(" in the ")[0]
    worst = max(caps, key=lambda c: sum(1 for who in can.values() if who <= c[0]) - c[1])
    only = [cell for cell, who in can.items() if who <= worst[0]]
    if len(only) > worst[1]:
        names = " and ".join(sorted({_agent_name(a) for a in agents if a.id in worst[0]}))
        reason = f"{len(only)} cells of {what} can be placed only by {names}, who may place at most {worst[1]}"
        # The rules that gave those cells to the limited agents are half of the conflict.
        binding, _ = _allowed(spec, target, agents, cap.world)
        given = [r.describe() for r in spec.rules if isinstance(r, AssignRule)
                 and any(r in binding[cell] for cell in only)]
        rules = given + rules
    else:
        reason = f"{what} needs {len(target.cells)} blocks; the limits let the agents place at most " \
                 f"{sum(n for _, n in caps)}"
    shown = " and ".join(f"'{r}'" for r in rules) or "the agents' own limits"
    raise InfeasibleMission(f"{shown}: {reason}", conflicts=rules or [reason])


def _check_supply(spec: MissionSpec, cap: _Capability, agents: list[Agent], target: Target, supply: Supply) -> None:
    placers, colour = _placers(spec, cap, agents, target)
    if supply.enough(target, placers, colour):
        return
    what = target.describe().split(" in the ")[0]
    reason = shortfall(supply, target, placers, colour, what)
    rules = [r.describe() for r in spec.rules if isinstance(r, AssignRule)]
    rules += [f"{b.selector.describe()} in {b.color}" for b in spec.blocks]
    if not rules:
        raise InvalidMission(reason)
    shown = " and ".join(f"'{r}'" for r in rules)
    raise InfeasibleMission(f"{shown}: {reason}", conflicts=rules + [reason])


def _unreachable_summary(agent: Agent, cells: set[Cell], world: World) -> str:
    """'cannot reach row 0' when the agent reaches no cell of that row, else the cells."""
    rows = {r for _, r in cells}
    if len(rows) == 1:
        row = next(iter(rows))
        if not any(agent.reaches(world.grid.cell_center_m((c, row))) for c in range(world.grid.cols)):
            return f"cannot reach row {row}"
    return f"cannot reach {_cells_phrase(cells)}"


def _check_capability(spec: MissionSpec, cap: _Capability, agents: list[Agent], target: Target) -> None:
    world = cap.world
    colour = _colour_of_cells(spec, target)
    rules, allowed = _allowed(spec, target, agents, world)
    by_id = {a.id: a for a in agents}
    nobody: set[Cell] = set()
    conflicts: dict[tuple[str, ...], dict[str, set[Cell]]] = {}
    other_reasons: dict[tuple[str, ...], dict[str, str]] = {}
    for cell in target.cells:
        if any(cap.why_not(a, cell, colour[cell]) is None for a in agents):
            if not any(cap.why_not(by_id[a], cell, colour[cell]) is None for a in allowed[cell]):
                key = tuple(r.describe() for r in rules[cell]) or ("their preferences",)
                for a in allowed[cell] or set():
                    reason = cap.why_not(by_id[a], cell, colour[cell]) or ""
                    if reason.startswith("cannot reach ["):
                        conflicts.setdefault(key, {}).setdefault(a, set()).add(cell)
                    else:
                        other_reasons.setdefault(key, {})[a] = reason
                if not allowed[cell]:
                    conflicts.setdefault(key, {})
        else:
            nobody.add(cell)
    if nobody:
        what = _cells_phrase(nobody)
        coloured = {colour[c] for c in nobody} - {None}
        extra = f" with a {'/'.join(sorted(coloured))} block" if coloured else ""
        them = "them" if len(nobody) > 1 else "it"
        declines = sorted({f"{_agent_name(a)} {why}" for c in nobody for a in agents
                           if (why := cap.why_not(a, c, colour[c]) or "").startswith("declined ")})
        if declines:
            shown = "; ".join(declines[:3]) + (" ..." if len(declines) > 3 else "")
            raise InvalidMission(f"nobody can place a block at {what}{extra}: {shown}; no other agent reaches {them}")
        raise InvalidMission(f"nobody can place a block at {what}{extra}: no agent reaches {them}")
    for key in {**conflicts, **other_reasons}:  # a rule may conflict with reach, or only with other reasons
        per_agent = conflicts.get(key, {})
        reasons = [
            f"{_agent_name(by_id[a])} {_unreachable_summary(by_id[a], cells, world)}" for a, cells in sorted(per_agent.items())
        ]
        reasons += [f"{_agent_name(by_id[a])} {r}" for a, r in sorted(other_reasons.get(key, {}).items())]
        rules_text = " and ".join(f"'{k}'" for k in key)
        if not reasons:
            raise InfeasibleMission(f"{rules_text} leave no agent allowed to place some cells", conflicts=list(key))
        raise InfeasibleMission(f"{rules_text} conflicts with '{'; '.join(reasons)}'", conflicts=list(key) + reasons)


def _agent_name(agent: Agent) -> str:
    word = "the human" if agent.kind == "human" else "the robot"
    return f"{word} {agent.id}"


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
    to_first = {c for c in shared if any(_through(c, a) for a in firsts) and not any(_through(c, b) for b in thens)}
    to_then = {c for c in shared if any(_through(c, b) for b in thens) and not any(_through(c, a) for a in firsts)}
    return [((a - b - to_then) | (a & b & to_first), (b - a - to_first) | (a & b & to_then))
            for a in firsts for b in thens]


def _order_pairs(spec: MissionSpec, target: Target):
    """(cells before, cells after, the rule in words) for every order and every step of a sequence."""
    for rule in spec.rules:
        if isinstance(rule, OrderRule):
            for first, then in order_cells(rule, target):
                yield first - then, then - first, rule
        elif isinstance(rule, SequenceRule):
            groups = sequence_groups(rule, target)
            for a, b in zip(groups, groups[1:]):
                yield a, b, rule


def _check_order_cycles(spec: MissionSpec, target: Target) -> None:
    edges: dict[Cell, list[tuple[Cell, str]]] = defaultdict(list)
    for early, late, rule in _order_pairs(spec, target):
        for a in early:
            for b in late:
                edges[a].append((b, rule.describe()))
    state: dict[Cell, int] = {}
    path: list[Cell] = []
    via: list[str] = []  # via[i] is the rule of the edge path[i] -> path[i + 1]

    def visit(node: Cell) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt, why in edges.get(node, ()):
            if state.get(nxt) == 1:
                return via[path.index(nxt):] + [why]
            if state.get(nxt) is None:
                via.append(why)
                found = visit(nxt)
                if found:
                    return found
                via.pop()
        state[node] = 2
        path.pop()
        return None

    for node in list(edges):
        if state.get(node) is None:
            found = visit(node)
            if found:
                names = list(dict.fromkeys(found))
                raise InvalidMission(
                    "the order rules form a cycle: " + " and ".join(f"'{n}'" for n in names) + " cannot all hold",
                    conflicts=names,
                )


def _sources(world: World, agents: list[Agent], by_colour: bool) -> list[tuple[cp.Source, list[Block], frozenset[str]]]:
    """Interchangeable blocks: same stock, same colour (when colours matter), same agents reach them."""
    groups: dict[tuple, list[Block]] = defaultdict(list)
    for b in world.blocks:
        reach = frozenset(a.id for a in agents if a.reaches(b.position_m) and b.mass_kg <= a.payload_kg)
        if reach:
            groups[(b.stock, b.color if by_colour else None, reach)].append(b)
    out = []
    for (stock, colour, reach), blocks in groups.items():
        # Nearest the grid first: the assembler hands blocks out in this order.
        blocks.sort(key=lambda b: (math.dist(b.position_m, world.grid.origin_m), b.id))
        suffix = f"_{colour}" if colour else ""
        sid = f"{stock}{suffix}_{'_'.join(sorted(reach))}"
        out.append((cp.Source(id=sid, zone=stock, block_ids=[b.id for b in blocks]), blocks, reach))
    return out


def _rule_selectors(rule) -> list[Selector]:
    return {
        AssignRule: lambda r: [r.selector],
        OrderRule: lambda r: [r.first, r.then_selector()],
        DeadlineRule: lambda r: [r.selector],
        SequenceRule: lambda r: [s.selector for s in r.steps],
    }.get(type(rule), lambda r: [])(rule)


def _parts_drawn(spec: MissionSpec, target: Target) -> bool:
    """Does every part the rules and colours name select some cell of this drawing?"""
    selectors = [sel for rule in spec.rules for sel in _rule_selectors(rule)] + [b.selector for b in spec.blocks]
    return all(select_cells(sel, target) for sel in selectors)


def ground(spec: MissionSpec, world: World, *, estimates: EstimateTable | None = None) -> Grounded:
    if spec.goal is None:
        if spec.clarification:
            raise ClarificationNeeded(spec.clarification)
        raise NotUnderstood(spec.unsupported or "the mission has no goal")
    agents = _team(spec, world)
    _check_references(spec, world, agents)
    cap = _Capability(world, estimates)
    supply = Supply(world, agents)

    drawn: dict[tuple[str, int], bool] = {}

    def acceptable(t: Target) -> bool:
        # "the four corners" of an O: a font whose drawing lacks a part a rule names is no choice
        if not drawn.setdefault((t.font, t.scale), _parts_drawn(spec, t)):
            return False
        # Who can place each cell is worked out once per position, for all three checks.
        placers, colour = _placers(spec, cap, agents, t)
        can = {cell: placers(cell) for cell in t.cells}
        return all(can.values()) and supply.enough(t, lambda cell: can[cell], colour) \
            and _limits_hold(spec, agents, t, can)

    # The largest glyph the blocks allow: the blocks of the rules' colours, within reach of the
    # agents the rules allow (with "only the robot", the robot's stock).
    target = place_goal(spec.goal, world, acceptable=acceptable)
    free_size = isinstance(spec.goal, GlyphGoal) and spec.goal.scale is None and spec.goal.height_cells is None
    if free_size and not acceptable(target):
        # Nothing fits every rule: explain it for the smallest glyph, the one closest to fitting.
        target = place_goal(spec.goal.model_copy(update={"size": "smallest"}), world,
                            acceptable=lambda t: _servable(spec, cap, agents, t))

    for rule in spec.rules:
        for sel in _rule_selectors(rule):
            if not select_cells(sel, target):
                raise InvalidMission(f"'{rule.describe()}': {sel.describe()} selects no cell of {target.describe().split(' in the ')[0]}")
    for block_rule in spec.blocks:
        if not select_cells(block_rule.selector, target):
            raise InvalidMission(f"'{block_rule.selector.describe()} in {block_rule.color}' selects no cell of the target")

    _check_colour_clash(spec, target)
    colour = _colour_of_cells(spec, target)
    for c in sorted({v for v in colour.values() if v}):
        need = sum(1 for v in colour.values() if v == c)
        have = sum(1 for b in world.blocks if b.color == c)
        if need > have:
            raise InvalidMission(f"the plan needs {need} {c} blocks; the world has {have}")
    _check_capability(spec, cap, agents, target)
    _check_supply(spec, cap, agents, target, supply)
    _check_limits(spec, cap, agents, target)
    _check_order_cycles(spec, target)
    problem, queries = _build_problem(spec, cap, agents, target, colour)
    return Grounded(target=target, problem=problem, agents=tuple(agents), estimate_queries=queries)


MAX_OPTIONS = 20_000
NEAREST_AGENTS = 6


def _centroid(blocks: list[Block]) -> tuple[float, float]:
    x = sum(b.position_m[0] for b in blocks) / len(blocks)
    y = sum(b.position_m[1] for b in blocks) / len(blocks)
    return x, y


def _detour(agent: Agent, centre: tuple[float, float], cell_point) -> float:
    return math.dist(agent.home_m, centre) + math.dist(centre, cell_point)


Candidates = dict[Cell, list[tuple[Agent, list[tuple[cp.Source, list[Block]]]]]]


def _option(agent: Agent, source: cp.Source, blocks: list[Block], cell: Cell, point,
            slowest: _SlowestBlocks) -> tuple[TaskEstimate, TaskEstimate, EstimateQuery]:
    """An option's built-in estimate: the longest over the source's blocks (which every block then
    meets), the worst effort, and the question for the agent about that farthest block. Only the
    blocks that can be the slowest or the most strenuous are estimated (`_SlowestBlocks`)."""
    kept = slowest.blocks(agent, source, blocks, point)
    estimates = [estimate_task(agent, b.position_m, point) for b in kept]
    far = max(range(len(kept)), key=lambda i: (estimates[i].duration_s, kept[i].id))
    effort = max(estimates, key=lambda e: e.effort)
    return estimates[far], effort, EstimateQuery(agent.id, source.id, cell, kept[far].position_m, point)


def _candidates(spec: MissionSpec, cap: _Capability, agents: list[Agent], target: Target, colour: dict, sources) -> Candidates:
    """Every capable agent per cell, with every source it can draw a block of the right colour from
    (and that it did not decline)."""
    source_colour = {s.id: blocks[0].color for s, blocks, _ in sources}
    usable: dict[tuple[str, str | None], list] = {}  # the same for every cell of one colour
    slowest = _SlowestBlocks()
    out: Candidates = {}
    for cell in target.cells:
        out[cell] = []
        point = cap.world.grid.cell_center_m(cell)
        for agent in agents:
            if cap.why_not(agent, cell, colour[cell]) is not None:
                continue
            key = (agent.id, colour[cell])
            if key not in usable:
                usable[key] = [
                    (source, blocks) for source, blocks, reach in sources
                    if agent.id in reach and not (colour[cell] and source_colour[source.id] != colour[cell])
                ]
            mine = usable[key]
            if cap.estimates is not None:
                mine = [(s, b) for s, b in mine if (answer := cap.estimates.get(
                    _option(agent, s, b, cell, point, slowest)[2])) is None or answer.feasible]
            if mine:
                out[cell].append((agent, mine))
    return out


def _prune(candidates: Candidates, allowed: dict[Cell, set[str]], grid, share: int) -> Candidates:
    """Per task the nearest agents the rules allow, each with the sources of least detour that hold
    `share` blocks."""
    out: Candidates = {}
    centres: dict[str, tuple[float, float]] = {}
    for cell, per_agent in candidates.items():
        point = grid.cell_center_m(cell)
        kept = sorted((ua for ua in per_agent if ua[0].id in allowed[cell]), key=lambda ua: math.dist(ua[0].base_m, point))
        out[cell] = []
        for agent, usable in kept[:NEAREST_AGENTS]:
            for source, blocks in usable:
                if source.id not in centres:
                    centres[source.id] = _centroid(blocks)
            chosen, held = [], 0
            for source, blocks in sorted(usable, key=lambda sb: _detour(agent, centres[sb[0].id], point)):
                if held >= share:
                    break
                chosen.append((source, blocks))
                held += len(blocks)
            out[cell].append((agent, chosen))
    return out


def _size(candidates: Candidates) -> int:
    return sum(len(usable) for per_agent in candidates.values() for _, usable in per_agent)


def _build_problem(spec: MissionSpec, cap: _Capability, agents: list[Agent], target: Target,
                   colour: dict) -> tuple[cp.SchedulingProblem, tuple[EstimateQuery, ...]]:
    """Every (task, agent, source) is an option. Past MAX_OPTIONS the model is too big to solve well
    in seconds, so options are pruned to the nearest agents and sources, as little as still leaves
    a complete greedy schedule; the problem's notes say so."""
    world = cap.world
    sources = _sources(world, agents, by_colour=any(v for v in colour.values()))
    full = _candidates(spec, cap, agents, target, colour, sources)
    if _size(full) <= MAX_OPTIONS:
        return _assemble(spec, world, agents, target, full, sources, notes=[], estimates=cap.estimates)
    _, allowed = _allowed(spec, target, agents, world)
    fair = math.ceil(len(target.cells) / len(agents))
    for factor in (2, 4, 8, 16):
        pruned = _prune(full, allowed, world.grid, share=factor * fair)
        if not _blocks_cover_tasks(pruned):
            continue
        note = (
            f"{_size(full)} (task, agent, source) options were cut to {_size(pruned)}: each task keeps its "
            f"{NEAREST_AGENTS} nearest allowed agents, each with the sources of least detour holding {factor * fair} blocks; "
            "optimality is with respect to that reduced choice"
        )
        return _assemble(spec, world, agents, target, pruned, sources, notes=[note], estimates=cap.estimates)
    return _assemble(spec, world, agents, target, full, sources, notes=[], estimates=cap.estimates)


def _blocks_cover_tasks(candidates: Candidates) -> bool:
    """Can every task still get its own block? A max flow from tasks through their sources."""
    flow = max_flow.SimpleMaxFlow()
    cells = list(candidates)
    source_ids: dict[str, int] = {}
    capacity: dict[str, int] = {}
    sink = 1 + len(cells)
    for i, cell in enumerate(cells, start=1):
        flow.add_arc_with_capacity(0, i, 1)
        for _, usable in candidates[cell]:
            for source, blocks in usable:
                if source.id not in source_ids:
                    source_ids[source.id] = sink + 1 + len(source_ids)
                    capacity[source.id] = len(blocks)
                flow.add_arc_with_capacity(i, source_ids[source.id], 1)
    for sid, node in source_ids.items():
        flow.add_arc_with_capacity(node, sink, capacity[sid])
    return flow.solve(0, sink) == flow.OPTIMAL and flow.optimal_flow() == len(cells)


class _SlowestBlocks:
    """The blocks of a source that may take an agent longest, or strain it most, to bring to a cell.

    An estimate grows with the distances home -> block and block -> cell (duration) and with
    home -> block, block -> cell and base -> block (effort), and depends on the block through
    nothing else. So the largest duration and the largest effort over a source are reached among
    the blocks that no other block matches or beats on all three distances: estimating only those
    gives the same figures with a fraction of the estimates (a big world has many blocks per source)."""

    def __init__(self) -> None:
        self._fixed: dict[tuple[str, str], list[tuple[float, float, Block]]] = {}

    def blocks(self, agent: Agent, source: cp.Source, blocks: list[Block], cell_point) -> list[Block]:
        key = (agent.id, source.id)
        if key not in self._fixed:
            # The cell-independent distances, largest home -> block first.
            fixed = [(math.dist(agent.home_m, b.position_m), math.dist(agent.base_m, b.position_m), b) for b in blocks]
            self._fixed[key] = sorted(fixed, key=lambda f: (-f[0], -f[1]))
        front: list[tuple[float, float, float]] = []
        kept = []
        for to_block, from_base, block in self._fixed[key]:
            to_cell = math.dist(block.position_m, cell_point)
            # Every block already kept is at least as far from home; is one also at least as far on both others?
            if any(c >= to_cell and b >= from_base for _, c, b in front):
                continue
            front.append((to_block, to_cell, from_base))
            kept.append(block)
        return kept


def _assemble(spec, world, agents, target, candidates: Candidates, sources, notes: list[str],
              estimates: EstimateTable | None = None) -> tuple[cp.SchedulingProblem, tuple[EstimateQuery, ...]]:
    grid = world.grid
    slowest = _SlowestBlocks()
    _, allowed_by_pref = _allowed(MissionSpec(goal=spec.goal), target, agents, world)
    used = {source.id for per_agent in candidates.values() for _, usable in per_agent for source, _ in usable}
    tasks = []
    queries: list[EstimateQuery] = []
    booked_from: list[tuple[str, str]] = []
    for cell in target.cells:
        point = grid.cell_center_m(cell)
        options = []
        for agent, usable in candidates[cell]:
            for source, blocks in usable:
                built_in, effort, query = _option(agent, source, blocks, cell, point, slowest)
                duration_s, origin = booked_duration_s(agent, built_in, estimates.get(query) if estimates else None)
                queries.append(query)
                booked_from.append((agent.id, origin))
                options.append(
                    cp.Option(
                        agent_id=agent.id,
                        source_id=source.id,
                        duration_ms=math.ceil(duration_s * 1000),
                        effort_millipoints=round(effort.effort * 1000),
                    )
                )
        if not options:  # every agent declined every block it could bring here
            raise InvalidMission(f"nobody can place a block at {_cells_phrase({cell})}: the agents that reach it declined it")
        tasks.append(cp.Task(id=task_id(cell), cell=cell, label=_fmt(cell), options=options))
    if estimates is not None:
        notes = notes + duration_notes(agents, booked_from, _declines(agents, estimates), estimates.timeout_s)

    def tasks_of(selector) -> list[str]:
        return _task_ids(select_cells(selector, target))

    constraints: list = []
    if len(agents) > 1:
        constraints.append(cp.ExclusiveZones(id="stock_zones", description="one agent at a time in each stock area"))
    kinds = {a.kind for a in agents}
    separation = next((r for r in reversed(spec.rules) if isinstance(r, SeparationRule)), None)
    radius = separation.min_cells if separation else 1
    if kinds == {"human", "manipulator"}:
        cells = list(target.cells)
        pairs = [
            (task_id(a), task_id(b))
            for i, a in enumerate(cells)
            for b in cells[i + 1 :]
            if max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= radius
        ]
        description = (
            separation.describe() if separation
            else "a person and an arm never work on the same or adjacent cells at the same time"
        )
        if pairs:
            constraints.append(cp.Separation(id="separation", description=description, pairs=pairs))

    bound = {id(rule): cells for rule, cells in assigned_cells(spec, target)}
    for i, rule in enumerate(spec.rules, start=1):
        cid, text = f"rule{i}", rule.describe()
        if isinstance(rule, AssignRule):
            ok = [a.id for a in agents if _matches(rule, a) == (rule.mode == "only")]
            task_ids = [task_id(c) for c in sorted(bound[id(rule)], key=lambda c: (c[1], c[0]))]
            constraints.append(cp.AllowedAgents(id=cid, description=text, task_ids=task_ids, agent_ids=ok))
        elif isinstance(rule, OrderRule):
            pairs = order_cells(rule, target)
            for k, (first, then) in enumerate(pairs, start=1):
                constraints.append(cp.Order(id=cid if len(pairs) == 1 else f"{cid}_{k}", description=text,
                                            first=_task_ids(first), then=_task_ids(then)))
        elif isinstance(rule, SequenceRule):
            groups = [sorted(map(task_id, sorted(g, key=lambda c: (c[1], c[0])))) for g in sequence_groups(rule, target)]
            for k, (a, b) in enumerate(zip(groups, groups[1:]), start=1):
                constraints.append(cp.Order(id=f"{cid}_{k}", description=f"{text} (step {k})", first=a, then=b))
        elif isinstance(rule, _LIMIT_RULES):
            ids, n = _rule_cap(rule, agents, target)
            if ids:
                constraints.append(cp.MaxTasks(id=cid, description=_limit_words(rule, target), agent_ids=ids,
                                               max_tasks=n))
        elif isinstance(rule, DeadlineRule):
            constraints.append(
                cp.Deadline(id=cid, description=text, task_ids=tasks_of(rule.selector), deadline_ms=round(rule.within_s * 1000))
            )
    for agent in agents:
        if agent.preferences.max_tasks is not None:
            constraints.append(
                cp.MaxTasks(
                    id=f"pref_{agent.id}_max", agent_ids=[agent.id], max_tasks=agent.preferences.max_tasks,
                    description=f"{agent.id} prefers to place at most {agent.preferences.max_tasks} blocks",
                )
            )
        avoided = [task_id(c) for c in target.cells if agent.id not in allowed_by_pref[c]]
        if avoided:
            constraints.append(
                cp.AllowedAgents(
                    id=f"pref_{agent.id}_avoid", task_ids=avoided, agent_ids=[a.id for a in agents if a.id != agent.id],
                    description=f"{agent.id} prefers not to place {_cells_phrase({tuple(map(int, t.split('_')[1:])) for t in avoided})}",
                )
            )

    objective = cp.Objective(
        time_weight=spec.objective.time, effort_weight=spec.objective.effort, balance_weight=spec.objective.balance
    )
    return cp.SchedulingProblem(
        name=target.describe(),
        agents=[cp.Agent(id=a.id, kind=a.kind) for a in agents],
        sources=[s for s, _, _ in sources if s.id in used],
        tasks=tasks,
        constraints=constraints,
        objective=objective,
        notes=notes,
    ), tuple(queries) if estimates is not None else ()


def _declines(agents: list[Agent], estimates: EstimateTable) -> list[tuple[str, str]]:
    """(agent, reason) for every option a member of the team declined while this was grounded."""
    team = {a.id for a in agents}
    return [(key[0], a.reason or "no reason given") for key, a in estimates.answers.items()
            if not a.feasible and key[0] in team]
