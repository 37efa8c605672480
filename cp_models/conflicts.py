"""Which tasks can never run at the same time, whatever their options: the conflict graph, and a
cover of its edges by cliques.

Two tasks overlap in time only if some pair of their options lets them: two different agents, not
of the two kinds a separation rule keeps apart on that pair of tasks, and not both in the same
exclusive stock zone. When no pair of options allows it (with one person and one arm, a separation
pair always), the two tasks are disjoint in every schedule, and the model may say so with task
intervals that are always present, whatever the option, instead of one optional interval per kind.
A clique of such tasks is one no-overlap: CP-SAT's energetic reasoning then sees that the clique's
work happens one task after the other, which the pairwise encoding never tells it (the X with two
cells' separation: 5 of its 9 cells form a clique whose work alone exceeds the agents' workload
bound).

Only the problem's hard rules and its named constraints are read (allowed agents remove options);
a model whose named constraints are switched by assumption literals (explain.py) must not use the
graph, since a conflict may come from a rule that the explanation switches off.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from itertools import combinations

from .problem import AllowedAgents, Option, SchedulingProblem, Separation, exclusive_zone_sets

__all__ = ["ConflictGraph", "MAX_CLIQUE_TASKS", "clique_cover", "conflict_graph"]

# The conflict graph is built on problems up to this many tasks (pairs grow with its square; the
# missions people type have tens of tasks, and beyond a few hundred nothing here is proven anyway).
MAX_CLIQUE_TASKS = 300


@dataclass(frozen=True)
class ConflictGraph:
    """edges: task pairs (each in the problem's task order) that never overlap; separated: those of
    them a separation rule names; cliques: cliques of the edges that cover every separated pair,
    each a tuple of task ids in the problem's order."""

    edges: frozenset[tuple[str, str]] = frozenset()
    separated: frozenset[tuple[str, str]] = frozenset()
    cliques: tuple[tuple[str, ...], ...] = ()

    def neighbours(self) -> dict[str, set[str]]:
        """Task -> the tasks it never overlaps."""
        out: dict[str, set[str]] = defaultdict(set)
        for x, y in self.edges:
            out[x].add(y)
            out[y].add(x)
        return out

    def covers(self, x: str, y: str) -> bool:
        """The separation pair (x, y) is held apart by a clique."""
        return (x, y) in self.separated or (y, x) in self.separated


def _usable_options(problem: SchedulingProblem) -> dict[str, list[Option]]:
    """Each task's options that its allowed-agents rules leave."""
    allowed: dict[str, set[str]] = {}
    for c in problem.constraints:
        if isinstance(c, AllowedAgents):
            for tid in c.task_ids:
                allowed[tid] = allowed.get(tid, set(c.agent_ids)) & set(c.agent_ids)
    return {t.id: [o for o in t.options if t.id not in allowed or o.agent_id in allowed[t.id]] for t in problem.tasks}


def _separated(problem: SchedulingProblem) -> dict[frozenset[str], set[frozenset[str]]]:
    """Task pair -> the kind pairs that may not work on it at once."""
    out: dict[frozenset[str], set[frozenset[str]]] = defaultdict(set)
    for c in problem.constraints:
        if isinstance(c, Separation):
            for x, y in c.pairs:
                if x != y:
                    out[frozenset((x, y))].add(frozenset(c.kinds))
    return out


def conflict_graph(problem: SchedulingProblem) -> ConflictGraph:
    """The pairs of tasks that no pair of options lets overlap, and a clique cover of those a
    separation rule names. Besides the separation pairs (tested option by option), tasks left with a
    single agent, or a single exclusive zone, conflict with the others left with the same: their
    agent's or zone's no-overlap says so already, but they let a clique grow."""
    tasks = [t.id for t in problem.tasks]
    index = {t: i for i, t in enumerate(tasks)}
    separated = _separated(problem)
    if not separated or len(tasks) > MAX_CLIQUE_TASKS:
        return ConflictGraph()
    options = _usable_options(problem)
    kind = {a.id: a.kind for a in problem.agents}
    exclusive = exclusive_zone_sets(problem)
    zone_of = {s.id: s.zone for s in problem.sources}

    def zone(o: Option) -> str:
        z = zone_of.get(o.source_id) if o.source_id is not None else None
        return z if z is not None and (exclusive is None or z in exclusive) else ""

    # Options that behave alike here (agent and exclusive zone) are compared once.
    profile = {t: sorted({(o.agent_id, zone(o)) for o in options[t]}) for t in tasks}
    named = []
    for pair in separated:
        x, y = sorted(pair, key=index.__getitem__)
        if not profile[x] or not profile[y]:
            continue  # a task with no usable option: the problem is infeasible, nothing to add
        if not any(a != b and frozenset((kind[a], kind[b])) not in separated[pair] and (not za or za != zb)
                   for a, za in profile[x] for b, zb in profile[y]):
            named.append((x, y))
    if not named:
        return ConflictGraph()
    forced: dict[tuple[str, str], list[str]] = defaultdict(list)
    for t in tasks:
        for i, what in enumerate(("agent", "zone")):
            values = {p[i] for p in profile[t]}
            if len(values) == 1 and (value := values.pop()):
                forced[what, value].append(t)
    named.sort(key=lambda e: (index[e[0]], index[e[1]]))
    edges = set(named) | {pair for group in forced.values() for pair in combinations(group, 2)}
    return ConflictGraph(frozenset(edges), frozenset(named), clique_cover(index, named, edges))


def clique_cover(index: dict[str, int], cover: list[tuple[str, str]], edges: set[tuple[str, str]]
                  ) -> tuple[tuple[str, ...], ...]:
    """Every edge of `cover` in some clique of `edges`: from each uncovered edge, in order, grow a
    clique greedily by the vertex adjacent to all of it that covers the most uncovered edges (ties:
    the problem's order). Deterministic, and polynomial where enumerating maximal cliques is not."""
    adjacent: dict[str, set[str]] = defaultdict(set)
    for x, y in edges:
        adjacent[x].add(y)
        adjacent[y].add(x)
    uncovered = {frozenset(e) for e in cover}
    cliques = []
    for x, y in cover:
        if frozenset((x, y)) not in uncovered:
            continue
        clique = [x, y]
        candidates = adjacent[x] & adjacent[y]
        while candidates:
            best = max(candidates, key=lambda v: (sum(frozenset((v, u)) in uncovered for u in clique), len(adjacent[v] & candidates), -index[v]))
            clique.append(best)
            candidates &= adjacent[best]
        clique.sort(key=index.__getitem__)
        uncovered -= {frozenset(pair) for pair in combinations(clique, 2)}
        cliques.append(tuple(clique))
    return tuple(cliques)
