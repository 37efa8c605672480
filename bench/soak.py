"""`python -m bench soak`: the closed loop soaked in faults, every plan revision checked by an
observer that shares no code with the planner (bench/plan_observer.py).

Three kinds of scenario, each a fresh set of processes on free loopback ports, in a seeded list:
- `demo`: `tessera demo --json --speed max` with 2 arms and 2 people, 1-3 faults of every kind
  (kill, slow, drop, remove, takeover, add) at seeded times (`@Ndone`, `@Ns`); and one fault-free
  run per mission, the makespan baseline;
- `restart`: `tessera serve --spawn-workers`, a mission from the chat and "go", `kill -9` of the
  service after some `done` events on the bus, the same command again, the mission to its end;
  then each agent's `progress` says whether a task ran twice;
- `outage`: an external `tessera router`, the service connected to it, a mission from the chat, a
  `drop` sim_fault to an arm from the bench's own peer, the router killed as soon as the `failed`
  event is on the bus (the repair starts) and started again 3 s later on the same endpoint.

The observer is a Zenoh client of the bench's own on each run's router. A run past its wall-clock
limit is hung, and killed (so is one the dispatcher ended at its deadline, as bench/adapt.py counts).
"""

from __future__ import annotations

import asyncio
import datetime
import json
import os
import platform
import random
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import httpx

from bench.plan_observer import BusObserver

__all__ = ["DEFAULT_SCENARIOS", "Scenario", "Service", "agent_runs", "bench_soak", "free_port", "markdown", "observe",
           "plan_scenarios", "run_soak", "sim_fault"]

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENARIOS = 110        # 100 demo runs, 5 service restarts, 5 router outages
MISSIONS = ("Build the letter L within the grid", "Build the letter T", "Build the digit 7", "Build the letter C")
# 8x8 as the lab, with 16 blocks: 4 per agent's stock, enough spares for strays and take-overs.
GRID, BLOCKS, ROBOTS, HUMANS = (8, 8), 16, 2, 2
WORLD_FLAGS = ["--grid", f"{GRID[0]}x{GRID[1]}", "--blocks", str(BLOCKS), "--robots", str(ROBOTS), "--humans", str(HUMANS)]
ARMS = tuple(f"r{k + 1}" for k in range(ROBOTS))
PEOPLE = tuple(f"h{k + 1}" for k in range(HUMANS))
AGENTS = ARMS + PEOPLE
FAULT_KINDS = ("kill", "slow", "drop", "remove", "takeover", "add")
DEMO_LIMIT_S = 240.0           # a demo takes 5-10 s; the dispatcher's own deadline is about 105 s
SERVICE_LIMIT_S = 240.0        # from "go" to the mission's end, restarts and outages included
READY_LIMIT_S = 120.0
TRIGGER_LIMIT_S = 60.0         # waiting for the done events (restart) or the failed event (outage)
OUTAGE_S = 3.0
TIME_LIMIT_S = "5"             # CP-SAT per plan, as bench/adapt.py
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
       "TESSERA_TIME_LIMIT_S": TIME_LIMIT_S}


@dataclass(frozen=True)
class Scenario:
    index: int
    kind: str                          # demo, restart, outage (and baseline: a fault-free demo)
    mission: str
    faults: tuple[str, ...] = ()       # demo: --fault specs
    kill_after_done: int = 0           # restart: kill -9 once this many done events were on the bus
    drop_before: bool = False          # restart: also a drop to an arm right after "go"
    seed: int = 0

    def label(self) -> str:
        if self.kind == "restart":
            return f"kill -9 after {self.kill_after_done} done" + (", drop" if self.drop_before else "")
        if self.kind == "outage":
            return f"drop, router down {OUTAGE_S:g} s at the failed event"
        return ", ".join(self.faults) or "no fault"


# --- the scenario list ---------------------------------------------------------------------------

def _world():
    from planner_service.domain.world import default_world

    return default_world(cols=GRID[0], rows=GRID[1], blocks=BLOCKS, humans=HUMANS, robots=ROBOTS)


def mission_targets(mission: str) -> list[tuple[int, int]]:
    """The mission's target cells on the soak's world, from the planner's own grammar (no solve):
    the faults need cells to remove, take over and add to."""
    from planner_service.interpret.interpreter import interpret
    from planner_service.interpret.llm import OfflineModel

    return [tuple(c) for c in asyncio.run(interpret(mission, _world(), OfflineModel())).grounded.target.cells]


