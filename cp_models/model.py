"""The CP-SAT model of a SchedulingProblem, built in the OR-Tools samples' order:
data -> variables -> constraints -> objective (-> hint).

Each task has a start and an end, and one optional fixed-size interval per option (agent, source);
exactly one is present. An option whose source is `available_after` a task starts after that task
ends (a precedence enforced by the option's presence). Durations do not depend on the order of an
agent's tasks: agents start and end every task at their home pose, which is exactly how the workers
move, so no circuit constraint is needed (see the README's "Scheduling model").

What makes small missions provable at once (issue 21; figures in bench/results/latency_corpus.json):
- tasks that never overlap whatever their options (a separation pair with one person and one arm)
  are one no-overlap of always-present task intervals per clique of the conflict graph
  (conflicts.py), not a pair of optional intervals per kind: CP-SAT's energetic reasoning then
  sees a clique's work end to end; a clique of three or more is also a linear load, which the
  prover's relaxation (no no-overlaps) keeps;
- each such interval's size is a linear function of the chosen option, so that the LP reads its
  energy in terms of the assignment;
- a task and what one agent or one zone does on the tasks it conflicts with fit in the makespan
  (neighbour loads), the bound that proves an H's centre, which touches every other cell; and
  two tasks left to one agent (or zone) with what one agent does on the tasks both conflict with
  (pair neighbour loads: the T whose stem the arms place, the person the rest);
- how many tasks each agent and each exclusive stock zone takes bounds its load (and an agent's
  effort) between its cheapest and its dearest tasks (count loads): the LP splits tasks into
  fractions and balances loads to the millisecond, the counts are integers;
- interchangeable agents (symmetry.py) are told apart, one schedule of each equivalent set left;
- when order rules cut the tasks into phases, each phase's own optimum bounds its share of the
  objective (phases.py).
None of these changes the objective or what is feasible: the optimum is the same.

With `guarded=True` every named constraint is switched by its own assumption literal, so that an
infeasible problem yields the set of constraints that conflict (see explain.py); the conflict
graph, the neighbour loads, the symmetry rule and the phase bounds are then left out, since each
reads named constraints that the explanation switches off (and the count loads, which only speed
up proofs of optimality, not of infeasibility).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property, reduce
from math import gcd

from .assemble import Choice
from .conflicts import ConflictGraph, clique_cover, conflict_graph
from .cp_sat import cp_model
from .phases import PhaseBounds
from .problem import (
    AllowedAgents,
    Constraint,
    Deadline,
    ExclusiveZones,
    MaxTasks,
    Option,
    Order,
    SchedulingProblem,
    Separation,
    Task,
    exclusive_zone_sets,
)
from .symmetry import interchangeable_agents

__all__ = ["COUNT_LOADS_MAX_TASKS", "OBJECTIVE_SCALE", "BuiltModel", "ModelData", "build_model", "model_data"]

# Integer objective = sum(round(weight * 1000) * term in ms or milli-points); divide by this for
# the reported objective in seconds and points.
WEIGHT_SCALE = 1000
OBJECTIVE_SCALE = WEIGHT_SCALE * 1000

OptionKey = tuple[str, int]  # (task id, index of the option in task.options)

# The count loads (add_count_loads) were measured on the missions of issue 21's Done-when (at most
# 30 blocks): there they prove most of the slow ones. Above, they cost: the 50 x 4 stock-zone problem
# (the makespan alone) was proven in 2.9 s without them, 4.6 s with them; so larger problems keep
# the model they had.
COUNT_LOADS_MAX_TASKS = 30


# An auxiliary variable and how to compute it from a full set of choices, so that a hint is
# complete: CP-SAT then takes it as a first solution instead of repairing it.
Derived = tuple[cp_model.IntVar, Callable[[dict[str, Choice]], int]]


@dataclass
class BuiltModel:
    model: cp_model.CpModel
    problem: SchedulingProblem
    tick_ms: int
    start: dict[str, cp_model.IntVar]
    end: dict[str, cp_model.IntVar]
    presence: dict[OptionKey, cp_model.IntVar]
    makespan: cp_model.IntVar
    assumptions: dict[str, cp_model.IntVar] = field(default_factory=dict)
    derived: list[Derived] = field(default_factory=list)
    objective: cp_model.LinearExprT = 0
    weights: tuple[int, int, int] = (0, 0, 0)  # integer (time per tick, effort per milli-point, balance per tick)
    horizon_ticks: int = 0
    agent_classes: list[list[str]] = field(default_factory=list)  # interchangeable agents the model tells apart
    conflict_cliques: int = 0  # no-overlaps of tasks that never overlap whatever their options
    count_loads: bool = False  # agents' and zones' loads bounded by their task counts (add_count_loads)

    def choices(self, solver: cp_model.CpSolver) -> dict[str, Choice]:
        out = {}
        for task in self.problem.tasks:
            for k, option in enumerate(task.options):
                if (task.id, k) in self.presence and solver.boolean_value(self.presence[task.id, k]):
                    out[task.id] = Choice(option=option, start_ms=solver.value(self.start[task.id]) * self.tick_ms)
                    break
        return out

    def objective_of(self, choices: dict[str, Choice]) -> int:
        """The model's integer objective for a complete set of choices (OBJECTIVE_SCALE units)."""
        time_w, effort_w, balance_w = self.weights
        makespan = max((c.end_ms for c in choices.values()), default=0) // self.tick_ms
        value = time_w * makespan + effort_w * sum(c.option.effort_millipoints for c in choices.values())
        if balance_w and len(self.problem.agents) > 1:
            loads = {a.id: 0 for a in self.problem.agents}
            for c in choices.values():
                loads[c.option.agent_id] += c.option.duration_ms // self.tick_ms
            value += balance_w * (max(loads.values()) - min(loads.values()))
        return value

    @cached_property
    def task_options(self) -> dict[str, list[Option]]:
        return {t.id: t.options for t in self.problem.tasks}

    def set_hint(self, choices: dict[str, Choice], model: cp_model.CpModel | None = None) -> None:
        """Replace the hint of the model (or of a copy of it) by these choices; complete choices
        hint every variable."""
        model, tick = model if model is not None else self.model, self.tick_ms
        model.clear_hints()  # type: ignore[no-untyped-call]  # (OR-Tools leaves it unannotated)
        for t in self.problem.tasks:
            choice = choices.get(t.id)
            if choice is None:
                continue
            if len(t.options) > 1:
                for k, o in enumerate(t.options):
                    model.add_hint(self.presence[t.id, k], o is choice.option)
            model.add_hint(self.start[t.id], choice.start_ms // tick)
            model.add_hint(self.end[t.id], choice.end_ms // tick)
        if choices:
            model.add_hint(self.makespan, max(c.end_ms for c in choices.values()) // tick)
        if len(choices) == len(self.problem.tasks):
            for var, value in self.derived:
                model.add_hint(var, value(choices))


# --- data -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ModelData:
    """The problem's numbers in model time units (ticks), and its options grouped the ways the
    constraints need them."""

    problem: SchedulingProblem
    tick: int
    dur: dict[OptionKey, int]
    shortest: dict[str, int]
    horizon: int
    head: dict[str, int]
    tail: dict[str, int]
    kind_of: dict[str, str]
    zone_of: dict[str, str | None]
    task_by_id: dict[str, Task]
    by_agent: dict[str, list[OptionKey]]
    by_source: dict[str, list[OptionKey]]

    @property
    def tasks(self) -> list[Task]:
        return self.problem.tasks

    def workload(self, keys: list[OptionKey], presence: dict[OptionKey, cp_model.IntVar]) -> cp_model.LinearExpr | int:
        return sum(self.dur[key] * presence[key] for key in keys)

    def by_zone(self, wanted: set[str] | None) -> dict[str, list[OptionKey]]:
        """The options that draw from each stock zone in `wanted` (None: every zone)."""
        in_zone: dict[str, list[OptionKey]] = defaultdict(list)
        for source in self.problem.sources:
            zone = self.zone_of[source.id]
            if zone is not None and (wanted is None or zone in wanted):
                in_zone[zone] += self.by_source[source.id]
        return in_zone


def _tick(problem: SchedulingProblem) -> int:
    """The coarsest time unit that loses nothing; FJSP data in whole seconds solves in seconds."""
    values = [o.duration_ms for t in problem.tasks for o in t.options]
    values += [c.deadline_ms for c in problem.constraints if isinstance(c, Deadline)]
    return max(1, reduce(gcd, [v for v in values if v > 0], 0))


def _heads_and_tails(problem: SchedulingProblem, shortest: dict[str, int]) -> tuple[dict[str, int], dict[str, int]]:
    """Least work that must happen before each task starts, and after it ends (hard precedences)."""
    succ: dict[str, list[str]] = defaultdict(list)
    indeg = {t.id: 0 for t in problem.tasks}
    for p in problem.precedences:
        succ[p.before].append(p.after)
        indeg[p.after] += 1
    order, ready = [], [t for t, d in indeg.items() if d == 0]
    while ready:
        t = ready.pop()
        order.append(t)
        for s in succ[t]:
            indeg[s] -= 1
            if indeg[s] == 0:
                ready.append(s)
    head = {t.id: 0 for t in problem.tasks}
    tail = {t.id: 0 for t in problem.tasks}
    if len(order) < len(indeg):
        return head, tail  # a precedence cycle: infeasible anyway, and no windows to speak of
    for t in order:
        for s in succ[t]:
            head[s] = max(head[s], head[t] + shortest[t])
    for t in reversed(order):
        for s in succ[t]:
            tail[t] = max(tail[t], shortest[s] + tail[s])
    return head, tail


def model_data(problem: SchedulingProblem) -> ModelData:
    tick = _tick(problem)
    tasks = problem.tasks
    dur = {(t.id, k): o.duration_ms // tick for t in tasks for k, o in enumerate(t.options)}
    shortest = {t.id: min(dur[t.id, k] for k in range(len(t.options))) for t in tasks}
    head, tail = _heads_and_tails(problem, shortest)
    by_agent: dict[str, list[OptionKey]] = defaultdict(list)
    by_source: dict[str, list[OptionKey]] = defaultdict(list)
    for t in tasks:
        for k, o in enumerate(t.options):
            by_agent[o.agent_id].append((t.id, k))
            if o.source_id is not None:
                by_source[o.source_id].append((t.id, k))
    return ModelData(
        problem=problem,
        tick=tick,
        dur=dur,
        shortest=shortest,
        horizon=sum(max(dur[t.id, k] for k in range(len(t.options))) for t in tasks) or 1,
        head=head,
        tail=tail,
        kind_of={a.id: a.kind for a in problem.agents},
        zone_of={s.id: s.zone for s in problem.sources},
        task_by_id={t.id: t for t in tasks},
        by_agent=by_agent,
        by_source=by_source,
    )


def _lower_bound(data: ModelData, used_agents: int) -> int:
    """The longest precedence chain, the work spread over the agents, and each agent's forced work."""
    shortest, head, tail = data.shortest, data.head, data.tail
    chain = max((head[t] + shortest[t] + tail[t] for t in shortest), default=0)
    spread = -(-sum(shortest.values()) // max(1, used_agents))
    forced: dict[str, int] = defaultdict(int)
    for t in data.tasks:
        if len({o.agent_id for o in t.options}) == 1:
            forced[t.options[0].agent_id] += shortest[t.id]
    return max([chain, spread, *forced.values()])


def _prefix_sums(values: list[int]) -> list[int]:
    """[0, v0, v0 + v1, ...]: entry k is the sum of the first k values."""
    out = [0]
    for v in values:
        out.append(out[-1] + v)
    return out


def _in_given_order(ids: list[str], wanted: set[str]) -> list[str]:
    """The wanted ids in the order the problem lists them: set order changes from run to run
    (string hashing is salted per process), and CP-SAT's search follows the model's order."""
    return [i for i in dict.fromkeys(ids) if i in wanted]


# --- the model under construction -------------------------------------------------------------

class _Builder:
    def __init__(self, data: ModelData, guarded: bool):
        self.data = data
        self.guarded = guarded
        self.model = cp_model.CpModel()
        self.busy: dict[str, cp_model.IntVar] = {}
        self._kind_presence: dict[tuple[str, str], cp_model.IntVar] = {}
        self._size: dict[str, cp_model.IntVar] = {}
        # Order rules' barriers, with the tasks that start after each and end before each.
        self.barriers: dict[str, tuple[cp_model.IntVar, list[str], list[str]]] = {}
        # Unguarded only: a conflict may come from a rule the explanation switches off.
        self.conflicts = ConflictGraph() if guarded else conflict_graph(data.problem)
        # Count loads (add_count_loads) where effort or balance weigh in, or stock zones are
        # exclusive (every grounded mission; never a flexible job shop), on problems of up to
        # COUNT_LOADS_MAX_TASKS tasks; never when guarded.
        w = data.problem.objective
        self.counted = not guarded and len(data.tasks) <= COUNT_LOADS_MAX_TASKS and (
            bool(w.effort_weight or (w.balance_weight and len(data.problem.agents) > 1))
            or any(isinstance(c, ExclusiveZones) for c in data.problem.constraints))

    # --- variables ----------------------------------------------------------------------------

    def add_variables(self) -> BuiltModel:
        """Windows from the precedence chains: a task cannot start before the work that must
        precede it, nor end later than the horizon minus the work that must follow it."""
        d, model = self.data, self.model
        horizon, head, tail, shortest = d.horizon, d.head, d.tail, d.shortest
        start = {t.id: model.new_int_var(head[t.id], horizon - tail[t.id] - shortest[t.id], f"start[{t.id}]") for t in d.tasks}
        end = {t.id: model.new_int_var(head[t.id] + shortest[t.id], horizon - tail[t.id], f"end[{t.id}]") for t in d.tasks}
        presence: dict[OptionKey, cp_model.IntVar] = {}
        self.interval: dict[OptionKey, cp_model.IntervalVar] = {}
        for t in d.tasks:
            single = len(t.options) == 1
            for k, o in enumerate(t.options):
                x = model.new_constant(1) if single else model.new_bool_var(f"x[{t.id},{o.agent_id},{o.source_id},{k}]")
                presence[t.id, k] = x
                if single:
                    self.interval[t.id, k] = model.new_fixed_size_interval_var(start[t.id], d.dur[t.id, k], f"iv[{t.id},{k}]")
                else:
                    self.interval[t.id, k] = model.new_optional_fixed_size_interval_var(
                        start[t.id], d.dur[t.id, k], x, f"iv[{t.id},{k}]"
                    )
        makespan = model.new_int_var(0, horizon, "makespan")
        self.built = BuiltModel(model, d.problem, d.tick, start, end, presence, makespan, horizon_ticks=horizon)
        self.start, self.end, self.presence, self.makespan = start, end, presence, makespan
        self.derived = self.built.derived
        return self.built

    # --- hard constraints ---------------------------------------------------------------------

    def add_one_option_per_task(self) -> None:
        """Exactly one option per task; its duration sets the end; the makespan covers every end
        plus the work that must follow it."""
        d, model = self.data, self.model
        for t in d.tasks:
            if len(t.options) == 1:
                model.add(self.end[t.id] == self.start[t.id] + d.dur[t.id, 0])
            else:
                model.add_exactly_one(self.presence[t.id, k] for k in range(len(t.options)))
                for k in range(len(t.options)):
                    model.add(self.end[t.id] == self.start[t.id] + d.dur[t.id, k]).only_enforce_if(self.presence[t.id, k])
            model.add(self.makespan >= self.end[t.id])
            if d.tail[t.id]:
                model.add(self.end[t.id] + d.tail[t.id] <= self.makespan)

    def add_no_overlap_per_agent(self) -> None:
        for keys in self.data.by_agent.values():
            self.model.add_no_overlap(self.interval[key] for key in keys)

    def add_block_supply(self) -> None:
        """The choice of block: a source serves at most as many tasks as it holds blocks (which
        block exactly is handed out afterwards, the blocks of a source being interchangeable)."""
        d = self.data
        for source in d.problem.sources:
            keys = d.by_source[source.id]
            if len(keys) > len(source.block_ids):
                self.model.add(sum(self.presence[key] for key in keys) <= len(source.block_ids))

    def add_precedences(self) -> None:
        for p in self.data.problem.precedences:
            self.model.add(self.end[p.before] <= self.start[p.after])

    def add_source_waits(self) -> None:
        """A block of a source with `available_after` is taken only once that task has ended: a
        precedence that holds only when the task draws from the source."""
        d = self.data
        for source in d.problem.sources:
            if source.available_after is None:
                continue
            cleared = self.end[source.available_after]
            for task_id, k in d.by_source[source.id]:
                constraint = self.model.add(cleared <= self.start[task_id])
                if len(d.task_by_id[task_id].options) > 1:
                    constraint.only_enforce_if(self.presence[task_id, k])

    def add_workload_bounds(self) -> None:
        """Redundant, and measured to matter (bench/): no agent works longer than the makespan, nor
        the team longer than all of its working members; and the makespan is at least a simple bound."""
        d, model = self.data, self.model
        used = [a.id for a in d.problem.agents if d.by_agent[a.id]]
        for a in d.problem.agents:
            self.busy[a.id] = model.new_int_var(0, d.horizon, f"busy[{a.id}]")
            self.derived.append((self.busy[a.id], lambda ch, a=a.id: sum(
                c.option.duration_ms for c in ch.values() if c.option.agent_id == a) // d.tick))  # type: ignore[misc]  # defaults bind the loop variables
            model.add(self.busy[a.id] == d.workload(d.by_agent[a.id], self.presence))
            model.add(self.busy[a.id] <= self.makespan)
        if used:
            model.add(sum(self.busy[a] for a in used) <= len(used) * self.makespan)
        model.add(self.makespan >= _lower_bound(d, len(used)))

    def add_count_loads(self) -> None:
        """Redundant, and measured to matter on the grounded missions (issue 21): how many tasks an
        agent does bounds its work and its effort, from below by its cheapest tasks and from above
        by its dearest, through one count per agent; the same for
        each exclusive stock zone's work (what bounds the makespan of "an E with the top row blue",
        two agents). The LP alone splits tasks into fractions and so balances the loads to the
        millisecond; the counts are integers, and a count fixed by the search (13 values for 12
        tasks) pins the load between two sums, so that the makespan, the busiest - least busy term
        and the effort are bounded as the integers have them. Measured on the prover's relaxation
        of "an O by the person and the robot" (12 blocks, balance weight 1): proven optimal at
        49.3205 in 0.015 deterministic s with the counts, 6.5 without (one worker); "an E with the
        top row blue" (the zone counts), 0.014 instead of 0.68. With the makespan alone too, where
        stock zones are exclusive: "the letter U, and make it snappy" (effort weight 0) proven in
        0.4 s instead of ending 1.0% from its bound, and the slow set's three other such problems
        proven 2-4 times sooner. Counts over order rules' windows were tried and left out: the E
        built in steps kept its relaxation's optimum (44.461, under the optimum because of the
        order, not of the split). Pure-makespan models without exclusive
        zones (the Brandimarte instances) are left as they were."""
        d, w = self.data, self.data.problem.objective
        if not self.counted:
            return
        self.built.count_loads = True
        for a in d.problem.agents:
            self.count_load(f"agent:{a.id}", d.by_agent[a.id], self.busy[a.id], with_effort=bool(w.effort_weight))
        for zone, keys in d.by_zone(exclusive_zone_sets(d.problem)).items():
            self.count_load(f"zone:{zone}", keys, d.workload(keys, self.presence))

    def count_load(self, name: str, keys: list[OptionKey], load: cp_model.LinearExprT, with_effort: bool = False) -> None:
        """count = how many tasks take one of `keys`; least[count] <= load <= most[count] (and the
        least effort), the tables being prefix sums of the tasks' cheapest and dearest keys."""
        d, model = self.data, self.model
        per_task: dict[str, list[OptionKey]] = defaultdict(list)
        for key in keys:
            per_task[key[0]].append(key)
        if len(per_task) < 2:
            return
        members = {t: [d.task_by_id[t].options[k] for _, k in ks] for t, ks in per_task.items()}

        def effort(key: OptionKey) -> int:
            return d.task_by_id[key[0]].options[key[1]].effort_millipoints

        def chosen(ch: dict[str, Choice]) -> int:
            return sum(any(ch[t].option is o for o in options) for t, options in members.items() if t in ch)

        count = model.new_int_var(0, len(per_task), f"count[{name}]")
        self.derived.append((count, chosen))
        model.add(count == sum(self.presence[key] for key in keys))
        tables: list[tuple[str, list[int], cp_model.LinearExprT, bool]] = [
            ("least_load", _prefix_sums(sorted(min(d.dur[k] for k in ks) for ks in per_task.values())), load, True),
            ("most_load", _prefix_sums(sorted((max(d.dur[k] for k in ks) for ks in per_task.values()), reverse=True)), load, False),
        ]
        light = sorted(min(effort(k) for k in ks) for ks in per_task.values())
        if with_effort and any(light):
            tables.append(("least_effort", _prefix_sums(light), sum(effort(k) * self.presence[k] for k in keys if effort(k)), True))
        for table_name, table, value, below in tables:
            level = model.new_int_var(0, table[-1], f"{table_name}[{name}]")
            self.derived.append((level, lambda ch, t=table: t[chosen(ch)]))  # type: ignore[misc]  # defaults bind the loop variables
            model.add_element(count, table, level)
            model.add(value >= level if below else value <= level)

    def add_conflict_cliques(self) -> None:
        """Tasks that never overlap, whatever their options (conflicts.py): one no-overlap of
        always-present task intervals per clique of the conflict graph."""
        d = self.data
        ordered = any(isinstance(c, Order) for c in d.problem.constraints)
        self.built.conflict_cliques = len(self.conflicts.cliques)
        for k, clique in enumerate(self.conflicts.cliques):
            self.model.add_no_overlap(self.task_interval(t, None, f"clique[{k},{t}]") for t in clique)
            # Redundant: the clique's work, done one task after the other, fits in the makespan. The
            # prover's relaxation (prover.py) drops every no-overlap, and with it this bound unless it
            # is said as a linear load: "an L, the person 3 cells away from the arm" has a clique of 7
            # of its 11 cells, and its relaxation's optimum rose from 40.39 to 43.60 (optimum 43.996).
            # Measured (default solve, wall clock lifted): "Spell HI" (20 corpus missions) proven
            # optimal at 122.056 (it stopped at 122.223, 0.14% from its bound, before); in the
            # relaxation only, without this row in the whole model, it was not. Left to the window
            # loads and the phase bounds when order rules hold (add_window_loads): with both, the
            # two ordered "Spell HI" missions ended 1.02% and 1.50% from their bounds (0.95%, 1.18%
            # without).
            if len(clique) > 2 and not ordered:
                self.model.add(sum(d.dur[t, j] * self.presence[t, j] for t in clique
                                   for j in range(len(d.task_by_id[t].options))) <= self.makespan)

    def resources_of(self) -> dict[OptionKey, list[str]]:
        """Option -> what its work occupies so that no other work there overlaps it: its agent, and
        its stock zone when an exclusive-zones rule covers it (read only when the zones are not
        switched by an assumption)."""
        d = self.data
        exclusive = exclusive_zone_sets(d.problem)
        out: dict[OptionKey, list[str]] = {}
        for t in d.tasks:
            for k, o in enumerate(t.options):
                zone = d.zone_of.get(o.source_id) if o.source_id is not None else None
                exclusive_zone = zone is not None and (exclusive is None or zone in exclusive)
                out[t.id, k] = [f"agent:{o.agent_id}"] + ([f"zone:{zone}"] if exclusive_zone else [])
        return out

    def add_neighbour_loads(self) -> None:
        """Redundant, and measured to matter (the inner seven cells of an H, 2 agents: proven in a
        thousandth of a deterministic second with it, not within one without): a task and the work
        one agent, or one stock zone, does on the tasks it conflicts with never overlap, so
        together they fit in the makespan."""
        d, model = self.data, self.model
        neighbours = self.conflicts.neighbours()
        if not neighbours:
            return
        resources = self.resources_of()
        index = {t.id: i for i, t in enumerate(d.tasks)}
        for t in d.tasks:
            near: dict[str, list[OptionKey]] = defaultdict(list)
            for u in sorted(neighbours.get(t.id, ()), key=index.__getitem__):
                for k in range(len(d.task_by_id[u].options)):
                    for r in resources[u, k]:
                        near[r].append((u, k))
            own = d.workload([(t.id, k) for k in range(len(t.options))], self.presence)
            for keys in near.values():
                if len({u for u, _ in keys}) > 1:  # one neighbour alone is a clique's business
                    model.add(own + d.workload(keys, self.presence) <= self.makespan)
        self.add_pair_neighbour_loads(neighbours, resources, index)

    def add_pair_neighbour_loads(self, neighbours: dict[str, set[str]], resources: dict[OptionKey, list[str]],
                                 index: dict[str, int]) -> None:
        """Redundant: the neighbour loads of two tasks that never overlap because one agent (or one
        zone) is left to both, on the tasks both conflict with. Those tasks, when one agent (or one
        zone) does them, never overlap one another, nor either of the two: all of it fits in the
        makespan. What it tells that the loads of one task do not: "the robots place the stem of
        the T and the person the rest" (7 blocks, 2 arms and a person), where the person's two
        cells of the bar flank the stem's top two cells; one arm doing both of those, and the
        person's two cells, cannot fit in the makespan the prover's relaxation had (its optimum
        rose from 20.962 to 21.159, the optimum: proven in 0.06 deterministic s, 0.93% from its
        bound after 0.70 before). Over separation pairs (x and y neighbours, both done by a person
        and an arm) the tasks both conflict with make triangles, which the cliques hold already;
        with them too, 2-agent letters' searches changed course for no bound (the L 3 cells apart
        ended 2.1% from its bound, 0.9% without)."""
        d, model = self.data, self.model
        forced = self.conflicts.edges - self.conflicts.separated
        for x, y in sorted(forced, key=lambda e: (index[e[0]], index[e[1]])):
            common = sorted((neighbours[x] & neighbours[y]) - {x, y}, key=index.__getitem__)
            if len(common) < 2:
                continue
            near: dict[str, list[OptionKey]] = defaultdict(list)
            for u in common:
                for k in range(len(d.task_by_id[u].options)):
                    for r in resources[u, k]:
                        near[r].append((u, k))
            pair = [(t, k) for t in (x, y) for k in range(len(d.task_by_id[t].options))]
            for keys in near.values():
                if len({u for u, _ in keys}) > 1:
                    model.add(d.workload(pair + keys, self.presence) <= self.makespan)

    def add_agent_symmetry_breaking(self) -> None:
        """Of interchangeable agents (symmetry.py), a later one does a task only if the one before
        it does an earlier task: one schedule of each set of equivalent ones is left."""
        if self.guarded:
            return
        d, model = self.data, self.model
        self.built.agent_classes = interchangeable_agents(d.problem)
        for ids in self.built.agent_classes:
            does = {a: [sum(self.presence[t.id, k] for k, o in enumerate(t.options) if o.agent_id == a) for t in d.tasks]
                    for a in ids}
            for before, after in zip(ids, ids[1:]):
                for i in range(len(d.tasks)):
                    model.add(does[after][i] <= sum(does[before][:i]))

    # --- helpers of the named constraints -----------------------------------------------------

    def guard(self, constraint_id: str) -> cp_model.IntVar | None:
        if not self.guarded:
            return None
        lit = self.model.new_bool_var(f"assume[{constraint_id}]")
        self.built.assumptions[constraint_id] = lit
        return lit

    def present_if(self, x: cp_model.IntVar, lit: cp_model.IntVar | None, name: str) -> cp_model.IntVar:
        """x, or (x and lit) when the constraint is guarded."""
        if lit is None:
            return x
        both = self.model.new_bool_var(name)
        self.model.add_bool_and([x, lit]).only_enforce_if(both)
        self.model.add_bool_or([x.negated(), lit.negated(), both])
        return both

    def done_by_kind(self, task_id: str, kind: str) -> cp_model.IntVar | None:
        d = self.data
        if (task_id, kind) not in self._kind_presence:
            keys = [(task_id, k) for k, o in enumerate(d.task_by_id[task_id].options) if d.kind_of[o.agent_id] == kind]
            if not keys:
                return None
            lit = self.model.new_bool_var(f"by_kind[{task_id},{kind}]")
            self.model.add(lit == sum(self.presence[key] for key in keys))
            self._kind_presence[task_id, kind] = lit
            self.derived.append((lit, lambda ch, t=task_id, k=kind: int(d.kind_of[ch[t].option.agent_id] == k)))  # type: ignore[misc]  # defaults bind the loop variables
        return self._kind_presence[task_id, kind]

    def task_interval(self, task_id: str, lit: cp_model.IntVar | None, name: str) -> cp_model.IntervalVar:
        """The task's span, whatever its option, present when `lit` is (always, with None)."""
        d = self.data
        if task_id not in self._size:
            lengths = [d.dur[task_id, k] for k in range(len(d.task_by_id[task_id].options))]
            size = self.model.new_int_var(min(lengths), max(lengths), f"size[{task_id}]")
            self.derived.append((size, lambda ch, t=task_id: ch[t].option.duration_ms // d.tick))  # type: ignore[misc]  # defaults bind the loop variables
            self.model.add(size == self.end[task_id] - self.start[task_id])
            if len(lengths) > 1:
                # Redundant, and measured to matter (the conflict cliques' proofs take a quarter of the
                # deterministic time with it): the size as a linear function of the chosen option, so
                # that the LP sees each interval's energy in terms of the assignment.
                self.model.add(size == sum(dur * self.presence[task_id, k] for k, dur in enumerate(lengths)))
            self._size[task_id] = size
        if lit is None:
            return self.model.new_interval_var(self.start[task_id], self._size[task_id], self.end[task_id], name)
        return self.model.new_optional_interval_var(self.start[task_id], self._size[task_id], self.end[task_id], lit, name)

    # --- named constraints: one method per kind -----------------------------------------------

    def add_named(self, c: Constraint) -> None:
        lit = self.guard(c.id)
        enforce = [lit] if lit is not None else []
        adders: dict[type, Callable[..., None]] = {
            AllowedAgents: self.add_allowed_agents,
            MaxTasks: self.add_max_tasks,
            Order: self.add_order,
            Deadline: self.add_deadline,
            ExclusiveZones: self.add_exclusive_zones,
            Separation: self.add_separation,
        }
        adders[type(c)](c, lit, enforce)

    def add_allowed_agents(self, c: AllowedAgents, lit: cp_model.IntVar | None, enforce: list[cp_model.IntVar]) -> None:
        """Must/never assignment: options of agents outside the allowed set are off."""
        allowed = set(c.agent_ids)
        for tid in c.task_ids:
            for k, o in enumerate(self.data.task_by_id[tid].options):
                if o.agent_id not in allowed:
                    self.model.add(self.presence[tid, k] == 0).only_enforce_if(enforce)

    def add_max_tasks(self, c: MaxTasks, lit: cp_model.IntVar | None, enforce: list[cp_model.IntVar]) -> None:
        keys = [key for a in dict.fromkeys(c.agent_ids) for key in self.data.by_agent[a] if c.counts(key[0])]
        self.model.add(sum(self.presence[key] for key in keys) <= c.max_tasks).only_enforce_if(enforce)

    def add_order(self, c: Order, lit: cp_model.IntVar | None, enforce: list[cp_model.IntVar]) -> None:
        """All of `first` ends before a barrier time, all of `then` starts after it."""
        d, model = self.data, self.model
        first_set, then_set = c.strict_sets()
        first, then = _in_given_order(c.first, first_set), _in_given_order(c.then, then_set)
        if not (first and then):
            return
        barrier = model.new_int_var(0, d.horizon, f"barrier[{c.id}]")
        if lit is None:
            self.barriers[c.id] = (barrier, first, then)
        self.derived.append((barrier, lambda ch, f=first: max(ch[t].end_ms for t in f) // d.tick))  # type: ignore[misc]  # defaults bind the loop variables
        for tid in first:
            model.add(self.end[tid] <= barrier).only_enforce_if(enforce)
        for tid in then:
            model.add(barrier <= self.start[tid]).only_enforce_if(enforce)
        # Redundant: each agent's share of `first` fits before the barrier, of `then` after it.
        for a in d.problem.agents:
            before = [(t, k) for t, k in d.by_agent[a.id] if t in first_set]
            after = [(t, k) for t, k in d.by_agent[a.id] if t in then_set]
            if before:
                model.add(d.workload(before, self.presence) <= barrier).only_enforce_if(enforce)
            if after:
                model.add(d.workload(after, self.presence) <= self.makespan - barrier).only_enforce_if(enforce)

    def add_window_loads(self) -> None:
        """Redundant, and measured to matter on the missions with order rules that leave some tasks
        free (issue 21: "an E, the left column first, then the top row, then the bottom row", where
        the middle row is free, so there are no phases): a task's window runs from the barrier of
        each order rule it follows to the barrier of each it precedes (or from 0, or to the
        makespan). The tasks of a window that never overlap one another (a clique of the conflict
        graph), and one agent's or one zone's work on them, fit between its two ends; the per-rule
        agent shares of add_order are the windows with one open end. The relaxation's bound on that
        E rose from 40.65 to 44.46 (optimum 46.17) with it, and the gap after the default solve fell
        from 10.9% to 3.7%. Left out when the order rules cut the tasks into phases, where the phase
        bounds hold those tasks: with both, "H, then I" ended 4.3% from its bound after the default
        budget (0.95% without); with the windows closed at both ends only, "an E row by row" was
        proven in 0.2 s (0.54% from the bound before) but "E please, going from top to bottom" (3
        missions) was no longer proven."""
        if not self.barriers or self.guarded:
            return
        d, model = self.data, self.model
        after: dict[str, list[str]] = defaultdict(list)
        before: dict[str, list[str]] = defaultdict(list)
        for rule, (_, first, then) in self.barriers.items():
            for task_id in first:
                before[task_id].append(rule)
            for task_id in then:
                after[task_id].append(rule)
        windows: dict[tuple[str | None, str | None], list[str]] = defaultdict(list)
        for task in d.tasks:
            for low in [*after[task.id], None]:
                for high in [*before[task.id], None]:
                    if low is not None or high is not None:
                        windows[low, high].append(task.id)
        resources = self.resources_of()
        for (low, high), task_ids in windows.items():
            span = (self.makespan if high is None else self.barriers[high][0]) - (0 if low is None else self.barriers[low][0])
            inside = set(task_ids)
            for clique in self.conflicts.cliques:
                members = [t for t in clique if t in inside]
                if len(members) > 1:
                    model.add(sum(d.dur[t, k] * self.presence[t, k] for t in members
                                  for k in range(len(d.task_by_id[t].options))) <= span)
            if low is None or high is None:
                continue  # one open end: add_order's shares
            per: dict[str, list[OptionKey]] = defaultdict(list)
            for t in task_ids:
                for k in range(len(d.task_by_id[t].options)):
                    for r in resources[t, k]:
                        per[r].append((t, k))
            for keys in per.values():
                model.add(d.workload(keys, self.presence) <= span)

    def add_deadline(self, c: Deadline, lit: cp_model.IntVar | None, enforce: list[cp_model.IntVar]) -> None:
        for tid in c.task_ids:
            self.model.add(self.end[tid] * self.data.tick <= c.deadline_ms).only_enforce_if(enforce)

    def add_exclusive_zones(self, c: ExclusiveZones, lit: cp_model.IntVar | None, enforce: list[cp_model.IntVar]) -> None:
        d, model = self.data, self.model
        for zone, keys in d.by_zone(None if c.zones is None else set(c.zones)).items():
            # Redundant: a zone serves one task at a time, so its total work fits in the makespan.
            model.add(d.workload(keys, self.presence) <= self.makespan).only_enforce_if(enforce)
            # One interval per task that may use the zone (not one per option): the options of
            # a task exclude each other, which a no-overlap over options would not know.
            per_task: dict[str, list[OptionKey]] = defaultdict(list)
            for key in keys:
                per_task[key[0]].append(key)
            spans = []
            for tid, task_keys in per_task.items():
                if len(task_keys) == 1 and lit is None:
                    spans.append(self.interval[task_keys[0]])
                    continue
                uses = model.new_bool_var(f"uses[{zone},{tid}]")
                self.derived.append((uses, lambda ch, t=tid, z=zone: int(d.zone_of.get(ch[t].option.source_id) == z)))  # type: ignore[misc]  # defaults bind the loop variables
                model.add(uses == sum(self.presence[key] for key in task_keys))
                spans.append(self.task_interval(tid, self.present_if(uses, lit, f"z[{c.id},{tid}]"), f"zone[{zone},{tid}]"))
            model.add_no_overlap(spans)

    def add_separation(self, c: Separation, lit: cp_model.IntVar | None, enforce: list[cp_model.IntVar]) -> None:
        """For each pair, the two tasks never overlap when done by the two kinds."""
        k0, k1 = c.kinds
        pairs = [(x, y) for x, y in c.pairs if x != y and not self.conflicts.covers(x, y)]  # cliques hold those apart
        if lit is None:
            return self._separation_cliques(pairs, {k0, k1})
        for x_id, y_id in pairs:
            for a_kind, b_kind in dict.fromkeys([(k0, k1), (k1, k0)]):
                a_lit, b_lit = self.done_by_kind(x_id, a_kind), self.done_by_kind(y_id, b_kind)
                if a_lit is None or b_lit is None:
                    continue
                self.model.add_no_overlap([
                    self.task_interval(x_id, self.present_if(a_lit, lit, f"s[{c.id},{x_id},{a_kind}]"), f"sep[{x_id},{a_kind}]"),
                    self.task_interval(y_id, self.present_if(b_lit, lit, f"s[{c.id},{y_id},{b_kind}]"), f"sep[{y_id},{b_kind}]"),
                ])

    def _separation_cliques(self, pairs: list[tuple[str, str]], kinds: set[str]) -> None:
        """The same rule, by cliques of its pairs: for a clique and two agents of the two kinds,
        the clique's tasks that either agent does never overlap (the same agent's never do, and
        the two agents' are kept apart pair by pair)."""
        d, model = self.data, self.model
        index = {t.id: i for i, t in enumerate(d.tasks)}
        ordered = sorted({(x, y) if index[x] <= index[y] else (y, x) for x, y in pairs}, key=lambda p: (index[p[0]], index[p[1]]))
        agents = [a for a in d.problem.agents if a.kind in kinds]
        couples = [(a, b) for i, a in enumerate(agents) for b in agents[i + 1:] if {a.kind, b.kind} == kinds]
        for clique in clique_cover(index, ordered, set(ordered)):
            for a, b in couples:
                keys = [(t, k) for t in clique for k, o in enumerate(d.task_by_id[t].options) if o.agent_id in (a.id, b.id)]
                if len({t for t, _ in keys}) > 1:
                    model.add_no_overlap(self.interval[key] for key in keys)

    def add_phase_bounds(self, phases: PhaseBounds | None) -> None:
        """Each phase's share of the objective is at least what the phase alone can do (phases.py):
        a barrier between consecutive phases (implied by the order rules, which put every task of
        a phase before every task of the next), and the phase's time between its barriers plus its
        effort, in the objective's units, at least its bound."""
        if phases is None or self.guarded:
            return
        d, model = self.data, self.model
        time_w, effort_w, _ = self.built.weights
        barriers: list[int | cp_model.IntVar] = [0]
        for k, (early, late) in enumerate(zip(phases.phases, phases.phases[1:])):
            b = model.new_int_var(0, d.horizon, f"phase_barrier[{k}]")
            self.derived.append((b, lambda ch, ids=early.task_ids: max(ch[t].end_ms for t in ids) // d.tick))  # type: ignore[misc]  # defaults bind the loop variables
            for t in early.task_ids:
                model.add(self.end[t] <= b)
            for t in late.task_ids:
                model.add(b <= self.start[t])
            barriers.append(b)
        barriers.append(self.makespan)
        # Redundant: each agent's and each zone's work in a phase fits between its barriers
        # (measured: "E please, going from top to bottom" proven in 2.3 s with it, not in 10 without).
        resources = self.resources_of()
        for k, phase in enumerate(phases.phases):
            per: dict[str, list[OptionKey]] = defaultdict(list)
            for t in phase.task_ids:
                for j in range(len(d.task_by_id[t].options)):
                    for r in resources[t, j]:
                        per[r].append((t, j))
            for keys in per.values():
                model.add(d.workload(keys, self.presence) <= barriers[k + 1] - barriers[k])
        for k, (phase, bound) in enumerate(zip(phases.phases, phases.bounds)):
            if bound:
                effort = sum(o.effort_millipoints * self.presence[t, j] for t in phase.task_ids
                             for j, o in enumerate(d.task_by_id[t].options) if o.effort_millipoints)
                model.add(time_w * (barriers[k + 1] - barriers[k]) + effort_w * effort >= bound)

    # --- objective ----------------------------------------------------------------------------

    def set_objective(self) -> None:
        """time weight * makespan + effort weight * effort + balance weight * (busiest - least busy)."""
        d, model = self.data, self.model
        w = d.problem.objective
        time_w = round(w.time_weight * WEIGHT_SCALE) * d.tick
        effort_w = round(w.effort_weight * WEIGHT_SCALE)
        balance_w = round(w.balance_weight * WEIGHT_SCALE) * d.tick
        terms = time_w * self.makespan
        if effort_w:
            terms += effort_w * sum(
                o.effort_millipoints * self.presence[t.id, k]
                for t in d.tasks for k, o in enumerate(t.options) if o.effort_millipoints
            )
        if balance_w and len(d.problem.agents) > 1:
            most = model.new_int_var(0, d.horizon, "busiest")
            least = model.new_int_var(0, d.horizon, "least_busy")

            def loads(ch: dict[str, Choice]) -> list[int]:
                return [sum(c.option.duration_ms for c in ch.values() if c.option.agent_id == a.id) // d.tick
                        for a in d.problem.agents]

            self.derived += [(most, lambda ch: max(loads(ch))), (least, lambda ch: min(loads(ch)))]
            model.add_max_equality(most, list(self.busy.values()))
            model.add_min_equality(least, list(self.busy.values()))
            terms += balance_w * (most - least)
        model.minimize(terms)
        self.built.objective = terms
        self.built.weights = (time_w, effort_w, balance_w if len(d.problem.agents) > 1 else 0)

def build_model(
    problem: SchedulingProblem,
    *,
    guarded: bool = False,
    hint: dict[str, Choice] | None = None,
    phases: PhaseBounds | None = None,
) -> BuiltModel:
    builder = _Builder(model_data(problem), guarded)
    built = builder.add_variables()
    builder.add_one_option_per_task()
    builder.add_no_overlap_per_agent()
    builder.add_block_supply()
    builder.add_precedences()
    builder.add_source_waits()
    builder.add_workload_bounds()
    builder.add_count_loads()
    builder.add_conflict_cliques()
    builder.add_agent_symmetry_breaking()
    builder.add_neighbour_loads()
    for c in problem.constraints:
        builder.add_named(c)
    if phases is None:  # the phase bounds hold wholly ordered tasks (see add_window_loads)
        builder.add_window_loads()
    builder.set_objective()
    builder.add_phase_bounds(phases)
    if guarded:
        built.model.add_assumptions(list(built.assumptions.values()))
    if hint:
        built.set_hint(hint)
    return built
