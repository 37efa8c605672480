"""The failover harness, shared by tests/test_replicas_failover.py, tests/test_failover_netns.py and
`python -m bench failover`: real processes of a replicated deployment (`tessera router`, `tessera
serve --replica` on one PostgreSQL database, a `tessera worker` per agent with its MuJoCo scene),
on this machine's loopback or on hosts made of network namespaces (bench/netns.py), and what is
measured and checked around a failure.

`Deployment` starts, kills, restarts and stops the processes (each one's output to a log file,
never a pipe that could fill). `take_over` times a failover from the kill: until another replica
holds the mission's lease (a new epoch), and until an agent accepted the new holder's first
assignment (an `accepted` logged after the kill; the log keeps each task's `accepted` once, so a
repeat of an old assignment adds none). `outcome` checks a mission the way the failover test
always has: done and verified, every event in the log once, the tasks done the plan's, and each
finished task run once by the workers' own count (their `agent_progress`).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx

__all__ = [
    "AGENTS",
    "LEASE_TTL_S",
    "ROOT",
    "SPEED",
    "Api",
    "Deployment",
    "Host",
    "free_port",
    "outcome",
    "progress",
    "start_mission",
    "take_over",
    "wait_done",
    "wait_lease",
    "wait_ready",
    "wait_status",
]

ROOT = Path(__file__).resolve().parent.parent
LEASE_TTL_S = 2.0
SPEED = 8.0
AGENTS = (("r1", "manipulator"), ("h1", "human"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass(frozen=True)
class Host:
    """Where a process runs and what its servers bind to: this machine's loopback, or a network
    namespace (`prefix` runs a program in it) at one of its addresses."""

    name: str = "localhost"
    address: str = "127.0.0.1"
    prefix: tuple[str, ...] = ()

    @property
    def loopback(self) -> bool:
        return not self.prefix


@dataclass
class Deployment:
    folder: Path
    token: str | None = None
    keys: Path | None = None  # `tessera router --new-users` output: the bus under a users file
    lease_ttl_s: float = LEASE_TTL_S
    speed: float = SPEED
    settings: dict[str, str] = field(default_factory=dict)  # more TESSERA_* for every process (bench service_load's solver)
    procs: dict[str, subprocess.Popen] = field(default_factory=dict)
    _how: dict[str, tuple[Host, tuple[str, ...]]] = field(default_factory=dict)
    _logs: dict[str, Any] = field(default_factory=dict)
    _stopped: set[str] = field(default_factory=set)  # killed or stopped on purpose

    def env(self) -> dict[str, str]:
        env = {**os.environ, "PYTHONPATH": str(ROOT), "TESSERA_TIME_LIMIT_S": "5", "TESSERA_LEASE_TTL_S": f"{self.lease_ttl_s:g}"}
        if self.token:
            env["TESSERA_API_TOKEN"] = self.token
        return {**env, **self.settings}

    def start(self, name: str, host: Host, *args: str) -> subprocess.Popen:
        self._how[name] = (host, args)
        if name not in self._logs:
            self._logs[name] = open(self.folder / f"{name}.log", "a")  # a restart appends
        proc = subprocess.Popen(
            [*host.prefix, sys.executable, "-m", "planner_service.cli", *args],
            env=self.env(),
            cwd=ROOT,
            stdout=self._logs[name],
            stderr=subprocess.STDOUT,
        )
        self.procs[name] = proc
        self._stopped.discard(name)
        return proc

    def router(self, name: str, host: Host, port: int, connect: tuple[str, ...] = (), mesh_users: tuple[str, ...] = ()) -> str:
        """Its endpoint. With `keys`, under the users file, its links signed in as `name` (one of
        `mesh_users`); without, open, and off loopback on purpose (--insecure)."""
        endpoint = f"tcp/{host.address}:{port}"
        mesh = [a for c in connect for a in ("--connect", c)]
        if self.keys is not None:
            users = ["--zenoh-users", str(self.keys / "zenoh-users"), "--mesh-users", ",".join(mesh_users), "--zenoh-user", name]
        else:
            users = [] if host.loopback else ["--insecure"]
        self.start(name, host, "router", "--listen", endpoint, *mesh, *users)
        return endpoint

    def replica(self, name: str, host: Host, db: str, connect: str, port: int, *, replica: bool = True) -> str:
        """Its HTTP base URL. Off loopback it binds to its host's address, with the API token, and
        the bus under the users file (as `planner`), or open on purpose (--insecure). `replica`
        False: the one service of its store (no --replica), as a deployment of one runs."""
        where = [] if host.loopback else ["--host", host.address]
        if self.keys is not None:
            where += ["--zenoh-users", str(self.keys / "zenoh-planner-users")]
        elif not host.loopback:
            where += ["--insecure"]
        self.start(
            name,
            host,
            "serve",
            *(["--replica"] if replica else []),
            "--db",
            db,
            "--port",
            str(port),
            *where,
            "--zenoh-connect",
            connect,
            "--worker-speed",
            f"{self.speed:g}",
        )
        return f"http://{host.address}:{port}"

    def worker(self, agent: str, kind: str, host: Host, connect: str) -> None:
        signed = [] if self.keys is None else ["--zenoh-user", agent, "--zenoh-password-file", str(self.keys / f"zenoh-{agent}")]
        # The failover is measured here, not the safety monitor (test_safety_e2e.py, bench safety): the
        # arm runs without one (else it would hold still, waiting for a monitor nobody started).
        self.start(agent, host, "worker", kind, "--id", agent, "--zenoh-connect", connect, "--speed", f"{self.speed:g}", "--seed", "0",
                   "--no-safety", *signed)

    def pid(self, name: str) -> int:
        return self.procs[name].pid

    def holder_of(self, holder: str) -> str:
        """The process named in a lease's holder ("... pid N ...")."""
        return next(n for n, p in self.procs.items() if f" pid {p.pid} " in holder)

    def kill(self, name: str) -> float:
        """SIGKILL, as a host that dies; the moment it was sent (monotonic)."""
        self._stopped.add(name)
        self.procs[name].send_signal(signal.SIGKILL)
        killed_at = time.monotonic()
        self.procs[name].wait(timeout=10)
        return killed_at

    def restart(self, name: str) -> None:
        self.stop_one(name)
        host, args = self._how[name]
        self.start(name, host, *args)

    def stop_one(self, name: str, timeout_s: float = 15) -> None:
        self._stopped.add(name)
        proc = self.procs[name]
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)

    def check_alive(self) -> None:
        """Raises, with its last words, if a process stopped by itself (not one killed here)."""
        for name, proc in self.procs.items():
            if proc.poll() is not None and name not in self._stopped:
                raise AssertionError(f"{name} stopped ({proc.returncode}): {self.said(name)[-1500:]}")

    def said(self, name: str) -> str:
        self._logs[name].flush()
        return (self.folder / f"{name}.log").read_text()

    def stop(self) -> None:
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in self.procs.values():
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
        for log in self._logs.values():
            log.close()

    def __enter__(self) -> Deployment:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