def _demo_faults(rng: random.Random, first_kind: str, target: list, free: list) -> tuple[str, ...]:
    """1-3 faults, the first of the kind given (so that the list cycles through all of them), each
    at a seeded time: after a number of tasks done, or a mission-clock second (at --speed max the
    mission clock is wall seconds, and a run lasts about two of them)."""
    n = len(target)
    kinds = [first_kind] + [rng.choice(FAULT_KINDS) for _ in range(rng.randrange(0, 3))]
    faults = []
    for kind in kinds:
        when = f"{rng.randrange(0, n - 1)}done" if rng.random() < 0.6 else f"{rng.randrange(0, 16) / 10:g}s"
        if kind == "kill":
            faults.append(f"kill:{rng.choice(AGENTS)}@{when}")
        elif kind == "slow":
            faults.append(f"slow:{rng.choice(AGENTS)}:{rng.choice([2, 3, 4])}@{when}")
        elif kind == "drop":
            faults.append(f"drop:{rng.choice(AGENTS)}@{when}")
        elif kind == "remove":
            faults.append("remove:{},{}@{}".format(*rng.choice(target), when))
        elif kind == "takeover":
            faults.append("takeover:{}:{},{}@{}".format(rng.choice(PEOPLE), *rng.choice(target), when))
        else:
            faults.append("add:{},{}@{}".format(*rng.choice(free), when))
    return tuple(dict.fromkeys(faults))


def plan_scenarios(n: int, seed: int, *, services: tuple[str, ...] | None = None) -> list[Scenario]:
    """The seeded list. By default about one in 22 is a service restart and as many a router
    outage (at least one each); `services` names them instead (the smoke test's choice)."""
    rng = random.Random(f"soak:{seed}")
    if services is None:
        k = max(1, round(n / 22)) if n >= 3 else 0
        services = ("restart",) * k + ("outage",) * k
    services = tuple(services)[:n]
    slots = sorted(rng.sample(range(n), len(services)))
    kinds = ["demo"] * n
    for slot, kind in zip(slots, services):
        kinds[slot] = kind
    world_cells = [(c, r) for c in range(GRID[0]) for r in range(GRID[1])]
    targets = {m: mission_targets(m) for m in MISSIONS}
    out, demos = [], 0
    for i, kind in enumerate(kinds):
        own = random.Random(f"soak:{seed}:{i}")
        mission = own.choice(MISSIONS)
        if kind == "demo":
            target = targets[mission]
            free = [c for c in world_cells if c not in set(target)]
            faults = _demo_faults(own, FAULT_KINDS[(seed + demos) % len(FAULT_KINDS)], target, free)
            demos += 1
            out.append(Scenario(i, kind, mission, faults=faults, seed=seed))
        elif kind == "restart":
            out.append(Scenario(i, kind, mission, kill_after_done=own.randrange(2, 7), drop_before=own.random() < 0.5,
                                seed=seed))
        else:
            out.append(Scenario(i, kind, mission, seed=seed))
    return out


# --- processes -----------------------------------------------------------------------------------

def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _spawn(args: list[str], log_path: Path, stdout: Path | None = None) -> subprocess.Popen:
    """A CLI process in a session of its own (so that it and its children can be ended together),
    its output in files: a pipe nobody reads fills up and stalls the process."""
    log_path.parent.mkdir(parents=True, exist_ok=True)
    out = open(stdout or log_path, "w")
    err = open(log_path, "a") if stdout else subprocess.STDOUT
    try:
        return subprocess.Popen([sys.executable, "-m", "planner_service.cli", *args], cwd=ROOT, env=ENV,
                                stdout=out, stderr=err, start_new_session=True)
    finally:
        out.close()
        if stdout:
            err.close()


def _end(proc: subprocess.Popen | None, grace_s: float = 20.0) -> None:
    if proc is None or proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=grace_s)
    except (ProcessLookupError, PermissionError):
        pass
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=10)


def observe(endpoint: str, alive: Callable[[], bool]) -> BusObserver | None:
    try:
        observer = BusObserver(endpoint, open_timeout_s=90.0, alive=alive)
    except TimeoutError:
        return None
    observer.fetch_layout()
    return observer


