"""Grounding: MissionSpec + World + the table as it is -> SchedulingProblem, with every check that
needs the world.

A mission is planned for the table as it is (`table`, the live table's snapshot; without one, the
world's start with every block in its stock): cells already holding the right block need no task,
blocks where the target does not want them are cleared first, and the blocks lying free are taken
where they lie (table_plan.py). Capability matching follows the VOTS idea (capability.py); the
rules are read against the target in rules.py and become the problem's constraints in problem.py.
Failures are MissionErrors with the precise reason.

Given an `EstimateTable` (what the live agents answered, estimates.py), an option an agent declined
is dropped, and a cell it declined for every block it could use is not its cell (so a glyph moves
where its cells can be served, and explanations quote the agent); answered durations are booked,
and the problem's notes say whose durations they are. Grounded.estimate_queries then lists the
questions the options raise, for whoever asks the agents.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import cp_models as cp
from planner_service.domain.spec import AssignRule, GlyphGoal, MinBlocksRule, MissionSpec, MostRule
from planner_service.domain.table import TableState
from planner_service.domain.targets import Target, place_goal, select_cells
from planner_service.domain.world import Agent, Cell, World
from planner_service.errors import ClarificationNeeded, InfeasibleMission, InvalidMission, NotUnderstood

from .capability import Capability
from .estimates import EstimateQuery, EstimateTable
from .problem import build_problem
from .rules import (
    KIND_WORDS,
    LIMIT_RULES,
    agent_name,
    allowed_agents,
    cells_phrase,
    colour_of_cells,
    fmt_cell,
    limit_words,
    limits,
    limits_hold,
    order_pairs,
    rule_selectors,
    runs_through,
    task_id,
)
from .supply import Supply, shortfall
from .table_plan import TablePlan, plan_table

__all__ = ["Grounded", "ground", "task_id"]


@dataclass(frozen=True)
class Grounded:
    target: Target
    problem: cp.SchedulingProblem
    agents: tuple[Agent, ...]
    estimate_queries: tuple[EstimateQuery, ...] = ()  # only when grounded with an EstimateTable
    table: TablePlan | None = field(default=None, compare=False)  # what the table meant for the target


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
        if ((isinstance(rule, AssignRule) and rule.mode == "only") or isinstance(rule, MostRule | MinBlocksRule)) \
                and kind is not None:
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
            shared = {c for c in cells_a & cells_b if runs_through(c, cells_a) == runs_through(c, cells_b)}
            if shared and a.color != b.color:
                them = "they" if len(shared) > 1 else "it"
                raise ClarificationNeeded(
                    f"{a.selector.describe().capitalize()} in {a.color} and {b.selector.describe()} in {b.color} "
                    f"share {cells_phrase(shared)}: which colour should {them} be?")


def _placers(spec: MissionSpec, cap: Capability, agents: list[Agent], target: Target):
    colour = colour_of_cells(spec, target)
    _, allowed = allowed_agents(spec, target, agents, cap.world)
    by_id = {a.id: a for a in agents}

    def placers(cell: Cell) -> set[str]:
        return {a for a in allowed[cell] if cap.why_not(by_id[a], cell, colour[cell]) is None}

    return placers, colour


def _servable(spec: MissionSpec, reading: _TableReading, agents: list[Agent], target: Target) -> bool:
    plan, cap, _ = reading.of(spec, target)
    placers, _ = _placers(spec, cap, agents, target)
    return all(placers(cell) for cell in plan.cells)


def _check_limits(spec: MissionSpec, cap: Capability, agents: list[Agent], target: Target, cells: list[Cell]) -> None:
    """Limits that cannot hold wherever the glyph goes, said with the count: 'the T needs 11 blocks;
    the limits let the agents place at most 6'."""
    placers, _ = _placers(spec, cap, agents, target)
    can = {cell: placers(cell) for cell in cells}
    if limits_hold(spec, agents, target, can):
        return
    rules = [limit_words(r, target) for r in spec.rules if isinstance(r, LIMIT_RULES)]
    caps = limits(spec, agents, target)
    what = target.describe().split(" in the ")[0]
    more = [r for r in spec.rules if isinstance(r, MinBlocksRule) and r.min_blocks > len(target.cells)]
    if more:  # 'at least 12' of an L's 9 blocks: no split of the blocks gives it
        raise InfeasibleMission(f"'{more[0].describe()}': {what} needs only {len(target.cells)} blocks",
                                conflicts=[more[0].describe()])
    worst = max(caps, key=lambda c: sum(1 for who in can.values() if who <= c[0]) - c[1])
    only = [cell for cell, who in can.items() if who <= worst[0]]
    if len(only) > worst[1]:
        names = " and ".join(sorted({agent_name(a) for a in agents if a.id in worst[0]}))
        reason = f"{len(only)} cells of {what} can be placed only by {names}, who may place at most {worst[1]}"
        # The rules that gave those cells to the limited agents are half of the conflict.
        binding, _ = allowed_agents(spec, target, agents, cap.world)
        given = [r.describe() for r in spec.rules if isinstance(r, AssignRule)
                 and any(r in binding[cell] for cell in only)]
        rules = given + rules
    else:
        reason = f"{what} needs {len(target.cells)} blocks; the limits let the agents place at most " \
                 f"{sum(n for _, n in caps)}"
    shown = " and ".join(f"'{r}'" for r in rules) or "the agents' own limits"
    raise InfeasibleMission(f"{shown}: {reason}", conflicts=rules or [reason])


