"""Issue 14's Zenoh side, end to end: `tessera serve` and `tessera router` as real subprocesses, real
worker processes with MuJoCo scenes, real zenoh sessions on loopback.

- With `--zenoh-users`, nobody without credentials gets in, and what h1 forges about r1's tasks
  (done and failed events on every events key, cancels on r1's tasks key) changes nothing: the
  mission ends done, every task run once by its own agent.
- A `tessera router` used through `--zenoh-connect`, killed for 3 s after 3 tasks are done, does
  not fail the mission: it ends done and verified, no task run twice.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import httpx
import psutil
import pytest
from conftest import ROOT

from agents.access_control import OBSERVER, PLANNER, SAFETY
from agents.bus import ZenohBus
from agents.credentials import Credentials, new_users, write_users
from agents.errors import BusError
from agents.protocol import AgentProgress, Keys, TaskCancel, TaskEvent, decode, encode

ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
       "TESSERA_TIME_LIMIT_S": "5"}
TESSERA = [sys.executable, "-m", "planner_service.cli"]
# The smallest L (7 blocks): work enough before and after the forgeries or the outage, in two thirds
# of the L's time.
MISSION = "Build a small L"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def make_users(tmp_path: Path) -> tuple[Path, dict[str, str]]:
    passwords = new_users([PLANNER, OBSERVER, SAFETY, "r1", "h1"])
    return write_users(tmp_path / "secrets", passwords)[0], passwords


def stop(proc: subprocess.Popen | None, sig=signal.SIGTERM) -> None:
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(sig)
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=10)


def stop_workers_of(endpoint: str) -> None:
    """The worker processes the service spawned for this endpoint (by pid; they outlive a crash)."""
    for proc in psutil.process_iter(["cmdline"]):
        cmdline = proc.info["cmdline"] or []
        if ("agents.worker" in cmdline or "agents.observer" in cmdline) and endpoint in cmdline:
            try:
                proc.kill()
            except psutil.NoSuchProcess:
                pass
    psutil.wait_procs([p for p in psutil.process_iter(["cmdline"]) if endpoint in (p.info["cmdline"] or [])],
                      timeout=5)


def worker_command_lines(endpoint: str) -> list[list[str]]:
    return [p.info["cmdline"] for p in psutil.process_iter(["cmdline"])
            if "agents.worker" in (p.info["cmdline"] or []) and endpoint in p.info["cmdline"]]


@contextmanager
def serving(tmp_path: Path, zenoh: list[str], endpoint: str, speed: str):
    port = free_port()
    # Without the safety monitor (issue 25): these runs measure recovery, not speed and separation.
    proc = subprocess.Popen([*TESSERA, "serve", "--spawn-workers", "--port", str(port), "--db", str(tmp_path / "t.db"),
                             "--worker-speed", speed, "--no-safety", *zenoh], env=ENV, cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        yield proc, f"http://127.0.0.1:{port}"
    finally:
        stop(proc)
        stop_workers_of(endpoint)


def wait_ready(base: str, proc: subprocess.Popen, timeout_s: float = 90) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, f"the service exited: {proc.stdout.read()}"
        try:
            r = httpx.get(f"{base}/readyz", timeout=2)
            if r.status_code == 200 and {"h1", "r1"} <= set(r.json()["agents"]):
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.3)
    raise AssertionError("the service never became ready with r1 and h1")


def start_mission(base: str, text: str = MISSION) -> tuple[str, dict]:
    plan = httpx.post(f"{base}/v1/chat", json={"message": text}, timeout=60).json()
    mission = plan["mission_id"]
    assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
    return mission, httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json()


def view(base: str, mission: str) -> dict:
    return httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json()


def wait_until(base: str, mission: str, predicate, timeout_s: float) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        current = view(base, mission)
        if predicate(current):
            return current
        time.sleep(0.3)
    raise AssertionError(f"mission {mission} never got there: {current['status']}: {current['message']}")


def logged_task_events(base: str, mission: str) -> list[dict]:
    text = httpx.get(f"{base}/v1/missions/{mission}/events", timeout=30).text
    events = [json.loads(line[5:]) for line in text.splitlines() if line.startswith("data:")]
    return [e for e in events if e.get("kind") == "task"]


def progress_of(bus: ZenohBus, mission: str) -> dict[str, list]:
    out = {}
    for agent in ("r1", "h1"):
        for reply in bus.query(Keys.progress(agent), timeout_s=3):
            report = decode(reply)
            if isinstance(report, AgentProgress):
                out[agent] = [p for p in report.finished if p.mission_id == mission]
    return out


def forge_as_h1(h1: ZenohBus, mission: str, r1_tasks: list[str]) -> None:
    """Everything h1 might say about r1's work: each is either refused by the router or dropped."""
    for task in r1_tasks:
        for key in (Keys.events(mission, "r1"), Keys.events(mission, "h1"), f"tessera/missions/{mission}/events"):
            for claimed in ("r1", "h1"):
                for kind in ("done", "failed"):
                    h1.publish(key, encode(TaskEvent(mission_id=mission, task_id=task, agent_id=claimed, event=kind,
                                                     reason="forged")))
        h1.publish(Keys.tasks("r1"), encode(TaskCancel(mission_id=mission, task_id=task, agent_id="r1",
                                                       reason="forged")))
    h1.publish(Keys.events(mission, "h1"), b"{not json")