# --- demo runs ------------------------------------------------------------------------------------

def _impossible_is_right(out: dict) -> bool:
    """As bench/adapt.py judges it: every cell the run gave up is out of reach of every agent left."""
    killed = {f["spec"].split(":")[1].split("@")[0] for f in out.get("faults", [])
              if f.get("spec", "").startswith("kill:") and f.get("applied")}
    world = _world()
    left = [a for a in world.agents if a.id not in killed]
    named = [tuple(t["cell"]) for t in out.get("tasks", []) if t["status"] == "failed" and t.get("cell")]
    return bool(named) and all(not any(a.reaches(world.grid.cell_center_m(c)) for a in left) for c in named)


def run_demo(sc: Scenario, workdir: Path) -> dict:
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    run_dir = workdir / f"{sc.kind}-{sc.index:03d}"
    args = ["demo", sc.mission, "--speed", "max", "--json", "--time-limit", TIME_LIMIT_S, "--out", str(run_dir / "out"),
            "--zenoh-listen", endpoint, *WORLD_FLAGS, *(x for f in sc.faults for x in ("--fault", f))]
    t0 = time.monotonic()
    proc = _spawn(args, run_dir / "stderr.log", stdout=run_dir / "stdout.json")
    observer = observe(endpoint, lambda: proc.poll() is None)
    hung = False
    try:
        proc.wait(timeout=max(1.0, DEMO_LIMIT_S - (time.monotonic() - t0)))
    except subprocess.TimeoutExpired:
        hung = True
        _end(proc, grace_s=5)
    wall = time.monotonic() - t0
    time.sleep(0.2)  # the last plan_update may still be on its way to the observer
    seen = observer.summary() if observer else None
    if observer:
        observer.dump(run_dir / "observed.jsonl")
        observer.close()
    text = (run_dir / "stdout.json").read_text() if (run_dir / "stdout.json").exists() else ""
    try:
        out = json.loads(text) if text.strip().startswith("{") else {}
    except ValueError:
        out = {}
    if not out and not hung:
        out = {"outcome": "error", "message": (run_dir / "stderr.log").read_text()[-500:]}
    return _demo_row(sc, out, seen, wall, hung, proc.returncode, run_dir)


def _demo_row(sc: Scenario, out: dict, seen: dict | None, wall: float, hung: bool, code, run_dir: Path) -> dict:
    message = out.get("message", "")
    outcome = "hung" if hung or "deadline" in message else out.get("outcome", "error")
    replans = out.get("replans", [])
    return {
        "scenario": sc.index, "kind": sc.kind, "mission": sc.mission, "faults": list(sc.faults),
        "outcome": outcome, "message": message if outcome != "verified" else "",
        "impossible_correct": _impossible_is_right(out) if outcome == "impossible" else None,
        "faults_applied": [f"{f['spec']}: {'applied' if f['applied'] else 'not applied'} ({f['note']})"
                           for f in out.get("faults", [])],
        "replans": [f"{r['reason']}/{r['decision']}" for r in replans],
        "observer": seen,
        "replans_unheard": max(0, len(replans) - (seen or {}).get("revisions", 0)),
        "revisions_failed_check": out.get("revisions_failed_check", 0),
        "executed_makespan_s": out.get("executed_makespan_s"), "actual_makespan_s": out.get("actual_makespan_s"),
        "planned_makespan_s": out.get("planned_makespan_s"),
        "wall_s": round(wall, 2), "exit_code": code, "run_dir": str(run_dir),
    }


# --- the service ----------------------------------------------------------------------------------

