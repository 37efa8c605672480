"""The simulation's table sensing (agents/observer.py) on an in-memory bus: what it believes, what it
publishes and when, what its queryable answers."""

from __future__ import annotations

from agents.bus import InMemoryBus
from agents.observer import SimulatedSensing
from agents.protocol import BlockPose, Keys, SensedTable, TaskAssignment, TaskEvent, decode, encode
from planner_service.domain.world import default_world
from planner_service.execution.world_layout import world_layout

WORLD = default_world()


def pose(block: str, cell, moved_by: str) -> BlockPose:
    x, y = WORLD.grid.cell_center_m(cell)
    return BlockPose(block_id=block, position_m=(x, y, 0.02), quaternion_wxyz=(1.0, 0.0, 0.0, 0.0), moved_by=moved_by, cell=cell)


def assignment(block: str, agent: str, task: str = "place_0_0") -> TaskAssignment:
    x, y = WORLD.grid.cell_center_m((0, 0))
    b = next(b for b in WORLD.blocks if b.id == block)
    return TaskAssignment(
        mission_id="m-1",
        task_id=task,
        agent_id=agent,
        block_id=block,
        cell=(0, 0),
        block_position_m=b.position_m,
        cell_position_m=(x, y),
        planned_start_s=0.0,
        planned_duration_s=1.0,
    )


def test_the_sensing_believes_the_agent_whose_task_it_is_and_puts_any_other_claim_right():
    hub = InMemoryBus.Hub()
    bus, other = InMemoryBus(hub), InMemoryBus(hub)
    sensing = SimulatedSensing(bus, world_layout(WORLD), period_s=60)
    sensing.start()
    heard: list[tuple[str, BlockPose]] = []
    other.subscribe(Keys.block("*", Keys.OBSERVER), lambda key, payload: heard.append((key, decode(payload))))
    start = sensing.table().poses

    # h1 claims b02 on a cell: no task gave it b02. Not believed; the truth goes out at once.
    other.publish(Keys.block("b02", "h1"), encode(pose("b02", (1, 1), "h1")))
    hub.drain()
    hub.drain()
    assert sensing.disbelieved == 1
    assert [p for _, p in heard] == [next(p for p in start if p.block_id == "b02")]
    # The planner gives b02 to r1: r1's report of it is believed, on r1's key only.
    other.publish(Keys.tasks("r1", "s1"), encode(assignment("b02", "r1")))
    other.publish(Keys.block("b02", "h1"), encode(pose("b02", (1, 1), "r1")))  # on h1's key: not r1's report
    other.publish(Keys.block("b02", "r1"), encode(pose("b02", (2, 2), "r1")))
    hub.drain()
    table = {p.block_id: p for p in sensing.table().poses}
    assert table["b02"].cell == (2, 2) and sensing.disbelieved == 2
    # While r1 holds b02 (its task not yet done) and for SETTLE_S after the move, the whole-table
    # publication leaves b02 out; the others go out.
    published = sensing.publish_table()
    assert published == len(WORLD.blocks) - 1
    other.publish(Keys.events("m-1", "r1"), encode(TaskEvent(mission_id="m-1", task_id="place_0_0", agent_id="r1", event="done")))
    hub.drain()
    assert "b02" not in sensing.held
    # A move the simulation makes (the fault injector, on the observer's key) is the truth; the
    # sensing's own publications coming back change nothing.
    other.publish(Keys.block("b05", Keys.OBSERVER), encode(pose("b05", (4, 4), "h1")))
    hub.drain()
    assert {p.block_id: p for p in sensing.table().poses}["b05"].cell == (4, 4)
    # The queryable answers the whole table.
    (reply,) = other.query(Keys.SENSING)
    answer = decode(reply)
    assert isinstance(answer, SensedTable) and len(answer.poses) == len(WORLD.blocks)
    sensing.close()