def test_with_zenoh_users_forged_events_and_cancels_change_nothing(tmp_path):
    users_file, passwords = make_users(tmp_path)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    zenoh = ["--zenoh-listen", endpoint, "--zenoh-users", str(users_file)]
    # Workers at 4x: the mission still outlasts both rounds of forgeries (at its start, after 2 done).
    with serving(tmp_path, zenoh, endpoint, speed="4") as (proc, base):
        wait_ready(base, proc)
        workers = worker_command_lines(endpoint)
        assert sorted(dict(zip(c, c[1:]))["--zenoh-user"] for c in workers) == ["h1", "r1"]
        assert not [c for c in workers for p in passwords.values() if p in " ".join(c)], "a password is visible in ps"
        with pytest.raises(BusError):
            ZenohBus(connect=endpoint, open_timeout_s=1)  # anonymous
        with pytest.raises(BusError):
            ZenohBus(connect=endpoint, credentials=Credentials("r1", passwords["h1"]), open_timeout_s=1)
        with ZenohBus(connect=endpoint, credentials=Credentials("h1", passwords["h1"])) as h1:
            mission, planned = start_mission(base)
            r1_tasks = [a["task_id"] for a in planned["schedule"]["assignments"] if a["agent_id"] == "r1"]
            assert r1_tasks
            wait_until(base, mission, lambda v: v["status"] == "executing", 30)
            forge_as_h1(h1, mission, r1_tasks)
            wait_until(base, mission, lambda v: v["progress"]["done"] >= 2 or v["status"] != "executing", 90)
            forge_as_h1(h1, mission, r1_tasks)
            final = wait_until(base, mission, lambda v: v["status"] in ("done", "failed", "cancelled"), 150)
            assert final["status"] == "done" and "verified" in final["message"], final["message"]
            events = logged_task_events(base, mission)
            assert not [e for e in events if e["reason"] == "forged"], "a forged event was counted"
            owner = {a["task_id"]: a["agent_id"] for a in planned["schedule"]["assignments"]}
            assert all(e["agent_id"] == owner[e["task_id"]] for e in events)
            finished = progress_of(h1, mission)
    assert sorted(p.task_id for p in finished["r1"]) == sorted(r1_tasks)
    assert all(p.ok and p.runs == 1 for ps in finished.values() for p in ps), "nothing cancelled, nothing run twice"


def start_router(endpoint: str, users_file: Path) -> subprocess.Popen:
    proc = subprocess.Popen([*TESSERA, "router", "--listen", endpoint, "--zenoh-users", str(users_file)], env=ENV,
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    said = [proc.stdout.readline() for _ in range(1)]
    while not said[-1].startswith("routing on") and said[-1] and len(said) < 8:  # notes first, if any
        said.append(proc.stdout.readline())
    if not said[-1].startswith("routing on"):
        proc.kill()  # before reading the rest: a live router's output never ends
        raise AssertionError("".join(said) + proc.stdout.read())
    return proc


def test_a_3_s_router_outage_after_3_tasks_still_ends_done(tmp_path):
    users_file, passwords = make_users(tmp_path)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router = start_router(endpoint, users_file)
    try:
        zenoh = ["--zenoh-connect", endpoint, "--zenoh-users", str(users_file)]
        # Workers at 4x: most of the mission is still to come when the router goes, as at 1x.
        with serving(tmp_path, zenoh, endpoint, speed="4") as (proc, base):
            wait_ready(base, proc)
            mission, planned = start_mission(base)
            wait_until(base, mission, lambda v: v["progress"]["done"] >= 3 or v["status"] != "executing", 120)
            router.send_signal(signal.SIGKILL)
            router.wait(timeout=10)
            time.sleep(3)
            router = start_router(endpoint, users_file)
            final = wait_until(base, mission, lambda v: v["status"] in ("done", "failed", "cancelled"), 180)
            assert final["status"] == "done" and "verified" in final["message"], final["message"]
            events = logged_task_events(base, mission)
            pairs = [(e["task_id"], e["event"]) for e in events]
            assert len(pairs) == len(set(pairs)), "every event is in the log once"
            assert {t for t, e in pairs if e == "done"} == {a["task_id"] for a in planned["schedule"]["assignments"]}
            with ZenohBus(connect=endpoint, credentials=Credentials(OBSERVER, passwords[OBSERVER])) as observer:
                finished = progress_of(observer, mission)
    finally:
        stop(router)
    runs = [p.runs for ps in finished.values() for p in ps]
    assert len(runs) == len(planned["schedule"]["assignments"]) and set(runs) == {1}, f"no task ran twice: {runs}"