class Service:
    """`tessera serve --spawn-workers` on a database of its own; started again with the same
    arguments after a kill -9."""

    def __init__(self, run_dir: Path, zenoh: list[str]):
        self.run_dir, self.port = run_dir, free_port()
        self.db = run_dir / "tessera.db"
        self.args = ["serve", "--spawn-workers", "--db", str(self.db), "--port", str(self.port), *zenoh,
                     "--worker-speed", "max", *WORLD_FLAGS]
        self.base = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None
        self.starts = 0

    def start(self) -> None:
        self.starts += 1
        self.proc = _spawn(self.args, self.run_dir / f"serve-{self.starts}.log")

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def wait_ready(self, timeout_s: float = READY_LIMIT_S) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and self.alive():
            try:
                r = httpx.get(f"{self.base}/readyz", timeout=2)
                if r.status_code == 200 and set(AGENTS) <= set(r.json()["agents"]):
                    return True
            except httpx.HTTPError:
                pass
            time.sleep(0.3)
        return False

    def kill9(self) -> None:
        os.kill(self.proc.pid, signal.SIGKILL)  # the service alone: its workers live on, as after a crash
        self.proc.wait(timeout=10)

    def chat_and_go(self, mission: str) -> tuple[str, dict]:
        first = httpx.post(f"{self.base}/v1/chat", json={"message": mission}, timeout=60).json()
        if "mission_id" not in first:  # the chat planned nothing (a refusal, or planning over its budget)
            raise NotPlanned(first.get("reply", str(first)))
        go = httpx.post(f"{self.base}/v1/chat", json={"message": "go", "conversation_id": first["conversation_id"]},
                        timeout=60).json()
        return first["mission_id"], {"plan": first.get("plan") or {}, "go_reply": go.get("reply", "")}

    def wait_end(self, mission: str, timeout_s: float) -> dict | None:
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                view = httpx.get(f"{self.base}/v1/missions/{mission}", timeout=5).json()
                if view.get("status") in ("done", "failed", "cancelled"):
                    return view
            except (httpx.HTTPError, ValueError):
                pass  # restarting
            if time.monotonic() >= deadline:
                return None
            time.sleep(0.3)

    def wait_for(self, trigger: threading.Event, mission: str, timeout_s: float = TRIGGER_LIMIT_S) -> bool:
        """Until the trigger fires; False if the mission ended first or time ran out."""
        deadline = time.monotonic() + timeout_s
        while not trigger.wait(0.25):
            if time.monotonic() > deadline or self.wait_end(mission, 0) is not None:
                return trigger.is_set()
        return True

    def stop(self) -> None:
        _end(self.proc)
        subprocess.run([sys.executable, "-m", "planner_service.cli", "stop-workers", "--db", str(self.db)],
                       cwd=ROOT, env=ENV, capture_output=True, timeout=60)


def sim_fault(agent: str, kind: str = "drop") -> dict:
    return {"schema_version": "2", "type": "sim_fault", "agent_id": agent, "kind": kind, "factor": 1.0}


def _busy_arm(plan: dict, rng: random.Random) -> str:
    """An arm the plan gives work to: a drop to an idle one would never strike."""
    working = sorted({a["agent_id"] for a in plan.get("schedule", {}).get("assignments", []) if a["agent_id"] in ARMS})
    return rng.choice(working or list(ARMS))


def agent_runs(observer: BusObserver, mission: str) -> dict:
    """What each agent says it did for this mission: every task run once, none done twice."""
    finished, answered = [], []
    for agent in AGENTS:
        for reply in observer.query(f"tessera/agents/{agent}/progress", timeout_s=3):
            if reply.get("type") == "agent_progress":
                answered.append(agent)
                finished += [{**f, "agent_id": agent} for f in reply.get("finished", []) if f.get("mission_id") == mission]
    twice = [f"{f['agent_id']}:{f['task_id']} ran {f['runs']} times" for f in finished if f.get("runs", 1) > 1]
    done_ids = [f["task_id"].split(".")[0] for f in finished if f.get("ok")]
    twice += [f"{t} done {done_ids.count(t)} times (under several wire ids)" for t in sorted(set(done_ids))
              if done_ids.count(t) > 1]
    return {"agents_answered": answered, "finished": len(finished), "ran_twice": twice}


class NotPlanned(Exception):
    """The chat answered the mission without a plan; the scenario is a row of its own, not a crash of the soak."""


def _not_planned_row(sc: Scenario, reply: str, observer, wall: float) -> dict:
    view = {"status": "not_planned", "message": f"the chat planned nothing: {reply}"}
    return _service_row(sc, view, observer.summary(), {}, wall, {})


