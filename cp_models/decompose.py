"""Decomposition for big problems: assign with a load bound, then sequence.

On a thousand tasks the whole model finds little beyond its first solution in seconds, while its
two halves are easy. First the assignment: the workload relaxation (bounds.py) leaves all but a few
tasks with one whole option; those keep it, and a small CP-SAT model places the split ones, every
agent's and every exclusive zone's load within a common bound C, within the block supply and the
mission's allowed-agent and max-task rules, minimising the objective with C for the makespan.
Then the sequence. When nothing but agents and stock zones orders the tasks (a source that waits
for a task does), each agent does its tasks of one zone in one go, and the (agent, zone) blocks
make a small open-shop model that CP-SAT solves to the end: on the stock-zone benchmarks its
makespan is the assignment's C. Otherwise the problem restricted to the chosen options (one per
task), every other rule included, is an easier CP-SAT model, started from the greedy schedule of
those options.
"""

from __future__ import annotations

from collections import defaultdict

from .assemble import Choice
from .bounds import WorkloadBound, exclusive_zone_sets
from .cp_sat import cp_model
from .greedy import best_greedy_choices
from .model import build_model
from .problem import AllowedAgents, ExclusiveZones, MaxTasks, Option, Order, SchedulingProblem
from .search import DTIME_PER_S, Budget, configure, run_cp_sat, solve_within

__all__ = ["DECOMPOSE_ABOVE_OPTIONS", "DECOMPOSE_UNORDERED_ABOVE_OPTIONS", "assign", "decompose", "restrict", "worth_decomposing"]

DECOMPOSE_ABOVE_OPTIONS = 5000
# Without precedences or order rules the assignment loses nothing it could know, and from this size
# the decomposition (polished by the whole model with what it leaves) beats the whole model alone:
# 1.9% and 1.8% above the LP bound at 200 x 10 and 400 x 20 stock zones, against 11.6% and 9.7%;
# 100 x 6 comes to 1.6% either way (bench/results).
DECOMPOSE_UNORDERED_ABOVE_OPTIONS = 1000
ASSIGN_SHARE = 0.5             # of the decomposition's time, for the assignment
# The assignment model is all linear: CP-SAT's deterministic clock runs about as fast as the wall
# clock on it (measured: 0.55 deterministic s in 0.54 s), ten times faster than on schedules.
ASSIGNMENT_DTIME_PER_S = 1.0
WHOLE = 1 - 1e-6  # an LP share this close to 1 is a whole option


def worth_decomposing(problem: SchedulingProblem) -> bool:
    options = sum(len(t.options) for t in problem.tasks)
    unordered = (not problem.precedences and not problem.source_waits()
                 and not any(isinstance(c, Order) for c in problem.constraints))
    return options > DECOMPOSE_ABOVE_OPTIONS or (unordered and options > DECOMPOSE_UNORDERED_ABOVE_OPTIONS)


def _allowed_options(problem: SchedulingProblem) -> dict[str, list[int]]:
    banned: set[tuple[str, str]] = set()
    for c in problem.constraints:
        if isinstance(c, AllowedAgents):
            ids = set(c.task_ids)
            banned |= {(t.id, o.agent_id) for t in problem.tasks if t.id in ids
                       for o in t.options if o.agent_id not in c.agent_ids}
    return {t.id: [k for k, o in enumerate(t.options) if (t.id, o.agent_id) not in banned] for t in problem.tasks}


Literal = int | cp_model.IntVar  # an option's literal, or 1 for a fixed task's option


