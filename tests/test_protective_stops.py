"""The planner hears the safety monitor (issue 25): a protective stop is a delay that shifts the
plan, and a cell a person reaches for again is re-allocated to that person (without a bus); the
dispatcher's watch hears each change of an arm's mode once (an in-memory bus)."""

from __future__ import annotations

import time

import pytest

import cp_models as cp
from agents.bus import InMemoryBus
from agents.protocol import BodySphere, Keys, SafetyCommand, SafetyPose, encode
from planner_service.domain.status import RepairDecision, RepairReason, TaskStatus
from planner_service.domain.world import default_world
from planner_service.execution.adaptation import Adaptation, Change
from planner_service.execution.clock import PlanClock
from planner_service.execution.live_table import LiveTable
from planner_service.execution.plan_state import PlanState
from planner_service.execution.protective_stops import LASTING_S, ProtectiveStops
from planner_service.execution.repairs import RepairContext, compute, snapshot
from planner_service.execution.revision_check import check_revision
from planner_service.execution.safety_watch import SafetyWatch
from planner_service.pipeline import plan

PARAMS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
REPAIR = cp.SolveParameters(time_limit_s=1, workers=2, seed=0)


@pytest.fixture(scope="module")
def lab():
    world = default_world()
    return world, plan("Build the letter L within the grid", world, parameters=PARAMS)


