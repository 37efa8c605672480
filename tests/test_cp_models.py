"""cp_models on small hand-made problems: optimality, constraints, the checker, the explanation."""

import itertools
import json

import pytest
from conftest import FJSP_DIR

import cp_models as cp
from cp_models import (
    Agent,
    AllowedAgents,
    Deadline,
    ExclusiveZones,
    MaxTasks,
    Option,
    Order,
    Precedence,
    SchedulingProblem,
    Separation,
    Source,
    Task,
)

PARAMS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)


def two_agent_problem(**extra) -> SchedulingProblem:
    agents = [Agent(id="h", kind="human"), Agent(id="r", kind="manipulator")]
    durations = {"a": (3000, 5000), "b": (4000, 2000), "c": (2000, 2000), "d": (6000, 3000)}
    tasks = [
        Task(id=t, cell=(i, 0), options=[Option(agent_id="h", duration_ms=dh, effort_millipoints=1000), Option(agent_id="r", duration_ms=dr)])
        for i, (t, (dh, dr)) in enumerate(durations.items())
    ]
    return SchedulingProblem(agents=agents, tasks=tasks, **extra)


def brute_force_makespan(problem: SchedulingProblem) -> int:
    """Optimal makespan with only no-overlap per agent: the best assignment's busiest agent."""
    best = None
    for choice in itertools.product(*[t.options for t in problem.tasks]):
        load: dict[str, int] = {}
        for o in choice:
            load[o.agent_id] = load.get(o.agent_id, 0) + o.duration_ms
        span = max(load.values())
        best = span if best is None else min(best, span)
    return best


def test_optimal_matches_brute_force():
    p = two_agent_problem()
    s = cp.solve(p, PARAMS)
    assert s.status == cp.SolveStatus.OPTIMAL
    assert s.makespan_s * 1000 == brute_force_makespan(p)
    assert s.gap == 0 and s.bound == pytest.approx(s.objective)
    assert cp.check_schedule(p, s) == []


def test_effort_weight_moves_work_to_the_robot():
    fast = cp.solve(two_agent_problem(), PARAMS)
    spared = cp.solve(two_agent_problem(objective=cp.Objective(time_weight=1, effort_weight=100)), PARAMS)
    assert sum(a.agent_id == "h" for a in spared.assignments) < sum(a.agent_id == "h" for a in fast.assignments)
    assert all(a.agent_id == "r" for a in spared.assignments)


def test_precedences_order_and_deadlines_hold():
    p = two_agent_problem(
        precedences=[Precedence(before="a", after="b")],
        constraints=[Order(id="o", description="c and d first", first=["c", "d"], then=["a", "b"])],
    )
    s = cp.solve(p, PARAMS)
    at = {a.task_id: a for a in s.assignments}
    assert at["a"].end_s <= at["b"].start_s
    assert max(at["c"].end_s, at["d"].end_s) <= min(at["a"].start_s, at["b"].start_s)
    assert cp.check_schedule(p, s) == []


def test_allowed_agents_and_max_tasks():
    p = two_agent_problem(constraints=[
        AllowedAgents(id="only_h", description="only h does a and b", task_ids=["a", "b"], agent_ids=["h"]),
        MaxTasks(id="max_h", description="h does at most 2", agent_ids=["h"], max_tasks=2),
    ])
    s = cp.solve(p, PARAMS)
    at = {a.task_id: a.agent_id for a in s.assignments}
    assert at["a"] == at["b"] == "h" and at["c"] == at["d"] == "r"


def test_zones_and_separation_forbid_overlap():
    sources = [Source(id="s1", zone="stock", block_ids=["x1", "x2"]), Source(id="s2", zone="stock", block_ids=["y1", "y2"])]
    agents = [Agent(id="h", kind="human"), Agent(id="r", kind="manipulator")]
    tasks = [Task(id=f"t{i}", cell=(i, 0),
                  options=[Option(agent_id=a, source_id=src, duration_ms=1000) for a in "hr" for src in ("s1", "s2")])
             for i in range(4)]
    zoned = SchedulingProblem(agents=agents, sources=sources, tasks=tasks,
                              constraints=[ExclusiveZones(id="z", description="one at a time in the stock")])
    s = cp.solve(zoned, PARAMS)
    assert s.makespan_s == 4.0  # the single stock area serialises everything
    assert len({a.block_id for a in s.assignments}) == 4
    free = SchedulingProblem(agents=agents, sources=sources, tasks=tasks)
    assert cp.solve(free, PARAMS).makespan_s == 2.0
    pairs = [("t0", "t1"), ("t1", "t2"), ("t2", "t3")]
    separated = SchedulingProblem(agents=agents, sources=sources, tasks=tasks,
                                  constraints=[Separation(id="s", description="apart", pairs=pairs)])
    s = cp.solve(separated, PARAMS)
    assert cp.check_schedule(separated, s) == []
    assert s.makespan_s == 2.0  # t0,t2 by one kind and t1,t3 by the other would clash; same-kind neighbours may not


