"""Planning for the table as it is: a mission planned while an earlier letter's blocks stand on the
grid keeps those on its target cells, clears the others back to a stock first, and places a cleared
block again only after its clear; executed on that table, the plan needs no repair at the start."""

from __future__ import annotations

import json
import threading

import pytest
from scripted import ScriptedAgent

import cp_models as cp
from agents.bus import InMemoryBus
from agents.protocol import BlockPose
from planner_service.domain.table import TableState
from planner_service.domain.world import default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.live_table import LiveTable
from planner_service.pipeline import plan
from planner_service.render import describe_plan

PARAMS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)


def built(world, mission: str) -> dict[str, BlockPose]:
    """The poses of a finished build of `mission`: each placed block on its cell, the rest in stock."""
    result = plan(mission, world, parameters=PARAMS)
    poses = {}
    for a in result.schedule.assignments:
        x, y = world.grid.cell_center_m(tuple(a.cell))
        poses[a.block_id] = BlockPose(block_id=a.block_id, position_m=(x, y, 0.02), quaternion_wxyz=(1, 0, 0, 0),
                                      moved_by="r1", cell=tuple(a.cell))
    return poses


@pytest.fixture(scope="module")
def after_t():
    world = default_world()
    table = LiveTable(world)
    for pose in built(world, "Build the letter T").values():
        table.update(pose)
    return world, table


def test_an_i_after_a_t_keeps_the_shared_cells_and_clears_the_others_first(after_t):
    world, table = after_t
    state = table.snapshot()
    on_grid = state.on_cells()
    result = plan("Build the letter I", world, parameters=PARAMS, table=state)
    target = set(result.target_cells)
    kept, clears = set(result.kept), result.clears
    assert kept == target & set(on_grid) and kept  # the T's bar and stem are most of the I
    assert {tuple(c["cell"]) for c in clears} == set(on_grid) - target
    tasks = {t.id: t for t in result.problem.tasks}
    assert not any(t.cell in kept for t in tasks.values() if t.id.startswith("place_"))
    assert {t.cell for t in tasks.values() if t.id.startswith("place_")} == target - kept
    # Each cleared block goes to a different free stock slot, and comes back only after its clear.
    slots = [tuple(c["destination_m"]) for c in clears]
    assert len(set(slots)) == len(slots)
    assert all(pos not in {tuple(s.xy) for s in state.spots.values()} for pos in slots)
    waits = {s.id: s.available_after for s in result.problem.sources if s.available_after}
    assert waits and set(waits.values()) <= {c["task_id"] for c in clears}
    by_task = {a.task_id: a for a in result.schedule.assignments}
    for a in result.schedule.assignments:
        if a.source_id in waits:
            assert a.start_s >= by_task[waits[a.source_id]].end_s - 1e-3
    assert not cp.check_schedule(result.problem, result.schedule)
    # The reply says what the table means for the mission.
    words = describe_plan(result)
    assert f"{len(kept)} blocks already stand where the letter I needs them" in words
    assert f"{len(clears)} are taken back to a stock first" in words
    assert "clears" in words  # the agents' share of the clears, counted apart from the placements


def test_an_untouched_table_plans_exactly_as_the_world_does():
    world = default_world()
    plain = plan("Build the letter T", world, parameters=PARAMS)
    with_table = plan("Build the letter T", world, parameters=PARAMS, table=TableState.initial(world))
    assert with_table.problem == plain.problem and with_table.clears == [] and with_table.kept == []
    assert with_table.schedule.makespan_s == plain.schedule.makespan_s


