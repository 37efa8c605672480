"""The simulated workers' own behaviour: sampled human durations, pacing, and a worker in a thread
driving its real MuJoCo scene over an in-memory bus."""

from __future__ import annotations

import math
import random
import statistics
import threading
import time

import pytest

from agents.bus import InMemoryBus
from agents.human import HumanWorker, sample_durations
from agents.manipulator import ManipulatorWorker
from agents.pacing import Pacer
from agents.protocol import BlockPose, ClearAssignment, Keys, SimFault, TaskAssignment, TaskEvent, Therblig, decode, encode
from planner_service.domain.durations import estimate_task
from planner_service.domain.world import default_world
from planner_service.execution.world_layout import world_layout


def test_sampled_human_durations_follow_the_model():
    model = [Therblig(name="transport_empty", mean_s=1.2, sigma_s=0.2), Therblig(name="grasp", mean_s=0.8, sigma_s=0.25),
             Therblig(name="transport_loaded", mean_s=1.0, sigma_s=0.15), Therblig(name="release", mean_s=0.5, sigma_s=0.15),
             Therblig(name="return", mean_s=1.1, sigma_s=0.2)]
    rng = random.Random(7)
    draws = [sample_durations(model, rng) for _ in range(4000)]
    for t in model:
        values = [d[t.name] for d in draws]
        assert abs(statistics.mean(values) - t.mean_s) < 0.02
        assert abs(statistics.stdev(values) - t.sigma_s) < 0.02
        assert min(values) >= 0.1 * t.mean_s
    totals = [sum(d.values()) for d in draws]
    # The plan books mean + 1.28 sigma (p_min 0.9): about 90% of draws finish within it.
    mean = sum(t.mean_s for t in model)
    sigma = sum(t.sigma_s**2 for t in model) ** 0.5
    within = sum(total <= mean + 1.2816 * sigma for total in totals) / len(totals)
    assert 0.87 < within < 0.93
    assert sample_durations(model, random.Random(1)) == sample_durations(model, random.Random(1))


class ManualClock:
    """A clock that only moves when the code under test sleeps (or the test advances it)."""

    def __init__(self):
        self.now, self.slept = 0.0, []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds


def test_pacer_runs_at_the_requested_speed():
    clock = ManualClock()
    pacer = Pacer(speed=10.0, clock=clock, sleep=clock.sleep)
    pacer.start(0.0)
    for step in range(1, 51):
        pacer(step * 0.01)  # half a second of sim time
    assert clock.now == pytest.approx(0.05)  # a twentieth of a second of wall time: 10x real time
    assert len(clock.slept) == 50
    clock.now += 1.0  # the simulation fell behind the wall clock: no sleeping to catch up backwards
    pacer(0.6)
    assert len(clock.slept) == 50

    fast = Pacer(speed=0, clock=clock, sleep=clock.sleep)
    fast.start(0.0)
    fast(100.0)
    assert len(clock.slept) == 50  # flat out never sleeps


def test_the_pacer_ticks_at_most_once_per_period():
    clock, ticks = ManualClock(), []
    pacer = Pacer(speed=1.0, tick=lambda: ticks.append(clock.now), period_s=0.2, clock=clock, sleep=clock.sleep)
    pacer.start(0.0)
    for step in range(1, 101):
        pacer(step * 0.01)
    assert 4 <= len(ticks) <= 5 and all(b - a >= 0.2 - 1e-9 for a, b in zip(ticks, ticks[1:]))


def assignment(world, agent_id, block_id, cell, mission="m-test"):
    agent = world.agent(agent_id)
    block = next(b for b in world.blocks if b.id == block_id)
    xy = world.grid.cell_center_m(cell)
    est = estimate_task(agent, block.position_m, xy)
    return TaskAssignment(mission_id=mission, task_id=f"place_{cell[0]}_{cell[1]}", agent_id=agent_id, block_id=block_id,
                          block_position_m=block.position_m, cell=cell, cell_position_m=xy, planned_start_s=0,
                          planned_duration_s=est.duration_s,
                          therbligs=[Therblig(name=n, mean_s=m, sigma_s=s) for n, m, s in est.therbligs])


def make_worker(kind: str, bus: InMemoryBus, layout, agent_id: str, *, speed: float):
    # No safety monitor joins these in-memory buses: an arm that waited for one would stop itself
    # (agents/safety/governor.py) and fail its task; the monitor's own tests are tests/test_safety*.py.
    if kind == "manipulator":
        return ManipulatorWorker(bus, layout, agent_id, speed=speed, safety=False)
    return HumanWorker(bus, layout, agent_id, speed=speed)