def _service_row(sc: Scenario, view: dict | None, seen: dict | None, runs: dict, wall: float, extra: dict) -> dict:
    status = view.get("status") if view else None
    message = view.get("message", "") if view else "the mission had not ended within the limit"
    outcome = "hung" if view is None or "deadline" in message else \
        "verified" if status == "done" and message.startswith("verified") else status
    replans = view.get("replans", []) if view else []
    return {
        "scenario": sc.index, "kind": sc.kind, "mission": sc.mission, "faults": [sc.label()],
        "outcome": outcome, "message": message if outcome != "verified" else "", "impossible_correct": None,
        "replans": [f"{r['reason']}/{r['decision']}" for r in replans], "observer": seen,
        "replans_unheard": max(0, len(replans) - (seen or {}).get("revisions", 0)),
        "revisions_failed_check": 0, "runs": runs, "wall_s": round(wall, 2), **extra,
    }


def run_restart(sc: Scenario, workdir: Path) -> dict:
    run_dir = workdir / f"{sc.kind}-{sc.index:03d}"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    service = Service(run_dir, ["--zenoh-listen", endpoint])
    rng = random.Random(f"soak:{sc.seed}:{sc.index}:run")
    t0 = time.monotonic()
    observer, view, runs, extra = None, None, {}, {}
    try:
        service.start()
        observer = observe(endpoint, service.alive)
        if observer is None or not service.wait_ready():
            return _service_row(sc, None, None, {}, time.monotonic() - t0, {"error": "the service never became ready"})
        observer.fetch_layout()
        done, enough = [0], threading.Event()
        mission_box: dict = {}

        def count(event: dict) -> None:
            if event.get("mission_id") == mission_box.get("id") and event.get("event") == "done":
                done[0] += 1
                if done[0] >= sc.kill_after_done:
                    enough.set()

        observer.hooks.append(count)
        try:
            mission_box["id"], chat = service.chat_and_go(sc.mission)
        except NotPlanned as refused:
            return _not_planned_row(sc, str(refused), observer, time.monotonic() - t0)
        t_go = time.monotonic()
        if sc.drop_before:
            arm = extra["drop_to"] = _busy_arm(chat["plan"], rng)
            observer.publish(f"tessera/sim/faults/{arm}", sim_fault(arm))
        triggered = service.wait_for(enough, mission_box["id"])
        service.kill9()
        extra.update(killed_after_done=done[0], kill_triggered=triggered, kill_at_s=round(time.monotonic() - t_go, 2),
                     revisions_before_kill=observer.summary()["revisions"])
        service.start()
        extra["ready_again"] = service.wait_ready()
        view = service.wait_end(mission_box["id"], SERVICE_LIMIT_S - (time.monotonic() - t_go))
        extra["mission_s"] = round(time.monotonic() - t_go, 2)
        runs = agent_runs(observer, mission_box["id"])
    finally:
        seen = observer.summary() if observer else None
        service.stop()
        if observer:
            observer.dump(run_dir / "observed.jsonl")
            observer.close()
    return _service_row(sc, view, seen, runs, time.monotonic() - t0, extra)


def run_outage(sc: Scenario, workdir: Path) -> dict:
    run_dir = workdir / f"{sc.kind}-{sc.index:03d}"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    router_args = ["router", "--listen", endpoint]
    routers = [_spawn(router_args, run_dir / "router-1.log")]
    service = Service(run_dir, ["--zenoh-connect", endpoint])
    rng = random.Random(f"soak:{sc.seed}:{sc.index}:run")
    t0 = time.monotonic()
    observer, view, runs, extra = None, None, {}, {}
    try:
        observer = observe(endpoint, lambda: routers[0].poll() is None)
        service.start()
        if observer is None or not service.wait_ready():
            return _service_row(sc, None, None, {}, time.monotonic() - t0, {"error": "the service never became ready"})
        observer.fetch_layout()
        killed, mission_box = threading.Event(), {}

        def kill_router(event: dict) -> None:
            # On the observer's own thread, the moment the failure is heard: the planner is repairing now.
            if (event.get("mission_id") == mission_box.get("id") and event.get("event") == "failed"
                    and event.get("reason") != "cancelled" and not killed.is_set()):
                killed.set()
                os.kill(routers[0].pid, signal.SIGKILL)
                mission_box["revisions_at_kill"] = observer.checker.revisions

        observer.hooks.append(kill_router)
        try:
            mission_box["id"], chat = service.chat_and_go(sc.mission)
        except NotPlanned as refused:
            return _not_planned_row(sc, str(refused), observer, time.monotonic() - t0)
        t_go = time.monotonic()
        arm = _busy_arm(chat["plan"], rng)
        observer.publish(f"tessera/sim/faults/{arm}", sim_fault(arm))
        extra["drop_to"] = arm
        extra["outage_triggered"] = service.wait_for(killed, mission_box["id"])
        if extra["outage_triggered"]:
            extra["failed_at_s"] = round(time.monotonic() - t_go, 2)
            routers[0].wait(timeout=10)
            time.sleep(OUTAGE_S)
            routers.append(_spawn(router_args, run_dir / "router-2.log"))
            extra["revisions_before_outage"] = mission_box.get("revisions_at_kill")
        view = service.wait_end(mission_box["id"], SERVICE_LIMIT_S - (time.monotonic() - t_go))
        extra["mission_s"] = round(time.monotonic() - t_go, 2)
        runs = agent_runs(observer, mission_box["id"])
    finally:
        seen = observer.summary() if observer else None
        service.stop()
        for router in routers:
            _end(router, grace_s=5)
        if observer:
            observer.dump(run_dir / "observed.jsonl")
            observer.close()
    return _service_row(sc, view, seen, runs, time.monotonic() - t0, extra)


