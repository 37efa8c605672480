"""`python -m bench security`: what credentials and access rules cost, and how long a router outage takes.

- Round trip through a router on loopback, between two client sessions in this process: r1
  publishes on its events key, the planner answers on r1's tasks key (the keys the rules name),
  through an open router and through one with the lab world's users and access rules.
- Opening a session with credentials, and being refused without them.
- A router outage in the middle of a mission: a router in this process, a dispatcher and two
  agents that take 0.4 s per task (no MuJoCo), each a client; after 3 tasks the router closes for
  `outage_s`, then listens again. The mission's wall time is compared with the same run without an
  outage, and the outage as the dispatcher saw it (tokens lost to catch-up done).
- A duplicate agent (issue 23): a second session claiming h1 once the first holds it, either an
  agent that stops when refused or one that ignores the refusal and would do any work it is sent.
  The mission that follows must be verified with no task run twice and none sent to the duplicate.
- Poisoned and forged block poses in the middle of a mission, against the table's sensing, and
  the mission after it (bench/pose_attacks.py).
- Amplification: how much work one HTTP request can ask for (bench/amplification.py).
"""

from __future__ import annotations

import socket
import statistics
import tempfile
import threading
import time
from pathlib import Path

import cp_models as cp
from agents.access_control import PLANNER, access_control, users_of
from agents.bus import ZenohBus
from agents.client import Outcome
from agents.credentials import Credentials, new_users, write_users
from agents.errors import BusError
from agents.instant import InstantAgent
from agents.protocol import Keys, SessionRefused, TaskAssignment, decode
from planner_service.domain.world import default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.sessions import AgentSessions
from planner_service.execution.world_layout import world_layout
from planner_service.pipeline import plan

from . import amplification
from .pose_attacks import bench_pose_attacks, markdown_rows
from .team import after_done, running_team

__all__ = ["bench_security", "markdown"]

MISSION = "Build the letter L within the grid"


