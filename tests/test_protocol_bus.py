"""The Zenoh protocol's messages, and both buses: in memory, and real zenoh sessions on loopback."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest
from conftest import ROOT
from pydantic import ValidationError

from agents.bus import InMemoryBus, ZenohBus
from agents.protocol import (
    PROTOCOL_VERSION,
    AgentProfile,
    BlockPose,
    FailureCode,
    Keys,
    LayoutRequest,
    PlanUpdate,
    Replan,
    TaskAssignment,
    TaskEvent,
    TaskRef,
    Therblig,
    common_version,
    decode,
    encode,
    json_schemas,
)


def free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def wait_for(predicate, timeout_s=10.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def test_round_trip_of_every_message():
    messages = [
        TaskAssignment(mission_id="m1", task_id="t1", agent_id="r1", block_id="b01", block_position_m=(0.1, 0.2),
                       cell=(1, 2), cell_position_m=(0.0, 0.0), planned_start_s=0, planned_duration_s=5,
                       therbligs=[Therblig(name="grasp", mean_s=0.8, sigma_s=0.2)]),
        TaskEvent(mission_id="m1", task_id="t1", agent_id="r1", event="done"),
        BlockPose(block_id="b01", position_m=(0, 0, 0.02), quaternion_wxyz=(1, 0, 0, 0), moved_by="r1", cell=(3, 4)),
        AgentProfile(agent_id="r1", kind="manipulator", base_m=(0, 0.5), reach_m=0.7, payload_kg=3),
    ]
    for m in messages:
        payload = encode(m)
        assert json.loads(payload)["schema_version"] == PROTOCOL_VERSION
        assert decode(payload) == m


def test_readers_ignore_unknown_fields_but_code_cannot_invent_them():
    """Version 3: a field a later version adds is ignored on reading; code that builds a message with a
    field that does not exist is refused; protocol 1 (the old events key) is not spoken."""
    data = json.loads(encode(TaskEvent(mission_id="m", task_id="t", agent_id="a", event="started")))
    read_back = decode(json.dumps({**data, "colour": "red", "schema_version": "4"}))
    assert isinstance(read_back, TaskEvent) and read_back.event == "started" and not hasattr(read_back, "colour")
    with pytest.raises(ValidationError, match="no field 'colour'"):
        TaskEvent(mission_id="m", task_id="t", agent_id="a", event="started", colour="red")
    with pytest.raises(ValidationError):
        decode(json.dumps({**data, "schema_version": "1"}))
    with pytest.raises(ValidationError):  # an id that would break a key expression
        decode(json.dumps({**data, "agent_id": "r1/../h1"}))


def test_a_version_2_peer_gets_version_2_messages():
    """The planner speaks the highest version both sides list; to a version 2 agent it writes
    schema_version 2 everywhere and leaves out the fields version 3 added."""
    event = TaskEvent(mission_id="m", task_id="place_1_2", agent_id="r1", event="failed", reason="slipped",
                      code=FailureCode.GRASP_FAILED)
    v2 = json.loads(encode(event, "2"))
    assert v2["schema_version"] == "2" and "code" not in v2 and v2["reason"] == "slipped"
    assert decode(encode(event)).failure is FailureCode.GRASP_FAILED
    assert decode(json.dumps(v2)).failure is FailureCode.OTHER  # version 2 has no code
    cancelled = decode(json.dumps({**v2, "reason": "cancelled"}))
    assert cancelled.failure is FailureCode.CANCELLED  # the word version 2 documents
    update = PlanUpdate(mission_id="m", revision=1, tasks=[], replan=Replan(
        at_s=1, reason="late", decision="shift", makespan_before_s=1, makespan_after_s=2, plan_time_s=1.5))
    nested = json.loads(encode(update, "2"))
    assert nested["replan"]["schema_version"] == "2" and "plan_time_s" not in nested["replan"]
    assert common_version(None) == "2" and common_version(["2", "3"]) == "3" and common_version(["2", "3", "7"]) == "3"
    assert common_version(["2", "3", "4", "7"]) == "4"
    with pytest.raises(ValueError):
        encode(LayoutRequest(), "2")  # a version 3 message has no version 2 form


@pytest.mark.parametrize("wire,kind,cell,block,round_,attempt", [
    ("place_3_6", "place", (3, 6), None, 1, 1),
    ("place_3_6-2", "place", (3, 6), None, 2, 1),
    ("place_10_0-2.3", "place", (10, 0), None, 2, 3),
    ("clear_b07", "clear", None, "b07", 1, 1),
    ("clear_b_07-3.2", "clear", None, "b_07", 3, 2),
])
def test_a_task_ref_has_one_wire_form(wire, kind, cell, block, round_, attempt):
    ref = TaskRef.parse(wire)
    assert (ref.kind, ref.cell, ref.block, ref.round, ref.attempt) == (kind, cell, block, round_, attempt)
    assert ref.wire == wire and TaskRef.parse(ref.next_attempt().wire).attempt == attempt + 1
    assert TaskRef.parse(ref.next_round().wire) == TaskRef(kind, cell, block, round_ + 1, 1)


@pytest.mark.parametrize("wire", ["place_3", "place_a_b", "clear_", "clear_b-1-2", "place_1_2.0", "t1", "place_1_2.x"])
def test_a_string_that_is_no_task_ref_is_refused(wire):
    with pytest.raises(ValueError):
        TaskRef.parse(wire)
    assert TaskRef.parse_or_none(wire) is None


def test_schema_export_covers_every_message_and_key():
    schemas = json_schemas()
    assert set(schemas["messages"]) >= {"task_assignment", "task_event", "block_pose", "agent_profile", "world_layout"}
    assert "tessera/agents/{agent}/alive" in schemas["keys"]
    out = subprocess.run([sys.executable, "-m", "planner_service.cli", "protocol", "--schema"], capture_output=True,
                         text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 0 and json.loads(out.stdout)["protocol_version"] == PROTOCOL_VERSION


@pytest.mark.parametrize("expr,key,ok", [
    ("tessera/agents/*/alive", "tessera/agents/r1/alive", True),
    ("tessera/agents/*/alive", "tessera/agents/r1/tasks", False),
    ("tessera/**", "tessera/world/blocks/b01", True),
    ("tessera/world/blocks/*", "tessera/world/blocks", False),
    ("tessera/missions/*/events/*", "tessera/missions/m1/events/r1", True),
    ("tessera/missions/m1/events/*", "tessera/missions/m1/events", False),
])
def test_the_in_memory_bus_matches_keys_as_zenoh_does(expr, key, ok):
    hub = InMemoryBus.Hub()
    with InMemoryBus(hub) as bus:
        got = []
        bus.subscribe(expr, lambda k, p: got.append(k))
        bus.publish(key, b"x")
        hub.drain()
        assert (got == [key]) is ok
    assert Keys.agent_of("tessera/agents/h2/alive") == "h2"


def test_in_memory_bus_pub_sub_liveliness_and_queries():
    hub = InMemoryBus.Hub()
    with InMemoryBus(hub) as a, InMemoryBus(hub) as b:
        got, alive = [], []
        a.subscribe("tessera/world/blocks/*", lambda k, p: got.append((k, p)))
        a.watch_liveliness(Keys.ALIVE_ALL, lambda k, up: alive.append((k, up)))
        token = b.declare_token(Keys.alive("r1"))
        b.serve(Keys.LAYOUT, lambda q: b"layout:" + q)
        b.publish(Keys.block("b01"), b"pose")
        hub.drain()
        assert got == [("tessera/world/blocks/b01", b"pose")]
        assert a.alive(Keys.ALIVE_ALL) == ["tessera/agents/r1/alive"]
        assert a.query(Keys.LAYOUT, b"?") == [b"layout:?"]
        token.close()
        hub.drain()
        assert alive == [("tessera/agents/r1/alive", True), ("tessera/agents/r1/alive", False)]


def test_zenoh_router_and_client_in_one_process():
    endpoint = free_endpoint()
    with ZenohBus(listen=endpoint) as router, ZenohBus(connect=endpoint) as client:
        got, alive = [], []
        router.subscribe(Keys.BLOCKS_ALL, lambda k, p: got.append(json.loads(p)["block_id"]))
        router.watch_liveliness(Keys.ALIVE_ALL, lambda k, up: alive.append((Keys.agent_of(k), up)))
        router.serve(Keys.LAYOUT, lambda q: b'{"ok": true}')
        token = client.declare_token(Keys.alive("h1"))
        assert wait_for(lambda: ("h1", True) in alive)
        assert client.query(Keys.LAYOUT) == [b'{"ok": true}']
        client.publish(Keys.block("b07"), encode(BlockPose(block_id="b07", position_m=(0, 0, 0.02),
                                                           quaternion_wxyz=(1, 0, 0, 0), moved_by="h1")))
        assert wait_for(lambda: got == ["b07"])
        token.close()
        assert wait_for(lambda: ("h1", False) in alive)


CHILD = """
import sys, threading, time
from agents.bus import ZenohBus
from agents.protocol import Keys
with ZenohBus(connect=sys.argv[1]) as bus:
    bus.subscribe(Keys.tasks("r9"), lambda k, p: None)  # a callback subscriber: the exit-hang case
    bus.declare_token(Keys.alive("r9"))
    print("ready", flush=True)
    time.sleep(float(sys.argv[2]))
