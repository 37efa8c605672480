import json
import math
from statistics import NormalDist

import pytest

import cp_models as cp
from planner_service.domain.durations import estimate_task, trapezoid_time_s
from planner_service.domain.spec import AssignRule, CellsGoal, GlyphGoal, MissionSpec, OrderRule, Selector
from planner_service.domain.world import Preferences, default_world
from planner_service.errors import InfeasibleMission, InvalidMission
from planner_service.grounding import ground, task_id
from planner_service.interpret.grammar import parse_mission


def grounded(mission, world=None):
    return ground(parse_mission(mission), world or default_world())


def test_problem_is_plain_json_data_that_round_trips():
    g = grounded("Build the letter L within the grid")
    p = g.problem
    assert len(p.tasks) == 11
    assert cp.SchedulingProblem.model_validate_json(p.model_dump_json()) == p
    assert {t.cell for t in p.tasks} == set(g.target.cells)


def test_eligibility_follows_reach():
    w = default_world()
    g = grounded("Build the letter L within the grid", w)
    human = w.agents_of("human")[0]
    for task in g.problem.tasks:
        agents = {o.agent_id for o in task.options}
        reach_cell = {a.id for a in w.agents if a.reaches(w.grid.cell_center_m(task.cell))}
        assert agents == reach_cell
    top = next(t for t in g.problem.tasks if t.cell == (1, 0))
    assert human.id not in {o.agent_id for o in top.options}


def test_payload_and_skills_are_requirements():
    w = default_world()
    arm = w.agents_of("manipulator")[0]
    arm.payload_kg = 0.01  # lighter than any block
    g = grounded("Build an L", w)
    assert all(o.agent_id != arm.id for t in g.problem.tasks for o in t.options)
    w = default_world()
    w.agents_of("human")[0].skills = []
    with pytest.raises(InvalidMission, match=r"nobody can place a block at cell \[3, 7\]"):
        ground(MissionSpec(goal=CellsGoal(cells=[(3, 7)])), w)  # only the person reaches row 7


def test_durations_are_therblig_sums():
    w = default_world()
    arm, human = w.agents_of("manipulator")[0], w.agents_of("human")[0]
    block, cell = w.blocks[0].position_m, w.grid.cell_center_m((3, 3))
    est = estimate_task(arm, block, cell)
    assert [n for n, _, _ in est.therbligs] == ["transport_empty", "grasp", "transport_loaded", "release", "return"]
    assert math.isclose(est.duration_s, sum(t for _, t, _ in est.therbligs))
    k = arm.kinematics
    assert est.duration_s > trapezoid_time_s(math.dist(arm.home_m, block), k.max_speed_m_s, k.accel_m_s2) + k.grasp_s
    h = estimate_task(human, block, cell)
    z = NormalDist().inv_cdf(human.timing.p_min)
    assert math.isclose(h.duration_s, h.mean_s + z * h.sigma_s)
    assert math.isclose(h.sigma_s, math.sqrt(sum(sd * sd for _, _, sd in h.therbligs)))
    assert h.effort > 0 and est.effort == 0


def test_p_min_raises_the_booked_human_time():
    w = default_world()
    human = w.agents_of("human")[0]
    block, cell = w.blocks[1].position_m, w.grid.cell_center_m((4, 6))
    low = estimate_task(human, block, cell).duration_s
    human.timing = human.timing.model_copy(update={"p_min": 0.99})
    assert estimate_task(human, block, cell).duration_s > low


def test_trapezoid():
    assert trapezoid_time_s(0, 1, 1) == 0
    assert math.isclose(trapezoid_time_s(0.25, 1, 1), 1.0)  # triangular: 2*sqrt(d/a)
    assert math.isclose(trapezoid_time_s(3, 1, 1), 4.0)  # d/v + v/a


def test_effort_grows_with_reach():
    w = default_world()
    human = w.agents_of("human")[0]
    block = w.blocks[1].position_m
    near = estimate_task(human, block, w.grid.cell_center_m((4, 7))).effort
    far = estimate_task(human, block, w.grid.cell_center_m((0, 1))).effort
    assert far > near