def _assignment_model(problem: SchedulingProblem, free: dict[str, list[int]],
                      fixed: dict[str, int]) -> tuple[cp_model.CpModel, dict[tuple[str, int], cp_model.IntVar]]:
    """CP-SAT over the free tasks' options; the fixed tasks count as constants in every load."""
    model = cp_model.CpModel()
    zone_of = {s.id: s.zone for s in problem.sources}
    exclusive = exclusive_zone_sets(problem)
    load: dict[tuple[str, str], list[tuple[int, Literal]]] = defaultdict(list)  # ("agent"|"zone", id) -> [(duration, literal)]
    count_of_source: dict[str, list[Literal]] = defaultdict(list)
    count_of_agent: dict[str, list[tuple[str, Literal]]] = defaultdict(list)
    effort: list[tuple[int, Literal]] = []
    x: dict[tuple[str, int], cp_model.IntVar] = {}
    for t in problem.tasks:
        literals: list[cp_model.IntVar] = []
        for k in free[t.id] if t.id in free else [fixed[t.id]]:
            o = t.options[k]
            lit: Literal = 1
            if t.id not in fixed:
                var = model.new_bool_var(f"x[{t.id},{k}]")
                x[t.id, k] = var
                literals.append(var)
                lit = var
            load["agent", o.agent_id].append((o.duration_ms, lit))
            count_of_agent[o.agent_id].append((t.id, lit))
            if o.source_id is not None:
                count_of_source[o.source_id].append(lit)
                zone = zone_of[o.source_id]
                if zone is not None and (exclusive is None or zone in exclusive):
                    load["zone", zone].append((o.duration_ms, lit))
            effort.append((o.effort_millipoints, lit))
        if literals:
            model.add_exactly_one(literals)
    horizon = sum(max(o.duration_ms for o in t.options) for t in problem.tasks)
    c = model.new_int_var(0, horizon, "C")
    for terms in load.values():
        model.add(sum(d * lit for d, lit in terms) <= c)
    for s in problem.sources:
        if len(count_of_source[s.id]) > len(s.block_ids):
            model.add(sum(count_of_source[s.id]) <= len(s.block_ids))
    for rule in problem.constraints:
        if isinstance(rule, MaxTasks):
            model.add(sum(lit for a in dict.fromkeys(rule.agent_ids) for tid, lit in count_of_agent[a]
                          if rule.counts(tid)) <= rule.max_tasks)
    w = problem.objective
    objective = round(w.time_weight * 1000) * c + round(w.effort_weight * 1000) * sum(e * lit for e, lit in effort if e)
    if w.balance_weight > 0 and len(problem.agents) > 1:
        busy = [sum(d * lit for d, lit in load["agent", a.id]) for a in problem.agents]
        most, least = model.new_int_var(0, horizon, "most"), model.new_int_var(0, horizon, "least")
        for b in busy:
            model.add(most >= b)
            model.add(least <= b)
        objective += round(w.balance_weight * 1000) * (most - least)
    model.minimize(objective)
    return model, x


def _round(problem: SchedulingProblem, relaxation: WorkloadBound, fixed: dict[str, int],
           allowed: dict[str, list[int]]) -> dict[str, int] | None:
    """The fixed tasks plus each split task on the option that raises its agent's and zone's load
    least, within the block supply: a complete assignment to hint CP-SAT with (None if the supply
    runs out)."""
    zone_of = {s.id: s.zone for s in problem.sources}
    exclusive = exclusive_zone_sets(problem)
    supply = {s.id: len(s.block_ids) for s in problem.sources}
    load: dict[str, int] = defaultdict(int)

    def resources(o: Option) -> list[str]:
        zone = zone_of.get(o.source_id) if o.source_id is not None else None
        exclusive_zone = zone is not None and (exclusive is None or zone in exclusive)
        return [f"agent:{o.agent_id}"] + ([f"zone:{zone}"] if exclusive_zone else [])

    tasks = {t.id: t for t in problem.tasks}
    for task_id, k in fixed.items():
        o = tasks[task_id].options[k]
        for r in resources(o):
            load[r] += o.duration_ms
        if o.source_id is not None:
            supply[o.source_id] -= 1
    out = dict(fixed)
    for t in problem.tasks:
        if t.id in fixed:
            continue
        usable = [k for k in allowed[t.id] if (source := t.options[k].source_id) is None or supply[source] > 0]
        if not usable:
            return None
        k = min(usable, key=lambda k: (max(load[r] for r in resources(t.options[k])) + t.options[k].duration_ms,
                                       -relaxation.fractions.get((t.id, k), 0.0), k))
        o = t.options[k]
        for r in resources(o):
            load[r] += o.duration_ms
        if o.source_id is not None:
            supply[o.source_id] -= 1
        out[t.id] = k
    return out


