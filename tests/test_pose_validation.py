"""Issue 23, finding 1: no pose poisons the table. A pose the world cannot hold (NaN, 1e308, off
the table, under it, a block the world does not have) is dropped, logged and counted per sender,
never put on the table and never stored, whether a mission executes or none does; and a database
that holds such poses already (an older Tessera's) is healed at start.

The rules themselves (domain/poses.py) against hand-made poses and the simulation's own table; then
the service end to end: uvicorn on 127.0.0.1, its own Zenoh router, a raw Zenoh client session
publishing the poses (test_world_table.py's observer), instant agents as real peers, a real SQLite
file, restarted."""

from __future__ import annotations

import json
import logging
import math
import sqlite3
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import httpx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_world_table import block_pose, free_port, observer, on_cell, serving

from agents.bus import ZenohBus
from agents.instant import InstantAgent
from agents.protocol import BlockPose
from agents.world_source import sim_world
from planner_service.domain.poses import impossible, table_top_m
from planner_service.domain.world import default_world
from planner_service.errors import MissionError
from planner_service.execution.live_table import LiveTable
from planner_service.execution.pose_gate import INVALID
from planner_service.execution.world_layout import world_layout
from planner_service.pipeline import plan_async
from planner_service.service.store import SQLiteStore

WORLD = default_world()
NAN, BIG = float("nan"), 1e308
UPRIGHT = (1.0, 0.0, 0.0, 0.0)
MISSION = "Build the letter L within the grid"


def why(block_id: str, position, quaternion=UPRIGHT, world=WORLD) -> str | None:
    return impossible(world, block_id, position, quaternion)


# --- the rules --------------------------------------------------------------------------------------


def test_every_start_slot_and_cell_of_the_generated_worlds_is_possible_and_the_table_is_the_sims():
    import sim.scene

    for args in [(), (12, 10, 30, 2, 3), (4, 4, 4, 1, 0), (8, 8, 12, 0, 2), (6, 3, 5, 3, 0)]:
        world = default_world(*args)
        for block in world.blocks:
            assert why(block.id, (*block.position_m, block.size_m / 2), world=world) is None, (args, block.id)
            for cell in world.cells():
                assert why(block.id, (*world.grid.cell_center_m(cell), block.size_m / 2), world=world) is None
        assert table_top_m(world) == pytest.approx(sim.scene._bounds(sim_world(world_layout(world)))), args


def test_what_no_table_can_hold_is_named():
    x, y, z = on_cell(3, 3)
    assert why("b01", (x, y, z)) is None
    assert why("b01", (x, y, 0.3), (math.cos(0.5), math.sin(0.5), 0.0, 0.0)) is None, "lifted and turned: possible"
    assert why("b01", (NAN, y, z)) == why("b01", (x, y, z), (NAN, 0, 0, 0)) == \
        "a number that is not finite (NaN or infinity)"
    assert why("b01", (float("inf"), y, z)) == "a number that is not finite (NaN or infinity)"
    assert impossible(WORLD, "b01", (x, y, z), UPRIGHT, sim_time_s=NAN) == "a number that is not finite (NaN or infinity)"
    assert why("b01", (BIG, y, z)) == why("b01", (5.0, y, z)) == why("b01", (x, -BIG, z)) == "off the table top"
    assert why("b01", (x, y, -0.5)) == why("b01", (x, y, -0.0)) == "below the table top"
    assert why("b01", (x, y, BIG)) == why("b01", (x, y, 3.0)) == "higher above the table than any agent reaches"
    assert why("b01", (x, y, z), (0.0, 0.0, 0.0, 0.0)) == why("b01", (x, y, z), (2.0, 0.0, 0.0, 0.0)) == \
        "a quaternion that is not a unit quaternion"
    assert why("b99", (x, y, z)) == "a block the world does not have"
    # Short arms: the table's sides are on the table, yet nobody reaches there.
    short = WORLD.model_copy(update={"agents": [a.model_copy(update={"reach_m": 0.3}) for a in WORLD.agents]})
    x0, x1, y0, y1 = table_top_m(short)
    assert why("b01", (x1 - 0.01, 0.0, z), world=short) == "out of every agent's reach"
    assert why("b01", (0.0, 0.47 - 0.34, z), world=short) is None, "within the arm's reach and the margin"