class Api:
    """One replica's HTTP API, with the deployment's token."""

    def __init__(self, base: str, token: str | None = None):
        self.base = base
        self.headers = {"Authorization": f"Bearer {token}"} if token else {}

    def get(self, path: str, timeout: float = 5) -> httpx.Response:
        return httpx.get(self.base + path, headers=self.headers, timeout=timeout)

    def post(self, path: str, timeout: float = 10, **kwargs: Any) -> httpx.Response:
        return httpx.post(self.base + path, headers=self.headers, timeout=timeout, **kwargs)


def wait_ready(
    api: Api, timeout_s: float = 90, agents: tuple[str, ...] = tuple(a for a, _ in AGENTS), alive: Callable[[], None] = lambda: None
) -> None:
    """Until the replica answers ready and sees the agents on the bus (`alive()` raises when a
    process it waits for has stopped)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        alive()
        try:
            r = api.get("/readyz", timeout=2)
            if r.status_code == 200 and set(agents) <= set(r.json().get("agents", [])):
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise AssertionError(f"{api.base} was not ready with {', '.join(agents)} within {timeout_s:g} s")


def start_mission(planner: Api, executor: Api, text: str, timeout_s: float = 30) -> tuple[str, dict]:
    """Planned on one replica, executed through another (any replica answers for any mission): the
    mission's id and plan."""
    reply = planner.post("/v1/chat", json={"message": text}, timeout=60)
    assert reply.status_code == 200, reply.text
    mission, plan = reply.json()["mission_id"], reply.json()["plan"]
    deadline = time.monotonic() + timeout_s
    while (r := executor.post(f"/v1/missions/{mission}/execute")).status_code == 409 and time.monotonic() < deadline:
        time.sleep(0.3)  # the workers are still joining
    assert r.status_code == 202, r.text
    return mission, plan


def wait_done(api: Api, mission: str, done: int, timeout_s: float = 60) -> dict:
    deadline = time.monotonic() + timeout_s
    while (view := api.get(f"/v1/missions/{mission}").json())["progress"]["done"] < done:
        assert view["status"] not in ("done", "failed", "cancelled"), f"the mission ended first: {view['message']}"
        assert time.monotonic() < deadline, f"the mission did not reach {done} tasks done"
        time.sleep(0.1)
    return view


def wait_status(api: Api, mission: str, timeout_s: float = 120) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        view = api.get(f"/v1/missions/{mission}").json()
        if view["status"] in ("done", "failed", "cancelled"):
            return view
        time.sleep(0.3)
    raise AssertionError(f"mission {mission} did not finish: {view}")


def wait_lease(store, mission: str, timeout_s: float = 30):
    """The mission's lease once a replica holds it."""
    deadline = time.monotonic() + timeout_s
    while (lease := store.lease(mission)) is None or not lease.holder:
        assert time.monotonic() < deadline, "no replica took the mission's lease"
        time.sleep(0.02)
    return lease


