"""What the model adds to prove small missions at once (issue 21) never changes the optimum.

The reference is the model with `guarded=True` and every assumption on: it has none of the
additions (conflict cliques, neighbour loads, the symmetry rule, phase bounds), and the plain
pairwise separation encoding instead. Random small problems are solved to optimality both ways
and must reach the same objective; a constraint that cut off the optimum would raise it."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from ortools.sat.python import cp_model
from test_properties import problems

import cp_models as cp
from cp_models.conflicts import conflict_graph
from cp_models.model import OBJECTIVE_SCALE, build_model
from cp_models.phases import order_phases, phase_bounds
from cp_models.prover import prove
from cp_models.search import Budget
from cp_models.symmetry import canonical, interchangeable_agents
from planner_service.domain.world import default_world
from planner_service.grounding import ground
from planner_service.interpret.grammar import parse_mission

SAME_OPTIMUM = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
GENEROUS = {"wall_limit_s": 300}


def optimum(built) -> int | None:
    """The model's proven optimal integer objective, or None (infeasible, or not proven in time)."""
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 2
    solver.parameters.max_time_in_seconds = 20
    solver.parameters.random_seed = 0
    status = solver.solve(built.model)
    if status == cp_model.INFEASIBLE:
        return -1
    return round(solver.objective_value) if status == cp_model.OPTIMAL else None


def reference(problem: cp.SchedulingProblem) -> int | None:
    return optimum(build_model(problem, guarded=True))


def letter(mission: str, **world) -> cp.SchedulingProblem:
    return ground(parse_mission(mission), default_world(**world)).problem


@st.composite
def separated(draw) -> cp.SchedulingProblem:
    """People and arms on a row of cells, neighbours (or cells up to 2 apart) kept apart: with
    one of each the separation pairs become conflict cliques, with more they are cliques of pairs."""
    problem = draw(problems())
    team = draw(st.sampled_from([("h", "r"), ("h", "r", "r2"), ("h", "h2", "r")]))
    agents = [cp.Agent(id=a, kind="human" if a.startswith("h") else "manipulator") for a in team]
    rename = {a.id: team[i % len(team)] for i, a in enumerate(problem.agents)}
    tasks = []
    for t in problem.tasks:
        seen, options = set(), []
        for o in t.options:
            new = o.model_copy(update={"agent_id": rename[o.agent_id]})
            if (new.agent_id, new.source_id) not in seen:
                seen.add((new.agent_id, new.source_id))
                options.append(new)
        tasks.append(t.model_copy(update={"options": options}))
    reach = draw(st.integers(1, 2))
    ids = [t.id for t in tasks]
    pairs = [(ids[i], ids[j]) for i in range(len(ids)) for j in range(i + 1, min(len(ids), i + 1 + reach))]
    constraints = [c for c in problem.constraints if not isinstance(c, (cp.Separation, cp.AllowedAgents, cp.MaxTasks))]
    constraints.append(cp.ExclusiveZones(id="zones", description="one at a time per zone"))
    if pairs:
        constraints.append(cp.Separation(id="sep", description="apart", pairs=pairs))
    return problem.model_copy(update={"agents": agents, "tasks": tasks, "constraints": constraints})


@st.composite
def with_twins(draw) -> cp.SchedulingProblem:
    """A random problem with one agent cloned one or two times: interchangeable agents."""
    problem = draw(problems())
    twin_of = next(a for a in problem.agents if a.id == problem.tasks[0].options[0].agent_id)
    copies = draw(st.integers(1, 2))
    agents = [*problem.agents, *(cp.Agent(id=f"{twin_of.id}_twin{i}", kind=twin_of.kind) for i in range(copies))]
    tasks = []
    for t in problem.tasks:
        extra = [o.model_copy(update={"agent_id": f"{twin_of.id}_twin{i}"}) for o in t.options if o.agent_id == twin_of.id
                 for i in range(copies)]
        tasks.append(t.model_copy(update={"options": [*t.options, *extra]}))
    # Rules that name agents would tell the twins apart: keep only those that name agents by kind.
    constraints = [c for c in problem.constraints if not isinstance(c, (cp.AllowedAgents, cp.MaxTasks))]
    return problem.model_copy(update={"agents": agents, "tasks": tasks, "constraints": constraints})


