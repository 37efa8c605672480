"""A mesh of Zenoh routers (`tessera router --listen EP --connect EP...`): a router per cell,
linked, so that a worker joins its cell's router and the service any. Real router processes on
loopback; the second starts first, so the link is retried until the first answers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from conftest import ROOT
from test_protocol_bus import free_endpoint, wait_for

from agents.bus import ZenohBus

ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def router(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "planner_service.cli", "router", *args], env=ENV, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def test_two_linked_routers_carry_puts_and_queries_between_their_clients_whichever_starts_first():
    cell_a, cell_b = free_endpoint(), free_endpoint()
    second = router("--listen", cell_b, "--connect", cell_a)  # before the router it links to
    time.sleep(1.0)
    first = router("--listen", cell_a)
    try:
        with ZenohBus(connect=cell_a) as worker, ZenohBus(connect=cell_b) as service:
            heard: list[bytes] = []
            worker.subscribe("tessera/agents/r1/**", lambda key, payload: heard.append(payload))
            worker.serve("tessera/agents/r1/profile", lambda _: b"r1's profile")
            assert wait_for(lambda: service.publish("tessera/agents/r1/sessions/x/tasks", b"task") or heard, 20), "no link"
            assert service.query("tessera/agents/r1/profile", timeout_s=2.0) == [b"r1's profile"]
    finally:
        for proc in (first, second):
            proc.send_signal(signal.SIGTERM)
        for proc in (first, second):
            proc.wait(timeout=10)
    said = second.stdout.read()
    assert f"linked to {cell_a}" in said and "Traceback" not in said, said


def test_a_mesh_under_a_users_file_without_the_routers_names_is_refused_in_words(tmp_path):
    users = tmp_path / "zenoh-users"
    users.write_text("planner:secret-one\n")
    out = subprocess.run(
        [sys.executable, "-m", "planner_service.cli", "router", "--listen", free_endpoint(), "--connect", free_endpoint(),
         "--zenoh-users", str(users)],
        env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode == 2 and "a mesh under --zenoh-users needs each router's name" in out.stderr, out.stderr


def test_a_mesh_under_a_users_file_carries_each_user_under_its_own_rules(tmp_path):
    """Each router signs its links in with its own line of the users file; a worker on one cell's
    router and the planner on the other hear each other, a worker still cannot write the planner's
    tasks (its own router holds it to its rules), and a session without credentials is refused."""
    from agents.credentials import Credentials, load_users

    out = subprocess.run(
        [sys.executable, "-m", "planner_service.cli", "router", "--new-users", str(tmp_path / "keys"), "--mesh-users", "router-a,router-b"],
        env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    users_file = tmp_path / "keys" / "zenoh-users"
    users = load_users(users_file)
    assert {"router-a", "router-b", "planner", "r1"} <= set(users)
    cell_a, cell_b = free_endpoint(), free_endpoint()
    mesh = ["--zenoh-users", str(users_file), "--mesh-users", "router-a,router-b"]
    second = router("--listen", cell_b, "--connect", cell_a, *mesh, "--zenoh-user", "router-b")
    first = router("--listen", cell_a, *mesh, "--zenoh-user", "router-a")
    try:
        with ZenohBus(connect=cell_a, credentials=Credentials("planner", users["planner"])) as planner, \
                ZenohBus(connect=cell_b, credentials=Credentials("r1", users["r1"])) as worker:
            events: list[bytes] = []
            tasks: list[bytes] = []
            planner.subscribe("tessera/missions/m1/events/*", lambda key, payload: events.append(payload))
            planner.subscribe("tessera/agents/*/tasks", lambda key, payload: tasks.append(payload))
            worker.subscribe("tessera/agents/r1/tasks", lambda key, payload: tasks.append(payload))
            assert wait_for(lambda: worker.publish("tessera/missions/m1/events/r1", b"done") or events, 20), "no link"
            assert wait_for(lambda: planner.publish("tessera/agents/r1/tasks", b"task") or b"task" in tasks, 10)
            tasks.clear()
            worker.publish("tessera/agents/h1/tasks", b"forged")
            time.sleep(1.0)
            assert b"forged" not in tasks, "a worker wrote a task through the mesh"
        try:
            ZenohBus(connect=cell_b, open_timeout_s=2).close()
            raise AssertionError("a session without credentials joined a router of the mesh")
        except Exception as exc:  # BusError: refused
            assert "cannot open" in str(exc), exc
    finally:
        for proc in (first, second):
            proc.send_signal(signal.SIGTERM)
        for proc in (first, second):
            proc.wait(timeout=10)
    said = " ".join(second.stdout.read().split())  # the console wraps long lines
    assert f"linked to {cell_a}" in said and "Traceback" not in said, said
