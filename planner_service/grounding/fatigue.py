"""A plan's bookings of a person's later tasks, grown with the fatigue the person's learned model
predicts for them (domain/fatigue.py, domain/duration_model.py).

Grounding books every option of a person rested (dose 0), since a task's place in their sequence
is the solver's choice. Given a schedule, each of the person's tasks has a dose: the work before it
in that plan (each task's predicted time, the rested median pace grown by the learned rate), less
what the gaps before it (rest) take away. Each option of the person is then booked at the p_min
quantile of the predictive at its task's dose, the rested booking times f(d) / f(0); a task the
schedule gave someone else is booked at the person's dose after their last task (it would come
on top). The effort of the option grows with the predicted slow-down, exp(r d) (never below the
rested effort): the objective's effort term then weighs a tiring person's later tasks more, by their
own learned rate, not by a constant.

A booking never goes below the rested one (a rate the data leave below zero books nothing shorter),
so the rested problem's bounds stay bounds of the re-booked one.

cp_models stays a pure library: it gets these per-option durations and efforts as plain numbers.
The pipeline solves three times at most (pipeline.py `_with_fatigue`): rested; re-booked by that
schedule's order, free to re-allocate (a tiring person's later tasks now cost more, so they may be
given fewer); and, when that moved the people's tasks, re-booked by the new order with the people's
tasks and order pinned (`pinned`), so that every booking is the one of the place its task has.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

import cp_models as cp
from planner_service.domain.fatigue import after_rest, after_work
from planner_service.domain.world import World

__all__ = ["MATERIAL", "Rebooked", "learned_people", "pinned", "rebook", "sequences"]

MATERIAL = 0.01  # a person's last task booked less than 1 % longer: not worth another solve


@dataclass(frozen=True)
class Rebooked:
    problem: cp.SchedulingProblem
    sequences: dict[str, tuple[str, ...]]  # the people's task order the bookings are for
    notes: tuple[str, ...]


def sequences(schedule: cp.Schedule, agent_ids: set[str]) -> dict[str, tuple[str, ...]]:
    """Each of these agents' tasks in the schedule, in the order they start."""
    mine: dict[str, list[cp.Assignment]] = defaultdict(list)
    for a in schedule.assignments:
        if a.agent_id in agent_ids:
            mine[a.agent_id].append(a)
    return {agent: tuple(a.task_id for a in sorted(mine.get(agent, []), key=lambda a: (a.start_s, a.task_id))) for agent in agent_ids}


def learned_people(problem: cp.SchedulingProblem, world: World) -> dict:
    """The people of the problem's team with a learned model (their DurationModel, by id)."""
    team = {a.id for a in problem.agents}
    return {
        a.id: a.duration_model
        for a in world.agents
        if a.id in team and a.kind == "human" and a.duration_model is not None and a.duration_model.learned
    }


def pinned(problem: cp.SchedulingProblem, schedule: cp.Schedule, people: set[str]) -> cp.SchedulingProblem:
    """`problem` with these people's tasks as in `schedule`: each of their tasks keeps only the option
    it has there, no other task keeps an option of theirs, and their tasks follow each other in its
    order. The rest of the team is free. Every schedule of it is one of `problem`'s."""
    chosen = {a.task_id: a for a in schedule.assignments}
    tasks = []
    for task in problem.tasks:
        a = chosen[task.id]
        if a.agent_id in people:
            keep = [o for o in task.options if o.agent_id == a.agent_id and o.source_id == a.source_id]
        else:
            keep = [o for o in task.options if o.agent_id not in people]
        tasks.append(task.model_copy(update={"options": keep}))
    chains = []
    for agent, order in sequences(schedule, people).items():
        for k, (before, after) in enumerate(zip(order, order[1:]), start=1):
            chains.append(
                cp.Order(
                    id=f"fatigue_{agent}_{k}",
                    first=[before],
                    then=[after],
                    description=f"{agent}'s tasks in the order their fatigue bookings are for",
                )
            )
    return cp.SchedulingProblem.model_validate(
        problem.model_copy(update={"tasks": tasks, "constraints": [*problem.constraints, *chains]}).model_dump()
    )


def rebook(base: cp.SchedulingProblem, schedule: cp.Schedule, world: World) -> Rebooked | None:
    """`base` (the problem as grounded: every person rested) with each learned person's options
    booked at the dose `schedule` predicts for them; None when nobody's bookings would grow by
    MATERIAL."""
    models = learned_people(base, world)
    if not models:
        return None
    options = {(t.id, o.agent_id, o.source_id): o for t in base.tasks for o in t.options}
    doses: dict[str, dict[str, float]] = {}
    last: dict[str, float] = {}
    for agent, model in models.items():
        rested = model.booked_factor()
        dose_s, end, doses[agent] = 0.0, None, {}
        for a in sorted((a for a in schedule.assignments if a.agent_id == agent), key=lambda a: (a.start_s, a.task_id)):
            if end is not None:
                dose_s = after_rest(dose_s, a.start_s - end)
            doses[agent][a.task_id] = dose_s / 60
            option = options.get((a.task_id, agent, a.source_id))
            mean_s = option.duration_ms / 1000 / rested if option is not None else a.end_s - a.start_s
            dose_s = after_work(dose_s, mean_s * model.pace(dose_s / 60))  # their predicted time, tiring as they go
            end = a.end_s
        last[agent] = dose_s / 60
    factors = {
        agent: {task: max(1.0, model.booked_factor(dose_min=d) / model.booked_factor()) for task, d in doses[agent].items()}
        for agent, model in models.items()
    }
    after_all = {agent: max(1.0, model.booked_factor(dose_min=last[agent]) / model.booked_factor()) for agent, model in models.items()}
    if all(max([after_all[a], *factors[a].values()]) < 1 + MATERIAL for a in models):
        return None
    tasks = []
    for task in base.tasks:
        changed = []
        for o in task.options:
            if o.agent_id not in models:
                changed.append(o)
                continue
            model = models[o.agent_id]
            d = doses[o.agent_id].get(task.id, last[o.agent_id])
            factor = factors[o.agent_id].get(task.id, after_all[o.agent_id])
            strain = max(1.0, math.exp(model.fatigue_rate_per_min * d))
            changed.append(
                o.model_copy(update={"duration_ms": math.ceil(o.duration_ms * factor), "effort_millipoints": round(o.effort_millipoints * strain)})
            )
        tasks.append(task.model_copy(update={"options": changed}))
    notes = []
    order = sequences(schedule, set(models))
    for agent, model in models.items():
        grown = [factors[agent][t] for t in order[agent]]
        if grown:
            notes.append(
                f"{agent}'s bookings grow with the fatigue predicted at each of their {len(grown)} tasks: "
                f"{min(grown):.2f}x to {max(grown):.2f}x the rested booking (learned fatigue rate "
                f"{model.fatigue_rate_per_min:.4f} log-pace per minute of work, sd "
                f"{model.filter.rate_sd_per_min:.4f})"
            )
    problem = base.model_copy(update={"tasks": tasks, "notes": [*base.notes, *notes]})
    return Rebooked(cp.SchedulingProblem.model_validate(problem.model_dump()), order, tuple(notes))