def _check_supply(spec: MissionSpec, cap: Capability, agents: list[Agent], target: Target, supply: Supply,
                  cells: list[Cell]) -> None:
    placers, colour = _placers(spec, cap, agents, target)
    if supply.enough(cells, placers, colour):
        return
    what = target.describe().split(" in the ")[0]
    reason = shortfall(supply, cells, placers, colour, what)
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
    return f"cannot reach {cells_phrase(cells)}"


def _check_capability(spec: MissionSpec, cap: Capability, agents: list[Agent], target: Target,
                      cells: list[Cell]) -> None:
    world = cap.world
    colour = colour_of_cells(spec, target)
    rules, allowed = allowed_agents(spec, target, agents, world)
    by_id = {a.id: a for a in agents}
    nobody: set[Cell] = set()
    conflicts: dict[tuple[str, ...], dict[str, set[Cell]]] = {}
    other_reasons: dict[tuple[str, ...], dict[str, str]] = {}
    for cell in cells:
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
        what = cells_phrase(nobody)
        coloured = {colour[c] for c in nobody} - {None}
        extra = f" with a {'/'.join(sorted(coloured))} block" if coloured else ""
        them = "them" if len(nobody) > 1 else "it"
        declines = sorted({f"{agent_name(a)} {why}" for c in nobody for a in agents
                           if (why := cap.why_not(a, c, colour[c]) or "").startswith("declined ")})
        if declines:
            shown = "; ".join(declines[:3]) + (" ..." if len(declines) > 3 else "")
            raise InvalidMission(f"nobody can place a block at {what}{extra}: {shown}; no other agent reaches {them}")
        raise InvalidMission(f"nobody can place a block at {what}{extra}: no agent reaches {them}")
    for key in {**conflicts, **other_reasons}:  # a rule may conflict with reach, or only with other reasons
        per_agent = conflicts.get(key, {})
        reasons = [
            f"{agent_name(by_id[a])} {_unreachable_summary(by_id[a], cells, world)}" for a, cells in sorted(per_agent.items())
        ]
        reasons += [f"{agent_name(by_id[a])} {r}" for a, r in sorted(other_reasons.get(key, {}).items())]
        rules_text = " and ".join(f"'{k}'" for k in key)
        if not reasons:
            raise InfeasibleMission(f"{rules_text} leave no agent allowed to place some cells", conflicts=list(key))
        raise InfeasibleMission(f"{rules_text} conflicts with '{'; '.join(reasons)}'", conflicts=list(key) + reasons)


def _check_order_cycles(spec: MissionSpec, target: Target) -> None:
    edges: dict[Cell, list[tuple[Cell, str]]] = defaultdict(list)
    for early, late, rule in order_pairs(spec, target):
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


def _parts_drawn(spec: MissionSpec, target: Target) -> bool:
    """Does every part the rules and colours name select some cell of this drawing?"""
    selectors = [sel for rule in spec.rules for sel in rule_selectors(rule)] + [b.selector for b in spec.blocks]
    return all(select_cells(sel, target) for sel in selectors)