def test_the_live_table_takes_no_pose_the_world_cannot_hold():
    # model_construct: past the protocol's own refusal of NaN, as a pose read from anywhere might be.
    table = LiveTable(WORLD, {"b01": BlockPose.model_construct(block_id="b01", position_m=(NAN, 0.0, 0.02),
                                                               quaternion_wxyz=UPRIGHT, moved_by="x", sim_time_s=0.0),
                              "b02": BlockPose(block_id="b03", position_m=on_cell(0, 0), quaternion_wxyz=UPRIGHT,
                                               moved_by="x")})
    start = table.copy().poses
    assert table.poses["b01"].moved_by == table.poses["b02"].moved_by == "world"
    for position in [(BIG, 0.0, 0.02), (NAN, NAN, NAN), (0.0, 0.0, -1.0)]:
        assert table.update(BlockPose.model_construct(block_id="b01", position_m=position, quaternion_wxyz=UPRIGHT,
                                                      moved_by="m", sim_time_s=0.0)) is None
    assert table.poses == start and table.version == 0
    assert table.update(BlockPose(block_id="b01", position_m=on_cell(1, 1), quaternion_wxyz=UPRIGHT, moved_by="o"))
    assert table.cell_of("b01") == (1, 1) and table.version == 1


def _table_positions(world=WORLD):
    x0, x1, y0, y1 = table_top_m(world)
    return st.tuples(st.floats(x0, x1), st.floats(y0, y1), st.floats(0.0, 0.6))


@settings(max_examples=25, deadline=None)
@given(moves=st.lists(st.tuples(st.sampled_from([b.id for b in WORLD.blocks]), _table_positions(),
                                st.sampled_from([UPRIGHT, (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)])),
                      max_size=8))
def test_a_mission_planned_on_any_possible_table_is_a_plan_or_a_mission_error_never_an_internal_one(moves):
    """Finding 2's part here: poses that pass the rules but put blocks anywhere (on target cells,
    stacked, on their side, in the air) never fail planning with anything but a MissionError."""
    import asyncio

    import cp_models as cp
    from planner_service.interpret.llm.offline import OfflineModel

    table = LiveTable(WORLD)
    for block_id, position, quaternion in moves:
        table.update(BlockPose(block_id=block_id, position_m=position, quaternion_wxyz=quaternion, moved_by="observer"))
    try:
        result = asyncio.run(plan_async(MISSION, WORLD, model=OfflineModel(),
                                        parameters=cp.SolveParameters(time_limit_s=2, workers=1, seed=0),
                                        table=table.snapshot()))
    except MissionError:
        return
    assert result.schedule.assignments or not result.target_cells or table.verify(result.target_cells).verified


# --- the service, end to end -------------------------------------------------------------------------

BAD = [  # block, position, who claims to have moved it
    ("b05", (NAN, 0.0, 0.02), "mallory"),
    ("b06", (BIG, 0.0, 0.02), "mallory"),
    ("b07", (5.0, 0.0, 0.02), "observer"),
    ("b08", (0.0, 0.0, -0.5), "r1"),
]


def publish_bad(put, tag: str) -> None:
    for block_id, position, sender in BAD:
        put(f"tessera/world/blocks/{block_id}", block_pose(block_id, position, moved_by=f"{sender}{tag}"))
    put("tessera/world/blocks/b09", b"{not json")


@contextmanager
def team(zport: int, speed: float = 0.0) -> Iterator[list[InstantAgent]]:
    stop = threading.Event()
    agents = [InstantAgent(ZenohBus(connect=f"tcp/127.0.0.1:{zport}"), a.id, a.kind, speed=speed) for a in WORLD.agents]
    for agent in agents:
        threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
    try:
        yield agents
    finally:
        stop.set()
        for agent in agents:
            agent.bus.close()


def wait_for_team(base: str) -> None:
    deadline = time.monotonic() + 30
    while set(httpx.get(f"{base}/readyz", timeout=5).json().get("agents", [])) < {"r1", "h1"}:
        assert time.monotonic() < deadline, "the agents never showed up"
        time.sleep(0.2)


