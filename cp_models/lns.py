"""Large neighbourhood search around an incumbent, reproducible by construction.

Each round frees a neighbourhood of tasks and keeps the rest of the incumbent: the kept tasks keep
their option (agent and source) and their order on their agent, but may still move in time. A
single-threaded CP-SAT solve of that smaller problem, with the incumbent as its hint and a bound
asking for a strictly better objective, runs for a fixed amount of deterministic time. Three
kinds of neighbourhood take turns: all tasks of the agent that ends last (it sets the makespan)
and of a few others drawn at random (seeded); all tasks in a time window; and a chain of tasks
that sets the makespan, plus tasks drawn at random. Each kind's size adapts as CP-SAT's own LNS
does: up when a neighbourhood was searched to the end, down when its time ran out first. Nothing
depends on the wall clock, so the same seed gives the same rounds. The chain replaced a third
kind, tasks drawn at random alone: on Brandimarte mk10 none of those rounds found a solution in
its time, while about one chain round in five improves the schedule.
"""

from __future__ import annotations

import random
from collections import defaultdict
from dataclasses import dataclass

from .assemble import Choice, left_shift
from .bounds import exclusive_zone_sets
from .cp_sat import cp_model
from .model import BuiltModel
from .search import Budget, Stop, configure

__all__ = ["Lns", "LnsResult"]

SUB_DTIME = 0.03            # deterministic seconds per neighbourhood
INITIAL_SIZE = 0.3          # share of the agents, of the makespan or of the tasks a neighbourhood frees
GROW, SHRINK = 1.1, 0.9     # its change after a neighbourhood searched to the end, or not
# Cloning, hinting and fixing a model, and loading it into CP-SAT, is work CP-SAT's clock does not
# see: about 10 ms a round whatever the size (measured: 674 rounds in 7.6 s on the 11 tasks of an
# H, each under a thousandth of a deterministic second), plus a share per option. Counting it as
# deterministic time keeps the budget in step with the wall clock on small models too.
ROUND_DTIME_FIXED = 0.001
ROUND_DTIME_PER_OPTION = 2e-6
# The kinds of neighbourhood, taken in turn.
NEIGHBOURHOODS = ("_agents_neighbourhood", "_window_neighbourhood", "_critical_neighbourhood")


@dataclass(frozen=True)
class LnsResult:
    choices: dict[str, Choice]
    objective: int
    rounds: int
    improvements: int


def _option_index(built: BuiltModel, task_id: str, choice: Choice) -> int:
    return next(k for k, o in enumerate(built.task_options[task_id]) if o is choice.option)