class _TableReading:
    """The table read against each target position grounding tries, with the capability and supply
    those blocks give; one shared reading while no block stands on the grid (the common case)."""

    def __init__(self, world: World, table: TableState, agents: list[Agent], estimates: EstimateTable | None):
        self.world, self.table, self.agents, self.estimates = world, table, agents, estimates
        self.empty_grid = not table.on_cells()
        self._by_blocks: dict[tuple, tuple[Capability, Supply]] = {}

    def of(self, spec: MissionSpec, target: Target) -> tuple[TablePlan, Capability, Supply]:
        plan = plan_table(self.world, self.table, target.cells, colour_of_cells(spec, target), self.agents)
        key = () if self.empty_grid else tuple(sorted((b.id, b.position_m) for b in plan.blocks))
        if key not in self._by_blocks:
            self._by_blocks[key] = (Capability(self.world, self.estimates, plan.blocks),
                                    Supply(self.world, self.agents, plan.blocks))
        return (plan, *self._by_blocks[key])


def _check_table(plan: TablePlan, world: World) -> None:
    if plan.stuck:
        shown = "; ".join(f"block {b} on {fmt_cell(c)}" for b, c in plan.stuck[:4])
        raise InvalidMission(f"the grid holds blocks nobody can take away ({shown}): no agent that reaches them "
                             "reaches a free stock slot")


def ground(spec: MissionSpec, world: World, *, estimates: EstimateTable | None = None,
           table: TableState | None = None) -> Grounded:
    if spec.goal is None:
        if spec.clarification:
            raise ClarificationNeeded(spec.clarification)
        raise NotUnderstood(spec.unsupported or "the mission has no goal")
    agents = _team(spec, world)
    _check_references(spec, world, agents)
    reading = _TableReading(world, table or TableState.initial(world), agents, estimates)

    drawn: dict[tuple[str, int], bool] = {}

    def acceptable(t: Target) -> bool:
        # "the four corners" of an O: a font whose drawing lacks a part a rule names is no choice
        if not drawn.setdefault((t.font, t.scale), _parts_drawn(spec, t)):
            return False
        plan, cap, supply = reading.of(spec, t)
        # Who can place each cell is worked out once per position, for all three checks.
        placers, colour = _placers(spec, cap, agents, t)
        can = {cell: placers(cell) for cell in plan.cells}
        return not plan.stuck and all(can.values()) and supply.enough(plan.cells, lambda cell: can[cell], colour) \
            and limits_hold(spec, agents, t, can)

    # The largest glyph the blocks allow: the blocks of the rules' colours, within reach of the
    # agents the rules allow (with "only the robot", the robot's stock).
    target = place_goal(spec.goal, world, acceptable=acceptable)
    free_size = isinstance(spec.goal, GlyphGoal) and spec.goal.scale is None and spec.goal.height_cells is None
    if free_size and not acceptable(target):
        # Nothing fits every rule: explain it for the smallest glyph, the one closest to fitting.
        target = place_goal(spec.goal.model_copy(update={"size": "smallest"}), world,
                            acceptable=lambda t: _servable(spec, reading, agents, t))

    for rule in spec.rules:
        for sel in rule_selectors(rule):
            if not select_cells(sel, target):
                raise InvalidMission(f"'{rule.describe()}': {sel.describe()} selects no cell of {target.describe().split(' in the ')[0]}")
    for block_rule in spec.blocks:
        if not select_cells(block_rule.selector, target):
            raise InvalidMission(f"'{block_rule.selector.describe()} in {block_rule.color}' selects no cell of the target")

    _check_colour_clash(spec, target)
    colour = colour_of_cells(spec, target)
    plan, cap, supply = reading.of(spec, target)
    _check_table(plan, world)
    for c in sorted({v for v in colour.values() if v}):
        need = sum(1 for cell in plan.cells if colour[cell] == c)
        have = sum(1 for b in plan.blocks if b.color == c)
        if need > have:
            raise InvalidMission(f"the plan needs {need} {c} blocks; the world has {have}"
                                 + ("" if plan.untouched else " off the cells they are needed on"))
    _check_capability(spec, cap, agents, target, plan.cells)
    _check_supply(spec, cap, agents, target, supply, plan.cells)
    _check_limits(spec, cap, agents, target, plan.cells)
    _check_order_cycles(spec, target)
    problem, queries = build_problem(spec, cap, agents, target, colour, plan)
    return Grounded(target=target, problem=problem, agents=tuple(agents), estimate_queries=queries, table=plan)