def plan_and_execute(base: str, text: str = MISSION, during=None) -> dict:
    r = httpx.post(f"{base}/v1/chat", json={"message": text}, timeout=60)
    assert r.status_code == 200, r.text
    mission = r.json()["mission_id"]
    assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
    deadline = time.monotonic() + 90
    ran_during = during is None
    while (view := httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json())["status"] not in \
            ("done", "failed", "cancelled"):
        assert time.monotonic() < deadline, view["message"]
        if not ran_during and view["status"] == "executing" and view["progress"]["done"] >= 1:
            during()
            ran_during = True
        time.sleep(0.05)
    assert ran_during, "the mission ended before the poses could be published during it"
    return view


def assert_stored_poses_possible(db) -> dict:
    store = SQLiteStore(db)
    try:
        stored = store.table_poses()
    finally:
        store.close()
    for block_id, row in stored.items():
        pose = row.pose
        assert impossible(WORLD, block_id, pose["position_m"], pose["quaternion_wxyz"]) is None, (block_id, pose)
    return stored


def test_poses_no_table_can_hold_are_refused_counted_and_never_stored_with_or_without_a_mission(tmp_path):
    db, zport = tmp_path / "tessera.db", free_port()
    # Paced agents (plan seconds 8 times faster than wall seconds) and small glyphs (7 blocks): a
    # mission lasts about 2 s, long enough to publish the bad poses while it executes.
    with serving(db, zport, worker_speed=8.0) as base, team(zport, speed=8.0), observer(zport) as put:
        wait_for_team(base)
        before = httpx.get(f"{base}/v1/world", timeout=10).json()["table"]
        publish_bad(put, "")  # no mission executes: the manager's side
        time.sleep(0.5)
        assert httpx.get(f"{base}/v1/world", timeout=10).json()["table"] == before, "nothing was taken"
        # During a mission: its dispatcher's side. It still ends done and verified.
        first = plan_and_execute(base, "Build a small L", during=lambda: publish_bad(put, "-during"))
        assert first["status"] == "done", first["message"]
        assert first["message"].startswith("verified"), first["message"]
        refused = httpx.get(f"{base}/v1/agents", timeout=10).json()["refused_poses"]
        for tag in ("", "-during"):
            assert refused[f"mallory{tag}"] == {INVALID: 1, "off the table top": 1}
            assert refused[f"observer{tag}"] == {"off the table top": 1}
            assert refused[f"r1{tag}"] == {"below the table top": 1}
        assert refused["(unreadable)"] == {INVALID: 2}
        # The next mission plans on the table the first left, and is verified too.
        second = plan_and_execute(base, "Build a small T")
        assert second["status"] == "done" and second["message"].startswith("verified"), second["message"]
    stored = assert_stored_poses_possible(db)
    assert all(row.moved_by in ("r1", "h1") for row in stored.values()), "only the agents' own moves"
    with serving(db, free_port()) as base:  # a restart on that database works
        table = httpx.get(f"{base}/v1/world", timeout=10).json()["table"]
        assert all(math.isfinite(v) for b in table["blocks"] for v in b["position_m"])


def seed_bad_rows(db) -> None:
    store = SQLiteStore(db)
    good = {"schema_version": "2", "type": "block_pose", "block_id": "b01", "position_m": list(on_cell(0, 0)),
            "quaternion_wxyz": list(UPRIGHT), "moved_by": "observer"}
    store.set_table_pose(good, mission_id=None, version=3)
    for block_id, position, sender in BAD:
        store.set_table_pose({**good, "block_id": block_id, "position_m": list(position), "moved_by": sender},
                             mission_id=None, version=4)
    store.set_table_pose({**good, "block_id": "b99"}, mission_id=None, version=5)  # a block the world lacks
    store.close()
    raw = sqlite3.connect(db)  # a row no Tessera wrote: another block's pose under b10's id
    raw.execute("INSERT INTO table_poses(block_id, pose, moved_by, version, updated) VALUES (?, ?, ?, 6, 0)",
                ("b10", json.dumps({**good, "block_id": "b11"}), "observer"))
    raw.commit()
    raw.close()


