"""The SchedulingProblem of a grounded mission: a place task per cell still to fill and a clear task
per block to take away, every option (agent, source) of each, and the mission's rules as named
constraints, with the table's precedences (a wrong-coloured block leaves before its cell is
placed; a cleared block is placed again only after its clear: `Source.available_after`).

Past MAX_OPTIONS options the model is too big to solve well in seconds, so options are pruned to
the nearest agents and sources, as little as still leaves a complete greedy schedule; the
problem's notes say so.
"""

from __future__ import annotations

import math

import cp_models as cp
from planner_service.domain.spec import (
    AssignRule,
    DeadlineRule,
    MissionSpec,
    OrderRule,
    SeparationRule,
    SequenceRule,
)
from planner_service.domain.targets import Target, select_cells
from planner_service.domain.world import Agent, Cell
from planner_service.errors import InvalidMission

from .capability import Capability
from .estimates import EstimateQuery, EstimateTable, booked_duration_s, duration_notes
from .options import (
    Candidates,
    SlowestBlocks,
    blocks_cover_tasks,
    centroid,
    clear_options,
    detour,
    place_estimate,
    separation_pairs,
    sources,
)
from .rules import (
    LIMIT_RULES,
    allowed_agents,
    assigned_cells,
    cells_phrase,
    fmt_cell,
    limit_words,
    matches,
    order_cells,
    rule_cap,
    sequence_groups,
    task_id,
    task_ids,
)
from .table_plan import TablePlan

__all__ = ["MAX_OPTIONS", "build_problem"]


MAX_OPTIONS = 20_000


NEAREST_AGENTS = 6


def _candidates(cap: Capability, agents: list[Agent], cells: list[Cell], colour: dict, sources) -> Candidates:
    """Every capable agent per cell, with every source it can draw a block of the right colour from
    (and that it did not decline)."""
    source_colour = {s.id: blocks[0].color for s, blocks, _ in sources}
    usable: dict[tuple[str, str | None], list] = {}  # the same for every cell of one colour
    slowest = SlowestBlocks()
    out: Candidates = {}
    for cell in cells:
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
                    place_estimate(agent, s, b, cell, point, slowest)[2])) is None or answer.feasible]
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
                    centres[source.id] = centroid(blocks)
            chosen, held = [], 0
            for source, blocks in sorted(usable, key=lambda sb: detour(agent, centres[sb[0].id], point)):
                if held >= share:
                    break
                chosen.append((source, blocks))
                held += len(blocks)
            out[cell].append((agent, chosen))
    return out


def _size(candidates: Candidates) -> int:
    return sum(len(usable) for per_agent in candidates.values() for _, usable in per_agent)


