"""Greedy list scheduling: the baseline, the solver's warm start, and the fallback.

A serial schedule-generation scheme: take tasks in a priority order that respects precedences (and
takes a task before those that may draw from a source waiting for it), and give each the option
(agent, source) that finishes earliest, inserted into the first gap where its agent, its zone and
its separation partners are free. Several priority rules are tried and the best complete schedule
is kept. It honours every constraint except deadlines, which it can only hope for.
"""

from __future__ import annotations

import heapq
import time
from collections import defaultdict
from collections.abc import Callable

from ortools.graph.python import min_cost_flow

from .assemble import Choice, assemble_schedule, objective_value
from .problem import (
    AllowedAgents,
    ExclusiveZones,
    MaxTasks,
    Option,
    Order,
    SchedulingProblem,
    Separation,
)
from .schedule import Schedule, SolveParameters, SolveStatus

__all__ = ["GREEDY_VARIANTS", "PRIORITY_RULES", "best_greedy_choices", "greedy_choices", "greedy_schedule"]


def _successors(problem: SchedulingProblem) -> dict[str, set[str]]:
    succ: dict[str, set[str]] = defaultdict(set)
    for p in problem.precedences:
        succ[p.before].add(p.after)
    for c in problem.constraints:
        if isinstance(c, Order):
            first, then = c.strict_sets()
            for f in first:
                succ[f] |= then
    return succ


def _tails(problem: SchedulingProblem, succ: dict[str, set[str]], order: list[str]) -> dict[str, int]:
    """Shortest possible remaining work from each task to the end (its own min duration included)."""
    shortest = {t.id: min(o.duration_ms for o in t.options) for t in problem.tasks}
    tail: dict[str, int] = {}
    for tid in reversed(order):
        tail[tid] = shortest[tid] + max((tail[s] for s in succ.get(tid, ())), default=0)
    return tail


def _topological(problem: SchedulingProblem, succ: dict[str, set[str]]) -> list[str] | None:
    indeg = {t.id: 0 for t in problem.tasks}
    for ss in succ.values():
        for s in ss:
            indeg[s] += 1
    queue = [t for t, d in indeg.items() if d == 0]
    order = []
    while queue:
        t = queue.pop()
        order.append(t)
        for s in succ.get(t, ()):
            indeg[s] -= 1
            if indeg[s] == 0:
                queue.append(s)
    return order if len(order) == len(indeg) else None


def _ordering(problem: SchedulingProblem, succ: dict[str, set[str]],
              waits: dict[str, str]) -> tuple[dict[str, set[str]], list[str]] | None:
    """Which tasks each task is taken before, and a topological order of them: the hard successors,
    and every task that may draw from a source waiting for it, so that an option from that source
    is open when its task is taken. When those extra edges close a cycle, the hard ones alone: an
    option that waits is then open only if its task happens to be scheduled first."""
    if waits:
        taken_after: dict[str, set[str]] = defaultdict(set, {t: set(ss) for t, ss in succ.items()})
        for t in problem.tasks:
            for o in t.options:
                if o.source_id in waits:
                    taken_after[waits[o.source_id]].add(t.id)
        order = _topological(problem, taken_after)
        if order is not None:
            return taken_after, order
    order = _topological(problem, succ)
    return (succ, order) if order is not None else None


PriorityRule = Callable[[SchedulingProblem, dict[str, int]], dict[str, tuple[int | str, ...]]]

PRIORITY_RULES: dict[str, PriorityRule] = {
    # Longest remaining path first: keeps the critical chain moving.
    "most_work_remaining": lambda p, tail: {t.id: (-tail[t.id],) for t in p.tasks},
    # Least flexible first: tasks with few options take theirs before others crowd them out.
    "fewest_options": lambda p, tail: {t.id: (len(t.options), -tail[t.id]) for t in p.tasks},
    # Problem order: for letters this is the grounding's stroke order, often a good one.
    "given_order": lambda p, tail: {t.id: (i,) for i, t in enumerate(p.tasks)},
}


# Every priority rule on its own, and the first one again with sources fixed by a min-cost flow.
GREEDY_VARIANTS = [(rule, False) for rule in PRIORITY_RULES] + [("most_work_remaining", True)]