@pytest.mark.parametrize("kind,agent_id,block_id,cell", [("manipulator", "r1", "b01", (2, 1)), ("human", "h1", "b02", (5, 6))])
def test_a_worker_places_a_block_and_reports_it(kind, agent_id, block_id, cell):
    world = default_world()
    layout = world_layout(world)
    hub = InMemoryBus.Hub()
    planner = InMemoryBus(hub)
    events, poses = [], []
    planner.subscribe(Keys.mission_events("m-test"), lambda k, p: events.append(decode(p)))
    planner.subscribe(Keys.BLOCKS_ALL, lambda k, p: poses.append(decode(p)))
    worker = make_worker(kind, InMemoryBus(hub), layout, agent_id, speed=0)
    stop = threading.Event()
    thread = threading.Thread(target=worker.run, args=(stop,), daemon=True)
    thread.start()
    deadline = time.monotonic() + 10
    while planner.alive(Keys.alive_any(agent_id)) == [] and time.monotonic() < deadline:
        time.sleep(0.01)
    profile = planner.query(Keys.profile(agent_id))
    assert decode(profile[0]).kind == kind
    # A valid pose of a block this table does not have (it failed the next task, issue 14): ignored.
    planner.publish(Keys.block("b99"), encode(BlockPose(block_id="b99", position_m=(0.0, 0.0, 0.02),
                                                        quaternion_wxyz=(1, 0, 0, 0), moved_by="observer")))
    planner.publish(Keys.tasks(agent_id, worker.session), encode(assignment(world, agent_id, block_id, cell)))
    deadline = time.monotonic() + 60
    while not any(isinstance(e, TaskEvent) and e.event in ("done", "failed") for e in events) and time.monotonic() < deadline:
        time.sleep(0.05)
    stop.set()
    thread.join(5)
    assert [e.event for e in events] == ["accepted", "started", "done"], [e.reason for e in events]
    (pose,) = [p for p in poses if isinstance(p, BlockPose) and p.moved_by == agent_id]
    assert pose.block_id == block_id and pose.moved_by == agent_id and tuple(pose.cell) == cell
    cx, cy = world.grid.cell_center_m(cell)
    assert abs(pose.position_m[0] - cx) < 0.015 and abs(pose.position_m[1] - cy) < 0.015


class Rig:
    """One simulated worker in a thread on an in-memory bus, and the planner's side of that bus."""

    def __init__(self, kind: str, agent_id: str, world=None, speed: float = 0):
        self.world = world or default_world()
        self.hub = InMemoryBus.Hub()
        self.planner = InMemoryBus(self.hub)
        self.events, self.poses = [], []
        self.planner.subscribe(Keys.mission_events("m-test"), lambda k, p: self.events.append(decode(p)))
        self.planner.subscribe(Keys.BLOCKS_ALL, lambda k, p: self.poses.append(decode(p)))
        self.worker = make_worker(kind, InMemoryBus(self.hub), world_layout(self.world), agent_id, speed=speed)
        self.agent_id, self.stop = agent_id, threading.Event()
        self.thread = threading.Thread(target=self.worker.run, args=(self.stop,), daemon=True)

    def __enter__(self) -> Rig:
        self.thread.start()
        deadline = time.monotonic() + 10
        while self.planner.alive(Keys.alive_any(self.agent_id)) == [] and time.monotonic() < deadline:
            time.sleep(0.01)
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join(5)

    def send(self, message, *, ended: int = 1) -> list[TaskEvent]:
        """Publish a task (or a fault) and wait until `ended` tasks have ended."""
        key = Keys.faults(self.agent_id) if isinstance(message, SimFault) else Keys.tasks(self.agent_id, self.worker.session)
        self.planner.publish(key, encode(message))
        deadline = time.monotonic() + 60
        while sum(e.event in ("done", "failed") for e in self.events) < ended and time.monotonic() < deadline:
            time.sleep(0.05)
        return self.events

    def took(self, task_id: str) -> float:
        """The task's sim-time duration, from its own events."""
        mine = {e.event: e.sim_time_s for e in self.events if e.task_id == task_id}
        return mine["done" if "done" in mine else "failed"] - mine["started"]