@SAME_OPTIMUM
@given(separated())
def test_conflict_cliques_neighbour_loads_and_separation_cliques_keep_the_optimum(problem):
    expected = reference(problem)
    assume(expected is not None)
    built = build_model(problem)
    if len(problem.agents) == 2:
        assert built.conflict_cliques or not conflict_graph(problem).separated
    assert optimum(built) == expected


@st.composite
def with_forced_agents(draw) -> cp.SchedulingProblem:
    """A separated problem whose first tasks are each left to one agent (an allowed-agents rule):
    tasks left to the same agent conflict, so their pair neighbour loads apply."""
    problem = draw(separated())
    count = draw(st.integers(2, max(2, len(problem.tasks))))
    rules = [cp.AllowedAgents(id=f"only_{t.id}", description="one agent", task_ids=[t.id], agent_ids=[t.options[0].agent_id])
             for t in problem.tasks[:count]]
    return problem.model_copy(update={"constraints": [*problem.constraints, *rules]})


@SAME_OPTIMUM
@given(with_forced_agents())
def test_pair_neighbour_loads_keep_the_optimum(problem):
    expected = reference(problem)
    assume(expected is not None)
    assert optimum(build_model(problem)) == expected


def test_pair_neighbour_loads_raise_the_relaxation_of_a_T_whose_stem_the_arms_place():
    # The person's two cells of the bar flank the stem's top two cells: one arm doing both of those
    # and the person's two cells do not fit in the makespan the relaxation had (20.962 without the
    # pair loads); with them its optimum is the optimum, 21.159.
    from planner_service.cli.options import world_from_args

    problem = ground(parse_mission("have the robots place the stem of the T and the person can do the rest"),
                     world_from_args(["--robots", "2", "--humans", "1", "--blocks", "16"])).problem
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_deterministic_time = 1.0
    built = build_model(problem)
    from cp_models.prover import relaxation

    assert solver.solve(relaxation(built.model)) == cp_model.OPTIMAL
    assert solver.objective_value / OBJECTIVE_SCALE == pytest.approx(21.159)


@SAME_OPTIMUM
@given(problems())
def test_the_strengthened_model_keeps_the_optimum_of_any_problem(problem):
    expected = reference(problem)
    assume(expected is not None)
    assert optimum(build_model(problem)) == expected


@SAME_OPTIMUM
@given(with_twins())
def test_the_symmetry_rule_keeps_the_optimum(problem):
    assert interchangeable_agents(problem), "the clones are interchangeable"
    expected = reference(problem)
    assume(expected is not None)
    built = build_model(problem)
    assert built.agent_classes
    assert optimum(built) == expected


@SAME_OPTIMUM
@given(with_twins())
def test_a_canonical_schedule_is_the_same_schedule_with_its_agents_renamed(problem):
    schedule = cp.greedy_schedule(problem)
    assume(schedule.has_solution)
    from cp_models.greedy import best_greedy_choices

    choices = best_greedy_choices(problem)
    renamed = canonical(problem, choices)
    built = build_model(problem)
    assert built.objective_of(renamed) == built.objective_of(choices)
    assert sorted(c.start_ms for c in renamed.values()) == sorted(c.start_ms for c in choices.values())
    # The rule holds: a later twin's first task comes after the earlier twin's first task.
    order = {t.id: i for i, t in enumerate(problem.tasks)}
    for ids in interchangeable_agents(problem):
        firsts = [min((order[t] for t, c in renamed.items() if c.option.agent_id == a), default=len(order)) for a in ids]
        assert firsts == sorted(firsts)