def test_a_block_of_the_wrong_colour_on_a_target_cell_leaves_before_the_cell_is_placed():
    world = default_world()
    red = next(b for b in world.blocks if b.color == "red")
    mission = "Build the letter L with the bottom row in blue"
    result = plan(mission, world, parameters=PARAMS)
    cell = max(map(tuple, result.target_cells), key=lambda c: (c[1], c[0]))  # a cell of the bottom row
    x, y = world.grid.cell_center_m(cell)
    table = LiveTable(world)
    table.update(BlockPose(block_id=red.id, position_m=(x, y, 0.02), quaternion_wxyz=(1, 0, 0, 0), moved_by="observer"))
    again = plan(mission, world, parameters=PARAMS, table=table.snapshot())
    assert [c["block_id"] for c in again.clears] == [red.id] and again.kept == []
    place = f"place_{cell[0]}_{cell[1]}"
    assert cp.Precedence(before=f"clear_{red.id}", after=place) in again.problem.precedences
    by_task = {a.task_id: a for a in again.schedule.assignments}
    assert by_task[place].start_s >= by_task[f"clear_{red.id}"].end_s - 1e-3


def test_a_letter_that_already_stands_needs_no_task():
    world = default_world()
    table = LiveTable(world)
    for pose in built(world, "Build the letter L").values():
        table.update(pose)
    again = plan("Build the letter L", world, parameters=PARAMS, table=table.snapshot())
    assert again.problem.tasks == [] and len(again.kept) == 11
    assert "already" in describe_plan(again)


def test_executed_on_that_table_the_plan_needs_no_repair_at_the_start(after_t):
    world, table = after_t
    table = table.copy()
    result = plan("Build the letter I", world, parameters=PARAMS, table=table.snapshot())
    hub = InMemoryBus.Hub()
    stops = {a.id: threading.Event() for a in world.agents}
    workers = {a.id: ScriptedAgent(InMemoryBus(hub), a.id, a.kind) for a in world.agents}
    for agent_id, worker in workers.items():
        threading.Thread(target=worker.run, args=(stops[agent_id],), daemon=True).start()
    try:
        report = Dispatcher(InMemoryBus(hub), result, speed=0, table=table).run(wait_for_agents_s=5)
    finally:
        for stop in stops.values():
            stop.set()
    assert report.ok, report.message
    assert report.replans == []  # the plan was made for this table: nothing to repair
    assert sorted(report.verification.final_cells) == sorted(tuple(c) for c in result.target_cells)
    cleared = {c["block_id"] for c in result.clears}
    assert all(table.cell_of(b) is None or table.cell_of(b) in result.target_cells for b in cleared)


def test_the_cli_plans_for_the_table_a_service_stored(tmp_path, capsys):
    """`tessera plan --db PATH` reads the live table the service keeps (its table_poses), so the
    CLI's plan of a new mission agrees with the chat's."""
    from planner_service.cli import main
    from planner_service.service.store import SQLiteStore

    world = default_world()
    store = SQLiteStore(tmp_path / "tessera.db")
    for version, pose in enumerate(built(world, "Build the letter T").values(), start=1):
        store.set_table_pose(pose.model_dump(mode="json"), mission_id="m-1", version=version)
    store.close()
    assert main(["plan", "Build the letter I", "--db", str(tmp_path / "tessera.db"), "--time-limit", "5",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["kept_cells"]) == 9 and len(out["clears"]) == 2
    assert main(["plan", "Build the letter I", "--time-limit", "5", "--json"]) == 0  # no --db: an empty table
    assert json.loads(capsys.readouterr().out)["kept_cells"] == []
    assert main(["plan", "Build the letter I", "--db", str(tmp_path / "nothing.db")]) == 2
    assert "there is no database" in capsys.readouterr().out


def test_a_limit_on_placements_does_not_count_the_clears(after_t):
    """'the human places at most 1 block': the clears that take stray blocks away are no placements."""
    world, table = after_t
    result = plan("Build the letter I; the human places at most 1 block", world, parameters=PARAMS,
                  table=table.snapshot())
    (limit,) = [c for c in result.problem.constraints if isinstance(c, cp.MaxTasks)]
    clears = {c["task_id"] for c in result.clears}
    assert clears and limit.task_ids is not None and not clears & set(limit.task_ids)
    human = [a for a in result.schedule.assignments if a.agent_id == "h1"]
    assert sum(1 for a in human if a.task_id not in clears) <= 1
    assert not cp.check_schedule(result.problem, result.schedule)
