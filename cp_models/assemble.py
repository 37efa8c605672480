"""Turning chosen options and start times into a Schedule: shared by the CP-SAT model and the greedy
scheduler (never by the checker, which must stay independent)."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from .problem import ExclusiveZones, Option, Order, SchedulingProblem, Separation
from .schedule import Assignment, Schedule, SolutionSource, SolveParameters, SolveStatus

__all__ = ["Choice", "assemble_schedule", "left_shift", "objective_value"]


@dataclass(frozen=True)
class Choice:
    option: Option
    start_ms: int

    @property
    def end_ms(self) -> int:
        return self.start_ms + self.option.duration_ms


def objective_value(problem: SchedulingProblem, choices: dict[str, Choice]) -> tuple[float, float, float]:
    """(objective, makespan_s, effort points) of a complete set of choices."""
    makespan_ms = max((c.end_ms for c in choices.values()), default=0)
    effort_points = sum(c.option.effort_millipoints for c in choices.values()) / 1000
    busy: dict[str, int] = defaultdict(int)
    for c in choices.values():
        busy[c.option.agent_id] += c.option.duration_ms
    loads = [busy[a.id] for a in problem.agents]
    imbalance_s = (max(loads) - min(loads)) / 1000
    w = problem.objective
    objective = w.time_weight * makespan_ms / 1000 + w.effort_weight * effort_points + w.balance_weight * imbalance_s
    return objective, makespan_ms / 1000, effort_points


def left_shift(problem: SchedulingProblem, choices: dict[str, Choice]) -> dict[str, Choice]:
    """Start every task as early as the tasks it must follow allow, keeping all relative orders.

    CP-SAT only cares about the objective, so tasks off the critical path may idle for no reason.
    Tasks are taken in start order and pulled left past nothing they conflict with (same agent,
    same exclusive zone, a separation partner of the other kind, a predecessor, the task its
    source waits for), so every constraint still holds and no task starts later than before.
    """
    kind = {a.id: a.kind for a in problem.agents}
    zone_of = {s.id: s.zone for s in problem.sources}
    exclusive_all = any(isinstance(c, ExclusiveZones) and c.zones is None for c in problem.constraints)
    exclusive = {z for c in problem.constraints if isinstance(c, ExclusiveZones) for z in (c.zones or [])}
    before: dict[str, set[str]] = defaultdict(set)
    for p in problem.precedences:
        before[p.after].add(p.before)
    for rule in problem.constraints:
        if isinstance(rule, Order):
            first, then = rule.strict_sets()
            for t in then:
                before[t] |= first
    partners: dict[str, list[tuple[str, tuple[str, str]]]] = defaultdict(list)
    for rule in problem.constraints:
        if isinstance(rule, Separation):
            for x, y in rule.pairs:
                partners[x].append((y, rule.kinds))
                partners[y].append((x, rule.kinds))

    waits = problem.source_waits()

    def zone(choice: Choice) -> str | None:
        z = zone_of.get(choice.option.source_id) if choice.option.source_id else None
        return z if z is not None and (exclusive_all or z in exclusive) else None

    # Ties by end too: a zero-length task that starts with another one precedes it.
    order = sorted(choices, key=lambda t: (choices[t].start_ms, choices[t].end_ms, t))
    done: dict[str, Choice] = {}
    last_of_agent: dict[str, int] = {}
    ends_in_zone: dict[str, int] = {}
    for tid in order:
        c = choices[tid]
        earliest = last_of_agent.get(c.option.agent_id, 0)
        z = zone(c)
        if z is not None:
            earliest = max(earliest, ends_in_zone.get(z, 0))
        earliest = max([earliest] + [done[u].end_ms for u in before[tid] if u in done])
        for other, (k0, k1) in partners[tid]:
            if other in done:
                pair = {kind[c.option.agent_id], kind[done[other].option.agent_id]}
                if (pair == {k0, k1}) if k0 != k1 else pair == {k0}:
                    earliest = max(earliest, done[other].end_ms)
        cleared = waits.get(c.option.source_id) if c.option.source_id is not None else None
        if cleared is not None:
            # Not yet shifted only when both are zero-length at one instant: then stay put.
            earliest = max(earliest, done[cleared].end_ms if cleared in done else c.start_ms)
        shifted = Choice(option=c.option, start_ms=min(c.start_ms, earliest))
        done[tid] = shifted
        last_of_agent[c.option.agent_id] = shifted.end_ms
        if z is not None:
            ends_in_zone[z] = max(ends_in_zone.get(z, 0), shifted.end_ms)
    return done


def assemble_schedule(
    problem: SchedulingProblem,
    choices: dict[str, Choice],
    *,
    status: SolveStatus,
    bound: float,
    solve_time_s: float,
    parameters: SolveParameters,
    solution_source: SolutionSource,
    message: str = "",
    makespan_bound_ms: int = 0,
    first_solution_s: float | None = None,
    reproducible: bool = False,
) -> Schedule:
    # Blocks of a source are interchangeable, so hand them out in start order, nearest first.
    next_block: dict[str, int] = defaultdict(int)
    sources = {s.id: s for s in problem.sources}
    cells = {t.id: t.cell for t in problem.tasks}
    assignments = []
    for task_id, choice in sorted(choices.items(), key=lambda kv: (kv[1].start_ms, kv[0])):
        block = None
        if choice.option.source_id is not None:
            source = sources[choice.option.source_id]
            block = source.block_ids[next_block[source.id]]
            next_block[source.id] += 1
        assignments.append(
            Assignment(
                task_id=task_id,
                agent_id=choice.option.agent_id,
                source_id=choice.option.source_id,
                block_id=block,
                cell=cells[task_id],
                start_s=choice.start_ms / 1000,
                end_s=choice.end_ms / 1000,
            )
        )
    objective, makespan_s, effort_points = objective_value(problem, choices)
    bound = min(bound, objective)
    gap = 0.0 if objective <= 0 else max(0.0, (objective - bound) / objective)
    # Not clamped to the makespan: a bound above it would be a bug, and the checks should see it.
    makespan_bound_s = makespan_bound_ms / 1000
    return Schedule(
        status=status,
        makespan_s=makespan_s,
        objective=round(objective, 6),
        bound=round(bound, 6),
        gap=round(gap, 6),
        makespan_bound_s=makespan_bound_s,
        makespan_gap=round(0.0 if makespan_s <= 0 else max(0.0, (makespan_s - makespan_bound_s) / makespan_s), 6),
        solve_time_s=round(solve_time_s, 4),
        first_solution_s=None if first_solution_s is None else round(first_solution_s, 4),
        reproducible=reproducible,
        effort_points=effort_points,
        solution_source=solution_source,
        parameters=parameters,
        assignments=assignments,
        message=message,
    )
