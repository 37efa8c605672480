"""The remaining work of a running mission as a SchedulingProblem: what a repair solves.

Built by the same code as the first plan (options.py, table_plan.py), from the table as it is now:
- a task under way, or sent to an agent still there, is *busy*: it keeps its agent as its only
  option, for the time it still needs, so that agent is not free before;
- every other task is re-optioned: the agents still available that its rules allow and that have
  not failed it for good, each with every source of the right colour it reaches, the blocks where
  they lie now (cleared ones at their slot, after their clear), each agent's booked durations
  times its pace so far;
- the mission's rules carry over, restricted to what is left (a limit counts what its agents
  already did; a deadline what time is left).
A task with no option left is named in `unplaceable`, for the caller to explain.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field

import cp_models as cp
from agents.task_ref import TaskRef
from planner_service.domain.table import TableState
from planner_service.domain.world import PICK_AND_PLACE, Block, Cell, Point, World

from .options import SlowestBlocks, clear_options, duration_ms, place_estimate, separation_pairs, sources
from .rules import fmt_cell
from .table_plan import LOOSE, Clear

__all__ = ["BusyTask", "PendingTask", "RemainingProblem", "RemainingWork", "allowed_by_rules", "base_id",
           "ground_remaining"]


def base_id(task_id: str) -> str:
    """The id the mission's rules know a task by: its first round's (a cell placed again is still
    that cell of the glyph)."""
    ref = TaskRef.parse_or_none(task_id)
    return task_id if ref is None else TaskRef(ref.kind, ref.cell, ref.block).task_id


@dataclass(frozen=True)
class PendingTask:
    """A task the repair may give to anyone able: not sent, or sent to an agent now lost."""

    task_id: str
    kind: str                          # place | clear
    cell: Cell                         # place: its target cell; clear: the cell the block is on
    block_id: str = ""                 # clear: the block it takes away
    colours: frozenset[str] | None = None   # place: the colours its cell allows (None: any)
    excluded: frozenset[str] = frozenset()  # agents that may not have it again
    destination: tuple[str, Point] | None = None  # clear: the (stock, slot) chosen for it
    after: str | None = None           # a clear that must end before it starts (its cell's wrong block)


@dataclass(frozen=True)
class BusyTask:
    """A task its agent has: it stays with it, for the time it still needs."""

    task_id: str
    agent_id: str
    remaining_s: float
    cell: Cell | None
    block_id: str
    clear_to: tuple[str, Point] | None = None  # a clear under way: where its block will be


@dataclass(frozen=True)
class RemainingWork:
    world: World
    base: cp.SchedulingProblem          # the mission's problem: its team, rules and objective
    available: frozenset[str]           # agents alive and not lost
    table: TableState
    pending: tuple[PendingTask, ...]
    busy: tuple[BusyTask, ...]
    paces: Mapping[str, float] = field(default_factory=dict)  # observed time / booked time, >= 1
    done: tuple[tuple[str, str], ...] = ()                     # (task, agent) of every task done
    now_s: float = 0.0


@dataclass(frozen=True)
class RemainingProblem:
    problem: cp.SchedulingProblem
    booked_s: dict[tuple[str, str, str | None], float]  # (task, agent, source) -> booked duration, no pace
    unplaceable: dict[str, str]                          # task id -> why it has no option


def allowed_by_rules(base: cp.SchedulingProblem, task_id: str) -> set[str] | None:
    """The agents the mission's rules allow for this task (None: any)."""
    allowed: set[str] | None = None
    for c in base.constraints:
        if isinstance(c, cp.AllowedAgents) and base_id(task_id) in c.task_ids:
            allowed = set(c.agent_ids) if allowed is None else allowed & set(c.agent_ids)
    return allowed