def assign(problem: SchedulingProblem, relaxation: WorkloadBound, budget: Budget, dtime: float) -> dict[str, int] | None:
    """An option per task (task id -> option index), or None if none was found in the budget."""
    allowed = _allowed_options(problem)
    fixed: dict[str, int] = {}
    for t in problem.tasks:
        shares = {k: relaxation.fractions.get((t.id, k), 0.0) for k in allowed[t.id]}
        best = max(shares, key=lambda k: (shares[k], -k), default=None)
        if best is not None and shares[best] >= WHOLE:
            fixed[t.id] = best
    # If the whole LP shares leave the split tasks no way through the block supply, free everything.
    for attempt_fixed in (fixed, {}):
        free = {t.id: allowed[t.id] for t in problem.tasks if t.id not in attempt_fixed}
        model, x = _assignment_model(problem, free, attempt_fixed)
        rounded = _round(problem, relaxation, attempt_fixed, allowed)
        if rounded is not None:
            for (task_id, k), lit in x.items():
                model.add_hint(lit, rounded[task_id] == k)
        solver = cp_model.CpSolver()
        workers = 1 if budget.reproducible else budget.parameters.workers
        configure(solver, budget, dtime=dtime if budget.reproducible else None, workers=workers, size=len(x),
                  wall_s=None if budget.reproducible else dtime / ASSIGNMENT_DTIME_PER_S)
        status, _ = solve_within(solver, model, budget)
        if status is None:
            break  # past the deadline
        budget.charge(solver.deterministic_time / ASSIGNMENT_DTIME_PER_S)
        if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            out = dict(attempt_fixed)
            out.update({task_id: k for (task_id, k), lit in x.items() if solver.boolean_value(lit)})
            return out
        if rounded is not None and _within_caps(problem, rounded):
            return rounded
    return None


def _within_caps(problem: SchedulingProblem, assignment: dict[str, int]) -> bool:
    """The rounding knows the block supply but not the max-task rules: check those."""
    agent_of = {t.id: t.options[assignment[t.id]].agent_id for t in problem.tasks}
    for rule in problem.constraints:
        if isinstance(rule, MaxTasks):
            agents = set(rule.agent_ids)
            if sum(a in agents and rule.counts(t) for t, a in agent_of.items()) > rule.max_tasks:
                return False
    return True


def restrict(problem: SchedulingProblem, assignment: dict[str, int]) -> SchedulingProblem:
    """The problem with one option per task: the same option objects, so choices map back as they are."""
    tasks = [t.model_copy(update={"options": [t.options[assignment[t.id]]]}) for t in problem.tasks]
    return problem.model_copy(update={"tasks": tasks})


def _blocks_suffice(problem: SchedulingProblem) -> bool:
    """No rule ties tasks together in time beyond their agent and their stock zone (a source that
    waits for a task is such a tie: the blocks model knows nothing of it)."""
    return (not problem.precedences and not problem.source_waits()
            and all(isinstance(c, (AllowedAgents, MaxTasks, ExclusiveZones)) for c in problem.constraints))