def test_a_database_that_holds_impossible_poses_is_healed_at_start_and_the_next_mission_is_verified(tmp_path, caplog):
    db, zport = tmp_path / "tessera.db", free_port()
    seed_bad_rows(db)
    assert set(SQLiteStore(db).table_poses()) == {"b01", "b05", "b06", "b07", "b08", "b99", "b10"}
    with caplog.at_level(logging.WARNING, logger="tessera.missions"):
        with serving(db, zport) as base, team(zport):
            healed = [r.getMessage() for r in caplog.records if "this world cannot hold" in r.getMessage()]
            assert len(healed) == 1 and healed[0].startswith("the store held 6 block poses"), healed
            table = {b["id"]: b for b in httpx.get(f"{base}/v1/world", timeout=10).json()["table"]["blocks"]}
            assert table["b01"]["cell"] == [0, 0], "the good pose stays"
            assert all(table[b]["moved_by"] == "world" for b in ("b05", "b06", "b07", "b08", "b10"))
            wait_for_team(base)
            view = plan_and_execute(base)
            assert view["status"] == "done" and view["message"].startswith("verified"), view["message"]
    stored = assert_stored_poses_possible(db)
    assert "b99" not in stored and stored.get("b10") is None or stored["b10"].pose["block_id"] == "b10"


# --- finding 2's part here: plausible forged poses never fail a run with an internal error ------------

TILTED = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)


def _forgeries(kind: str, result) -> list[BlockPose]:
    """Poses that pass the rules but lie: what an agent with credentials can publish today."""
    world, target = result.world, list(result.target_cells)
    blocks = [b.id for b in world.blocks]
    at = {"upright": UPRIGHT, "tilted": TILTED}

    def pose(block_id, xy, z=0.02, q="upright"):
        return BlockPose(block_id=block_id, position_m=(*xy, z), quaternion_wxyz=at[q], moved_by="h1")

    if kind == "on_targets":  # issue 23's finding 2: six blocks claimed on target cells
        return [pose(b, world.grid.cell_center_m(c)) for b, c in zip(blocks[:6], target)]
    if kind == "stacked":  # every block claimed on one cell of the target
        return [pose(b, world.grid.cell_center_m(target[0]), 0.02 + 0.04 * i) for i, b in enumerate(blocks)]
    if kind == "all_tipped":  # every block on its side where it lies: none can be picked
        return [pose(b.id, b.position_m, q="tilted") for b in world.blocks]
    if kind == "in_the_air":  # blocks claimed hovering over the cells
        return [pose(b, world.grid.cell_center_m(c), 0.3) for b, c in zip(blocks, target)]
    raise ValueError(kind)


@pytest.mark.parametrize("kind", ["on_targets", "stacked", "all_tipped", "in_the_air"])
def test_plausible_forged_poses_during_a_run_never_fail_it_with_an_internal_error(kind):
    from test_dispatcher import run

    def forge(bus, mission, result):
        for pose in _forgeries(kind, result):
            bus.publish(f"tessera/world/blocks/{pose.block_id}", pose.model_dump_json().encode())

    r = run(on_start=forge)
    assert not r.report.message.startswith("internal error"), r.report.message
    assert not [p for p in r.report.replans if "internal error" in p.detail], r.report.replans


# --- a simulated worker mirrors only what its scene can hold ------------------------------------------


def test_a_simulated_worker_mirrors_no_pose_its_table_cannot_hold():
    from agents.bus import InMemoryBus
    from agents.human import HumanWorker

    layout = world_layout(WORLD)
    person = HumanWorker(InMemoryBus(InMemoryBus.Hub()), layout, "h1", speed=0)
    start = {b: person.sim.block_pose(b) for b in person.sim.block_ids}
    for position in [(BIG, 0.0, 0.02), (0.0, 0.0, -0.5), (0.0, 0.0, 50.0), (5.0, 0.0, 0.02)]:
        person.on_block_pose(BlockPose(block_id="b01", position_m=position, quaternion_wxyz=UPRIGHT, moved_by="m"))
    person.on_block_pose(BlockPose(block_id="b02", position_m=on_cell(3, 3), quaternion_wxyz=UPRIGHT, moved_by="o"))
    person.apply_mirrors()
    person.sim.step(50)
    assert person.sim.block_pose("b01")[0] == pytest.approx(start["b01"][0], abs=1e-3), "the junk moved nothing"
    assert person.sim.block_cells()["b02"] == (3, 3), "a pose it can hold is mirrored"
    assert not person.sim.warnings()
    assert person.drops.dropped == 4