def build_problem(spec: MissionSpec, cap: Capability, agents: list[Agent], target: Target, colour: dict,
                  plan: TablePlan) -> tuple[cp.SchedulingProblem, tuple[EstimateQuery, ...]]:
    """Every (task, agent, source) is an option; pruned past MAX_OPTIONS (the module's docstring)."""
    world = cap.world
    found = sources(plan.blocks, agents, by_colour=any(v for v in colour.values()), after=plan.after,
                    origin_m=world.grid.origin_m)
    full = _candidates(cap, agents, plan.cells, colour, found)
    notes: list[str] = []
    candidates = full
    if _size(full) > MAX_OPTIONS:
        _, allowed = allowed_agents(spec, target, agents, world)
        fair = math.ceil(len(plan.cells) / len(agents))
        for factor in (2, 4, 8, 16):
            pruned = _prune(full, allowed, world.grid, share=factor * fair)
            if blocks_cover_tasks(pruned):
                candidates = pruned
                notes = [f"{_size(full)} (task, agent, source) options were cut to {_size(pruned)}: each task keeps "
                         f"its {NEAREST_AGENTS} nearest allowed agents, each with the sources of least detour holding "
                         f"{factor * fair} blocks; optimality is with respect to that reduced choice"]
                break
    tasks, queries, booked_from = _place_tasks(agents, candidates, world, cap.estimates)
    tasks += _clear_tasks(plan, world, agents)
    if cap.estimates is not None:
        notes += duration_notes(agents, booked_from, _declines(agents, cap.estimates), cap.estimates.timeout_s)
    elif any(origin == "learned" for _, origin in booked_from):  # a store's learned models, no agents asked
        notes += duration_notes(agents, [b for b in booked_from if b[1] == "learned"], [], 0.0)
    present = {t.id for t in tasks}
    # A limit on how many blocks an agent places counts placements, not the clears (when there are any).
    places = None if not plan.clears else [t.id for t in tasks if t.id not in {c.task_id for c in plan.clears}]
    constraints = _zones_and_separation(spec, agents, tasks) + _rule_constraints(spec, agents, target, present, places)
    used = {o.source_id for t in tasks for o in t.options if o.source_id}
    return cp.SchedulingProblem(
        name=target.describe(),
        agents=[cp.Agent(id=a.id, kind=a.kind) for a in agents],
        sources=[s for s, _, _ in found if s.id in used],
        tasks=tasks,
        precedences=[cp.Precedence(before=clear, after=task_id(cell)) for cell, clear in plan.before.items()
                     if task_id(cell) in present],
        constraints=constraints,
        objective=cp.Objective(time_weight=spec.objective.time, effort_weight=spec.objective.effort,
                               balance_weight=spec.objective.balance),
        notes=notes,
    ), tuple(queries) if cap.estimates is not None else ()


def _place_tasks(agents: list[Agent], candidates: Candidates, world, estimates: EstimateTable | None):
    """A task per cell to fill, with every candidate (agent, source) as an option; the questions
    for the agents; and whose durations were booked."""
    slowest = SlowestBlocks()
    tasks, queries, booked_from = [], [], []
    for cell, per_agent in candidates.items():
        point = world.grid.cell_center_m(cell)
        options = []
        for agent, usable in per_agent:
            for source, blocks in usable:
                built_in, effort, query = place_estimate(agent, source, blocks, cell, point, slowest)
                duration_s, origin = booked_duration_s(agent, built_in, estimates.get(query) if estimates else None)
                queries.append(query)
                booked_from.append((agent.id, origin))
                options.append(cp.Option(agent_id=agent.id, source_id=source.id, duration_ms=math.ceil(duration_s * 1000),
                                         effort_millipoints=round(effort.effort * 1000)))
        if not options:  # every agent declined every block it could bring here
            raise InvalidMission(f"nobody can place a block at {cells_phrase({cell})}: the agents that reach it declined it")
        tasks.append(cp.Task(id=task_id(cell), cell=cell, label=fmt_cell(cell), options=options))
    return tasks, queries, booked_from


def _clear_tasks(plan: TablePlan, world, agents: list[Agent]) -> list[cp.Task]:
    blocks = {b.id: b for b in world.blocks}
    tasks = []
    for clear in plan.clears:
        options = clear_options(clear, blocks[clear.block_id], clear.from_m, agents)
        if not options:
            raise InvalidMission(f"nobody can take block {clear.block_id} off {fmt_cell(clear.cell)} to a free stock slot")
        tasks.append(cp.Task(id=clear.task_id, cell=clear.cell, options=options,
                             label=f"clear block {clear.block_id} off {fmt_cell(clear.cell)}"))
    return tasks


def _zones_and_separation(spec: MissionSpec, agents: list[Agent], tasks: list[cp.Task]) -> list:
    """One agent at a time in a stock area; a person and an arm never on neighbouring cells at once
    (clears included: they work on a cell too)."""
    constraints: list = []
    if len(agents) > 1:
        constraints.append(cp.ExclusiveZones(id="stock_zones", description="one agent at a time in each stock area"))
    separation = next((r for r in reversed(spec.rules) if isinstance(r, SeparationRule)), None)
    if {a.kind for a in agents} == {"human", "manipulator"}:
        pairs = separation_pairs([(t.id, t.cell) for t in tasks if t.cell is not None],
                                 separation.min_cells if separation else 1)
        description = (separation.describe() if separation
                       else "a person and an arm never work on the same or adjacent cells at the same time")
        if pairs:
            constraints.append(cp.Separation(id="separation", description=description, pairs=pairs))
    return constraints