def test_interchangeable_blocks_form_sources_and_durations_cover_every_block():
    w = default_world()
    g = grounded("Build the letter L within the grid", w)
    sources = {s.id: s for s in g.problem.sources}
    assert sum(len(s.block_ids) for s in sources.values()) == 12
    assert {s.zone for s in sources.values()} == {st.id for st in w.stocks}
    blocks = {b.id: b for b in w.blocks}
    for task in g.problem.tasks:
        for o in task.options:
            agent = w.agent(o.agent_id)
            for b in sources[o.source_id].block_ids:
                need = estimate_task(agent, blocks[b].position_m, w.grid.cell_center_m(task.cell)).duration_s
                assert o.duration_ms >= need * 1000 - 1


def test_colours_split_sources_and_count():
    g = grounded("Build an L in red with blue corners", default_world(blocks=24))
    colour = {b.id: b.color for b in default_world(blocks=24).blocks}
    sources = {s.id: s for s in g.problem.sources}
    for task in g.problem.tasks:
        wanted = "blue" if task.cell in {(1, 0), (1, 6), (5, 6)} else "red"
        assert all(colour[b] == wanted for o in task.options for b in sources[o.source_id].block_ids)
    # The size comes from the blocks the rules allow: 7 red blocks make the small L, not the 11-block one.
    small = grounded("Build an L in red", default_world(blocks=14)).target
    assert (small.font, small.scale, len(small.cells)) == ("3x5", 1, 7)
    assert grounded("Build an L", default_world(blocks=14)).target.font == "5x7"
    # Even the smallest L needs 7: said for the smallest, not for the largest.
    with pytest.raises(InvalidMission, match="needs 7 red blocks; the world has 6"):
        grounded("Build an L in red")
    with pytest.raises(InvalidMission, match="no green blocks"):
        grounded("Build an L in green")


def test_mission_rules_become_named_constraints():
    g = grounded("Build the letter L; the human places the corner blocks")
    (rule,) = [c for c in g.problem.constraints if c.id == "rule1"]
    assert isinstance(rule, cp.AllowedAgents) and rule.agent_ids == ["h1"]
    assert sorted(rule.task_ids) == sorted(task_id(c) for c in [(1, 1), (1, 7), (5, 7)])
    kinds = {c.kind for c in g.problem.constraints}
    assert {"exclusive_zones", "separation"} <= kinds
    sep = next(c for c in g.problem.constraints if c.kind == "separation")
    assert (task_id((1, 1)), task_id((1, 2))) in [tuple(p) for p in sep.pairs]


def test_corners_for_the_human_move_the_l_down_into_reach():
    g = grounded("Build the letter L; the human places the corner blocks")
    assert min(r for _, r in g.target.cells) == 1


def test_validation_messages():
    w = default_world()
    with pytest.raises(InvalidMission, match=r"cell \[8, 0\] is outside the 8x8 grid"):
        ground(MissionSpec(goal=CellsGoal(cells=[(8, 0)])), w)
    with pytest.raises(InvalidMission, match=r"needs at least 13 blocks; the world has 4"):
        grounded("Build the letter M", default_world(blocks=4))
    with pytest.raises(InvalidMission, match=r"unknown agent 'r9'; the world has h1, r1"):
        grounded("Build an L; r9 places the corners")
    with pytest.raises(InvalidMission, match=r"needs an arm, but the world has none"):
        grounded("Build an L using only the robot", default_world(robots=0))
    with pytest.raises(InvalidMission, match=r"cycle: 'the top bar before the stem' and 'the stem before the top bar'"):
        grounded("Build a T. Place the top bar before the stem; place the stem before the top bar")
    with pytest.raises(InvalidMission, match=r"nobody can place a block at cell \[0, 0\]"):
        ground(MissionSpec(goal=CellsGoal(cells=[(0, 0), (7, 7)])), default_world(humans=1, robots=0))
    # a part that no font draws (an O's corners exist in the 3x5 font, which grounding then picks)
    with pytest.raises(InvalidMission, match="selects no cell"):
        grounded("Build an L; the human places cell (0, 0)", default_world(blocks=20))


def test_rule_against_reach_is_explained_in_words():
    spec = MissionSpec(
        goal=GlyphGoal(text="L", anchor="top"),
        rules=[AssignRule(agent_kind="human", selector=Selector(kind="row", index=0))],
    )
    with pytest.raises(InfeasibleMission) as err:
        ground(spec, default_world())
    assert err.value.message == "'the human places row 0' conflicts with 'the human h1 cannot reach row 0'"