def take_over(store, mission: str, lease, killed_at: float, *, timeout_s: float = 30) -> dict:
    """From the kill (`killed_at`, monotonic) of `lease`'s holder: seconds until another replica
    holds the lease, and until an agent accepted the new holder's first assignment (None when it
    sent none: every task left was assigned already)."""
    logged = max((e["seq"] for e in store.events(mission)), default=0)
    while (now := store.lease(mission)).epoch == lease.epoch:
        assert time.monotonic() - killed_at < timeout_s, "no replica took the lease over"
        time.sleep(0.02)
    took_lease_s = time.monotonic() - killed_at
    first_accepted_s = None
    while first_accepted_s is None and time.monotonic() - killed_at < timeout_s:
        if [e for e in store.events(mission, after=logged) if e["kind"] == "task" and e["event"] == "accepted"]:
            first_accepted_s = time.monotonic() - killed_at
        elif now.holder and (row := store.mission(mission)) is not None and row.status.terminal:
            break
        else:
            time.sleep(0.02)
    return {
        "took_lease_s": round(took_lease_s, 3),
        "first_accepted_s": None if first_accepted_s is None else round(first_accepted_s, 3),
        "epoch": now.epoch,
        "holder": now.holder,
    }


def progress(prefix: tuple[str, ...], endpoint: str, agents: tuple[str, ...] = tuple(a for a, _ in AGENTS), keys: Path | None = None) -> list[dict]:
    """The agents' `agent_progress`, asked over the bus by a process of its own on the host of
    `prefix` (a zenoh session's threads are its runtime's, not this thread's namespace's); with
    `keys`, signed in as the observer (anyone with credentials may ask)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    if keys is not None:
        env["TESSERA_PROGRESS_PASSWORD_FILE"] = str(keys / "zenoh-observer")
    done = subprocess.run(
        [*prefix, sys.executable, "-m", "bench.replica_harness", "progress", endpoint, *agents],
        env=env, cwd=ROOT, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


def outcome(api: Api, mission: str, ask: Callable[[], list[dict]]) -> dict:
    """What the mission came to, once it ended: verified or not, and each check of "every task done
    exactly once" (`ask()`: the agents' progress, asked then)."""
    view = wait_status(api, mission)
    reports = ask()
    events = [json.loads(line[5:]) for line in api.get(f"/v1/missions/{mission}/events", timeout=30).text.splitlines() if line.startswith("data:")]
    task_events = [(e["task_id"], e["event"]) for e in events if e.get("kind") == "task"]
    # A repair may re-issue a task under a new id ("place_1_4.2"), or add one (a cell found changed
    # needs clearing): a task is known by its first id, and none may be done twice under any.
    planned = sorted(_base(a["task_id"]) for a in view["schedule"]["assignments"])
    logged_done = sorted(_base(t) for t, e in task_events if e == "done")
    finished = [f for r in reports for f in r["finished"] if f["mission_id"] == mission and f["ok"]]
    ran = sorted(_base(f["task_id"]) for f in finished)
    checks = {
        "done and verified": view["status"] == "done" and "verified" in view["message"],
        "every event in the log once": len(task_events) == len(set(task_events)),
        "no task done twice, by the log": len(logged_done) == len(set(logged_done)),
        "no task run twice, by the workers": len(ran) == len(set(ran)) and all(f["runs"] == 1 for f in finished),
        "the log and the workers agree": logged_done == ran,
    }
    return {
        "status": view["status"],
        "message": view["message"],
        "tasks": len(planned),
        # By the workers' own count: a task run more than once, or run again under a repair's new id.
        "done_twice": sum(f["runs"] - 1 for f in finished) + len(ran) - len(set(ran)),
        "checks": checks,
        "failed": [k for k, v in checks.items() if not v],
        "ok": all(checks.values()),
        # To see what went wrong, when something did:
        "ran_twice": sorted({t for t in ran if ran.count(t) > 1}),
        "not_done": sorted(set(planned) - set(logged_done)),
        "done_not_planned": sorted(set(logged_done) - set(planned)),
        "replans": [f"{p['reason']}/{p['decision']}" for p in view.get("replans", [])],
    }


def _base(task_id: str) -> str:
    return task_id.split(".")[0]


def _progress_main(endpoint: str, agents: list[str]) -> None:
    from agents.bus import ZenohBus
    from agents.credentials import Credentials, read_password
    from planner_service.execution.link_watch import ask_progress

    signed = os.environ.get("TESSERA_PROGRESS_PASSWORD_FILE")
    credentials = Credentials("observer", read_password(signed)) if signed else None
    with ZenohBus(connect=endpoint, credentials=credentials) as bus:
        reports = ask_progress(bus, agents)
    print(json.dumps([r.model_dump(mode="json") for r in reports]))


if __name__ == "__main__":
    if sys.argv[1:2] == ["progress"]:
        _progress_main(sys.argv[2], sys.argv[3:])
