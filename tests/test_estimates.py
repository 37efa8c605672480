"""Planning with the agents' own estimates: grounding with an answer table (pure), the gatherer over
a bus, and the simulated workers' answers over an in-memory bus."""

from __future__ import annotations

import math
import threading
import time

import pytest

import cp_models as cp
from agents.bus import InMemoryBus
from agents.human import HumanWorker
from agents.manipulator import ManipulatorWorker
from agents.protocol import EstimateReply, EstimateRequest, Keys, decode, encode
from planner_service.domain.durations import estimate_task
from planner_service.domain.spec import AssignRule, CellsGoal, MissionSpec, Selector
from planner_service.domain.world import default_world
from planner_service.errors import InfeasibleMission, InvalidMission
from planner_service.execution.estimates import EstimateGatherer, EstimateScope
from planner_service.execution.world_layout import world_layout
from planner_service.grounding import AgentEstimate, EstimateTable, ground, ground_with_estimates
from planner_service.interpret.grammar import parse_mission
from planner_service.pipeline import plan

L = "Build the letter L within the grid"
SOLVER = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)


def col_of(world, xy) -> int:
    g = world.grid
    return round((xy[0] - g.origin_m[0]) / g.cell_pitch_m + (g.cols - 1) / 2)


def answering(rule):
    """An Estimator that answers every query with rule(query) (None: no answer), and remembers them."""
    asked = []

    def estimator(queries):
        asked.extend(queries)
        answers = {q.key: a for q in queries if (a := rule(q)) is not None}
        return EstimateTable(answers)

    estimator.asked = asked
    return estimator


def outside_rule(world):
    """The acceptance scenario: r1 takes 2.5 s but declines column 1; h1's mean is 4.0 s."""
    def rule(q):
        if q.agent_id == "h1":
            return AgentEstimate(True, 4.0)
        if col_of(world, q.cell_position_m) == 1:
            return AgentEstimate(False, 0.0, f"column 1 is blocked for r1 (cell [{q.cell[0]}, {q.cell[1]}])")
        return AgentEstimate(True, 2.5)
    return rule


def test_answers_are_booked_and_declined_cells_move_the_glyph():
    world = default_world()
    estimator = answering(outside_rule(world))
    result = plan(L, world, parameters=SOLVER, estimator=estimator)
    assert not cp.check_schedule(result.problem, result.schedule)
    r1 = [a for a in result.schedule.assignments if a.agent_id == "r1"]
    assert r1 and all(a.cell[0] != 1 for a in r1)
    assert all(a.end_s - a.start_s == pytest.approx(2.5) for a in r1)
    # Every option of the final problem was asked about: r1's all book 2.5 s, none in column 1.
    options = [(t, o) for t in result.problem.tasks for o in t.options]
    assert {o.duration_ms for _, o in options if o.agent_id == "r1"} == {2500}
    assert not any(o.agent_id == "r1" and t.cell[0] == 1 for t, o in options)
    # A person's answer is a mean: the planner's chance margin goes on top, per option.
    h1 = world.agent("h1")
    for task, option in options:
        if option.agent_id == "h1":
            blocks = [b for b in world.blocks if b.id in next(s.block_ids for s in result.problem.sources
                                                              if s.id == option.source_id)]
            built = max((estimate_task(h1, b.position_m, world.grid.cell_center_m(task.cell)) for b in blocks),
                        key=lambda e: e.duration_s)
            assert option.duration_ms == math.ceil((4.0 + built.duration_s - built.mean_s) * 1000)
            assert built.duration_s > built.mean_s
    notes = " ".join(result.problem.notes)
    assert "r1's own estimate" in notes and "h1's own estimate (its mean plus the chance margin)" in notes
    assert "r1 declined 14 of the options it was asked about: column 1 is blocked for r1 (cell [1, " in notes
    # The L left the column r1 declines (h1 cannot reach its top); no question was asked twice.
    assert result.target.placement == "moved off centre so that every cell can be reached"
    assert not any(c[0] == 1 and c[1] == 0 for c in result.target.cells)
    keys = [q.key for q in estimator.asked]
    assert len(keys) == len(set(keys))