def _sources_by_flow(problem: SchedulingProblem, allowed: dict[str, set[str]]) -> dict[str, str] | None:
    """A source for every task that draws blocks, within capacities, of least total duration: a
    min-cost flow. Taking the nearest block task by task can use up a source that a later task has
    no alternative to; fixing the sources first cannot."""
    tasks = [t for t in problem.tasks if any(o.source_id for o in t.options)]
    if not tasks:
        return {}
    flow = min_cost_flow.SimpleMinCostFlow()
    source_node = {s.id: 2 + len(tasks) + i for i, s in enumerate(problem.sources)}
    sink = 1
    for i, task in enumerate(tasks, start=2):
        flow.add_arc_with_capacity_and_unit_cost(0, i, 1, 0)
        cost: dict[str, int] = {}
        for o in task.options:
            if o.source_id is None or (task.id in allowed and o.agent_id not in allowed[task.id]):
                continue
            cost[o.source_id] = min(cost.get(o.source_id, o.duration_ms), o.duration_ms)
        for sid, c in cost.items():
            flow.add_arc_with_capacity_and_unit_cost(i, source_node[sid], 1, c)
    for s in problem.sources:
        flow.add_arc_with_capacity_and_unit_cost(source_node[s.id], sink, len(s.block_ids), 0)
    flow.set_node_supply(0, len(tasks))
    flow.set_node_supply(sink, -len(tasks))
    if flow.solve() != flow.OPTIMAL:
        return None
    node_source = {n: sid for sid, n in source_node.items()}
    chosen = {}
    for arc in range(flow.num_arcs()):
        tail, head = flow.tail(arc), flow.head(arc)
        if 2 <= tail < 2 + len(tasks) and flow.flow(arc) > 0:
            chosen[tasks[tail - 2].id] = node_source[head]
    return chosen