def _radius(base: cp.SchedulingProblem) -> int:
    """The separation the mission keeps between a person and an arm, in cells."""
    cell = {t.id: t.cell for t in base.tasks}
    pairs = [p for c in base.constraints if isinstance(c, cp.Separation) for p in c.pairs]
    return max((max(abs(cell[x][0] - cell[y][0]), abs(cell[x][1] - cell[y][1])) for x, y in pairs
                if cell.get(x) and cell.get(y)), default=1)


class _Builder:
    def __init__(self, work: RemainingWork):
        self.work = work
        team = {a.id for a in work.base.agents}
        self.agents = [a for a in work.world.agents if a.id in team and a.id in work.available
                       and PICK_AND_PLACE in a.skills]
        self.blocks = {b.id: b for b in work.world.blocks}
        self.booked: dict[tuple[str, str, str | None], float] = {}
        self.unplaceable: dict[str, str] = {}
        self.slowest = SlowestBlocks()
        self.by_colour = any(self._colours_of_source(s) != self._every for s in work.base.sources) \
            or any(t.colours is not None for t in work.pending)

    @property
    def _every(self) -> set[str]:
        return {b.color for b in self.work.world.blocks}

    def _colours_of_source(self, source: cp.Source) -> set[str]:
        return {self.blocks[b].color for b in source.block_ids if b in self.blocks}

    def supply(self) -> tuple[list[Block], dict[str, str]]:
        """The blocks a place task may take, where they will be taken from, and the clear each waits for."""
        work, table = self.work, self.work.table
        moving = {t.block_id for t in work.busy} | {t.block_id for t in work.pending if t.kind == "clear"}
        out = [self.blocks[b].model_copy(update={"position_m": table.spots[b].xy,
                                                 "stock": table.spots[b].stock or LOOSE})
               for b in table.free() if b not in moving]
        after: dict[str, str] = {}
        clears = [(t.task_id, t.block_id, t.destination) for t in work.pending if t.kind == "clear"]
        clears += [(t.task_id, t.block_id, t.clear_to) for t in work.busy if t.clear_to is not None]
        for task_id, block_id, destination in clears:
            if destination is not None:
                stock, slot = destination
                out.append(self.blocks[block_id].model_copy(update={"position_m": slot, "stock": stock}))
                after[block_id] = task_id
        return out, after

    def place_options(self, task: PendingTask, found) -> list[cp.Option]:
        point = self.work.world.grid.cell_center_m(task.cell)
        allowed = allowed_by_rules(self.work.base, task.task_id)
        colours = task.colours or self._every
        options = []
        for agent in self.agents:
            if (allowed is not None and agent.id not in allowed) or agent.id in task.excluded or not agent.reaches(point):
                continue
            pace = self.work.paces.get(agent.id, 1.0)
            for source, members, reach in found:
                if agent.id not in reach or (self.by_colour and members[0].color not in colours):
                    continue
                built_in, effort, _ = place_estimate(agent, source, members, task.cell, point, self.slowest)
                self.booked[(task.task_id, agent.id, source.id)] = built_in.duration_s
                options.append(cp.Option(agent_id=agent.id, source_id=source.id,
                                         duration_ms=duration_ms(built_in.duration_s * pace),
                                         effort_millipoints=round(effort.effort * 1000)))
        return options

    def clear_task_options(self, task: PendingTask) -> list[cp.Option]:
        if task.destination is None:
            return []
        stock, slot = task.destination
        xy = self.work.table.spots[task.block_id].xy
        clear = Clear(task.task_id, task.block_id, task.cell, xy, stock, slot)
        options = clear_options(clear, self.blocks[task.block_id], xy, self.agents, pace=dict(self.work.paces),
                                excluded=task.excluded)
        for option in options:  # the booked duration, without the pace
            self.booked[(task.task_id, option.agent_id, None)] = option.duration_ms / 1000 / self.work.paces.get(
                option.agent_id, 1.0)
        return options

    def tasks(self, found) -> list[cp.Task]:
        tasks = []
        for busy in self.work.busy:
            tasks.append(cp.Task(id=busy.task_id, cell=busy.cell, label=f"{busy.task_id} (under way)",
                                 options=[cp.Option(agent_id=busy.agent_id, duration_ms=duration_ms(busy.remaining_s))]))
        for task in self.work.pending:
            options = self.place_options(task, found) if task.kind == "place" else self.clear_task_options(task)
            if not options:
                self.unplaceable[task.task_id] = "no option"
                continue
            label = fmt_cell(task.cell) if task.kind == "place" else f"clear block {task.block_id} off {fmt_cell(task.cell)}"
            tasks.append(cp.Task(id=task.task_id, cell=task.cell, label=label, options=options))
        return tasks

    def constraints(self, tasks: list[cp.Task]) -> list:
        work = self.work
        present = {t.id for t in tasks}
        by_base: dict[str, list[str]] = defaultdict(list)
        for t in sorted(present):
            by_base[base_id(t)].append(t)

        def mapped(ids) -> list[str]:
            return [t for i in ids for t in by_base.get(i, ())]

        agent_ids = {a.id for a in self.agents}
        out: list = []
        for c in work.base.constraints:
            if isinstance(c, cp.ExclusiveZones):
                out.append(c)
            elif isinstance(c, cp.MaxTasks):
                ids = [a for a in c.agent_ids if a in agent_ids]
                if ids:  # what the limit counts, less what its agents already did of it
                    did = sum(1 for t, a in work.done if a in c.agent_ids and c.counts(base_id(t)))
                    counted = None if c.task_ids is None else [t for t in sorted(present) if c.counts(base_id(t))]
                    out.append(c.model_copy(update={"agent_ids": ids, "max_tasks": max(0, c.max_tasks - did),
                                                    "task_ids": counted}))
            elif isinstance(c, cp.Order):
                first, then = mapped(c.first), mapped(c.then)
                if set(first) - set(then) and set(then) - set(first):
                    out.append(c.model_copy(update={"first": first, "then": then}))
            elif isinstance(c, cp.Deadline):
                ids, left_ms = mapped(c.task_ids), c.deadline_ms - round(work.now_s * 1000)
                if ids and left_ms > 0:
                    out.append(c.model_copy(update={"task_ids": ids, "deadline_ms": left_ms}))
        separation = next((c for c in work.base.constraints if isinstance(c, cp.Separation)), None)
        if separation is not None:
            pairs = separation_pairs([(t.id, t.cell) for t in tasks if t.cell is not None], _radius(work.base))
            if pairs:
                out.append(separation.model_copy(update={"pairs": pairs}))
        return out


