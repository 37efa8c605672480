"""A source available only after a task: a block cleared off a wrong cell back to a stock is placed
again only once its clear has ended. Every path that produces a schedule must respect it."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ortools.sat.python import cp_model
from pydantic import ValidationError

import cp_models as cp
from cp_models import Agent, Deadline, Option, Precedence, SchedulingProblem, Source, Task
from cp_models.assemble import Choice, assemble_schedule, left_shift
from cp_models.bounds import chain_bound_ms, relaxations
from cp_models.decompose import decompose
from cp_models.greedy import GREEDY_VARIANTS
from cp_models.lns import Lns
from cp_models.model import build_model
from cp_models.search import Budget
from planner_service.cli.solve import load_problem

PARAMS = cp.SolveParameters(time_limit_s=1, workers=2, seed=0)
FAST = cp.SolveParameters(time_limit_s=0.3, workers=1, seed=0)
PROPERTY = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def clear_then_place(*, place_first: bool = False, far: bool = True, **extra) -> SchedulingProblem:
    """The human clears a wrong block back to the stock (5 s); the arm places a block, the cleared
    one in 1 s or (far=True) a far one in 9 s. Without the wait the arm would take the cleared
    block at once and end at 5 s; with it the best is to wait and end at 6 s."""
    agents = [Agent(id="h", kind="human"), Agent(id="r", kind="manipulator")]
    sources = [Source(id="back", zone="stock", block_ids=["w1"], available_after="clear")]
    options = [Option(agent_id="r", source_id="back", duration_ms=1000)]
    if far:
        sources.append(Source(id="far", zone="far", block_ids=["f1"]))
        options.append(Option(agent_id="r", source_id="far", duration_ms=9000))
    clear = Task(id="clear", cell=(0, 0), options=[Option(agent_id="h", duration_ms=5000, effort_millipoints=1000)])
    place = Task(id="place", cell=(1, 0), options=options)
    tasks = [place, clear] if place_first else [clear, place]
    return SchedulingProblem(agents=agents, sources=sources, tasks=tasks, **extra)


def at(schedule: cp.Schedule) -> dict[str, cp.Assignment]:
    return {a.task_id: a for a in schedule.assignments}


def assert_waits_respected(problem: SchedulingProblem, schedule: cp.Schedule) -> None:
    """The rule, read directly (the checker says the same, independently)."""
    waits = {s.id: s.available_after for s in problem.sources if s.available_after}
    by_task = at(schedule)
    for a in schedule.assignments:
        if a.source_id in waits:
            assert a.start_s >= by_task[waits[a.source_id]].end_s - 1e-3, (a, by_task[waits[a.source_id]])


# --- the field itself -------------------------------------------------------------------------------

def test_validator_rejects_an_unknown_task_and_a_self_loop():
    data = json.loads(clear_then_place().model_dump_json())
    data["sources"][0]["available_after"] = "nope"
    with pytest.raises(ValidationError, match="source back: available_after names unknown task 'nope'"):
        SchedulingProblem.model_validate(data)
    agents = [Agent(id="r", kind="manipulator")]
    with pytest.raises(ValidationError, match="draws from the source itself"):
        SchedulingProblem(agents=agents, sources=[Source(id="s", block_ids=["b"], available_after="t")],
                          tasks=[Task(id="t", options=[Option(agent_id="r", source_id="s", duration_ms=1000)])])


def test_old_json_without_the_field_still_loads_and_the_new_one_round_trips(tmp_path):
    data = json.loads(clear_then_place().model_dump_json())
    for source in data["sources"]:
        source.pop("available_after")
    (tmp_path / "old.json").write_text(json.dumps(data))
    old = load_problem(tmp_path / "old.json")
    assert all(s.available_after is None for s in old.sources)
    assert old.schema_version == cp.problem.SCHEMA_VERSION == "1"
    (tmp_path / "new.json").write_text(clear_then_place().model_dump_json())
    new = load_problem(tmp_path / "new.json")
    assert new.sources[0].available_after == "clear" and new == clear_then_place()


# --- every way to a schedule --------------------------------------------------------------------------

def test_cp_sat_waits_for_the_clear():
    p = clear_then_place()
    s = cp.solve(p, PARAMS)
    assert s.status == cp.SolveStatus.OPTIMAL
    placed, cleared = at(s)["place"], at(s)["clear"]
    assert placed.source_id == "back" and placed.block_id == "w1"
    assert placed.start_s >= cleared.end_s == 5.0
    assert s.makespan_s == 6.0  # waiting beats the far block (9 s), and taking it at once is not allowed
    assert cp.check_schedule(p, s) == []


def test_the_model_itself_waits():
    # cp.solve drops a solution the checker refuses, so read the model's own optimum as well.
    p = clear_then_place(far=False)
    built = build_model(p)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers, solver.parameters.random_seed, solver.parameters.max_time_in_seconds = 1, 0, 5
    assert solver.solve(built.model) == cp_model.OPTIMAL
    choices = built.choices(solver)
    assert choices["place"].start_ms >= choices["clear"].end_ms == 5000
    assert solver.value(built.makespan) * built.tick_ms == 6000


def test_cp_sat_takes_the_far_block_when_waiting_costs_more():
    p = clear_then_place().model_copy(update={"tasks": [
        Task(id="clear", options=[Option(agent_id="h", duration_ms=20000)]), clear_then_place().task("place")]})
    s = cp.solve(p, PARAMS)
    assert s.status == cp.SolveStatus.OPTIMAL and at(s)["place"].source_id == "far" and s.makespan_s == 20.0


@pytest.mark.parametrize("place_first", [False, True])
def test_every_greedy_variant_waits_for_the_clear(place_first):
    # Without the far block the place has no alternative: a variant that takes it before the clear
    # would find no schedule at all.
    p = clear_then_place(place_first=place_first, far=False)
    for rule, flow in GREEDY_VARIANTS:
        choices = cp.greedy_choices(p, rule, flow_sources=flow)
        assert choices is not None and set(choices) == {"clear", "place"}, (rule, flow)
        assert choices["place"].start_ms >= choices["clear"].end_ms == 5000, (rule, flow)
    g = cp.greedy_schedule(p, FAST)
    assert g.has_solution and cp.check_schedule(p, g) == []
    assert_waits_respected(p, g)


def test_a_warm_start_that_takes_the_block_early_is_repaired():
    p = clear_then_place()
    early = cp.Schedule(status=cp.SolveStatus.FEASIBLE, assignments=[
        cp.Assignment(task_id="clear", agent_id="h", start_s=0.0, end_s=5.0),
        cp.Assignment(task_id="place", agent_id="r", source_id="back", block_id="w1", start_s=0.0, end_s=1.0)])
    assert cp.warm_start_choices(p, early) is not None  # it is read back, and only the search repairs it
    s = cp.solve(p, PARAMS, warm_start=early)
    assert s.has_solution and cp.check_schedule(p, s) == []
    assert at(s)["place"].start_s >= at(s)["clear"].end_s and s.makespan_s == 6.0


def test_left_shift_keeps_a_zero_length_place_after_its_zero_length_clear():
    # Both at one instant, the place sorts first ("again" < "clear"), and the clear cannot move
    # (its agent is busy before it): pulling the place left would take the block too early.
    agents = [Agent(id="h", kind="human"), Agent(id="r", kind="manipulator")]
    before = Task(id="x", options=[Option(agent_id="h", duration_ms=3000)])
    clear = Task(id="clear", options=[Option(agent_id="h", duration_ms=0)])
    again = Task(id="again", options=[Option(agent_id="r", source_id="back", duration_ms=0)])
    p = SchedulingProblem(agents=agents, sources=[Source(id="back", block_ids=["w1"], available_after="clear")],
                          tasks=[before, clear, again])
    shifted = left_shift(p, {"x": Choice(before.options[0], 0), "clear": Choice(clear.options[0], 3000),
                             "again": Choice(again.options[0], 3000)})
    assert shifted["clear"].end_ms == 3000 and shifted["again"].start_ms >= 3000


def test_hints_stay_complete_and_feasible():
    p = clear_then_place()
    choices = cp.greedy_choices(p)
    built = build_model(p, hint=choices)
    hinted = set(built.model.proto.solution_hint.vars)
    domains = [list(v.domain) for v in built.model.proto.variables]
    free = [i for i, domain in enumerate(domains) if i not in hinted and domain[0] != domain[-1]]
    assert free == []
    solver = cp_model.CpSolver()
    solver.parameters.num_workers, solver.parameters.random_seed = 1, 0
    solver.parameters.max_time_in_seconds = 5
    solver.parameters.fix_variables_to_their_hinted_value = True
    assert solver.solve(built.model) in (cp_model.OPTIMAL, cp_model.FEASIBLE)


def test_neighbourhood_search_improves_only_as_far_as_the_wait_allows():
    p = clear_then_place()
    built = build_model(p)
    clear, place = p.task("clear"), p.task("place")
    far = {"clear": Choice(option=clear.options[0], start_ms=0), "place": Choice(option=place.options[1], start_ms=0)}
    result = Lns(built, Budget(FAST), seed_offset=1000).run(far, 0.05)
    assert result.improvements >= 1 and result.choices["place"].option.source_id == "back"
    assert result.choices["place"].start_ms >= result.choices["clear"].end_ms == 5000
    assert result.objective == built.objective_of(result.choices)


def test_the_decomposition_sequences_with_the_wait():
    # Nothing but agents and zones would order these tasks, so without the wait the decomposition
    # would sequence them in blocks, the place at time 0.
    p = clear_then_place(far=False)
    makespan_lp, _ = relaxations(p, weighted=False)
    choices = decompose(p, makespan_lp, Budget(FAST), 0.2)
    assert choices is not None and choices["place"].start_ms >= choices["clear"].end_ms


def test_bounds_stay_below_the_schedule():
    p = clear_then_place()
    makespan_lp, weighted_lp = relaxations(p, weighted=True)
    s = cp.solve(p, PARAMS)
    assert max(makespan_lp.bound_ms, chain_bound_ms(p)) <= s.makespan_s * 1000
    assert weighted_lp.bound <= s.objective + 1e-6 and s.makespan_bound_s <= s.makespan_s


# --- the checker and the explanation -------------------------------------------------------------------

def test_the_checker_flags_a_block_taken_before_its_clear():
    p = clear_then_place()
    good = assemble_schedule(p, cp.greedy_choices(p),
                             status=cp.SolveStatus.FEASIBLE, bound=0.0, solve_time_s=0.0, parameters=FAST, solution_source="greedy")
    assert cp.check_schedule(p, good) == []
    bad = good.model_copy(update={"makespan_s": 5.0, "objective": 5.0, "assignments": [
        a.model_copy(update={"start_s": 2.0, "end_s": 3.0}) if a.task_id == "place" else a for a in good.assignments]})
    violations = cp.check_schedule(json.loads(p.model_dump_json()), json.loads(bad.model_dump_json()))
    assert violations == ["task place takes a block of source back at 2000 ms, before clear ends at 5000 ms"]
    # A block of the other source has nothing to wait for.
    far = bad.model_copy(update={"makespan_s": 11.0, "objective": 11.0, "assignments": [
        a.model_copy(update={"source_id": "far", "block_id": "f1", "start_s": 2.0, "end_s": 11.0}) if a.task_id == "place" else a
        for a in good.assignments]})
    assert cp.check_schedule(p, far) == []


def test_a_deadline_before_the_clear_can_end_is_explained():
    p = clear_then_place(far=False, constraints=[
        Deadline(id="soon", description="the block is placed within 3 s", task_ids=["place"], deadline_ms=3000)])
    s = cp.solve(p, FAST)
    assert s.status == cp.SolveStatus.INFEASIBLE
    assert [c.id for c in s.conflicts] == ["soon"] and "within 3 s" in s.message


def test_a_wait_against_a_precedence_is_infeasible_without_any_rule():
    # The wait is hard structure, not a named rule: nothing of the mission's is to blame.
    p = clear_then_place(far=False, precedences=[Precedence(before="place", after="clear")])
    s = cp.solve(p, FAST)
    assert s.status == cp.SolveStatus.INFEASIBLE and s.conflicts == []
    assert cp.explain_infeasibility(p, FAST) == []
    assert cp.greedy_schedule(p, FAST).status == cp.SolveStatus.TIMEOUT


# --- random problems ------------------------------------------------------------------------------------

@st.composite
def problems_with_clears(draw) -> SchedulingProblem:
    """Place tasks drawing from ordinary sources and from one-block sources that wait for clear
    tasks (whose options have no source); with `rules`, precedences and named rules on top."""
    agents = [Agent(id=f"a{i}", kind=draw(st.sampled_from(["human", "manipulator"]))) for i in range(draw(st.integers(1, 3)))]
    agent_ids = [a.id for a in agents]
    sources = [Source(id=f"s{i}", zone=f"z{draw(st.integers(0, 1))}", block_ids=[f"s{i}b{k}" for k in range(draw(st.integers(1, 4)))])
               for i in range(draw(st.integers(0, 2)))]
    tasks = []
    for c in range(draw(st.integers(1, 3))):
        by = draw(st.lists(st.sampled_from(agent_ids), min_size=1, unique=True))
        tasks.append(Task(id=f"c{c}", cell=(c, 1), options=[Option(agent_id=a, duration_ms=draw(st.integers(0, 4000))) for a in by]))
        sources.append(Source(id=f"back{c}", zone="z0", block_ids=[f"w{c}"], available_after=f"c{c}"))
    for t in range(draw(st.integers(1, 5))):
        options = []
        for a in draw(st.lists(st.sampled_from(agent_ids), min_size=1, unique=True)):
            for src in draw(st.lists(st.sampled_from(sources), min_size=1, max_size=2, unique_by=lambda s: s.id)):
                options.append(Option(agent_id=a, source_id=src.id, duration_ms=draw(st.integers(0, 4000)),
                                      effort_millipoints=draw(st.integers(0, 2000))))
        tasks.append(Task(id=f"t{t}", cell=(t, 0), options=options))
    ids = [t.id for t in tasks]
    precedences, constraints = [], []
    if draw(st.booleans()):
        precedences = [Precedence(before=ids[i], after=ids[j]) for i in range(len(ids)) for j in range(len(ids))
                       if i != j and draw(st.integers(0, 12)) == 0]
        if len(agents) > 1 and draw(st.booleans()):
            constraints.append(cp.ExclusiveZones(id="zones", description="one at a time per zone"))
        if draw(st.booleans()):
            constraints.append(cp.Separation(id="sep", description="neighbours apart", pairs=list(zip(ids, ids[1:]))))
        if draw(st.booleans()):
            constraints.append(Deadline(id="deadline", description="a deadline", task_ids=ids, deadline_ms=draw(st.integers(1000, 20000))))
    objective = cp.Objective(time_weight=draw(st.sampled_from([0.5, 1.0])), effort_weight=draw(st.sampled_from([0.0, 1.0])),
                             balance_weight=draw(st.sampled_from([0.0, 1.0])))
    return SchedulingProblem(agents=agents, sources=sources, tasks=tasks, precedences=precedences,
                             constraints=constraints, objective=objective)


@PROPERTY
@given(problems_with_clears())
def test_every_schedule_waits_and_passes_the_checker(problem):
    schedule = cp.solve(problem, FAST)  # raises ScheduleInvalidError if the checker disagrees
    if schedule.has_solution:
        assert cp.check_schedule(problem, schedule) == []
        assert_waits_respected(problem, schedule)
        assert schedule.makespan_bound_s <= schedule.makespan_s + 1e-9 and schedule.bound <= schedule.objective + 1e-6
    simple = not problem.precedences and not problem.constraints
    greedy = cp.greedy_schedule(problem, FAST)
    if greedy.has_solution:
        violations = cp.check_schedule(problem, greedy)
        assert all("deadline" in v for v in violations), violations
        assert_waits_respected(problem, greedy)
    elif simple:
        # Clears need no block and nothing else orders the tasks: a schedule exists exactly when
        # the blocks go round, and the greedy one with sources fixed by a flow then finds one.
        assert not schedule.has_solution, "the greedy scheduler missed a schedule"
    if greedy.has_solution:
        # From a plan that takes every waiting block at once (a repair's hint may do that).
        waits = problem.source_waits()
        early = greedy.model_copy(update={"assignments": [
            a.model_copy(update={"start_s": 0.0, "end_s": a.end_s - a.start_s}) if a.source_id in waits else a
            for a in greedy.assignments]})
        warm = cp.solve(problem, FAST, warm_start=early)
        if warm.has_solution:
            assert cp.check_schedule(problem, warm) == []
            assert_waits_respected(problem, warm)
