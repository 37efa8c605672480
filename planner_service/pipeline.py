"""The planning pipeline: mission text -> interpretation -> SchedulingProblem -> checked Schedule;
and, for a mission this world cannot do, the suggestions that can (planner_service/suggestions).

With a `table` (the live table's snapshot), the mission is planned for the blocks where they are:
cells already filled need no task, blocks in the way are cleared first (grounding/table_plan.py).
With an `estimator` (the live agents, asked over the bus), the interpreted spec is grounded again
with what the agents answer about their options before it is solved (grounding/consult.py). A
person whose learned model predicts they tire has their later tasks booked longer, and the plan is
solved again with those bookings (grounding/fatigue.py)."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import cp_models as cp
from planner_service.domain.table import TableState
from planner_service.domain.world import World
from planner_service.errors import InfeasibleMission, MissionError, PlanningTimeout
from planner_service.grounding import Estimator, ground_with_estimates
from planner_service.grounding.fatigue import pinned, rebook, sequences
from planner_service.interpret.assisted import AssistedModel
from planner_service.interpret.interpreter import MAX_REPAIRS, Interpretation, interpret, revise
from planner_service.interpret.llm import OfflineModel
from planner_service.interpret.llm.base import ChatModel

if TYPE_CHECKING:
    from planner_service.suggestions import Suggestion

__all__ = ["PlanResult", "plan", "plan_async", "suggestions_for"]


@dataclass(frozen=True)
class PlanResult:
    interpretation: Interpretation
    world: World
    schedule: cp.Schedule

    @property
    def problem(self) -> cp.SchedulingProblem:
        return self.interpretation.grounded.problem

    @property
    def target(self):
        return self.interpretation.grounded.target

    @property
    def target_cells(self) -> list[tuple[int, int]]:
        return list(self.target.cells)

    @property
    def clears(self) -> list[dict]:
        """The blocks taken off the grid first, each with the stock slot it goes to."""
        table = self.interpretation.grounded.table
        return [c.to_json() for c in table.clears] if table else []

    @property
    def kept(self) -> list[tuple[int, int]]:
        """The target cells that already hold their block."""
        table = self.interpretation.grounded.table
        return sorted(table.kept, key=lambda c: (c[1], c[0])) if table else []

    def to_json(self) -> dict[str, Any]:
        """The `tessera plan --json` contract."""
        schedule = self.schedule.model_dump(mode="json")
        return {
            "mission": self.interpretation.mission,
            "adapter": self.interpretation.adapter,
            "model": self.interpretation.model,
            "notes": list(self.interpretation.notes),
            "prompt_version": self.interpretation.prompt_version,
            "spec": self.interpretation.spec.model_dump(mode="json"),
            "understood": self.interpretation.spec.understood(),
            "target": {"description": self.target.describe(), "text": self.target.text, "font": self.target.font,
                       "scale": self.target.scale, "offset": list(self.target.offset), "size": list(self.target.size)},
            "world": self.world.model_dump(mode="json"),
            "target_cells": [list(c) for c in self.target.cells],
            "kept_cells": [list(c) for c in self.kept],
            "clears": self.clears,
            "schedule": schedule,
            "problem": self.problem.model_dump(mode="json"),
        }


async def plan_async(
    mission: str,
    world: World,
    *,
    model: ChatModel | None = None,
    parameters: cp.SolveParameters | None = None,
    max_repairs: int = MAX_REPAIRS,
    estimator: Estimator | None = None,
    table: TableState | None = None,
    suggest: bool = True,
) -> PlanResult:
    """The plan; or the MissionError that says why there is none, with `suggestions` when the
    mission cannot be done in this world (and `suggest`): the nearest missions that plan, each
    planned here with the same world, table and solver, and what the world lacks."""
    parameters = parameters or cp.SolveParameters()
    try:
        return await _plan(mission, world, model, parameters, max_repairs, estimator, table)
    except MissionError as exc:
        if suggest:
            exc.suggestions = await suggestions_for(exc, world, parameters=parameters, table=table)
        raise


async def suggestions_for(error: MissionError, world: World, *, parameters: cp.SolveParameters,
                          table: TableState | None = None) -> list[Suggestion]:
    """What would let a refused mission be done ([] for a refusal not about this world): each
    suggested mission planned by this pipeline, offline, with the same world, table and solver."""
    # Imported here, not at the top: a plan that succeeds never reads them (tests/test_startup.py).
    from planner_service import suggestions

    async def planner(text: str, solver: cp.SolveParameters) -> PlanResult:
        return await plan_async(text, world, parameters=solver, table=table, suggest=False)

    return await suggestions.suggest(error, world, planner, parameters=parameters, table=table)


async def _plan(mission: str, world: World, model: ChatModel | None, parameters: cp.SolveParameters,
                max_repairs: int, estimator: Estimator | None, table: TableState | None) -> PlanResult:
    model = model or OfflineModel()
    interpretation = await _consult(await interpret(mission, world, model, max_repairs=max_repairs, table=table),
                                    world, estimator, table)
    # CP-SAT releases the GIL; a thread keeps an event loop (the service's) responsive meanwhile.
    schedule = await asyncio.to_thread(cp.solve, interpretation.grounded.problem, parameters)
    if schedule.status == cp.SolveStatus.INFEASIBLE:
        infeasible = _infeasible(schedule, interpretation)
        # One repair round with CP-SAT's explanation, in case the model misread the mission. Not for a
        # deterministic adapter (it would answer the same), nor after the interpreter's own round.
        reader = _reader(model, interpretation)
        if getattr(reader, "deterministic", False) or interpretation.infeasibility_rounds:
            raise infeasible
        try:
            interpretation = await revise(interpretation, world, reader, infeasible, max_repairs=max_repairs, table=table)
        except MissionError as exc:
            # The model stood by its spec, or its new answer is unusable: the first verdict stands.
            if exc is infeasible:
                raise
            raise infeasible from exc
        interpretation = await _consult(interpretation, world, estimator, table)
        schedule = await asyncio.to_thread(cp.solve, interpretation.grounded.problem, parameters)
    if schedule.status == cp.SolveStatus.INFEASIBLE:
        raise _infeasible(schedule, interpretation)
    if schedule.status == cp.SolveStatus.TIMEOUT:
        raise PlanningTimeout(
            f"no plan was found within the {parameters.time_limit_s:g} s time limit; "
            "try a longer --time-limit or a smaller mission"
        )
    if schedule.status == cp.SolveStatus.MODEL_INVALID:
        raise InfeasibleMission(f"the scheduling model was rejected: {schedule.message}")
    interpretation, schedule = await _with_fatigue(interpretation, world, schedule, parameters)
    return PlanResult(interpretation=interpretation, world=world, schedule=schedule)


def _reader(model: ChatModel, interpretation: Interpretation) -> ChatModel:
    """The adapter that read the mission: of a grammar-and-model pair, the one whose reading was used."""
    if isinstance(model, AssistedModel):
        return model.helper if interpretation.adapter == model.helper.name else model.primary
    return model


async def _with_fatigue(interpretation: Interpretation, world: World, schedule: cp.Schedule,
                        parameters: cp.SolveParameters) -> tuple[Interpretation, cp.Schedule]:
    """The plan again with a tiring person's later tasks booked longer (grounding/fatigue.py): booked
    at the doses the rested schedule predicts and solved again, free to re-allocate; if that moved
    the people's tasks, booked at the doses of the new order and solved with their tasks and order
    pinned, so that each booking is its task's. Each solve is warm-started, within half the time
    limit. A solve that finds nothing keeps the plan before it."""
    rested = interpretation.grounded.problem
    first = rebook(rested, schedule, world)
    if first is None:
        return interpretation, schedule
    quicker = parameters.model_copy(update={"time_limit_s": max(0.5, parameters.time_limit_s / 2)})
    free = await asyncio.to_thread(cp.solve, first.problem, quicker, warm_start=schedule)
    if not free.has_solution:
        return interpretation, schedule
    people = set(first.sequences)
    problem, final = first.problem, free
    if sequences(free, people) != first.sequences and (second := rebook(rested, free, world)) is not None:
        held = await asyncio.to_thread(cp.solve, pinned(second.problem, free, people), quicker, warm_start=free)
        if held.has_solution:
            problem, final = second.problem, _against(held, schedule, free, rested)
    return replace(interpretation, grounded=replace(interpretation.grounded, problem=problem)), final


def _against(held: cp.Schedule, rested: cp.Schedule, free: cp.Schedule, problem: cp.SchedulingProblem) -> cp.Schedule:
    """The pinned solve's schedule, as a schedule of the whole re-booked problem: proven for the
    pinned one only, so feasible, with the rested plan's bounds (every booking and effort is at least
    the rested one's, so they hold; not the balance term's, which is not monotone)."""
    bound = rested.bound if problem.objective.balance_weight == 0 else 0.0
    return held.model_copy(update={
        "status": cp.SolveStatus.FEASIBLE, "bound": bound,
        "gap": (held.objective - bound) / held.objective if held.objective > 0 else 0.0,
        "makespan_bound_s": rested.makespan_bound_s,
        "makespan_gap": (held.makespan_s - rested.makespan_bound_s) / held.makespan_s if held.makespan_s > 0 else 0.0,
        "solve_time_s": rested.solve_time_s + free.solve_time_s + held.solve_time_s,
        "reproducible": rested.reproducible and free.reproducible and held.reproducible,
        "parameters": rested.parameters})


async def _consult(interpretation: Interpretation, world: World, estimator: Estimator | None,
                   table: TableState | None) -> Interpretation:
    """The interpretation grounded again with the agents' answers (the bus is slow: a thread)."""
    if estimator is None:
        return interpretation
    grounded = await asyncio.to_thread(ground_with_estimates, interpretation.spec, world, estimator, table)
    return replace(interpretation, grounded=grounded)


def _infeasible(schedule: cp.Schedule, interpretation: Interpretation) -> InfeasibleMission:
    error = InfeasibleMission(
        f"no plan can satisfy the mission: {schedule.message}",
        conflicts=[c.description for c in schedule.conflicts],
    )
    error.spec = interpretation.spec  # the rules CP-SAT's explanation names are this spec's
    return error


def plan(mission: str, world: World, *, model: ChatModel | None = None, parameters: cp.SolveParameters | None = None,
         estimator: Estimator | None = None, table: TableState | None = None) -> PlanResult:
    return asyncio.run(plan_async(mission, world, model=model, parameters=parameters, estimator=estimator, table=table))
