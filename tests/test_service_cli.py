"""`tessera serve` tells what it does (endpoints, workers, access log, 5xx with traceback), takes the
world flags of `tessera plan`, and `tessera stop-workers` stops that service's workers only."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import time

import httpx
from conftest import ROOT
from fastapi import APIRouter
from fastapi.testclient import TestClient

from agents.bus import InMemoryBus
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.service.route import ServiceRoute
from planner_service.service.worker_pool import pool_workers, spawn_workers, stop_workers
from planner_service.settings import Settings

ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
       "TESSERA_TIME_LIMIT_S": "5"}


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_serve_says_where_it_listens_takes_world_flags_and_logs_each_request(tmp_path):
    port, zport = free_port(), free_port()
    log = tmp_path / "serve.log"
    with open(log, "w") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "planner_service.cli", "serve", "--port", str(port), "--zenoh-listen",
             f"tcp/127.0.0.1:{zport}", "--db", str(tmp_path / "t.db"), "--grid", "12x8", "--blocks", "30"],
            env=ENV, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            assert proc.poll() is None, log.read_text()
            try:
                if httpx.get(f"{base}/healthz", timeout=2).status_code == 200:
                    break
            except httpx.HTTPError:
                pass
            assert time.monotonic() < deadline
            time.sleep(0.2)
        layout = httpx.get(f"{base}/v1/world", timeout=5).json()["layout"]
        assert (layout["cols"], layout["rows"], len(layout["blocks"])) == (12, 8, 30)
        reply = httpx.post(f"{base}/v1/chat", json={"message": "Spell HI"}, timeout=30).json()
        assert reply["plan"]["target"]["text"] == "HI" and len(reply["plan"]["target_cells"]) == 28
        assert httpx.get(f"{base}/v1/missions/m-none", timeout=5).status_code == 404
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    text = log.read_text()
    assert f"HTTP on {base}: console {base}/, API docs {base}/docs" in text
    assert f"Zenoh router listening on tcp/127.0.0.1:{zport}" in text
    assert "12x8 grid, 30 blocks" in text
    assert '"POST /v1/chat HTTP/1.1" 200' in text and '"GET /v1/missions/m-none HTTP/1.1" 404' in text


def test_serve_refuses_world_flags_that_cannot_work(tmp_path):
    out = subprocess.run([sys.executable, "-m", "planner_service.cli", "serve", "--grid", "12x8", "--world", "w.yaml",
                          "--db", str(tmp_path / "t.db")], env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "not both" in out.stdout + out.stderr
    assert "Traceback" not in out.stdout + out.stderr


def test_serve_on_a_taken_port_says_so_in_one_line_and_starts_nothing(tmp_path):
    # issue 22: it announced "HTTP on ...", then the bind error, then a multiprocessing traceback, exit 3
    import socket

    for taken_flag in ("--port", "--zenoh-listen"):
        with socket.socket() as taken:
            taken.bind(("127.0.0.1", 0))
            taken.listen()
            port = taken.getsockname()[1]
            ports = {"--port": str(port if taken_flag == "--port" else free_port()),
                     "--zenoh-listen": f"tcp/127.0.0.1:{port if taken_flag == '--zenoh-listen' else free_port()}"}
            out = subprocess.run([sys.executable, "-m", "planner_service.cli", "serve", "--spawn-workers",
                                  *(x for kv in ports.items() for x in kv), "--db", str(tmp_path / "t.db")],
                                 env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=60)
        said = (out.stdout + out.stderr).strip()
        assert out.returncode == 2, said
        assert said.startswith("cannot serve:") and len(said.splitlines()) == 1, said
        assert str(port) in said and taken_flag in said and "HTTP on" not in said
    assert not (tmp_path / "worker-logs").exists(), "no worker was spawned"


def test_a_5xx_is_logged_with_its_traceback_and_the_client_gets_json_only(tmp_path, caplog):
    app = create_app(Settings(db_path=tmp_path / "t.db"), bus=InMemoryBus(InMemoryBus.Hub()), world=default_world())
    broken = APIRouter(route_class=ServiceRoute)

    @broken.get("/broken")
    async def fails():
        raise RuntimeError("the disk is on fire")

    app.include_router(broken)
    with TestClient(app) as client, caplog.at_level(logging.ERROR, logger="tessera"):
        response = client.get("/broken")
    assert response.status_code == 500
    assert response.json() == {"error": {"kind": "internal", "message": "internal error: RuntimeError"}}
    assert "fire" not in response.text and "Traceback" not in response.text
    record = next(r for r in caplog.records if r.name.startswith("tessera"))
    assert "GET /broken failed" in record.getMessage() and record.exc_info[1].args == ("the disk is on fire",)


def test_stop_workers_stops_this_services_workers_and_no_one_elses(tmp_path):
    agent = default_world().agents[0]
    # Two services' worker folders; the workers wait for routers that are not there.
    mine, theirs = tmp_path / "mine" / "worker-logs", tmp_path / "theirs" / "worker-logs"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    procs = {**spawn_workers([agent], endpoint, 0, 0, mine)}
    other = spawn_workers([agent], endpoint, 0, 0, theirs)
    try:
        deadline = time.monotonic() + 20
        while agent.id not in pool_workers(mine) or agent.id not in pool_workers(theirs):
            assert time.monotonic() < deadline, "the workers did not start"
            time.sleep(0.1)
        out = subprocess.run([sys.executable, "-m", "planner_service.cli", "stop-workers", "--db",
                              str(mine.parent / "tessera.db"), "--json"], env=ENV, cwd=ROOT, capture_output=True,
                             text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        assert f'"agent_id": "{agent.id}"' in out.stdout and f'"pid": {procs[agent.id].pid}' in out.stdout
        procs[agent.id].wait(timeout=10)
        assert agent.id not in pool_workers(mine)
        assert other[agent.id].poll() is None, "another service's worker was stopped"
        assert agent.id in pool_workers(theirs)
        again = subprocess.run([sys.executable, "-m", "planner_service.cli", "stop-workers", "--db",
                                str(mine.parent / "tessera.db")], env=ENV, cwd=ROOT, capture_output=True, text=True,
                               timeout=60)
        assert "no running worker in the pool" in again.stdout
    finally:
        stop_workers(procs)
        stop_workers(other)