def test_unanswered_and_zero_durations_keep_the_built_in_model():
    world = default_world()
    spec = parse_mission(L)
    plain = ground(spec, world).problem
    for rule in (lambda q: None, lambda q: AgentEstimate(True, 0.0, "reach checked; no duration estimate")):
        estimator = answering(rule)
        grounded = ground_with_estimates(spec, world, estimator)
        assert [t.options for t in grounded.problem.tasks] == [t.options for t in plain.tasks]
        assert any("from the built-in model" in n for n in grounded.problem.notes)
        assert len(estimator.asked) == len({q.key for q in estimator.asked}) > 0
    assert not plain.notes  # without an estimator nothing changes, not even the notes


def test_a_declined_cell_nobody_else_reaches_is_explained_with_the_agents_reason():
    world = default_world()
    reason = "IK does not converge for the cell [1, 0]"
    def rule(q):
        return AgentEstimate(False, 0.0, reason) if tuple(q.cell) == (1, 0) else AgentEstimate(True, 5.0)

    spec = MissionSpec(goal=CellsGoal(cells=[(1, 0), (1, 1)]))
    with pytest.raises(InvalidMission) as info:
        ground_with_estimates(spec, world, answering(rule))
    assert "nobody can place a block at cell [1, 0]" in info.value.message
    assert f"the robot r1 declined [1, 0]: {reason}" in info.value.message


def test_a_rule_that_needs_a_declined_agent_names_both():
    world = default_world()
    def rule(q):
        return AgentEstimate(False, 0.0, "the gripper is broken") if q.agent_id == "r1" else AgentEstimate(True, 4.0)

    spec = MissionSpec(goal=CellsGoal(cells=[(2, 5), (3, 5)]),
                       rules=[AssignRule(agent_kind="manipulator", selector=Selector(kind="cells", cells=[(2, 5)]))])
    with pytest.raises(InfeasibleMission) as info:
        ground_with_estimates(spec, world, answering(rule))
    assert "the robot r1 declined [2, 5]: the gripper is broken" in info.value.message
    assert any("the gripper is broken" in c for c in info.value.details["conflicts"])


def test_the_gatherer_asks_in_parallel_caches_per_mission_and_ignores_bad_replies():
    world = default_world()
    hub = InMemoryBus.Hub()
    planner, agent_bus = InMemoryBus(hub), InMemoryBus(hub)
    seen: list[EstimateRequest] = []
    lock = threading.Lock()

    def r1(payload: bytes) -> bytes:
        request = decode(payload)
        with lock:
            seen.append(request)
        time.sleep(0.05)  # a slow agent: parallel questions still finish in about one answer's time
        return encode(EstimateReply(agent_id="r1", feasible=True, duration_s=3.0))

    agent_bus.serve(Keys.estimate("r1"), r1)
    agent_bus.serve(Keys.estimate("h1"), lambda p: encode(EstimateReply(agent_id="r2", feasible=True, duration_s=1.0)))
    gatherer = EstimateGatherer(planner)
    scope = EstimateScope.of(world)
    grounded = ground_with_estimates(parse_mission(L), world, gatherer.estimator(scope))
    r1_options = [o for t in grounded.problem.tasks for o in t.options if o.agent_id == "r1"]
    assert {o.duration_ms for o in r1_options} == {3000}
    assert len(seen) == len(r1_options) == len({(r.block_position_m, r.cell_position_m) for r in seen})
    blocks = {b.position_m for b in world.blocks}
    cells = {world.grid.cell_center_m(c) for c in world.cells()}
    assert all(tuple(r.block_position_m) in blocks and tuple(r.cell_position_m) in cells for r in seen)
    # h1's replies named another agent: ignored, so h1 keeps the built-in model.
    assert any(n.startswith("durations of h1:") and "built-in" in n for n in grounded.problem.notes)
    # The same mission planned again asks nothing new; a disconnected agent is asked anew.
    before = len(seen)
    ground_with_estimates(parse_mission(L), world, gatherer.estimator(scope))
    assert len(seen) == before
    gatherer.forget("r1")
    ground_with_estimates(parse_mission(L), world, gatherer.estimator(scope))
    assert len(seen) == 2 * before