@st.composite
def phased(draw) -> cp.SchedulingProblem:
    """A random problem whose tasks an order rule (or a chain of them) cuts into phases."""
    problem = draw(problems())
    ids = [t.id for t in problem.tasks]
    assume(len(ids) >= 2)
    cuts = sorted(draw(st.sets(st.integers(1, len(ids) - 1), min_size=1, max_size=min(3, len(ids) - 1))))
    groups = [ids[a:b] for a, b in zip([0, *cuts], [*cuts, len(ids)])]
    orders = [cp.Order(id=f"step{k}", description=f"step {k}", first=a, then=b) for k, (a, b) in enumerate(zip(groups, groups[1:]))]
    constraints = [c for c in problem.constraints if not isinstance(c, cp.Order)] + orders
    # Precedences inside a phase would push some of its tasks into a later layer.
    return problem.model_copy(update={"constraints": constraints, "precedences": []})


@SAME_OPTIMUM
@given(phased())
def test_phase_bounds_are_lower_bounds_and_keep_the_optimum(problem):
    phases = order_phases(problem)
    assert phases is not None and [list(p.task_ids) for p in phases] == [
        c.first for c in problem.constraints if isinstance(c, cp.Order)] + [problem.constraints[-1].then]
    expected = reference(problem)
    assume(expected is not None and expected >= 0)
    bounds = phase_bounds(problem, phases, cp.solve, cp.SolveParameters(time_limit_s=1, workers=1, **GENEROUS),
                          OBJECTIVE_SCALE)
    assert bounds.total <= expected
    assert optimum(build_model(problem, phases=bounds)) == expected


def test_a_person_and_an_arm_kept_apart_are_conflict_cliques():
    problem = letter("Build an X, keep the person at least 2 cells from the robot at all times")
    graph = conflict_graph(problem)
    separation = next(c for c in problem.constraints if isinstance(c, cp.Separation))
    assert graph.separated == {tuple(p) for p in separation.pairs}
    assert all(any({x, y} <= set(c) for c in graph.cliques) for x, y in graph.separated)
    assert max(len(c) for c in graph.cliques) == 5  # the X's arms and centre: five cells within 2 of each other


def test_with_two_arms_a_separation_pair_is_no_conflict():
    # Two arms may work side by side; only an arm and a person may not.
    problem = letter("Build the letter U", robots=2, humans=1, blocks=20)
    assert conflict_graph(problem).separated == frozenset()


def test_the_centre_of_an_H_is_proven_by_the_neighbour_loads():
    # The seven inner cells of an H: the centre touches all six others, so nothing runs beside it.
    # Without the neighbour loads max_lp did not prove it within 1 deterministic s given the
    # optimum; with them, in about a thousandth (0.006 here before the count loads, whose LP rows
    # take it to 0.021: still max_lp's first phase, a twentieth of the prover's share).
    problem = letter("Build an H, place the corners last")
    inner = next(p for p in order_phases(problem) if len(p.task_ids) == 7)
    from cp_models.phases import phase_problem

    built = build_model(phase_problem(problem, inner))
    proof = prove(built, Budget(cp.SolveParameters(time_limit_s=10, **GENEROUS)), work=0.35)
    assert proof.proven and proof.dtime <= 0.03


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("mission, sizes", [("Build an H, place the corners last", [7, 4]),
                                            ("Build an H, legs first, then the bar", [10, 1])])
def test_an_H_in_phases_is_proven_by_them_with_the_same_schedule_every_time(mission, sizes, workers):
    # Before the phase bounds, both ended FEASIBLE after the whole 10 s budget (gaps 4.5% and 7%).
    problem = letter(mission)
    assert [len(p.task_ids) for p in order_phases(problem)] == sizes
    parameters = cp.SolveParameters(time_limit_s=10, workers=workers, seed=0, **GENEROUS)
    first, second = cp.solve(problem, parameters), cp.solve(problem, parameters)
    for schedule in (first, second):
        assert schedule.status == cp.SolveStatus.OPTIMAL and schedule.reproducible
        assert cp.check_schedule(problem, schedule) == []
    assert [a.model_dump() for a in first.assignments] == [a.model_dump() for a in second.assignments]


def test_orders_that_leave_tasks_free_make_no_phases():
    # "top bar, then the middle, then the bottom one": the E's stem is in no step.
    problem = letter("Build an E, top bar, then the middle, then the bottom one")
    assert any(isinstance(c, cp.Order) for c in problem.constraints)
    assert order_phases(problem) is None


