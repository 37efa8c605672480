"""Why a problem is infeasible: a smallest set of named constraints that cannot hold together.

Every named constraint gets an assumption literal (model.build_model(guarded=True)). CP-SAT returns
a sufficient set of assumptions when it proves infeasibility; deletion then shrinks that set until
dropping any one member makes the rest satisfiable, so each reported constraint matters.
"""

from __future__ import annotations

from .cp_sat import cp_model
from .model import build_model
from .problem import AllowedAgents, SchedulingProblem
from .schedule import Conflict, SolveParameters
from .search import DTIME_PER_S, Budget, solve_within, wall_limit_s

__all__ = ["explain_infeasibility"]


def _unservable(problem: SchedulingProblem) -> list[Conflict] | None:
    """A task whose allowed-agent rules leave no option is a conflict that needs no search."""
    by_id = {c.id: c for c in problem.constraints}
    for task in problem.tasks:
        rules = [c for c in problem.constraints if isinstance(c, AllowedAgents) and task.id in c.task_ids]
        agents = {o.agent_id for o in task.options}
        for rule in rules:
            agents &= set(rule.agent_ids)
        if not agents and rules:
            return [Conflict(id=c.id, description=by_id[c.id].description) for c in rules]
    return None


def explain_infeasibility(problem: SchedulingProblem, parameters: SolveParameters, *,
                          budget: Budget | None = None) -> list[Conflict] | None:
    """The conflicting named constraints; [] if the problem is infeasible without any of them;
    None if infeasibility could not be shown within the time limit. Within `budget`'s deadline
    when given (the solve's, whose time it shares), else within the parameters' own; a solve the
    clock stops is noted in the budget (the answer then depends on the machine)."""
    budget = budget if budget is not None else Budget(parameters)
    built = build_model(problem, guarded=True)
    by_lit = {lit.index: cid for cid, lit in built.assumptions.items()}
    descriptions = {c.id: c.description for c in problem.constraints}

    def infeasible(active: list[str]) -> tuple[bool | None, list[str]]:
        built.model.clear_assumptions()
        built.model.add_assumptions([built.assumptions[c] for c in active])
        solver = cp_model.CpSolver()
        # The whole explanation shares one time limit; no single solve may eat all of it.
        share = max(1.0, parameters.time_limit_s / 4)
        solver.parameters.max_time_in_seconds = max(0.01, min(budget.wall_left(),
                                                              share * wall_limit_s(parameters) / parameters.time_limit_s))
        solver.parameters.random_seed = parameters.seed
        if parameters.reproducible:
            # One thread and a deterministic limit: the same conflict every time (search.py).
            solver.parameters.num_workers = 1
            solver.parameters.max_deterministic_time = share * DTIME_PER_S
        else:
            solver.parameters.num_workers = parameters.workers
        # Feasibility is all we ask: stop at the first solution.
        solver.parameters.stop_after_first_solution = True
        status, _ = solve_within(solver, built.model, budget)
        if status == cp_model.INFEASIBLE:
            core = [by_lit[i] for i in solver.sufficient_assumptions_for_infeasibility() if i in by_lit]
            return True, core
        if status in (cp_model.FEASIBLE, cp_model.OPTIMAL):
            return False, []
        return None, []

    # The world itself may be the problem (too few blocks in reach, say): then no rule is to blame.
    if infeasible([])[0]:
        return []
    quick = _unservable(problem)
    if quick is not None:
        return quick
    verdict, core = infeasible(list(built.assumptions))
    if not verdict:
        return None
    core = [c for c in built.assumptions if c in set(core)]
    for cid in list(core):
        if cid not in core:
            continue
        trial = [c for c in core if c != cid]
        verdict, smaller = infeasible(trial)
        if verdict:
            core = [c for c in trial if c in set(smaller)] if smaller else trial
    return [Conflict(id=c, description=descriptions[c]) for c in core]