def start(worker):
    stop = threading.Event()
    thread = threading.Thread(target=worker.run, args=(stop,), daemon=True)
    thread.start()
    return stop, thread


def test_the_simulated_workers_answer_from_their_own_models():
    world = default_world()
    layout = world_layout(world)
    hub = InMemoryBus.Hub()
    planner = InMemoryBus(hub)
    arm = ManipulatorWorker(InMemoryBus(hub), layout, "r1", speed=0, safety=False)  # no monitor on this bus
    person = HumanWorker(InMemoryBus(hub), layout, "h1", speed=0)
    runs = [start(arm), start(person)]
    try:
        deadline = time.monotonic() + 10
        while len(planner.alive(Keys.ALIVE_ALL)) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        block = next(b for b in world.blocks if b.id == "b01").position_m

        def ask(agent, cell):
            request = EstimateRequest(block_position_m=block, cell_position_m=world.grid.cell_center_m(cell))
            (reply,) = planner.query(Keys.estimate(agent), encode(request))
            return decode(reply)

        near = ask("r1", (2, 1))
        assert near.feasible and near.agent_id == "r1" and 4.0 < near.duration_s < 8.0
        far = ask("r1", (7, 7))
        assert not far.feasible and "out of reach" in far.reason
        # The person answers the mean of the model it samples from: the planner's mean.
        mean = ask("h1", (5, 6))
        expected = estimate_task(world.agent("h1"), block, world.grid.cell_center_m((5, 6)))
        assert mean.feasible and mean.duration_s == pytest.approx(expected.mean_s, abs=1e-6)
        assert not ask("h1", (5, 0)).feasible
        # A malformed request gets a clear refusal, not silence.
        (bad,) = planner.query(Keys.estimate("r1"), b'{"type": "estimate_request"}')
        assert decode(bad).reason == "bad request"
        # The arm's answer is its simulated duration: the task then takes that long in its scene.
        outcome = arm.arm.pick_and_place("b01", (2, 1))
        assert outcome.ok and outcome.duration_s == pytest.approx(near.duration_s, abs=0.05)
    finally:
        for stop, thread in runs:
            stop.set()
            thread.join(5)


def test_a_worker_refuses_a_body_it_cannot_use_before_it_connects(tmp_path, capsys):
    from agents.worker import main

    missing = tmp_path / "missing.json"
    assert main("manipulator", "r1", connect="tcp/127.0.0.1:9", body=str(missing)) == 2
    assert "cannot read" in capsys.readouterr().err
    typo = tmp_path / "typo.json"
    typo.write_text('{"reach_m": 0.6, "speed": 0.4}')
    assert main("manipulator", "r1", connect="tcp/127.0.0.1:9", body=str(typo)) == 2
    assert "is not an agent body: speed" in capsys.readouterr().err


@pytest.mark.parametrize("agent_id,body,message", [
    ("r1", {"model": {"max_speed": 0.4}}, "unknown arm model keys for r1: max_speed"),
    ("r1", {"model": {"max_speed_m_s": "fast"}}, "needs non-negative numbers: max_speed_m_s"),
    ("h1", {"model": {"hand_speed_m_s": 0.4}}, "its body sets only reach_m and payload_kg"),
    ("r9", {"reach_m": 0.5}, "the world has no agent 'r9'"),
])
def test_bodies_that_cannot_apply_say_why(agent_id, body, message):
    from agents.body import AgentBody, apply_body
    from agents.errors import BodyError

    with pytest.raises(BodyError, match=message):
        apply_body(world_layout(default_world()), agent_id, AgentBody.model_validate(body))
    slow = apply_body(world_layout(default_world()), "r1", AgentBody(reach_m=0.6, model={"max_speed_m_s": 0.4}))
    r1 = next(a for a in slow.agents if a.id == "r1")
    assert r1.reach_m == 0.6 and r1.model["max_speed_m_s"] == 0.4 and r1.model["accel_m_s2"] == 2.0