class Clock:
    """The mission clock, moved by hand."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


def start(world, result):
    state = PlanState.from_schedule(result.problem, result.schedule, PlanClock(0))
    a = Adaptation(RepairContext(world, result.problem, REPAIR), state, LiveTable(world), list(result.target_cells), threshold=0.1, clock=lambda: 0.0)
    a.available = {x.id for x in world.agents}
    clock = Clock()
    return a, ProtectiveStops(world, a, clock), clock


def command(mode: str, person: str | None = "h1", arm: str = "r1") -> SafetyCommand:
    return SafetyCommand(
        arm_id=arm,
        mode=mode,
        speed_scale={"full": 1.0, "reduced": 0.3, "stop": 0.0}[mode],
        seq=0,
        monitor="m",
        wall_time_s=time.time(),
        person=person,
        separation_m=0.05,
        protective_distance_m=0.2,
    )


def hand_over(world, cell) -> list[tuple[float, float, float]]:
    x, y = world.grid.cell_center_m(cell)
    return [(x + 0.01, y - 0.01, 0.05)]


def test_a_protective_stop_is_a_delay_of_the_task_under_way_and_shifts_the_plan(lab):
    world, result = lab
    a, stops, clock = start(world, result)
    record = next(r for r in a.state.ordered() if r.agent_id == "r1")
    a.state.move(record, TaskStatus.RELEASED)
    a.state.move(record, TaskStatus.STARTED)
    record.plan_start_s = 0.0
    before = a.state.makespan_s
    assert stops.heard(command("stop"), []).replans == []  # the stop begins: nothing known of its length yet
    clock.now_s = 0.3
    assert stops.heard(command("reduced"), []).replans == [], "a short halt is absorbed"
    assert stops.heard(command("stop"), []).replans == []
    clock.now_s = 4.3
    change = stops.heard(command("full"), [])
    (replan,) = change.replans
    assert replan.reason == RepairReason.PROTECTIVE_STOP and replan.decision == RepairDecision.SHIFT
    assert "r1 held 4.0 s by a protective stop" in replan.detail
    assert record.held_s == pytest.approx(4.0)
    assert record.planned_end_s >= record.booked_s + 4.0 - 1e-3, "the task under way ends later by the time held"
    assert a.state.makespan_s >= before
    assert check_revision(a.state) == []


def test_a_cell_contested_again_is_re_allocated_to_the_person_who_keeps_reaching_for_it(lab):
    world, result = lab
    a, stops, clock = start(world, result)
    # The arm's last task in the plan (not under way) is the cell the person reaches for.
    record = [r for r in a.state.ordered() if r.agent_id == "r1" and r.cell is not None][-1]
    a.state.move(record, TaskStatus.RELEASED)  # already sent: it must be withdrawn from the arm
    sent = record.wire_id
    hands = hand_over(world, record.cell)
    first = stops.heard(command("stop"), far := hand_over(world, (6, 0)))
    assert first.repair is None and stops.watch({"h1": hands}).repair is None, "once is not yet a claim on the cell"
    clock.now_s = 1.0
    stops.heard(command("reduced"), hands)
    assert stops.heard(command("stop"), hands).repair is None, "a creep and a stop again under the same hand: one reach"
    clock.now_s = 2.0
    stops.heard(command("full"), hands)
    assert stops.watch({"h1": far}).repair is None  # the hand left: that reach is over
    clock.now_s = 9.0
    second = stops.heard(command("stop"), hands)
    assert second.repair is not None and second.repair.reason == RepairReason.PROTECTIVE_STOP
    assert second.withdraw == [("r1", sent)] and record.status == TaskStatus.WAITING
    assert stops.contested[("r1", tuple(record.cell), "h1")] == 2
    assert "h1 reached for" in second.repair.detail and "given to h1" in second.repair.detail
    job = snapshot(a.ctx, a.state, a.table.snapshot(), a.available, (second.repair,))
    change = a.repaired(job, compute(job, dict(a.ctx.lost)), 0.1)
    (replan,) = change.replans
    assert replan.reason == RepairReason.PROTECTIVE_STOP and replan.decision == RepairDecision.REALLOCATE
    moved = next(r for r in a.state.unfinished() if r.cell == record.cell)
    assert moved.agent_id == "h1", "the cell is the person's now"
    assert stops.given == [(tuple(record.cell), "h1")]
    assert check_revision(a.state) == []


def test_a_task_under_way_stays_with_the_arm_and_a_stop_with_nobody_near_contests_nothing(lab):
    world, result = lab
    a, stops, clock = start(world, result)
    record = next(r for r in a.state.ordered() if r.agent_id == "r1" and r.cell is not None)
    a.state.move(record, TaskStatus.RELEASED)
    a.state.move(record, TaskStatus.STARTED)
    hands = hand_over(world, record.cell)
    for _ in range(3):
        clock.now_s += 10.0
        assert stops.heard(command("stop"), hands).repair is None
        stops.heard(command("full"), hands)
        stops.watch({"h1": []})
    assert record.agent_id == "r1" and stops.given == []
    other = next(r for r in a.state.ordered() if r.agent_id == "r1" and r.status == TaskStatus.WAITING and r.cell is not None)
    for _ in range(3):
        clock.now_s += 10.0
        assert stops.heard(command("stop", person=None), hand_over(world, other.cell)).repair is None
        stops.heard(command("full", person=None), [])
        assert stops.watch({"h1": hand_over(world, other.cell)}).repair is None, "no arm held by h1"


def test_the_watch_hands_the_dispatcher_each_change_of_mode_once_and_where_the_hands_were():
    hub = InMemoryBus.Hub()
    monitor, arm, person = InMemoryBus(hub), InMemoryBus(hub), InMemoryBus(hub)
    watch = SafetyWatch(InMemoryBus(hub))
    watch.start()
    # An arm's first command is a stop until the monitor sees it: not a change.
    for mode in ("stop", "reduced", "reduced", "full", "stop", "stop", "full"):
        monitor.publish(Keys.safety_command("r1"), encode(command(mode)))
    person.publish(
        Keys.pose("h1"),
        encode(
            SafetyPose(
                agent_id="h1",
                kind="human",
                seq=1,
                wall_time_s=time.time(),
                hands=[BodySphere(name="right", center_m=(0.1, 0.2, 0.05), radius_m=0.05)],
            )
        ),
    )
    arm.publish(Keys.pose("h2"), encode(SafetyPose(agent_id="h1", kind="human", seq=1, wall_time_s=time.time())))  # not its key: dropped
    hub.drain()
    assert [c.mode for c in watch.take_changes()] == ["reduced", "full", "stop", "full"]
    assert watch.take_changes() == [] and watch.stops == {"r1": 1}
    assert watch.hands == {"h1": [(0.1, 0.2, 0.05)]}
    watch.close()


def test_a_lasting_stop_with_its_person_idle_gives_the_arm_s_next_task_to_them(lab):
    """The stall of docs/safety.md: the arm creeps towards the person at rest and stops; nobody
    moves. LASTING_S into the stop the arm's first task not yet started goes to the person (they
    move, the stop lifts), once a stop."""
    world, result = lab
    a, stops, clock = start(world, result)
    held = next(r for r in a.state.ordered() if r.agent_id == "r1" and r.cell is not None)
    a.state.move(held, TaskStatus.RELEASED)
    a.state.move(held, TaskStatus.STARTED)  # under way: the arm finishes it once the person has left
    # The person has no task under way (theirs wait on others): at rest.
    rest = hand_over(world, (6, 0))  # the resting hand: over none of the arm's cells
    assert stops.heard(command("stop"), rest).repair is None
    clock.now_s = LASTING_S - 0.1
    assert stops.watch({"h1": rest}).repair is None, "not lasting yet"
    clock.now_s = LASTING_S + 0.1
    change = stops.watch({"h1": rest})
    assert change.repair is not None and change.repair.reason == RepairReason.PROTECTIVE_STOP
    assert "lasting protective stop" in change.repair.detail and "given to h1" in change.repair.detail
    assert held.agent_id == "r1" and held.status == TaskStatus.STARTED, "the task under way is the arm's"
    ((cell, person),) = stops.given
    assert person == "h1" and cell != tuple(held.cell)
    job = snapshot(a.ctx, a.state, a.table.snapshot(), a.available, (change.repair,))
    (replan,) = a.repaired(job, compute(job, dict(a.ctx.lost)), 0.1).replans
    assert replan.decision == RepairDecision.REALLOCATE
    assert next(r for r in a.state.unfinished() if tuple(r.cell or ()) == cell).agent_id == "h1"
    assert check_revision(a.state) == []
    clock.now_s += 10.0
    assert stops.watch({"h1": rest}) == Change(), "once a stop"


def test_a_lasting_stop_with_nothing_left_to_give_asks_the_person_to_step_back_once(lab):
    world, result = lab
    a, stops, clock = start(world, result)
    arm_tasks = [r for r in a.state.ordered() if r.agent_id == "r1"]
    for r in a.state.unfinished():
        if r.agent_id == "h1" or r is not arm_tasks[-1]:
            a.state.move(r, TaskStatus.DONE)
    last = arm_tasks[-1]
    a.state.move(last, TaskStatus.RELEASED)
    a.state.move(last, TaskStatus.STARTED)  # the arm's last task, under way beside the person's rest
    rest = hand_over(world, (6, 0))
    stops.heard(command("stop"), rest)
    clock.now_s = LASTING_S
    change = stops.watch({"h1": rest})
    assert change.repair is None and change.withdraw == []
    ((person, arm, text),) = change.asks
    assert person == "h1" and arm == "r1" and "please step back from r1" in text and "held 3.0 s" in text
    clock.now_s += 5.0
    assert stops.watch({"h1": rest}).asks == [], "once a stop"
    stops.heard(command("full"), rest)  # lifted
    stops.heard(command("stop"), rest)  # a new stop
    clock.now_s += LASTING_S
    assert len(stops.watch({"h1": rest}).asks) == 1, "a new stop may ask again"


def test_a_stop_lasting_while_its_person_works_is_left_alone(lab):
    world, result = lab
    a, stops, clock = start(world, result)
    mine = next(r for r in a.state.ordered() if r.agent_id == "h1")
    a.state.move(mine, TaskStatus.RELEASED)
    a.state.move(mine, TaskStatus.STARTED)
    stops.heard(command("stop"), [])
    clock.now_s = 2 * LASTING_S
    assert stops.watch({"h1": hand_over(world, (6, 0))}) == Change(), "a working person moves by themselves"
