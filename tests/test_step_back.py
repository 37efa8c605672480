"""A lasting protective stop with nothing left to give the person (issue 25, docs/safety.md, "A
lasting stop"): the dispatcher asks the person on the bus to step back (`step_back` on their tasks
key), and the simulated person does: its hand, even one left over the arm's cell, draws back off
the table and rests there. Real MuJoCo scenes and a real dispatcher on an in-memory bus; the whole
loop over a router is tests/test_safety_e2e.py's."""

from __future__ import annotations

import math
import threading
import time

import pytest

import cp_models as cp
from agents.bus import InMemoryBus
from agents.human import HumanWorker
from agents.protocol import Keys, SimFault, StepBack, decode, encode
from planner_service.domain.world import default_world
from planner_service.execution.adaptation import Change
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.world_layout import world_layout
from planner_service.pipeline import plan
from sim.hand import STEP_BACK_M


def wait_for(what, timeout_s: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not what() and time.monotonic() < deadline:
        time.sleep(0.02)
    return bool(what())


def test_the_dispatcher_asks_the_person_on_their_tasks_key_and_reports_it():
    world = default_world()
    result = plan("Build the letter L within the grid", world, parameters=cp.SolveParameters(time_limit_s=2, workers=2, seed=0))
    hub = InMemoryBus.Hub()
    heard: list = []
    InMemoryBus(hub).subscribe(Keys.tasks("h1"), lambda key, payload: heard.append((key, decode(payload))))
    streamed: list[tuple[str, str]] = []
    d = Dispatcher(InMemoryBus(hub), result, mission_id="m-stepback", speed=0, on_ask=lambda p, t: streamed.append((p, t)))
    d.versions.learned("h1", ["2", "3", "4", "5", "6"])
    d.carry_out(Change(asks=[("h1", "r1", "h1, please step back from r1")]))
    assert wait_for(lambda: heard, 5.0)  # the in-memory bus delivers on a thread of its own
    asks = [(key, m) for key, m in heard if isinstance(m, StepBack)]
    assert asks == [(Keys.tasks("h1"), StepBack(mission_id="m-stepback", agent_id="h1", arm_id="r1", reason="h1, please step back from r1"))]
    assert streamed == [("h1", "h1, please step back from r1")], "and on the mission's stream"
    assert [(s["agent_id"], s["arm_id"]) for s in d.step_backs] == [("h1", "r1")], "and in the report"
    # A person's agent of version 5 has no such message: the mission's stream alone says it.
    d.versions.learned("h1", ["2", "3", "4", "5"])
    heard.clear()
    d.carry_out(Change(asks=[("h1", "r1", "again")]))
    time.sleep(0.3)
    assert not [m for _, m in heard if isinstance(m, StepBack)] and len(streamed) == 2


def test_a_simulated_person_asked_to_step_back_takes_its_hand_off_the_arms_cell_and_off_the_table():
    world = default_world()
    hub = InMemoryBus.Hub()
    planner = InMemoryBus(hub)
    person = HumanWorker(InMemoryBus(hub), world_layout(world), "h1", speed=1.0)
    stop = threading.Event()
    thread = threading.Thread(target=person.run, args=(stop,), daemon=True)
    thread.start()
    try:
        assert wait_for(lambda: planner.alive(Keys.alive_any("h1")) != [])
        cell = (1, 2)  # one of the arm's cells of the L; the person's hand is left there (up to 60 s)
        planner.publish(Keys.faults("h1"), encode(SimFault(agent_id="h1", kind="intrude", cell=cell, hold_s=60.0)))
        over = world.grid.cell_center_m(cell)
        assert wait_for(lambda: math.dist(person.hand_position()[:2], over) < 0.05), person.hand_position()
        time.sleep(0.5)
        assert math.dist(person.hand_position()[:2], over) < 0.05, "left there while nobody asks"
        # Someone else's ask is not this person's.
        planner.publish(Keys.tasks("h1", person.session), encode(StepBack(mission_id="m-1", agent_id="h2", arm_id="r1")))
        time.sleep(0.3)
        assert math.dist(person.hand_position()[:2], over) < 0.05
        asked = time.monotonic()
        planner.publish(
            Keys.tasks("h1", person.session), encode(StepBack(mission_id="m-1", agent_id="h1", arm_id="r1", reason="h1, please step back from r1"))
        )
        back = person.hand.stepped_back_m()
        assert wait_for(lambda: math.dist(person.hand_position(), back) < 0.005, 10.0), person.hand_position()
        took_s = time.monotonic() - asked
        human = world.agent("h1")
        # Off the table, STEP_BACK_M behind the shoulder, at once (the reach back and the step, a
        # second or two of paced time), and it stays there while idle.
        assert back[1] == human.base_m[1] - STEP_BACK_M and back[1] < -world.grid.size_m[1] / 2, back
        assert took_s < 5.0, took_s
        time.sleep(0.5)
        assert math.dist(person.hand_position(), back) < 0.005
    finally:
        stop.set()
        thread.join(10)


def test_a_hand_left_over_a_cell_is_an_intrusion_with_a_hold():
    from agents.faults import parse_fault

    spec = parse_fault("intrude:h1:2,1:30s@4done")
    assert (spec.kind, spec.agent, spec.cell, spec.hold_s, spec.after_done) == ("intrude", "h1", (2, 1), 30.0, 4)
    assert parse_fault("intrude:h1:2,1@3s").hold_s is None, "a moment's hold, as before"
    for bad in ("intrude:h1:2,1:0s@3s", "intrude:h1:2,1:601s@3s"):
        with pytest.raises(ValueError, match="hold"):
            parse_fault(bad)