def _endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def _round_trips(router_kwargs: dict, credentials: dict[str, Credentials | None], n: int) -> dict:
    endpoint = _endpoint()
    with ZenohBus(listen=endpoint, **router_kwargs), \
            ZenohBus(connect=endpoint, credentials=credentials["r1"]) as r1, \
            ZenohBus(connect=endpoint, credentials=credentials[PLANNER]) as planner:
        answered = threading.Event()
        planner.subscribe(Keys.mission_events("m-bench"), lambda k, p: planner.publish(Keys.tasks("r1"), p))
        r1.subscribe(Keys.tasks("r1"), lambda k, p: answered.set())
        time.sleep(0.3)
        times = []
        for i in range(n + 50):
            answered.clear()
            t0 = time.perf_counter()
            r1.publish(Keys.events("m-bench", "r1"), b"x" * 64)
            if not answered.wait(2.0):
                raise SystemExit("a round trip got no answer: the access rules refuse the bench's keys")
            if i >= 50:  # warm-up
                times.append(time.perf_counter() - t0)
    times.sort()
    return {"round_trips": n, "p50_ms": round(1000 * times[len(times) // 2], 3),
            "p99_ms": round(1000 * times[int(len(times) * 0.99)], 3)}


def _sessions(router_kwargs: dict, good: Credentials, runs: int = 20) -> dict:
    endpoint = _endpoint()
    opened, refused = [], []
    with ZenohBus(listen=endpoint, **router_kwargs):
        for _ in range(runs):
            t0 = time.perf_counter()
            ZenohBus(connect=endpoint, credentials=good).close()
            opened.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            try:
                ZenohBus(connect=endpoint, open_timeout_s=0).close()
            except BusError:
                refused.append(time.perf_counter() - t0)
    return {"runs": runs, "open_median_ms": round(1000 * statistics.median(opened), 2),
            "anonymous_refused": len(refused), "refusal_median_ms": round(1000 * statistics.median(refused), 2)}


class _SteadyAgent(InstantAgent):
    def execute(self, task) -> Outcome:
        time.sleep(0.4)
        return super().execute(task)


def _mission(outage_s: float | None) -> dict:
    world = default_world()
    result = plan(MISSION, world, parameters=cp.SolveParameters(time_limit_s=5, workers=2, seed=0))
    endpoint = _endpoint()
    router = [ZenohBus(listen=endpoint)]

    def blip() -> None:
        router[0].close()
        time.sleep(outage_s)
        router[0] = ZenohBus(listen=endpoint)

    try:
        with running_team(endpoint, world, _SteadyAgent) as agents, ZenohBus(connect=endpoint) as bus:
            dispatcher = Dispatcher(bus, result, speed=0, deadline_s=180)
            if outage_s is not None:
                after_done(dispatcher, 3, blip)
            t0 = time.monotonic()
            report = dispatcher.run(wait_for_agents_s=10)
            wall = time.monotonic() - t0
    finally:
        router[0].close()
    runs = [task for a in agents for task in a.done]
    return {"outage_s": outage_s, "outcome": report.outcome.value, "wall_s": round(wall, 2),
            "outages_seen": dispatcher.link.outages, "outage_seen_s": [round(x, 2) for x in dispatcher.link.lasted_s],
            "tasks": len(result.schedule.assignments),
            "tasks_run": len(runs), "tasks_run_twice": len(runs) - len(set(runs))}


def _wait(condition, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    return bool(condition())


def _duplicate(stubborn: bool) -> dict:
    """A second h1 joins once the first holds the id; then the mission runs."""
    world = default_world()
    result = plan(MISSION, world, parameters=cp.SolveParameters(time_limit_s=5, workers=2, seed=0))
    endpoint = _endpoint()
    stop = threading.Event()  # the duplicate's
    with ZenohBus(listen=endpoint) as router, ZenohBus(connect=endpoint) as duplicate_bus, \
            running_team(endpoint, world, InstantAgent) as agents:
        sessions = AgentSessions(router).start()
        _wait(lambda: sessions.alive() == {a.id for a in world.agents})
        heard: list = []
        thread = None
        if stubborn:  # listens on its own session's key and on the bare one, and never stops
            for key in (Keys.tasks("h1", duplicate_bus.session_id), Keys.tasks("h1")):
                duplicate_bus.subscribe(key, lambda k, p: heard.append(decode(p)))
            duplicate_bus.declare_token(Keys.alive("h1", duplicate_bus.session_id))
            _wait(lambda: any(isinstance(m, SessionRefused) for m in heard))
            duplicate = None
        else:
            duplicate = InstantAgent(duplicate_bus, "h1", "human")
            thread = threading.Thread(target=duplicate.run, args=(stop,), daemon=True)
            thread.start()
            _wait(lambda: duplicate.refused is not None)
        try:
            t0 = time.monotonic()
            report = Dispatcher(router, result, speed=0, deadline_s=120, sessions=sessions).run(wait_for_agents_s=10)
            wall = time.monotonic() - t0
        finally:
            stop.set()
            if thread is not None:
                thread.join(timeout=5)
            sessions.close()
    runs = [task for a in agents for task in a.done] + (list(duplicate.done) if duplicate else [])
    given = [m for m in heard if isinstance(m, TaskAssignment)] + (list(duplicate.done) if duplicate else [])
    return {"duplicate": "ignores its refusal" if stubborn else "stops when refused",
            "refused": sessions.refused.get("h1", 0), "duplicate_stopped": duplicate is not None and duplicate.refused is not None,
            "tasks_to_duplicate": len(given), "outcome": report.outcome.value,
            "wall_s": round(wall, 2),
            "tasks": len(result.schedule.assignments), "tasks_run": len(runs), "tasks_run_twice": len(runs) - len(set(runs))}


def bench_security(round_trips: int = 2000, outage_s: float = 3.0) -> dict:
    layout = world_layout(default_world())
    with tempfile.TemporaryDirectory() as tmp:
        passwords = new_users(users_of(layout))
        users_file = write_users(Path(tmp) / "secrets", passwords)[0]
        secured = {"users_file": users_file, "access": access_control(layout)}
        as_users = {u: Credentials(u, passwords[u]) for u in (PLANNER, "r1")}
        latency = {"open": _round_trips({}, {PLANNER: None, "r1": None}, round_trips),
                   "users and rules": _round_trips(secured, as_users, round_trips)}
        sessions = _sessions(secured, as_users["r1"])
    missions = [_mission(None), _mission(outage_s)]
    duplicates = [_duplicate(stubborn=False), _duplicate(stubborn=True)]
    return {"mission": MISSION, "latency": latency, "sessions": sessions, "missions": missions,
            "duplicates": duplicates, "rules": len(access_control(layout)["rules"]),
            "pose_attacks": bench_pose_attacks(_endpoint(), _SteadyAgent),
            "amplification": amplification.bench_amplification()}


def markdown(r: dict) -> list[str]:
    lat, ses = r["latency"], r["sessions"]
    lines = [
        "## Zenoh security and router outages (`python -m bench security`)", "",
        f"Round trips through a router on loopback (r1 publishes its event, the planner answers on r1's tasks "
        f"key), {lat['open']['round_trips']} each after 50 for warm-up, two client sessions in one process:", "",
        "| router | p50 | p99 |", "|---|---|---|",
    ]
    lines += [f"| {name} | {v['p50_ms']:.3f} ms | {v['p99_ms']:.3f} ms |" for name, v in lat.items()]
    lines += ["", f"The rules: {r['rules']} allow rules over a default deny (the lab world). Opening a session with "
              f"credentials: median {ses['open_median_ms']:.1f} ms over {ses['runs']}; anonymous sessions refused "
              f"{ses['anonymous_refused']} of {ses['runs']}, in a median {ses['refusal_median_ms']:.1f} ms.", "",
              f"\"{r['mission']}\" with two agents that take 0.4 s per task (no MuJoCo), dispatcher and agents "
              "each a client of a router in the same process, the router closed after 3 tasks:", "",
              "| outage | outcome | mission wall s | outages seen (tokens lost to catch-up done) | tasks run / planned | run twice |",
              "|---|---|---|---|---|---|"]
    for m in r["missions"]:
        outage = "none" if m["outage_s"] is None else f"{m['outage_s']:g} s"
        seen = ", ".join(f"{x:.1f} s" for x in m["outage_seen_s"]) or "none"
        lines.append(f"| {outage} | {m['outcome']} | {m['wall_s']:.1f} | {m['outages_seen']} ({seen}) | "
                     f"{m['tasks_run']} / {m['tasks']} | {m['tasks_run_twice']} |")
    if r.get("duplicates"):
        lines += ["", "A duplicate agent: a second session claiming h1 once the first holds the id (protocol 4, "
                  "docs/protocol.md \"One session per agent\"), then the same mission with instant agents:", "",
                  "| duplicate | refused | stopped | tasks sent to it | outcome | tasks run / planned | run twice |",
                  "|---|---|---|---|---|---|---|"]
        for d in r["duplicates"]:
            lines.append(f"| {d['duplicate']} | {d['refused']} | {d['duplicate_stopped']} | {d['tasks_to_duplicate']} | "
                         f"{d['outcome']} | {d['tasks_run']} / {d['tasks']} | {d['tasks_run_twice']} |")
    lines.append("")
    if r.get("pose_attacks"):  # results saved before the pose attacks have none
        lines += markdown_rows(r["pose_attacks"])
    if r.get("amplification"):
        lines += amplification.markdown_rows(r["amplification"])
    return lines
