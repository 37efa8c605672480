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


def test_a_mesh_under_a_users_file_is_refused_in_words(tmp_path):
    users = tmp_path / "zenoh-users"
    users.write_text("planner:secret-one\n")
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "planner_service.cli",
            "router",
            "--listen",
            free_endpoint(),
            "--connect",
            free_endpoint(),
            "--zenoh-users",
            str(users),
        ],
        env=ENV,
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and "--connect with --zenoh-users is not supported yet" in out.stderr, out.stderr
