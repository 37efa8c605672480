"""The options of a task: which agent can do it, drawing its block from which source, how long it
takes and what it costs. One implementation for the first plan (ground.py) and for the repairs of a
running mission (remaining.py), so both book the same durations for the same work.

- A *source* is a group of interchangeable blocks: the same stock area (or loose), the same colour
  when colours matter, the same agents reaching them, and, for a block cleared off a cell, the
  same clear it waits for (`Source.available_after`).
- A place option books the duration of its source's slowest block for that agent and cell
  (`SlowestBlocks`), so that every block of the source meets it; a clear option the way from the
  block to its stock slot.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable

from ortools.graph.python import max_flow

import cp_models as cp
from planner_service.domain.durations import TaskEstimate, estimate_task
from planner_service.domain.world import PICK_AND_PLACE, Agent, Block, Cell, Point

from .estimates import EstimateQuery
from .table_plan import Clear

__all__ = ["Candidates", "SlowestBlocks", "blocks_cover_tasks", "centroid", "clear_options", "detour",
           "duration_ms", "place_estimate", "separation_pairs", "sources"]

Candidates = dict[Cell, list[tuple[Agent, list[tuple[cp.Source, list[Block]]]]]]


def duration_ms(seconds: float) -> int:
    return max(1, math.ceil(seconds * 1000))


def sources(blocks: list[Block], agents: list[Agent], *, by_colour: bool,
            after: dict[str, str] | None = None, origin_m: Point = (0.0, 0.0)) -> list[tuple[cp.Source, list[Block], frozenset[str]]]:
    """Interchangeable blocks: same stock, same colour (when colours matter), same agents reach
    them, the same clear to wait for. Ids are stable (a repair's source keeps the first plan's id
    when nothing about it changed, so the plan in force is a valid hint)."""
    after = after or {}
    groups: dict[tuple, list[Block]] = defaultdict(list)
    for b in blocks:
        reach = frozenset(a.id for a in agents if a.reaches(b.position_m) and b.mass_kg <= a.payload_kg)
        if reach:
            groups[(b.stock, b.color if by_colour else None, reach, after.get(b.id))].append(b)
    out = []
    for (stock, colour, reach, waits_for), members in groups.items():  # in the blocks' order: deterministic
        # Nearest the grid first: the assembler hands blocks out in this order.
        members.sort(key=lambda b: (math.dist(b.position_m, origin_m), b.id))
        suffix = f"_{colour}" if colour else ""
        sid = f"{stock}{suffix}_{'_'.join(sorted(reach))}" + (f"_after_{waits_for}" if waits_for else "")
        out.append((cp.Source(id=sid, zone=None if stock == "loose" else stock, block_ids=[b.id for b in members],
                              available_after=waits_for), members, reach))
    return out


def centroid(blocks: list[Block]) -> Point:
    return (sum(b.position_m[0] for b in blocks) / len(blocks), sum(b.position_m[1] for b in blocks) / len(blocks))


def detour(agent: Agent, centre: Point, cell_point: Point) -> float:
    return math.dist(agent.home_m, centre) + math.dist(centre, cell_point)


class SlowestBlocks:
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


def place_estimate(agent: Agent, source: cp.Source, blocks: list[Block], cell: Cell, point: Point,
                   slowest: SlowestBlocks) -> tuple[TaskEstimate, TaskEstimate, EstimateQuery]:
    """An option's built-in estimate: the longest over the source's blocks (which every block then
    meets), the worst effort, and the question for the agent about that farthest block."""
    kept = slowest.blocks(agent, source, blocks, point)
    estimates = [estimate_task(agent, b.position_m, point) for b in kept]
    far = max(range(len(kept)), key=lambda i: (estimates[i].duration_s, kept[i].id))
    effort = max(estimates, key=lambda e: e.effort)
    return estimates[far], effort, EstimateQuery(agent.id, source.id, cell, kept[far].position_m, point)


def clear_options(clear: Clear, block: Block, xy: Point, agents: list[Agent], *, pace: dict[str, float] | None = None,
                  excluded: Iterable[str] = ()) -> list[cp.Option]:
    """Who can take the block off its cell to its slot: it reaches both and can lift it."""
    pace, excluded = pace or {}, set(excluded)
    options = []
    for agent in agents:
        if (agent.id in excluded or PICK_AND_PLACE not in agent.skills or block.mass_kg > agent.payload_kg
                or not agent.reaches(xy) or not agent.reaches(clear.destination_m)):
            continue
        estimate = estimate_task(agent, xy, clear.destination_m)
        options.append(cp.Option(agent_id=agent.id, duration_ms=duration_ms(estimate.duration_s * pace.get(agent.id, 1.0)),
                                 effort_millipoints=round(estimate.effort * 1000)))
    return options


def separation_pairs(cells: list[tuple[str, Cell]], radius: int) -> list[tuple[str, str]]:
    """Task pairs whose cells are within `radius` (Chebyshev) of each other, in the tasks' order."""
    return [(x, y) for i, (x, a) in enumerate(cells) for y, b in cells[i + 1:]
            if max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= radius]


def blocks_cover_tasks(candidates: Candidates) -> bool:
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
