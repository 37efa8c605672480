"""Phases: when the mission's order rules cut every task into groups done one after the other, each
group's own optimum bounds its share of the objective.

"Build an H, the corners last" has two phases: the seven inner cells, then the four corners; "legs
first, then the bar" two as well (both legs, then the bar); "row by row" has one per row. No task of a phase
may start before every task of the phase before has
ended, so the makespan is at least the sum of the phases' spans, and the objective (time weight *
makespan + effort weight * effort) at least the sum over the phases of time weight * span + effort
weight * the phase's effort. Each phase alone is a smaller problem of the same kind, and a
relaxation of its part of the whole: its own tasks, agents, sources (every block still in stock),
zones, separation pairs and allowed agents; no order, deadline, task limit or balance term, which
only add constraints or cost. A single-threaded CP-SAT solve of it, stopped by deterministic time,
gives a proven lower bound on that part, and the model is told each one (model.py). CP-SAT cannot
see the decomposition itself: on the H with its corners last, the inner seven cells and the four
corners are proven apart within a few hundredths of a deterministic second, while the whole model
with both phases was not proven in 20 s by CP-SAT's 8-worker portfolio.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from .assemble import Choice
from .problem import AllowedAgents, Constraint, ExclusiveZones, Order, SchedulingProblem, Separation
from .schedule import Schedule, SolveParameters

__all__ = ["Phase", "PhaseBounds", "order_phases", "phase_bounds", "phase_problem"]


@dataclass(frozen=True)
class Phase:
    """The tasks of one phase, in the problem's order."""

    task_ids: tuple[str, ...]


def order_phases(problem: SchedulingProblem) -> list[Phase] | None:
    """The phases, when the order rules (and precedences) put every task of each phase before
    every task of the next one: tasks are layered by their longest chain of predecessors, and
    each pair of consecutive layers must be wholly ordered. None if that fails, or if there is
    only one layer."""
    task_ids = [t.id for t in problem.tasks]
    before: dict[str, set[str]] = {t: set() for t in task_ids}  # task -> tasks that must end before it starts
    for c in problem.constraints:
        if isinstance(c, Order):
            first, then = c.strict_sets()
            for t in then:
                before[t] |= first
    for p in problem.precedences:
        before[p.after].add(p.before)
    if not any(before.values()):
        return None
    # Layer by the longest chain of predecessors (a cycle means no phases: the problem is infeasible).
    layer: dict[str, int] = {}
    while len(layer) < len(task_ids):
        ready = [t for t in task_ids if t not in layer and all(b in layer for b in before[t])]
        if not ready:
            return None
        for t in ready:
            layer[t] = 1 + max((layer[b] for b in before[t]), default=-1)
    closure = {t: _ancestors(t, before) for t in task_ids}
    groups = [[t for t in task_ids if layer[t] == k] for k in range(max(layer.values()) + 1)]
    for early, late in zip(groups, groups[1:]):
        if not all(set(early) <= closure[t] for t in late):
            return None
    return [Phase(tuple(g)) for g in groups] if len(groups) > 1 else None


def _ancestors(task: str, before: dict[str, set[str]]) -> set[str]:
    seen, stack = set(), list(before[task])
    while stack:
        t = stack.pop()
        if t not in seen:
            seen.add(t)
            stack.extend(before[t])
    return seen


def phase_problem(problem: SchedulingProblem, phase: Phase) -> SchedulingProblem:
    """The phase alone, relaxed as the module docstring says."""
    ids = set(phase.task_ids)
    constraints: list[Constraint] = []
    for c in problem.constraints:
        if isinstance(c, AllowedAgents) and (kept := [t for t in c.task_ids if t in ids]):
            constraints.append(c.model_copy(update={"task_ids": kept}))
        elif isinstance(c, Separation) and (pairs := [p for p in c.pairs if p[0] in ids and p[1] in ids]):
            constraints.append(c.model_copy(update={"pairs": pairs}))
        elif isinstance(c, ExclusiveZones):
            constraints.append(c)
    return problem.model_copy(update={
        "tasks": [t for t in problem.tasks if t.id in ids],
        "sources": [s.model_copy(update={"available_after": None}) for s in problem.sources],
        "precedences": [p for p in problem.precedences if p.before in ids and p.after in ids],
        "constraints": constraints,
        "objective": problem.objective.model_copy(update={"balance_weight": 0.0}),
    })


@dataclass(frozen=True)
class PhaseBounds:
    """Each phase's proven lower bound (the model's integer objective units), and the phases'
    best schedules one after the other (None if a phase found none): an incumbent of the whole
    when it keeps the whole's rules (the caller checks)."""

    phases: list[Phase]
    bounds: list[int]
    choices: dict[str, Choice] | None
    reproducible: bool = True  # no phase's solve was stopped by the wall clock

    @property
    def total(self) -> int:
        return sum(self.bounds)


def phase_bounds(problem: SchedulingProblem, phases: list[Phase], solve: Callable[..., Schedule],
                 parameters: SolveParameters, scale: int) -> PhaseBounds:
    """Solve each phase alone with `parameters` (single-threaded, reproducible); `scale` converts
    a schedule's objective to the model's integer units."""
    bounds: list[int] = []
    choices: dict[str, Choice] | None = {}
    offset_ms, reproducible = 0, True
    for phase in phases:
        sub = phase_problem(problem, phase)
        schedule = solve(sub, parameters)
        reproducible = reproducible and (schedule.reproducible or not parameters.reproducible)
        # The bound is rounded to 6 decimals in the schedule: the objective is an integer in
        # model units, so the rounded bound's floor (plus a hair for float error) is still one.
        bounds.append(max(0, math.floor(schedule.bound * scale + 1e-3)) if schedule.has_solution else 0)
        if choices is not None and schedule.has_solution:
            options = {t.id: t.options for t in sub.tasks}
            for a in schedule.assignments:
                option = next(o for o in options[a.task_id] if o.agent_id == a.agent_id and o.source_id == a.source_id)
                choices[a.task_id] = Choice(option=option, start_ms=offset_ms + round(a.start_s * 1000))
            offset_ms += round(schedule.makespan_s * 1000)
        else:
            choices = None
    return PhaseBounds(phases, bounds, choices, reproducible)