# --- the soak -------------------------------------------------------------------------------------

RUNNERS = {"demo": run_demo, "baseline": run_demo, "restart": run_restart, "outage": run_outage}


def run_soak(n: int, seed: int, *, baseline: bool = True, services: tuple[str, ...] | None = None,
             scenario_list: list[Scenario] | None = None, workdir: Path | None = None, keep: bool = False,
             log: Callable[[str], None] = print) -> dict:
    """The seeded list of `n` scenarios, or `scenario_list` as given (the smoke test's: a few chosen
    ones, each kind once)."""
    scenarios = plan_scenarios(n, seed, services=services) if scenario_list is None else list(scenario_list)
    workdir = Path(workdir or tempfile.mkdtemp(prefix="tessera-soak-"))
    started, rows, baselines = time.monotonic(), [], {}
    for sc in scenarios:
        if baseline and sc.kind == "demo" and sc.mission not in baselines:
            clean = Scenario(1000 + len(baselines), "baseline", sc.mission, seed=seed)
            baselines[sc.mission] = run_demo(clean, workdir)
            log(_line(baselines[sc.mission]))
            if not keep and _clean(baselines[sc.mission]):
                shutil.rmtree(baselines[sc.mission]["run_dir"], ignore_errors=True)
        row = RUNNERS[sc.kind](sc, workdir)
        base = baselines.get(sc.mission) or {}
        row["fault_free_executed_makespan_s"] = base.get("executed_makespan_s")
        row["fault_free_actual_makespan_s"] = base.get("actual_makespan_s")
        ratio = (row.get("executed_makespan_s") or 0) / base["executed_makespan_s"] \
            if row["outcome"] == "verified" and base.get("executed_makespan_s") and row.get("executed_makespan_s") else None
        row["makespan_vs_fault_free"] = None if ratio is None else round(ratio, 3)
        rows.append(row)
        log(_line(row))
        if not keep and _clean(row):
            shutil.rmtree(row.get("run_dir") or workdir / f"{sc.kind}-{sc.index:03d}", ignore_errors=True)
    result = {"scenarios": len(rows), "seed": seed, "rows": rows, "baselines": list(baselines.values()),
              "totals": totals(rows, list(baselines.values())), "wall_s": round(time.monotonic() - started, 1),
              "workdir": str(workdir)}
    return result


def _clean(row: dict) -> bool:
    seen = row.get("observer") or {}
    return (row["outcome"] == "verified" and not seen.get("revisions_failed") and not seen.get("false_failures")
            and not (row.get("runs") or {}).get("ran_twice"))


def _line(row: dict) -> str:
    seen = row.get("observer") or {}
    return (f"[{row['kind']} {row['scenario']}] {row['mission']} | {', '.join(row['faults']) or 'no fault'} -> "
            f"{row['outcome']}{' (' + row['message'][:120] + ')' if row['message'] else ''}; "
            f"revisions {seen.get('revisions', '?')}, failed check {seen.get('revisions_failed', '?')}, "
            f"false failures {seen.get('false_failures', '?')}; {row['wall_s']} s")


