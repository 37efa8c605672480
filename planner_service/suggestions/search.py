"""The search for suggestions: the relaxations of a refused mission, least change first, each
planned before it is offered, then the additions to the world.

A relaxation is offered only if all of this holds, within the budget:
1. the relaxed spec has words (wording.py): its mission text;
2. that text, read again by the interpreter (the offline grammar, whoever read the refused mission),
   reads back as the relaxed spec, every word read;
3. the text plans as it stands: the pipeline's own `plan` (interpretation, grounding, CP-SAT,
   the independent checker) gives a schedule.

The budget is the mission's own time limit plus one second for the whole search (`budget_s`);
every solve in it gets at most what is left, and a relaxation still unplanned when the budget runs
out is not offered. At most `MAX_RELAXATIONS` are offered, one per subject (one change of the
size, of a given rule, ...): the least change of each. When no single change plans, pairs of them
are tried, from the first few single changes.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from cp_models.schedule import Schedule, SolveParameters
from planner_service.domain.spec import ALL, MissionSpec, Selector
from planner_service.domain.table import TableState
from planner_service.domain.targets import select_cells
from planner_service.domain.world import World
from planner_service.errors import MissionError
from planner_service.grounding import Grounded, ground

from .additions import additions
from .relaxations import Relaxation, blamed_rules, relaxations
from .suggestion import Suggestion
from .wording import mission_text, reads_back

if TYPE_CHECKING:  # the pipeline calls the search: only its result's type is needed here
    from planner_service.pipeline import PlanResult

__all__ = ["BUDGET_MARGIN_S", "MAX_ADDITIONS", "MAX_RELAXATIONS", "SUGGESTED_KINDS", "Planner", "suggest"]

MAX_RELAXATIONS = 3
MAX_ADDITIONS = 3
MAX_PAIRED = 4  # single changes whose relaxed spec is relaxed once more when none plans alone
BUDGET_MARGIN_S = 1.0  # the search's budget beyond the mission's own time limit
MIN_SOLVE_S = 0.05  # a solve with less time than this left is not started
# The refusals that say the mission cannot be done in this world; not a mission not understood,
# a question back, or a timeout.
SUGGESTED_KINDS = ("infeasible", "invalid")

# Plans a mission text as `tessera plan` would, with these solver parameters (the pipeline's own
# plan, without suggestions of its own); raises MissionError when it cannot.
Planner = Callable[[str, SolveParameters], Awaitable["PlanResult"]]


class _Clock:
    def __init__(self, budget_s: float):
        self.deadline = time.monotonic() + budget_s

    def left_s(self) -> float:
        return self.deadline - time.monotonic()


@dataclass
class _Probe:
    """Grounding and solving for the relaxations' numbers (relaxations.Probe), on the clock."""

    world: World
    table: TableState | None
    parameters: SolveParameters
    clock: _Clock

    def solver(self, share: float = 1.0) -> SolveParameters | None:
        """The mission's solver parameters with at most `share` of the time left."""
        left = self.clock.left_s() * share
        if left < MIN_SOLVE_S:
            return None
        return self.parameters.model_copy(update={"time_limit_s": min(self.parameters.time_limit_s, left), "wall_limit_s": None})

    def grounded(self, spec: MissionSpec) -> Grounded | None:
        try:
            return ground(spec, self.world, table=self.table)
        except MissionError:
            return None

    def _schedule(self, spec: MissionSpec) -> tuple[Grounded, Schedule] | None:
        grounded = self.grounded(spec)
        # Half of what is left at most: the relaxed spec is still to be planned before it is offered.
        parameters = self.solver(share=0.5)
        if grounded is None or parameters is None:
            return None
        from cp_models.solver import solve  # OR-Tools: imported when a relaxation first needs a solve

        schedule = solve(grounded.problem, parameters)
        return (grounded, schedule) if schedule.has_solution else None

    def finish_s(self, spec: MissionSpec, selector: Selector) -> float | None:
        solved = self._schedule(spec)
        if solved is None:
            return None
        grounded, schedule = solved
        if selector == ALL:
            return float(schedule.makespan_s)
        cells = select_cells(selector, grounded.target)
        ends = [a.end_s for a in schedule.assignments if a.cell is not None and tuple(a.cell) in cells]
        return float(max(ends)) if ends else None

    def plans(self, spec: MissionSpec) -> bool:
        return self._schedule(spec) is not None


async def _offer(relaxation: Relaxation, made: tuple[MissionSpec, str], planner: Planner, probe: _Probe) -> Suggestion | None:
    """The relaxation as a suggestion, if its text reads back as its spec and plans."""
    spec, change = made
    text = mission_text(spec)
    parameters = probe.solver()
    if text is None or parameters is None:
        return None
    try:
        result = await planner(text, parameters)
    except MissionError:
        return None
    read = result.interpretation.spec
    if not reads_back(spec, read):
        return None
    schedule: Schedule = result.schedule
    return Suggestion(change=change, mission=text, kind=relaxation.kind, spec=read, blocks=len(result.target_cells), makespan_s=schedule.makespan_s)


async def _search(spec: MissionSpec, world: World, blamed: set[int] | None, planner: Planner, probe: _Probe) -> list[Suggestion]:
    offered: list[Suggestion] = []
    subjects: set[str] = set()
    tried: list[tuple[Relaxation, tuple[MissionSpec, str]]] = []
    for relaxation in relaxations(spec, world, blamed):
        if len(offered) >= MAX_RELAXATIONS or probe.clock.left_s() < MIN_SOLVE_S:
            break
        if relaxation.subject in subjects:
            continue
        made = await asyncio.to_thread(relaxation.make, probe)
        if made is None:
            continue
        suggestion = await _offer(relaxation, made, planner, probe)
        if suggestion is None:
            tried.append((relaxation, made))
            continue
        subjects.add(relaxation.subject)
        offered.append(suggestion)
    if offered:
        return offered
    # No single change plans: each of the first few changes, and one more on top of it.
    pairs = [
        (first.cost + second.cost, change, second)
        for first, (relaxed, change) in tried[:MAX_PAIRED]
        for second in relaxations(relaxed, world, None)
        if second.subject != first.subject
    ]
    pairs.sort(key=lambda p: p[0])  # stable: among equals, the order of the first changes
    for _, change, second in pairs:
        if offered or probe.clock.left_s() < MIN_SOLVE_S:
            break
        made = await asyncio.to_thread(second.make, probe)
        if made is None:
            continue
        suggestion = await _offer(second, (made[0], f"{change}, and {made[1]}"), planner, probe)
        if suggestion is not None:
            offered.append(suggestion)
    return offered


async def suggest(
    error: MissionError,
    world: World,
    planner: Planner,
    *,
    parameters: SolveParameters,
    table: TableState | None = None,
    budget_s: float | None = None,
) -> list[Suggestion]:
    """What would let the refused mission be done, best first: the relaxations that plan (at most
    MAX_RELAXATIONS), then what the world lacks (at most MAX_ADDITIONS). [] for a refusal that is
    not about this world, or one with no spec (the mission was never read)."""
    spec = error.spec
    if error.kind not in SUGGESTED_KINDS or not isinstance(spec, MissionSpec) or spec.goal is None:
        return []
    clock = _Clock(parameters.time_limit_s + BUDGET_MARGIN_S if budget_s is None else budget_s)
    probe = _Probe(world, table, parameters, clock)
    blamed = blamed_rules(spec, error.details.get("conflicts") or [])
    offered = await _search(spec, world, blamed, planner, probe)
    return offered + additions(spec, world)[:MAX_ADDITIONS]