def test_source_capacity_is_respected():
    agents = [Agent(id="r", kind="manipulator")]
    sources = [Source(id="near", block_ids=["n1"]), Source(id="far", block_ids=["f1", "f2"])]
    tasks = [Task(id=f"t{i}", options=[Option(agent_id="r", source_id="near", duration_ms=1000),
                                       Option(agent_id="r", source_id="far", duration_ms=3000)]) for i in range(3)]
    s = cp.solve(SchedulingProblem(agents=agents, sources=sources, tasks=tasks), PARAMS)
    assert s.makespan_s == 7.0
    assert sorted(a.block_id for a in s.assignments) == ["f1", "f2", "n1"]


def test_infeasible_names_the_smallest_conflict():
    p = two_agent_problem(constraints=[
        AllowedAgents(id="only_h", description="only the human places blocks", task_ids=["a", "b", "c", "d"], agent_ids=["h"]),
        MaxTasks(id="max_h", description="the human places at most 2 blocks", agent_ids=["h"], max_tasks=2),
        Deadline(id="late", description="everything done within 100 s", task_ids=["a", "b", "c", "d"], deadline_ms=100_000),
    ])
    s = cp.solve(p, PARAMS)
    assert s.status == cp.SolveStatus.INFEASIBLE
    assert {c.id for c in s.conflicts} == {"only_h", "max_h"}
    assert s.message == "'only the human places blocks' conflicts with 'the human places at most 2 blocks'"


def test_deadline_conflict_is_explained():
    p = two_agent_problem(constraints=[
        Deadline(id="soon", description="everything done within 6 s", task_ids=["a", "b", "c", "d"], deadline_ms=6000),
        AllowedAgents(id="only_r", description="only the robot places blocks", task_ids=["a", "b", "c", "d"], agent_ids=["r"]),
    ])
    s = cp.solve(p, PARAMS)
    assert s.status == cp.SolveStatus.INFEASIBLE and {c.id for c in s.conflicts} == {"soon", "only_r"}


def test_unservable_task_is_explained_without_search():
    p = two_agent_problem(constraints=[
        AllowedAgents(id="x", description="only r does a", task_ids=["a"], agent_ids=["r"]),
        AllowedAgents(id="y", description="only h does a", task_ids=["a"], agent_ids=["h"]),
    ])
    s = cp.solve(p, PARAMS)
    assert s.status == cp.SolveStatus.INFEASIBLE and {c.id for c in s.conflicts} == {"x", "y"}


def test_problem_validation_catches_dangling_references():
    with pytest.raises(ValueError, match="unknown agent"):
        SchedulingProblem(agents=[Agent(id="a", kind="machine")], tasks=[Task(id="t", options=[Option(agent_id="zz", duration_ms=1)])])
    with pytest.raises(ValueError, match="duplicate task"):
        SchedulingProblem(agents=[Agent(id="a", kind="machine")],
                          tasks=[Task(id="t", options=[Option(agent_id="a", duration_ms=1)])] * 2)


# --- the independent checker ------------------------------------------------------------------

@pytest.fixture
def solved():
    p = two_agent_problem(
        sources=[Source(id="s", zone="z", block_ids=["b1", "b2", "b3", "b4"])],
        precedences=[Precedence(before="a", after="d")],
    )
    p = SchedulingProblem.model_validate({**p.model_dump(), "tasks": [
        {**t.model_dump(), "options": [{**o.model_dump(), "source_id": "s"} for o in t.options]} for t in p.tasks
    ]})
    s = cp.solve(p, PARAMS)
    assert cp.check_schedule(p, s) == []
    return p.model_dump(mode="json"), s.model_dump(mode="json")


def mutate(schedule, fn):
    s = json.loads(json.dumps(schedule))
    fn(s)
    return s