@st.composite
def chained_orders(draw) -> cp.SchedulingProblem:
    """A separated problem with two chained order rules (a, then b, then c) and some tasks in no
    step: windows bounded by two barriers, and free tasks, as in "an E: the left column first,
    then the top row, then the bottom row"."""
    problem = draw(separated())
    ids = [t.id for t in problem.tasks]
    assume(len(ids) >= 4)
    steps = draw(st.lists(st.sampled_from([0, 1, 2, None]), min_size=len(ids), max_size=len(ids)))
    groups = [[t for t, s in zip(ids, steps) if s == k] for k in range(3)]
    assume(all(groups))
    constraints = [c for c in problem.constraints if not isinstance(c, cp.Order)]
    constraints += [cp.Order(id=f"step{k}", description="in order", first=groups[k], then=groups[k + 1]) for k in range(2)]
    return problem.model_copy(update={"constraints": constraints})


@SAME_OPTIMUM
@given(chained_orders())
def test_window_loads_keep_the_optimum(problem):
    expected = reference(problem)
    assume(expected is not None)
    assert optimum(build_model(problem)) == expected


def test_window_loads_raise_the_relaxation_of_an_E_in_steps():
    # The middle row is in no step, so there are no phases; the relaxation (no no-overlaps) was
    # 40.65 without the window loads, 44.46 with them (the optimum is 46.17).
    from cp_models.prover import relaxation

    problem = letter("Build an E: the left column first, then the top row, then the bottom row")
    assert order_phases(problem) is None
    built = build_model(problem)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.linearization_level = 2
    solver.parameters.max_deterministic_time = 1.0
    assert solver.solve(relaxation(built.model)) == cp_model.OPTIMAL
    assert solver.objective_value / OBJECTIVE_SCALE > 44


def test_count_loads_prove_the_relaxation_of_a_balanced_O_at_once():
    # Balance weight 1: the relaxation's optimum is the optimum (49.3205), which one worker took
    # 6.5 deterministic s to prove without the counts (the LP balances fractions of tasks), and
    # under a hundredth with them.
    from cp_models.prover import relaxation

    problem = letter("Build an O using both the person and the robot.")
    assert problem.objective.balance_weight > 0
    built = build_model(problem)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.linearization_level = 2
    solver.parameters.max_deterministic_time = 0.1
    assert solver.solve(relaxation(built.model)) == cp_model.OPTIMAL
    assert solver.objective_value / OBJECTIVE_SCALE == pytest.approx(49.3205)


def test_count_loads_leave_flexible_job_shops_as_they_were():
    # The makespan alone and no exclusive stock zones (the Brandimarte instances): no counts, the
    # same model as before them. A grounded mission has its zones: counts even for the makespan alone.
    from bench.fjsp import FJSP_DIR

    def counted(problem: cp.SchedulingProblem) -> bool:
        return any(v.name.startswith("count[") for v in build_model(problem).model.proto.variables)

    assert not counted(cp.to_problem(cp.read_fjsp(FJSP_DIR / "mk01.fjs")))
    problem = letter("Build an O using both the person and the robot.")
    pure = problem.model_copy(update={"objective": cp.Objective(time_weight=1.0, effort_weight=0.0, balance_weight=0.0)})
    assert counted(problem) and counted(pure)
    assert not counted(pure.model_copy(update={"constraints": [c for c in pure.constraints if c.kind != "exclusive_zones"]}))


@SAME_OPTIMUM
@given(problems())
def test_a_complete_hint_satisfies_the_count_loads(problem):
    # The counts and their levels are derived from a full set of choices, so a greedy schedule's
    # hint stays complete (CP-SAT then takes it as a first solution instead of repairing it).
    from cp_models.greedy import best_greedy_choices
    from cp_models.solver import _candidate

    candidate = _candidate(problem, best_greedy_choices(problem), "greedy")  # checked, agents renamed canonically
    assume(candidate is not None)
    built = build_model(problem, hint=candidate.choices)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.fix_variables_to_their_hinted_value = True
    solver.parameters.max_time_in_seconds = 10
    assert solver.solve(built.model) in (cp_model.OPTIMAL, cp_model.FEASIBLE)