def _examples(rows: list[dict], limit: int = 3) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for row in rows:
        for p in (row.get("observer") or {}).get("problems", []):
            bucket = out.setdefault(p["check"] + (f" ({p['among']})" if p.get("among") else ""), [])
            if len(bucket) < limit:
                bucket.append(f"scenario {row['scenario']} ({row['kind']}): {p['message']}")
    return out


def totals(rows: list[dict], baselines: list[dict]) -> dict:
    every = rows + baselines
    seen = [r.get("observer") or {} for r in every]
    ratios = [r["makespan_vs_fault_free"] for r in rows if r.get("makespan_vs_fault_free")]
    by_check: dict[str, int] = {}
    for s in seen:
        for p in s.get("problems", []):
            name = p["check"] + (f" ({p['among']})" if p.get("among") else "")
            by_check[name] = by_check.get(name, 0) + 1
    count = lambda f: sum(1 for r in rows if f(r))  # noqa: E731
    return {
        "by_kind": {k: count(lambda r, k=k: r["kind"] == k) for k in ("demo", "restart", "outage")},
        "verified": count(lambda r: r["outcome"] == "verified"),
        "correctly_impossible": count(lambda r: r["outcome"] == "impossible" and r["impossible_correct"]),
        "wrongly_impossible": count(lambda r: r["outcome"] == "impossible" and not r["impossible_correct"]),
        "hung": count(lambda r: r["outcome"] == "hung"),
        "other": count(lambda r: r["outcome"] not in ("verified", "impossible", "hung")),
        "revisions_observed": sum(s.get("revisions", 0) for s in seen),
        "revisions_failed_check": sum(s.get("revisions_failed", 0) for s in seen),
        "problems_by_check": by_check,
        "planner_revisions_failed_check": sum(r.get("revisions_failed_check") or 0 for r in every),
        "plan_time_not_checkable": sum(s.get("plan_time_not_checkable", 0) for s in seen),
        "false_failures": sum(s.get("false_failures", 0) for s in seen),
        "replans_unheard": sum(r.get("replans_unheard", 0) for r in every),
        "gaps_excused_by_outage": sum(s.get("excused_gaps", 0) for s in seen),
        "observer_missing": sum(1 for r in every if not r.get("observer")),
        "tasks_ran_twice": sum(len((r.get("runs") or {}).get("ran_twice", [])) for r in rows),
        "makespan_vs_fault_free": {"n": len(ratios), "median": statistics.median(ratios) if ratios else None,
                                   "min": min(ratios, default=None), "max": max(ratios, default=None)},
        "wall_s_demo_median": statistics.median([r["wall_s"] for r in rows if r["kind"] == "demo"] or [0]),
        "examples": _examples(every),
    }


def bench_soak(results: Path, *, scenarios: int = DEFAULT_SCENARIOS, seed: int = 0) -> dict:
    command = f"python -m bench soak --scenarios {scenarios} --seed {seed}"
    result = run_soak(scenarios, seed, log=lambda line: print(line, flush=True))
    return {"command": command, "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform(),
                        "load_average": list(os.getloadavg())},
            "world": {"grid": f"{GRID[0]}x{GRID[1]}", "blocks": BLOCKS, "robots": ROBOTS, "humans": HUMANS},
            "missions": list(MISSIONS), "limits_s": {"demo": DEMO_LIMIT_S, "service": SERVICE_LIMIT_S},
            "scenario_list": [asdict(s) for s in plan_scenarios(scenarios, seed)], **result}


# --- the report -----------------------------------------------------------------------------------

def _f(x, spec=".2f") -> str:
    return "-" if x is None else format(x, spec)