class Lns:
    def __init__(self, built: BuiltModel, budget: Budget, *, seed_offset: int, target: int | None = None,
                 stop: Stop | None = None):
        self.built = built
        self.budget = budget
        self.seed_offset = seed_offset
        self.target = target  # an objective no schedule can beat: reaching it ends the search
        self.stop = stop or Stop()  # may be shared with other searches that end together
        problem = built.problem
        self._agents = [a.id for a in problem.agents if any(o.agent_id == a.id for t in problem.tasks for o in t.options)]
        self._task_ids = [t.id for t in problem.tasks]
        self._options = sum(len(t.options) for t in problem.tasks)
        self._preds: dict[str, set[str]] = defaultdict(set)
        for p in problem.precedences:
            self._preds[p.after].add(p.before)
        self._waits = problem.source_waits()
        exclusive = exclusive_zone_sets(problem)
        self._zone_of = {s.id: s.zone for s in problem.sources if s.zone is not None and (exclusive is None or s.zone in exclusive)}

    def interrupt(self) -> None:
        """Stop at once (from another thread): the result is then the incumbent so far."""
        self.stop.interrupt()

    def run(self, incumbent: dict[str, Choice], work: float) -> LnsResult:
        rng = random.Random(self.budget.parameters.seed * 1_000_003 + self.seed_offset)
        best, objective = incumbent, self.built.objective_of(incumbent)
        sizes = [INITIAL_SIZE] * len(NEIGHBOURHOODS)
        used, rounds, improvements = 0.0, 0, 0
        round_cost = ROUND_DTIME_FIXED + ROUND_DTIME_PER_OPTION * self._options
        while used < work and not self.stop.is_set() and (self.target is None or objective > self.target):
            if self.budget.wall_left() <= 0:
                self.budget.note_wall_stop()
                break
            kind = rounds % len(NEIGHBOURHOODS)
            rounds += 1
            free = getattr(self, NEIGHBOURHOODS[kind])(rng, best, sizes[kind])
            model = self._sub_model(best, free, objective)
            solver = cp_model.CpSolver()
            configure(solver, self.budget, dtime=min(SUB_DTIME, work - used), seed_offset=self.seed_offset + rounds,
                      size=self._options)
            run = self.stop.run(self.built, model, solver, self.budget)
            if run is None:
                break
            used += run.dtime + round_cost
            if run.objective is not None and run.choices is not None and run.objective < objective:
                best, objective, improvements = run.choices, run.objective, improvements + 1
            # Each kind adapts its own size, as CP-SAT's own LNS does.
            if run.status in (cp_model.OPTIMAL, cp_model.INFEASIBLE):
                sizes[kind] = min(1.0, sizes[kind] * GROW)  # searched to the end: look wider
            else:
                sizes[kind] = max(0.01, sizes[kind] * SHRINK)
        return LnsResult(choices=best, objective=objective, rounds=rounds, improvements=improvements)

    def _agents_neighbourhood(self, rng: random.Random, incumbent: dict[str, Choice], size: float) -> set[str]:
        """All tasks of the agent that ends last and of some others."""
        last = max(incumbent.values(), key=lambda c: (c.end_ms, c.option.agent_id)).option.agent_id
        others = [a for a in self._agents if a != last]
        count = min(len(others), max(0, round(size * len(self._agents)) - 1))
        agents = {last, *rng.sample(others, count)}
        return {t for t, c in incumbent.items() if c.option.agent_id in agents}

    def _window_neighbourhood(self, rng: random.Random, incumbent: dict[str, Choice], size: float) -> set[str]:
        """All tasks that overlap a stretch of time."""
        makespan = max(c.end_ms for c in incumbent.values())
        width = size * makespan
        lo = rng.uniform(0, max(0.0, makespan - width))
        return {t for t, c in incumbent.items() if c.end_ms > lo and c.start_ms < lo + width}

    def _critical_neighbourhood(self, rng: random.Random, incumbent: dict[str, Choice], size: float) -> set[str]:
        """A chain of tasks that sets the makespan, each ending when the next starts on the same
        agent, zone, precedence or waiting source, and tasks drawn at random to make up the size."""
        shifted = left_shift(self.built.problem, incumbent)
        by_end: dict[int, list[str]] = defaultdict(list)
        for task_id, c in shifted.items():
            by_end[c.end_ms].append(task_id)
        current = max(shifted, key=lambda t: (shifted[t].end_ms, t))
        chain = [current]
        while shifted[current].start_ms > 0:
            here = shifted[current]
            before = [t for t in sorted(by_end.get(here.start_ms, ())) if self._linked(shifted[t], here, t, current)]
            if not before:
                break
            current = before[0]
            chain.append(current)
        free = set(chain)
        rest = [t for t in self._task_ids if t not in free]
        extra = max(0, round(size * len(self._task_ids)) - len(free))
        return free | set(rng.sample(rest, min(extra, len(rest))))

    def _linked(self, a: Choice, b: Choice, a_id: str, b_id: str) -> bool:
        if a.option.agent_id == b.option.agent_id or a_id in self._preds.get(b_id, ()):
            return True
        if b.option.source_id is not None and self._waits.get(b.option.source_id) == a_id:
            return True  # b takes a block that a put back
        za, zb = self._zone(a), self._zone(b)
        return za is not None and za == zb

    def _zone(self, c: Choice) -> str | None:
        return self._zone_of.get(c.option.source_id) if c.option.source_id is not None else None

    def _sub_model(self, incumbent: dict[str, Choice], free: set[str], objective: int) -> cp_model.CpModel:
        built = self.built
        model = built.model.clone()
        built.set_hint(incumbent, model=model)
        kept: dict[str, list[tuple[int, int, str]]] = defaultdict(list)
        for task_id in self._task_ids:
            if task_id in free:
                continue
            choice = incumbent[task_id]
            options = built.task_options[task_id]
            if len(options) > 1:
                model.add(built.presence[task_id, _option_index(built, task_id, choice)] == 1)
            kept[choice.option.agent_id].append((choice.start_ms, choice.end_ms, task_id))
        for tasks in kept.values():
            tasks.sort()
            for (_, _, x), (_, _, y) in zip(tasks, tasks[1:]):
                model.add(built.end[x] <= built.start[y])
        model.add(built.objective <= objective - 1)
        return model