def _sequence_in_blocks(problem: SchedulingProblem, assignment: dict[str, int], budget: Budget, dtime: float,
                        parts: int) -> dict[str, Choice] | None:
    """Each agent does its tasks of one stock zone in one go: a block per (agent, zone), cut into
    `parts` pieces of about equal length. Tens of blocks instead of a thousand tasks make a small
    open-shop model that CP-SAT solves to the end, and on the stock-zone benchmarks its makespan
    is the assignment's largest load (one piece per pair already comes within 0.1% of it)."""
    zone_of = {s.id: s.zone for s in problem.sources}
    exclusive = exclusive_zone_sets(problem)
    per_pair: dict[tuple[str, str | None], list[tuple[str, Option]]] = defaultdict(list)
    for t in problem.tasks:
        o = t.options[assignment[t.id]]
        zone = zone_of.get(o.source_id) if o.source_id is not None else None
        per_pair[o.agent_id, zone if zone is not None and (exclusive is None or zone in exclusive) else None].append((t.id, o))
    model = cp_model.CpModel()
    horizon = sum(o.duration_ms for t in problem.tasks for o in [t.options[assignment[t.id]]])
    makespan = model.new_int_var(0, horizon, "makespan")
    on: dict[str, list[cp_model.IntervalVar]] = defaultdict(list)
    pieces: list[tuple[cp_model.IntVar, list[tuple[str, Option]]]] = []
    for (agent, zone), tasks in per_pair.items():
        # Cut the pair's tasks into `parts` runs of about equal length.
        total = sum(o.duration_ms for _, o in tasks)
        runs: list[list[tuple[str, Option]]] = []
        run: list[tuple[str, Option]] = []
        done = 0
        for task_id, o in tasks:
            run.append((task_id, o))
            done += o.duration_ms
            if len(runs) < parts - 1 and done >= total * (len(runs) + 1) / parts:
                runs.append(run)
                run = []
        runs += [run] if run else []
        for k, run in enumerate(runs):
            length = sum(o.duration_ms for _, o in run)
            start = model.new_int_var(0, horizon - length, f"start[{agent},{zone},{k}]")
            interval = model.new_fixed_size_interval_var(start, length, f"block[{agent},{zone},{k}]")
            on[f"agent:{agent}"].append(interval)
            if zone is not None:
                on[f"zone:{zone}"].append(interval)
            model.add(start + length <= makespan)
            pieces.append((start, run))
    for intervals in on.values():
        model.add_no_overlap(intervals)
    model.minimize(makespan)
    solver = cp_model.CpSolver()
    configure(solver, budget, dtime=dtime, size=len(pieces))
    status, _ = solve_within(solver, model, budget)
    if status is None:
        return None  # past the deadline
    budget.charge(solver.deterministic_time / DTIME_PER_S)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return None
    out = {}
    for start, run in pieces:
        at = solver.value(start)
        for task_id, o in run:
            out[task_id] = Choice(option=o, start_ms=at)
            at += o.duration_ms
    return out


def _sequence(problem: SchedulingProblem, assignment: dict[str, int], budget: Budget, seconds: float) -> dict[str, Choice] | None:
    """The tasks in time, each on its assigned option: in blocks when nothing but agents and zones
    orders them, else the whole model restricted to the chosen options, from its greedy schedule."""
    dtime = seconds * DTIME_PER_S
    if budget.wall_left() <= 0:
        budget.note_wall_stop()
        return None  # past the deadline: no sequence, and no model built for nothing
    if _blocks_suffice(problem):
        candidates = [_sequence_in_blocks(problem, assignment, budget, dtime / 2, parts) for parts in (1, 2)]
        found = [c for c in candidates if c is not None]
        if found:
            return min(found, key=lambda c: (max(x.end_ms for x in c.values()), found.index(c)))
    fixed = restrict(problem, assignment)
    start = best_greedy_choices(fixed)
    built = build_model(fixed, hint=start)
    solver = cp_model.CpSolver()
    workers = 1 if budget.reproducible else budget.parameters.workers
    configure(solver, budget, dtime=dtime if budget.reproducible else None, workers=workers,
              size=len(problem.tasks), wall_s=None if budget.reproducible else seconds)
    run = run_cp_sat(built, built.model, solver, budget)
    budget.charge(run.dtime / DTIME_PER_S)
    return run.choices if run.choices is not None else start


def decompose(problem: SchedulingProblem, relaxation: WorkloadBound, budget: Budget, seconds: float) -> dict[str, Choice] | None:
    """Assignment, then sequencing, in about `seconds` of an idle machine; None if the
    assignment finds nothing."""
    assignment = assign(problem, relaxation, budget, seconds * ASSIGN_SHARE * ASSIGNMENT_DTIME_PER_S)
    if assignment is None:
        return None
    return _sequence(problem, assignment, budget, seconds * (1 - ASSIGN_SHARE))