def markdown(r: dict) -> list[str]:
    t = r["totals"]
    n = r["scenarios"]
    m = t["makespan_vs_fault_free"]
    lines = ["## Soak (`python -m bench soak`)", "",
             f"`{r['command']}`, {r['date']}, on {r['machine']['platform']} ({r['machine']['cpus']} cores, load average "
             f"{', '.join(f'{x:.1f}' for x in r['machine']['load_average'])} at the start); {r['wall_s']:.0f} s in all. "
             f"World {r['world']['grid']}, {r['world']['blocks']} blocks, {r['world']['robots']} arms, "
             f"{r['world']['humans']} people; missions {', '.join(r['missions'])}. Demo runs are `tessera demo --json "
             "--speed max` with 1-3 seeded faults of every kind; restarts kill -9 `tessera serve --spawn-workers` "
             "mid-mission and start it again; outages kill an external `tessera router` at the `failed` event of a "
             f"dropped grasp and start it again {OUTAGE_S:g} s later. Every `plan_update` is checked by an observer of "
             "the bench's own (bench/plan_observer.py, no planner code): revisions +1, no agent double-booked, no "
             "waiting task before `replan.plan_time_s`, `makespan_after_s` the last planned end; and false failures "
             "(a `task_failed` repair of a task reported done whose block the bus already showed on its cell).", "",
             "| scenarios | verified | correctly impossible | wrongly impossible | hung | other | revisions seen | "
             "failed the observer's check | planner's `revisions_failed_check` | plan_time_s not checkable | "
             "false failures | tasks run twice | makespan / fault-free (median, min-max) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
             f"| {n} ({', '.join(f'{v} {k}' for k, v in t['by_kind'].items())}) | {t['verified']} | "
             f"{t['correctly_impossible']} | {t['wrongly_impossible']} | {t['hung']} | {t['other']} | "
             f"{t['revisions_observed']} | {t['revisions_failed_check']} "
             f"({', '.join(f'{k}: {v}' for k, v in sorted(t['problems_by_check'].items()) if k != 'false_failure') or '-'}) | "
             f"{t['planner_revisions_failed_check']} | {t['plan_time_not_checkable']} | {t['false_failures']} | "
             f"{t['tasks_ran_twice']} | {_f(m['median'])} ({_f(m['min'])}-{_f(m['max'])}, {m['n']} runs) |", ""]
    lines += [f"Problems found, by check (a count of problems; a revision may have several), and examples. A "
              "double-booking is `(done)` when one of the two tasks is done, `(live)` when neither is. Repairs the "
              f"demo or the service reported that the observer never heard: {t['replans_unheard']}; revision gaps "
              f"excused because the observer itself was cut off: {t['gaps_excused_by_outage']}.", ""]
    for check, examples in sorted(t["examples"].items()):
        lines += [f"- `{check}`: {t['problems_by_check'].get(check, 0)}, e.g. " + "; ".join(examples)]
    lines += ["", "Service scenarios (run s: from the first process started to the last stopped; mission s: from "
              "\"go\" to the mission's end):", "",
              "| # | kind | mission | what | outcome | run s | mission s | repairs | revisions seen / failed | "
              "repairs unheard | tasks run twice |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in (x for x in r["rows"] if x["kind"] != "demo"):
        seen = row.get("observer") or {}
        lines.append(f"| {row['scenario']} | {row['kind']} | {row['mission']} | {', '.join(row['faults'])} | "
                     f"{row['outcome']}{' (' + row['message'] + ')' if row['message'] else ''} | {row['wall_s']} | "
                     f"{row.get('mission_s', '-')} | {', '.join(row['replans']) or '-'} | {seen.get('revisions', '-')} / "
                     f"{seen.get('revisions_failed', '-')} | {row.get('replans_unheard', 0)} | "
                     f"{'; '.join((row.get('runs') or {}).get('ran_twice', [])) or 0} |")
    lines += ["", "Demo runs (plan seconds; the fault-free makespan of each mission: "
              + ", ".join(f"{b['mission']} {_f(b.get('executed_makespan_s'), '.1f')} s" for b in r["baselines"]) + "):", "",
              "| # | mission | faults | outcome | repairs | revisions seen / failed | false failures | makespan / fault-free | wall s |",
              "|---|---|---|---|---|---|---|---|---|"]
    for row in (x for x in r["rows"] if x["kind"] == "demo"):
        seen = row.get("observer") or {}
        why = f" ({row['message']})" if row["message"] else ""
        lines.append(f"| {row['scenario']} | {row['mission'].removeprefix('Build the ')} | {', '.join(row['faults'])} | "
                     f"{row['outcome']}{why} | {', '.join(row['replans']) or '-'} | {seen.get('revisions', '-')} / "
                     f"{seen.get('revisions_failed', '-')} | {seen.get('false_failures', '-')} | "
                     f"{_f(row.get('makespan_vs_fault_free'))} | {row['wall_s']} |")
    return lines + [""]
