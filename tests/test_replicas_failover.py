"""Failover between real replica processes: one Zenoh router (`tessera router`) on loopback, two
`tessera serve --replica` on one PostgreSQL database of the session's throwaway cluster, and a
simulated worker per agent (`tessera worker`, MuJoCo). The replica that dispatches the mission is
killed with SIGKILL in the middle of it: the other takes the lease once it expires, resumes the
mission from the stored log, the stored table and the agents' progress, and finishes it verified,
every task done exactly once (the workers' own count: each finished task ran once). The time from
the kill until the survivor holds the lease, and until an agent accepted its first assignment, is
printed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import httpx
from conftest import ROOT
from test_service_e2e import free_port, wait_status

from agents.bus import ZenohBus
from planner_service.execution.link_watch import ask_progress
from planner_service.service.store import open_store

LEASE_TTL_S = 2.0
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "TESSERA_TIME_LIMIT_S": "5", "TESSERA_LEASE_TTL_S": str(LEASE_TTL_S)}


def wait_ready(base: str, timeout_s: float = 60) -> None:
    """Until the replica answers ready and sees both workers on the bus."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            r = httpx.get(f"{base}/readyz", timeout=2)
            if r.status_code == 200 and {"r1", "h1"} <= set(r.json().get("agents", [])):
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise AssertionError(f"{base} was not ready with r1 and h1 within {timeout_s:g} s")


def cli(*args: str, log) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "planner_service.cli", *args], env=ENV, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)


def test_the_dispatching_replica_killed_mid_mission_another_finishes_it_every_task_once(postgres_url, tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    ports = [free_port(), free_port()]
    procs: dict[str, subprocess.Popen] = {}
    logs = {name: open(tmp_path / f"{name}.log", "w") for name in ("router", "a", "b", "r1", "h1")}  # files: never a full pipe
    try:
        procs["router"] = cli("router", "--listen", endpoint, log=logs["router"])
        for name, port in zip(("a", "b"), ports):
            procs[name] = cli(
                "serve", "--replica", "--db", postgres_url, "--port", str(port), "--zenoh-connect", endpoint, "--worker-speed", "8", log=logs[name]
            )
        # The failover is measured here, not the safety monitor (test_safety_e2e.py): the arm runs
        # without one, as its --no-safety says in its log.
        for agent, kind in (("r1", "manipulator"), ("h1", "human")):
            procs[agent] = cli("worker", kind, "--id", agent, "--zenoh-connect", endpoint, "--speed", "8", "--seed", "0",
                               "--no-safety", log=logs[agent])
        bases = [f"http://127.0.0.1:{p}" for p in ports]
        for base in bases:
            wait_ready(base)
        store = open_store(postgres_url)
        # Planned on one replica, executed through the other: any replica answers for any mission.
        mission = httpx.post(f"{bases[0]}/v1/chat", json={"message": "Build the letter L within the grid"}, timeout=60).json()["mission_id"]
        deadline = time.monotonic() + 30
        while (r := httpx.post(f"{bases[1]}/v1/missions/{mission}/execute", timeout=10)).status_code == 409 and time.monotonic() < deadline:
            time.sleep(0.3)  # the workers are still joining
        assert r.status_code == 202, r.text
        deadline = time.monotonic() + 60
        while httpx.get(f"{bases[1]}/v1/missions/{mission}", timeout=5).json()["progress"]["done"] < 2:
            assert time.monotonic() < deadline, "the mission did not get going"
            time.sleep(0.1)
        lease = store.lease(mission)
        victim = next(n for n in ("a", "b") if f" pid {procs[n].pid} " in lease.holder)
        survivor, base = ("b", bases[1]) if victim == "a" else ("a", bases[0])
        logged = max(e["seq"] for e in store.events(mission))
        procs[victim].send_signal(signal.SIGKILL)
        killed = time.monotonic()
        procs[victim].wait(timeout=10)
        while (now := store.lease(mission)).epoch == lease.epoch:
            assert time.monotonic() - killed < 15, "no replica took the lease over"
            time.sleep(0.02)
        took_lease_s = time.monotonic() - killed
        assert f" pid {procs[survivor].pid} " in now.holder and now.epoch == lease.epoch + 1
        # The new holder's first message: an assignment the dead one never sent, which an agent accepts
        # (the log keeps each task's `accepted` once, so a repeat of an old one adds none).
        while not [e for e in store.events(mission, after=logged) if e["kind"] == "task" and e["event"] == "accepted"]:
            assert time.monotonic() - killed < 30, "the new holder sent nothing"
            time.sleep(0.02)
        first_sent_s = time.monotonic() - killed
        print(
            f"\nfailover: lease taken {took_lease_s:.2f} s after the kill (ttl {LEASE_TTL_S:g} s), "
            f"the new holder's first assignment accepted {first_sent_s:.2f} s after the kill"
        )
        view = wait_status(base, mission, timeout_s=60)
        assert view["status"] == "done" and "verified" in view["message"], view["message"]
        events = [
            json.loads(line[5:])
            for line in httpx.get(f"{base}/v1/missions/{mission}/events", timeout=30).text.splitlines()
            if line.startswith("data:")
        ]
        task_events = [(e["task_id"], e["event"]) for e in events if e.get("kind") == "task"]
        assert len(task_events) == len(set(task_events)), "every event is in the log exactly once"
        assigned = {a["task_id"] for a in view["schedule"]["assignments"]}
        assert {t for t, e in task_events if e == "done"} == assigned
        with ZenohBus(connect=endpoint) as bus:
            reports = ask_progress(bus, ["r1", "h1"])
        finished = [f for r in reports for f in r.finished if f.mission_id == mission and f.ok]
        assert sorted(f.task_id.split(".")[0] for f in finished) == sorted(t.split(".")[0] for t in assigned), reports
        assert all(f.runs == 1 for f in finished), "no task was done twice"
        assert store.lease(mission).holder == "", "let go when the mission ended"
        store.close()
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in procs.values():
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
        for f in logs.values():
            f.close()
    said = (tmp_path / f"{survivor}.log").read_text()
    assert "Traceback" not in said and "took the lease of mission" in said, said[-3000:]