def test_preferences_become_rules():
    w = default_world()
    w.agents_of("human")[0].preferences = Preferences(max_tasks=3, avoid_cells=[(1, 6)])
    g = grounded("Build an L", w)
    ids = {c.id for c in g.problem.constraints}
    assert {"pref_h1_max", "pref_h1_avoid"} <= ids
    s = cp.solve(g.problem, cp.SolveParameters(time_limit_s=5, workers=2, seed=0))
    placed = [a for a in s.assignments if a.agent_id == "h1"]
    assert len(placed) <= 3 and all(tuple(a.cell) != (1, 6) for a in placed)


def test_team_counts():
    with pytest.raises(InvalidMission, match="asks for 2 arms; the world has 1"):
        grounded("Build a U with two robots")
    g = grounded("Build a U with one robot", default_world(robots=2, blocks=20))
    assert [a.id for a in g.agents if a.kind == "manipulator"] == ["r1"]


def test_order_rules_use_the_rest_of_the_cells():
    g = grounded("Build the letter L, starting with the vertical stroke")
    (order,) = [c for c in g.problem.constraints if isinstance(c, cp.Order)]
    assert len(set(order.first) - set(order.then)) == 7 and len(set(order.then) - set(order.first)) == 4
    assert isinstance(parse_mission("Build the letter L, starting with the vertical stroke").rules[0], OrderRule)


def test_an_order_against_two_parts_orders_each_of_them():
    """'the stem, then the top and bottom bars': the E's bottom left corner (the stem's and the bottom bar's)
    still goes before the top bar, so the whole stem comes before the rest of each bar."""
    g = grounded("Build the letter E. First the stem, then the top and bottom bars.")
    orders = [c for c in g.problem.constraints if isinstance(c, cp.Order)]
    assert len(orders) == 2
    cells = {tuple(c) for c in g.target.cells}
    left, top, bottom = min(c for c, _ in cells), min(r for _, r in cells), max(r for _, r in cells)
    stem = {task_id(c) for c in cells if c[0] == left}
    for order, row in zip(orders, (top, bottom)):
        early, late = order.strict_sets()
        assert early == stem - {task_id((left, row))}
        assert late == {task_id(c) for c in cells if c[1] == row and c[0] != left}


def test_only_the_slowest_blocks_are_estimated_and_the_figures_are_the_same():
    # Grounding estimates, per (task, agent, source), only the blocks no other block of the source
    # beats on every distance: the largest duration and effort must be those over all blocks.
    from planner_service.grounding.options import SlowestBlocks, sources

    world = default_world(cols=16, rows=16, blocks=90, humans=2, robots=2)
    slowest = SlowestBlocks()
    compared = skipped = 0
    for source, blocks, reach in sources(list(world.blocks), list(world.agents), by_colour=False):
        for agent in (a for a in world.agents if a.id in reach):
            for cell in [(0, 0), (5, 9), (15, 15), (8, 3), (12, 14)]:
                point = world.grid.cell_center_m(cell)
                kept = slowest.blocks(agent, source, blocks, point)
                assert kept and set(b.id for b in kept) <= {b.id for b in blocks}
                everything = [estimate_task(agent, b.position_m, point) for b in blocks]
                chosen = [estimate_task(agent, b.position_m, point) for b in kept]
                assert max(e.duration_s for e in chosen) == max(e.duration_s for e in everything)
                assert max(e.effort for e in chosen) == max(e.effort for e in everything)
                compared += 1
                skipped += len(blocks) - len(kept)
    assert compared > 20 and skipped > compared  # most blocks are never estimated


def test_a_cell_both_sides_of_an_order_share_goes_with_the_part_that_runs_through_it(capsys):
    """'legs first, then the bar': an H's junctions are the legs' (they run through them), so the whole
    legs come before the bar's own cell; an L's corner, where both parts end, is ordered against neither."""
    from planner_service.cli import main

    def orders(mission: str) -> list[tuple[set, set]]:
        assert main(["plan", mission, "--time-limit", "2", "--workers", "2", "--seed", "0", "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        return [(set(c["first"]), set(c["then"])) for c in out["problem"]["constraints"] if c["kind"] == "order"]

    legs = orders("Build an H, the legs first, then the bar")
    assert sorted(len(a) for a, _ in legs) == [5, 5] and all(b == {"place_3_3"} for _, b in legs)
    assert all(not (a & b) for a, b in legs)
    (stem, foot), = orders("Build an L; the stem before the foot")
    assert not (stem & foot) and len(stem | foot) == len(stem) + len(foot) < 11  # the corner is free