@pytest.mark.parametrize("mutation,expected", [
    (lambda s: s["assignments"].pop(), "not assigned"),
    (lambda s: s["assignments"].append(dict(s["assignments"][0])), "assigned twice"),
    (lambda s: s["assignments"][0].update(end_s=s["assignments"][0]["start_s"] + 0.5), "needs"),
    (lambda s: s["assignments"][0].update(agent_id="nobody"), "not an option"),
    (lambda s: s["assignments"][1].update(block_id=s["assignments"][0]["block_id"]), "used by both"),
    (lambda s: s["assignments"][0].update(block_id="b9"), "not in source"),
    (lambda s: s["assignments"][0].update(start_s=-1.0), "before time 0"),
    (lambda s: s.update(makespan_s=s["makespan_s"] + 1), "reported makespan"),
    (lambda s: s.update(objective=s["objective"] - 1), "reported objective"),
    (lambda s: s["assignments"][0].update(cell=[9, 9]), "its cell is"),
])
def test_checker_catches_each_violation(solved, mutation, expected):
    problem, schedule = solved
    errors = cp.check_schedule(problem, mutate(schedule, mutation))
    assert any(expected in e for e in errors), errors


def test_checker_catches_overlaps_precedence_and_zone(solved):
    problem, schedule = solved
    by = {a["task_id"]: a for a in schedule["assignments"]}

    def same_time(s):
        for a in s["assignments"]:
            length = a["end_s"] - a["start_s"]
            a["start_s"], a["end_s"] = 0.0, length
    errors = cp.check_schedule(problem, mutate(schedule, same_time))
    assert any("at the same time" in e for e in errors) or any("must end before" in e for e in errors)
    problem["constraints"] = [{"kind": "exclusive_zones", "id": "z", "description": "one at a time", "zones": None}]
    errors = cp.check_schedule(problem, mutate(schedule, same_time))
    assert any("use zone z" in e for e in errors)
    assert by


def test_checker_is_independent_of_the_model():
    import ast
    import inspect

    import cp_models.checker as checker
    tree = ast.parse(inspect.getsource(checker))
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {alias.name for n in ast.walk(tree) if isinstance(n, ast.Import) for alias in n.names}
    assert imported <= {"__future__", "collections", "collections.abc", "typing"}


# --- greedy and FJSP --------------------------------------------------------------------------

def test_greedy_is_valid_and_never_better_than_optimal():
    p = two_agent_problem(precedences=[Precedence(before="a", after="b")])
    g = cp.greedy_schedule(p)
    assert g.status == cp.SolveStatus.FEASIBLE and g.solution_source == "greedy"
    assert cp.check_schedule(p, g) == []
    assert g.objective >= cp.solve(p, PARAMS).objective - 1e-9


def test_fjsp_import_and_contract():
    inst = cp.read_fjsp(FJSP_DIR / "mk01.fjs")
    assert (len(inst.jobs), inst.machines, inst.operations) == (10, 6, 55)
    p = cp.to_problem(inst)
    s = cp.solve(p, cp.SolveParameters(time_limit_s=10, workers=2, seed=0))
    assert cp.check_schedule(p, s) == []
    assert s.makespan_s >= 40  # the proven optimum
    rows = cp.fjsp_assignments(s)
    assert len(rows) == 55 and {r["machine"] for r in rows} <= set(range(6))
    first = rows[0]
    assert (first["job"], first["op"]) == (0, 0)
    alternatives = dict(inst.jobs[0][0])
    assert first["end_s"] - first["start_s"] == alternatives[first["machine"]]


@pytest.mark.parametrize("text,match", [
    ("", "empty"),
    ("2 2\n1 1 1 5\n", "header says 2 jobs"),
    ("1 2\n1 1 3 5\n", "out of range"),
    ("1 2\n2 1 1 5\n", "missing|token count"),
    ("1 2\n1 1 1 x\n", "non-integer"),
])
def test_fjsp_format_errors(text, match):
    with pytest.raises(cp.FjspFormatError, match=match):
        cp.parse_fjsp(text)


# --- effort units: milli-points per option, points in the schedule ----------------------------

def test_effort_names_say_their_units_and_old_problems_still_load():
    p = two_agent_problem(objective=cp.Objective(time_weight=1, effort_weight=100))
    s = cp.solve(p, PARAMS)
    chosen = {a.task_id: a.agent_id for a in s.assignments}
    millipoints = sum(o.effort_millipoints for t in p.tasks for o in t.options if o.agent_id == chosen[t.id])
    assert s.effort_points == millipoints / 1000
    data = s.model_dump(mode="json")
    assert data["effort"] == s.effort_points and "effort_points" not in data  # the documented JSON key
    # A problem saved before the rename calls the option field "effort": same unit, still accepted,
    # by the model and by the checker reading the raw JSON.
    old = p.model_dump(mode="json")
    for t in old["tasks"]:
        for o in t["options"]:
            o["effort"] = o.pop("effort_millipoints")
    assert SchedulingProblem.model_validate(old) == p
    assert cp.check_schedule(old, data) == []
    assert cp.Schedule.model_validate(data) == s