def greedy_choices(
    problem: SchedulingProblem, rule: str = "most_work_remaining", *, flow_sources: bool = False
) -> dict[str, Choice] | None:
    """One serial schedule, or None when the rule paints itself into a corner. With flow_sources,
    each task's source is fixed beforehand by a min-cost flow over the block supply."""
    succ = _successors(problem)
    waits = problem.source_waits()
    ordering = _ordering(problem, succ, waits)
    if ordering is None:
        return None
    taken_after, order = ordering
    tail = _tails(problem, taken_after, order)
    priority = PRIORITY_RULES[rule](problem, tail)

    allowed: dict[str, set[str]] = {}
    caps: list[tuple[set[str], int, MaxTasks]] = []
    zones_exclusive: set[str] | None = set()
    separations: dict[str, list[tuple[str, str, str]]] = defaultdict(list)
    for c in problem.constraints:
        if isinstance(c, AllowedAgents):
            for tid in c.task_ids:
                allowed[tid] = allowed.get(tid, set(c.agent_ids)) & set(c.agent_ids)
        elif isinstance(c, MaxTasks):
            caps.append((set(c.agent_ids), c.max_tasks, c))
        elif isinstance(c, ExclusiveZones):
            if c.zones is None or zones_exclusive is None:
                zones_exclusive = None
            else:
                zones_exclusive |= set(c.zones)
        elif isinstance(c, Separation):
            k0, k1 = c.kinds
            for x, y in c.pairs:
                separations[x].append((y, k0, k1))
                separations[y].append((x, k0, k1))

    kind = {a.id: a.kind for a in problem.agents}
    source_zone = {s.id: s.zone for s in problem.sources}
    remaining = {s.id: len(s.block_ids) for s in problem.sources}
    cap_used = [0] * len(caps)
    agent_busy: dict[str, list[tuple[int, int]]] = defaultdict(list)
    zone_busy: dict[str, list[tuple[int, int]]] = defaultdict(list)
    done: dict[str, Choice] = {}
    tasks = {t.id: t for t in problem.tasks}
    preds_left: dict[str, int] = defaultdict(int)
    for ss in taken_after.values():
        for s in ss:
            preds_left[s] += 1
    ready_at: dict[str, int] = defaultdict(int)
    heap = [(priority[t], t) for t in order if preds_left[t] == 0]
    heapq.heapify(heap)

    def exclusive(zone: str | None) -> bool:
        return zone is not None and (zones_exclusive is None or zone in zones_exclusive)

    fixed_source = _sources_by_flow(problem, allowed) if flow_sources else {}
    if fixed_source is None:
        return None

    def usable(o: Option, tid: str) -> bool:
        if tid in allowed and o.agent_id not in allowed[tid]:
            return False
        if tid in fixed_source and o.source_id != fixed_source[tid]:
            return False
        if o.source_id is not None and remaining[o.source_id] <= 0:
            return False
        if o.source_id in waits and waits[o.source_id] not in done:
            return False
        return all(not (o.agent_id in agents and cap.counts(tid) and cap_used[i] >= limit)
                   for i, (agents, limit, cap) in enumerate(caps))

    while heap:
        _, tid = heapq.heappop(heap)
        best: tuple[tuple[float, int, str], Choice] | None = None
        for o in tasks[tid].options:
            if not usable(o, tid):
                continue
            blocking = list(agent_busy[o.agent_id])
            zone = source_zone.get(o.source_id) if o.source_id else None
            if zone is not None and exclusive(zone):
                blocking += zone_busy[zone]
            for other, k0, k1 in separations.get(tid, ()):
                if other in done:
                    pair = {kind[o.agent_id], kind[done[other].option.agent_id]}
                    if pair == {k0, k1} if k0 != k1 else pair == {k0}:
                        blocking.append((done[other].start_ms, done[other].end_ms))
            ready = ready_at[tid] if o.source_id not in waits else max(ready_at[tid], done[waits[o.source_id]].end_ms)
            start = _earliest_gap(sorted(blocking), ready, o.duration_ms)
            w = problem.objective
            score = (w.time_weight * (start + o.duration_ms) + w.effort_weight * o.effort_millipoints, start, o.agent_id)
            if best is None or score < best[0]:
                best = (score, Choice(option=o, start_ms=start))
        if best is None:
            return None
        choice = best[1]
        done[tid] = choice
        o = choice.option
        agent_busy[o.agent_id].append((choice.start_ms, choice.end_ms))
        if o.source_id is not None:
            remaining[o.source_id] -= 1
            zone = source_zone[o.source_id]
            if zone is not None and exclusive(zone):
                zone_busy[zone].append((choice.start_ms, choice.end_ms))
        for i, (agents, _limit, cap) in enumerate(caps):
            if o.agent_id in agents and cap.counts(tid):
                cap_used[i] += 1
        for s in succ.get(tid, ()):
            ready_at[s] = max(ready_at[s], choice.end_ms)
        for s in taken_after.get(tid, ()):
            preds_left[s] -= 1
            if preds_left[s] == 0:
                heapq.heappush(heap, (priority[s], s))
    return done if len(done) == len(tasks) else None


def _earliest_gap(blocking: list[tuple[int, int]], earliest: int, duration: int) -> int:
    """First start >= earliest such that [start, start + duration) meets no blocking interval."""
    start = earliest
    for b_start, b_end in blocking:
        if b_end <= start or b_end <= b_start:
            continue
        if b_start >= start + duration:
            break
        start = b_end
    return start


def best_greedy_choices(problem: SchedulingProblem) -> dict[str, Choice] | None:
    best: tuple[float, dict[str, Choice]] | None = None
    for rule, flow_sources in GREEDY_VARIANTS:
        choices = greedy_choices(problem, rule, flow_sources=flow_sources)
        if choices is not None:
            objective = objective_value(problem, choices)[0]
            if best is None or objective < best[0]:
                best = (objective, choices)
    return best[1] if best else None


def greedy_schedule(problem: SchedulingProblem, parameters: SolveParameters | None = None) -> Schedule:
    """The best schedule over all priority rules, as a FEASIBLE Schedule (or TIMEOUT if none)."""
    t0 = time.perf_counter()
    best = best_greedy_choices(problem)
    params = parameters or SolveParameters()
    if best is None:
        return Schedule(
            status=SolveStatus.TIMEOUT,
            solve_time_s=time.perf_counter() - t0,
            parameters=params,
            message="the greedy scheduler found no complete schedule",
        )
    return assemble_schedule(
        problem,
        best,
        status=SolveStatus.FEASIBLE,
        bound=0.0,
        solve_time_s=time.perf_counter() - t0,
        parameters=params,
        solution_source="greedy",
        first_solution_s=time.perf_counter() - t0,
        reproducible=True,
    )
