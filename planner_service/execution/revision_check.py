"""Every revision of a running plan passes the independent checker before anything is sent, exactly
like the first plan.

The plan in force is written as a SchedulingProblem with one option per task (its agent, its
source while it is not done, the duration it is planned to take) and a Schedule of its planned
times, and handed to cp_models' `check_schedule`, which shares no code with the planner: no agent
does two things at once (done tasks included), every zone, separation, order, precedence and
"placed only after its clear" rule holds over the tasks not done, each block serves one task, and
the reported makespan and objective are the tasks' own. On top of that: nothing that has not
started is scheduled before the revision's plan time, and the revision's makespan is its last end.
"""

from __future__ import annotations

import cp_models as cp
from planner_service.domain.status import TaskStatus

from .plan_state import PlanState
from .tasks import FINISHED

__all__ = ["check_revision"]

_TOL_S = 0.002


def _constraints(state: PlanState, present: set[str]) -> list:
    """The rules of the plan in force over the tasks not done (a done task's rules were kept when it ran)."""
    out = []
    for c in state.problem.constraints:
        if isinstance(c, cp.ExclusiveZones):
            out.append(c)
        elif isinstance(c, cp.Separation):
            pairs = [p for p in c.pairs if p[0] in present and p[1] in present]
            if pairs:
                out.append(c.model_copy(update={"pairs": pairs}))
        elif isinstance(c, cp.Order):
            first, then = [t for t in c.first if t in present], [t for t in c.then if t in present]
            if set(first) - set(then) and set(then) - set(first):
                out.append(c.model_copy(update={"first": first, "then": then}))
        elif isinstance(c, cp.AllowedAgents):
            ids = [t for t in c.task_ids if t in present]
            if ids:
                out.append(c.model_copy(update={"task_ids": ids}))
    return out


def check_revision(state: PlanState) -> list[str]:
    """Every way the plan in force breaks a rule, in words; empty when it may be published."""
    records = [r for r in state.ordered() if r.assigned and r.status not in (TaskStatus.CANCELLED, TaskStatus.FAILED)]
    spans = state.spans()
    live = {r.task_id for r in records if r.status not in FINISHED}
    sources = state.sources
    used: dict[str, list[str]] = {}
    tasks, assignments = [], []
    for r in records:
        start, end = spans[r.task_id]
        source = r.source_id if r.task_id in live and r.source_id in sources else None
        if source is not None:
            used.setdefault(source, []).append(r.block_id)
        tasks.append(cp.Task(id=r.task_id, cell=r.cell, options=[cp.Option(
            agent_id=r.agent_id, source_id=source, duration_ms=max(0, round((end - start) * 1000)),
            effort_millipoints=r.effort_millipoints)]))
        assignments.append(cp.Assignment(task_id=r.task_id, agent_id=r.agent_id, source_id=source,
                                         block_id=r.block_id if source else None, cell=r.cell, start_s=start, end_s=end))
    # A source as the plan uses it: the blocks its tasks draw, so that a block promised twice shows.
    present = {t.id for t in tasks}
    problem_sources = [sources[s].model_copy(update={
        "block_ids": sorted(set(blocks)),
        "available_after": sources[s].available_after if sources[s].available_after in present else None})
        for s, blocks in used.items()]
    try:
        problem = cp.SchedulingProblem(
            name="plan in force", agents=list(state.team), sources=problem_sources, tasks=tasks,
            precedences=[p for p in state.problem.precedences if p.before in live and p.after in live],
            constraints=_constraints(state, live & present), objective=state.problem.objective)
    except ValueError as exc:
        return [f"the plan in force is not a valid problem: {exc}"]
    makespan = max((a.end_s for a in assignments), default=0.0)
    schedule = cp.Schedule(status=cp.SolveStatus.FEASIBLE, assignments=assignments, makespan_s=makespan,
                           objective=state.objective())
    errors = cp.check_schedule(problem, schedule)
    at = state.predicted_at
    errors += [f"{r.task_id} is planned to start at {r.planned_start_s:.3f} s, before the revision's time {at:.3f} s"
               for r in records if r.status in (TaskStatus.WAITING, TaskStatus.RELEASED, TaskStatus.ACCEPTED)
               and r.planned_start_s < at - _TOL_S]
    if abs(state.makespan_s - makespan) > _TOL_S:
        errors.append(f"the revision says makespan {state.makespan_s:.3f} s; its last task ends at {makespan:.3f} s")
    return errors