def ground_remaining(work: RemainingWork) -> RemainingProblem:
    builder = _Builder(work)
    blocks, after = builder.supply()
    found = sources(blocks, builder.agents, by_colour=builder.by_colour, after=after, origin_m=work.world.grid.origin_m)
    tasks = builder.tasks(found)
    present = {t.id for t in tasks}
    used = {o.source_id for t in tasks for o in t.options if o.source_id}
    # A cleared block's source waits for its clear, which must then be in the problem.
    kept = [s for s, _, _ in found if s.id in used and (s.available_after is None or s.available_after in present)]
    kept_ids = {s.id for s in kept}
    tasks = [t.model_copy(update={"options": [o for o in t.options if o.source_id is None or o.source_id in kept_ids]})
             for t in tasks]
    for t in [t for t in tasks if not t.options]:
        builder.unplaceable[t.id] = "no option"
    tasks = [t for t in tasks if t.options]
    present = {t.id for t in tasks}
    precedences = [cp.Precedence(before=t.after, after=t.task_id) for t in work.pending
                   if t.after and t.after in present and t.task_id in present]
    problem = cp.SchedulingProblem(
        name=f"{work.base.name} (the remaining work)", agents=[a for a in work.base.agents if a.id in work.available]
        or list(work.base.agents), sources=kept, tasks=tasks, precedences=precedences,
        constraints=builder.constraints(tasks), objective=work.base.objective, notes=[])
    return RemainingProblem(problem, builder.booked, builder.unplaceable)