def test_a_worker_clears_a_stray_block_back_to_a_stock_slot():
    with Rig("manipulator", "r1") as rig:
        world, block = rig.world, rig.world.blocks[0]
        cell_xy = world.grid.cell_center_m((2, 2))
        # The table's sensing reports the block on [2, 2]: the worker mirrors it into its own scene.
        rig.planner.publish(Keys.block(block.id), encode(BlockPose(
            block_id=block.id, position_m=(*cell_xy, 0.02), quaternion_wxyz=(1, 0, 0, 0), moved_by=Keys.OBSERVER)))
        rig.hub.drain()
        clear = ClearAssignment(mission_id="m-test", task_id="clear_b01", agent_id="r1", block_id=block.id,
                                block_position_m=cell_xy, destination_m=block.position_m, stock_id=block.stock,
                                planned_start_s=0, planned_duration_s=5.0)
        events = rig.send(clear)
    assert [e.event for e in events] == ["accepted", "started", "done"], [e.reason for e in events]
    pose = [p for p in rig.poses if p.moved_by == "r1"][-1]
    assert math.dist(pose.position_m[:2], block.position_m) < 0.015 and pose.cell is None


@pytest.mark.parametrize("kind,agent_id,block_id,cell", [("manipulator", "r1", "b03", (2, 2)), ("human", "h1", "b04", (5, 5))])
def test_an_injected_drop_fails_the_next_grasp_and_the_block_falls_back(kind, agent_id, block_id, cell):
    with Rig(kind, agent_id) as rig:
        rig.send(SimFault(agent_id=agent_id, kind="drop"), ended=0)
        rig.hub.drain()
        events = rig.send(assignment(rig.world, agent_id, block_id, cell))
        assert events[-1].event == "failed" and "injected fault" in events[-1].reason
        pose = [p for p in rig.poses if p.moved_by == agent_id][-1]
        start = next(b.position_m for b in rig.world.blocks if b.id == block_id)
        assert math.dist(pose.position_m[:2], start) < 0.02 and abs(pose.position_m[2] - 0.02) < 0.005
        again = assignment(rig.world, agent_id, block_id, cell).model_copy(update={"task_id": "retry"})
        assert rig.send(again, ended=2)[-1].event == "done"  # the drop was for one grasp only


@pytest.mark.parametrize("kind,agent_id,block_id,cell", [("manipulator", "r1", "b05", (3, 1)), ("human", "h1", "b06", (4, 6))])
def test_an_injected_slowdown_multiplies_the_time_a_task_takes(kind, agent_id, block_id, cell):
    with Rig(kind, agent_id) as rig:
        rig.send(SimFault(agent_id=agent_id, kind="slow", factor=3.0), ended=0)
        rig.hub.drain()
        task = assignment(rig.world, agent_id, block_id, cell)
        assert rig.send(task)[-1].event == "done"
    # The arm idles twice its working time at home; the person's every step takes three times as long
    # (the booked time is the person's 90% quantile, so three means take about 2.4 times it).
    assert rig.took(task.task_id) > 2.2 * task.planned_duration_s


def test_a_worker_that_joins_late_starts_from_the_live_table():
    """The planner's tessera/world/layout serves the live table too (protocol 3): a worker that
    joins after blocks were moved puts them where they are, not back in the stocks; an agent that
    asks in version 2 (an empty query) gets the version 2 layout, stock positions only."""
    from agents.protocol import LayoutRequest, WorldLayout, read
    from agents.world_source import fetch_world_layout
    from planner_service.execution.live_table import LiveTable
    from planner_service.execution.world_layout import layout_server

    world = default_world()
    table = LiveTable(world)
    moved = world.blocks[0]
    x, y = world.grid.cell_center_m((3, 4))
    table.update(BlockPose(block_id=moved.id, position_m=(x, y, moved.size_m / 2), quaternion_wxyz=(1, 0, 0, 0),
                           moved_by="observer", cell=(3, 4)))
    hub = InMemoryBus.Hub()
    planner, worker_bus = InMemoryBus(hub), InMemoryBus(hub)
    planner.serve(Keys.LAYOUT, layout_server(world, table))
    layout = fetch_world_layout(worker_bus)
    assert layout.schema_version == "6" and [p.block_id for p in layout.table] == [moved.id]
    worker = HumanWorker(worker_bus, layout, "h1")
    position, _ = worker.sim.block_pose(moved.id)
    assert math.dist(position[:2], (x, y)) < 1e-6  # where the table has it, not its stock slot
    untouched = world.blocks[1]
    assert math.dist(worker.sim.block_pose(untouched.id)[0][:2], untouched.position_m) < 1e-6
    old = read(WorldLayout, planner_reply := worker_bus.query(Keys.LAYOUT)[0])
    assert old.schema_version == "2" and b'"table"' not in planner_reply
    assert encode(LayoutRequest(), "3")  # what a version 3 agent asks with