def _rule_constraints(spec: MissionSpec, agents: list[Agent], target: Target, present: set[str],
                      places: list[str] | None) -> list:
    """The mission's rules and the agents' preferences, over the tasks there are (a cell already
    filled has none)."""
    def ids(cells) -> list[str]:
        return [t for t in task_ids(cells) if t in present]

    constraints: list = []
    bound = {id(rule): cells for rule, cells in assigned_cells(spec, target)}
    for i, rule in enumerate(spec.rules, start=1):
        cid, text = f"rule{i}", rule.describe()
        if isinstance(rule, AssignRule):
            ok = [a.id for a in agents if matches(rule, a) == (rule.mode == "only")]
            if bound_ids := ids(bound[id(rule)]):
                constraints.append(cp.AllowedAgents(id=cid, description=text, task_ids=bound_ids, agent_ids=ok))
        elif isinstance(rule, OrderRule):
            pairs = [(ids(first), ids(then)) for first, then in order_cells(rule, target)]
            for k, (first, then) in enumerate(pairs, start=1):
                if first and then:
                    constraints.append(cp.Order(id=cid if len(pairs) == 1 else f"{cid}_{k}", description=text,
                                                first=first, then=then))
        elif isinstance(rule, SequenceRule):
            groups = [sorted(ids(g)) for g in sequence_groups(rule, target)]
            for k, (a, b) in enumerate(zip(groups, groups[1:]), start=1):
                if a and b:
                    constraints.append(cp.Order(id=f"{cid}_{k}", description=f"{text} (step {k})", first=a, then=b))
        elif isinstance(rule, LIMIT_RULES):
            agent_ids, n = rule_cap(rule, agents, target)
            if agent_ids:
                constraints.append(cp.MaxTasks(id=cid, description=limit_words(rule, target), agent_ids=agent_ids,
                                               max_tasks=n, task_ids=places))
        elif isinstance(rule, DeadlineRule):
            if deadline_ids := ids(select_cells(rule.selector, target)):
                constraints.append(cp.Deadline(id=cid, description=text, task_ids=deadline_ids,
                                               deadline_ms=round(rule.within_s * 1000)))
    return constraints + _preference_constraints(spec, agents, target, present, places)


def _preference_constraints(spec: MissionSpec, agents: list[Agent], target: Target, present: set[str],
                            places: list[str] | None) -> list:
    constraints: list = []
    _, allowed_by_pref = allowed_agents(MissionSpec(goal=spec.goal), target, agents, None)
    for agent in agents:
        if agent.preferences.max_tasks is not None:
            constraints.append(cp.MaxTasks(
                id=f"pref_{agent.id}_max", agent_ids=[agent.id], max_tasks=agent.preferences.max_tasks, task_ids=places,
                description=f"{agent.id} prefers to place at most {agent.preferences.max_tasks} blocks"))
        avoided = [c for c in target.cells if agent.id not in allowed_by_pref[c] and task_id(c) in present]
        if avoided:
            constraints.append(cp.AllowedAgents(
                id=f"pref_{agent.id}_avoid", task_ids=[task_id(c) for c in avoided],
                agent_ids=[a.id for a in agents if a.id != agent.id],
                description=f"{agent.id} prefers not to place {cells_phrase(set(avoided))}"))
    return constraints


def _declines(agents: list[Agent], estimates: EstimateTable) -> list[tuple[str, str]]:
    """(agent, reason) for every option a member of the team declined while this was grounded."""
    team = {a.id for a in agents}
    return [(key[0], a.reason or "no reason given") for key, a in estimates.answers.items()
            if not a.feasible and key[0] in team]