print("closed", flush=True)
"""


def test_liveliness_across_processes_appears_and_vanishes_when_killed():
    endpoint = free_endpoint()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with ZenohBus(listen=endpoint) as router:
        events = []
        router.watch_liveliness(Keys.ALIVE_ALL, lambda k, up: events.append((Keys.agent_of(k), up)))
        child = subprocess.Popen([sys.executable, "-c", CHILD, endpoint, "60"], env=env, stdout=subprocess.PIPE, text=True)
        try:
            assert child.stdout.readline().strip() == "ready"
            assert wait_for(lambda: ("r9", True) in events)
            assert router.alive(Keys.ALIVE_ALL) == [Keys.alive("r9")]
            child.send_signal(signal.SIGKILL)
            t0 = time.monotonic()
            assert wait_for(lambda: ("r9", False) in events, timeout_s=5)
            assert time.monotonic() - t0 < 5
        finally:
            child.kill()
            child.wait()


def test_a_process_with_callback_subscribers_exits_cleanly():
    endpoint = free_endpoint()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    with ZenohBus(listen=endpoint):
        proc = subprocess.run([sys.executable, "-c", CHILD, endpoint, "0.2"], env=env, capture_output=True, text=True,
                              timeout=30)
    assert proc.returncode == 0 and proc.stdout.split() == ["ready", "closed"]


def test_the_protocol_document_covers_every_key_and_message():
    doc = (ROOT / "docs" / "protocol.md").read_text()
    schemas = json_schemas()
    for key in schemas["keys"]:
        assert f"`{key}`" in doc, f"docs/protocol.md does not describe {key}"
    for message in schemas["messages"]:
        assert f"`{message}`" in doc, f"docs/protocol.md does not describe the {message} message"


def test_the_worlds_ids_are_the_protocols_key_safe_ids():
    from agents.protocol import BLOCK_ID_PATTERN, ID_PATTERN
    from planner_service.domain import world

    assert world.BLOCK_ID_PATTERN == BLOCK_ID_PATTERN and world.STOCK_ID_PATTERN == ID_PATTERN
    with pytest.raises(ValidationError):
        world.Block(id="b-1", stock="s", position_m=(0, 0))  # '-' would make clear_b-1-2 ambiguous
    with pytest.raises(ValidationError):
        world.StockArea(id="a/b", side="human", center_m=(0, 0), size_m=(0.1, 0.1))
