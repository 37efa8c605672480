"""Valid lower bounds on the makespan, computed from the problem alone.

The workload relaxation is a linear program: let each task be split across its options (x >= 0,
summing to 1 per task) and ask for the least C such that every agent's work, every exclusive
zone's work fits in C, within the blocks each source holds and the mission's
allowed-agent and max-task rules. Every schedule meets all of these with its own makespan as C, so
the LP's optimum is a lower bound. The longest precedence chain is another. GLOP solves the LP
(1000 tasks x 12 options: about 0.1 s); its fractional assignment also seeds the decomposition.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

from ortools.linear_solver import pywraplp

from .conflicts import conflict_graph
from .problem import AllowedAgents, MaxTasks, SchedulingProblem, exclusive_zone_sets

__all__ = ["WorkloadBound", "chain_bound_ms", "exclusive_zone_sets", "makespan_lower_bound_ms", "relaxations", "workload_relaxation"]

# GLOP's answer is exact up to its tolerances; shave a little so the bound stays a bound.
_SAFETY = 1e-6


@dataclass(frozen=True)
class WorkloadBound:
    """bound: milliseconds of makespan, or (weighted=True) the objective in its reported units."""

    bound: float
    fractions: dict[tuple[str, int], float]  # (task id, option index) -> share in the LP optimum

    @property
    def bound_ms(self) -> int:
        return int(self.bound)


def _disallowed(problem: SchedulingProblem) -> set[tuple[str, str]]:
    """(task, agent) pairs that an allowed-agents rule excludes."""
    out = set()
    for c in problem.constraints:
        if isinstance(c, AllowedAgents):
            allowed = set(c.agent_ids)
            task_ids = set(c.task_ids)
            for t in problem.tasks:
                if t.id in task_ids:
                    out |= {(t.id, o.agent_id) for o in t.options if o.agent_id not in allowed}
    return out


class _WorkloadLp:
    """The relaxation's LP, built once: solved for the makespan, or for the whole objective, or
    both (the second solve starts from the first one's basis)."""

    def __init__(self, problem: SchedulingProblem, balance: bool):
        self.problem = problem
        solver = self.solver = pywraplp.Solver.CreateSolver("GLOP")
        exclusive = exclusive_zone_sets(problem)
        zone_of = {s.id: s.zone for s in problem.sources}
        banned = _disallowed(problem)
        inf = solver.infinity()
        self.c = solver.NumVar(0, inf, "C")
        self.most = solver.NumVar(0, inf, "most") if balance else None
        self.least = solver.NumVar(0, inf, "least") if balance else None
        # Rows are built coefficient by coefficient: pywraplp's operator overloading is ten times slower.
        rows: dict[tuple[str, str], pywraplp.Constraint] = {}

        def load_row(kind: str, name: str) -> pywraplp.Constraint:
            if (kind, name) not in rows:
                row = rows[kind, name] = solver.Constraint(-inf, 0, f"{kind}[{name}]")
                row.SetCoefficient(self.c, -1)
            return rows[kind, name]

        spread = {}
        if balance:
            for a in problem.agents:
                most, least = solver.Constraint(-inf, 0, f"most[{a.id}]"), solver.Constraint(0, inf, f"least[{a.id}]")
                most.SetCoefficient(self.most, -1)
                least.SetCoefficient(self.least, -1)
                spread[a.id] = (most, least)
        caps = [(set(r.agent_ids), solver.Constraint(0, r.max_tasks), r) for r in problem.constraints
                if isinstance(r, MaxTasks)]
        supply = {s.id: solver.Constraint(0, len(s.block_ids), f"supply[{s.id}]") for s in problem.sources}
        # Tasks that never overlap (conflicts.py): a clique's work fits in C, and so does a task's
        # own work with what one agent or one zone does on the tasks it conflicts with.
        graph = conflict_graph(problem)
        cliques_of: dict[str, list[str]] = defaultdict(list)
        for c_key, clique in enumerate(graph.cliques):
            for tid in clique:
                cliques_of[tid].append(str(c_key))
        # In the problem's order: set order changes from process to process (string hashing).
        index = {t.id: i for i, t in enumerate(problem.tasks)}
        neighbours = {t: sorted(near, key=index.__getitem__) for t, near in graph.neighbours().items()}
        self.x: dict[tuple[str, int], pywraplp.Variable] = {}
        own: dict[str, list[tuple[pywraplp.Variable, int]]] = defaultdict(list)
        self.servable = True
        for t in problem.tasks:
            one = solver.Constraint(1, 1, f"one[{t.id}]")
            for k, o in enumerate(t.options):
                if (t.id, o.agent_id) in banned:
                    continue
                var = self.x[t.id, k] = solver.NumVar(0, 1, f"x[{t.id},{k}]")
                one.SetCoefficient(var, 1)
                load_row("agent", o.agent_id).SetCoefficient(var, o.duration_ms)
                if o.source_id is not None:
                    supply[o.source_id].SetCoefficient(var, 1)
                    zone = zone_of[o.source_id]
                    if zone is not None and (exclusive is None or zone in exclusive):
                        load_row("zone", zone).SetCoefficient(var, o.duration_ms)
                for clique_key in cliques_of.get(t.id, ()):
                    load_row("clique", clique_key).SetCoefficient(var, o.duration_ms)
                resources = [f"agent:{o.agent_id}"]
                if o.source_id is not None and (zone := zone_of[o.source_id]) is not None and (exclusive is None or zone in exclusive):
                    resources.append(f"zone:{zone}")
                for v in neighbours.get(t.id, ()):
                    for r in resources:
                        load_row("near", f"{v},{r}").SetCoefficient(var, o.duration_ms)
                own[t.id].append((var, o.duration_ms))
                for agents, row, rule in caps:
                    if o.agent_id in agents and rule.counts(t.id):
                        row.SetCoefficient(var, 1)
                for row in spread.get(o.agent_id, ()):
                    row.SetCoefficient(var, o.duration_ms)
            self.servable = self.servable and any((t.id, k) in self.x for k in range(len(t.options)))
        # A task's own work counts in each of its neighbourhood's rows (built above, per resource).
        for (kind, name), row in rows.items():
            if kind == "near":
                for var, duration in own[name.split(",", 1)[0]]:
                    row.SetCoefficient(var, duration)
        # Measured on the 1000 x 20 stock-zone problem: half the time of the default initial basis.
        solver.SetSolverSpecificParametersAsString("initial_basis: MAROS")

    def _solve(self) -> dict[tuple[str, int], float] | None:
        if not self.servable or self.solver.Solve() != pywraplp.Solver.OPTIMAL:
            return None
        return {key: var.solution_value() for key, var in self.x.items()}

    def makespan(self) -> WorkloadBound | None:
        objective = self.solver.Objective()
        objective.Clear()
        objective.SetCoefficient(self.c, 1)
        objective.SetMinimization()
        fractions = self._solve()
        if fractions is None:
            return None
        # Every task fits in the makespan too (kept out of the LP: a thousand rows for nothing).
        longest_task = max(min(o.duration_ms for o in t.options) for t in self.problem.tasks)
        # Makespans are whole milliseconds, so the next integer above the LP optimum (less GLOP's
        # tolerance) is still a bound.
        value = self.c.solution_value()
        return WorkloadBound(bound=max(longest_task, math.ceil(value - _SAFETY * max(1.0, value))), fractions=fractions)

    def weighted(self) -> WorkloadBound | None:
        w = self.problem.objective
        objective = self.solver.Objective()
        objective.Clear()
        objective.SetCoefficient(self.c, w.time_weight / 1000)
        if self.most is not None:
            objective.SetCoefficient(self.most, w.balance_weight / 1000)
            objective.SetCoefficient(self.least, -w.balance_weight / 1000)
        if w.effort_weight:
            options = {t.id: t.options for t in self.problem.tasks}
            for (task_id, k), var in self.x.items():
                effort = options[task_id][k].effort_millipoints
                if effort:
                    objective.SetCoefficient(var, w.effort_weight * effort / 1000)
        objective.SetMinimization()
        fractions = self._solve()
        if fractions is None:
            return None
        return WorkloadBound(bound=max(0.0, objective.Value() * (1 - _SAFETY) - 1e-6), fractions=fractions)


def _balance(problem: SchedulingProblem) -> bool:
    return problem.objective.balance_weight > 0 and len(problem.agents) > 1


def workload_relaxation(problem: SchedulingProblem, *, weighted: bool = False) -> WorkloadBound | None:
    """The LP bound on the makespan, or with weighted=True on the whole objective (time weight * C
    + effort weight * effort + balance weight * (busiest - least busy load)). None if the LP is
    infeasible (then so is the problem) or fails."""
    if not problem.tasks:
        return None
    lp = _WorkloadLp(problem, balance=weighted and _balance(problem))
    return lp.weighted() if weighted else lp.makespan()


def relaxations(problem: SchedulingProblem, *, weighted: bool) -> tuple[WorkloadBound | None, WorkloadBound | None]:
    """The makespan bound and (if asked) the objective bound from one LP: the second solve starts
    from the first one's basis (measured on the L at scale 7, 39,645 options: 2.4 s each alone)."""
    if not problem.tasks:
        return None, None
    lp = _WorkloadLp(problem, balance=weighted and _balance(problem))
    objective = lp.weighted() if weighted else None
    return lp.makespan(), objective


def chain_bound_ms(problem: SchedulingProblem) -> int:
    """The longest chain of hard precedences, each task at its shortest option."""
    shortest = {t.id: min(o.duration_ms for o in t.options) for t in problem.tasks}
    succ: dict[str, list[str]] = defaultdict(list)
    indeg = {t.id: 0 for t in problem.tasks}
    for p in problem.precedences:
        succ[p.before].append(p.after)
        indeg[p.after] += 1
    ready = [t for t, d in indeg.items() if d == 0]
    finish = {t: shortest[t] for t in ready}
    seen = 0
    while ready:
        t = ready.pop()
        seen += 1
        for s in succ[t]:
            finish[s] = max(finish.get(s, 0), finish[t] + shortest[s])
            indeg[s] -= 1
            if indeg[s] == 0:
                ready.append(s)
    if seen < len(indeg):
        return max(shortest.values(), default=0)  # a cycle: infeasible anyway
    return max(finish.values(), default=0)


def makespan_lower_bound_ms(problem: SchedulingProblem, relaxation: WorkloadBound | None = None) -> int:
    lp = relaxation.bound_ms if relaxation is not None else 0
    return max(lp, chain_bound_ms(problem))
