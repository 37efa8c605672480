"""Simulated worker processes: one `python -m agents.worker` per agent, each in its own session,
found again after a restart of the planner and stopped with psutil.

A pool is the folder of the workers' logs (the service's is worker-logs/ beside its database).
Each worker carries its pool in its environment (TESSERA_WORKER_POOL), so `tessera stop-workers`
stops one service's workers and never another's, even on the same router.
With credentials, each worker joins as its own Zenoh user; the password goes in its environment,
never on its command line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path

import psutil

from agents.credentials import PASSWORD_ENV
from planner_service.domain.world import Agent

__all__ = ["OBSERVER", "POOL_VARIABLE", "SAFETY", "pool_workers", "running_worker", "safety_runs_at", "spawn_observer",
           "spawn_safety", "spawn_workers", "stop_pool_workers", "stop_workers"]

ROOT = Path(__file__).resolve().parent.parent.parent
POOL_VARIABLE = "TESSERA_WORKER_POOL"
OBSERVER = "observer"  # the table's sensing (agents/observer.py): in the pool under this id, beside the agents
SAFETY = "safety"      # the safety monitor (agents/safety/monitor.py): in the pool under this id too


def safety_runs_at(speed: float) -> bool:
    """Whether a simulation at this real-time factor gets a safety monitor: not flat out (0), where
    nothing bounds a reaction in the simulation's own time (docs/safety.md)."""
    return speed > 0


def _die_with_parent() -> None:
    """Linux: the worker gets SIGTERM when the process that spawned it dies, even by SIGKILL."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _command(agent: Agent, endpoint: str, speed: float, seed: int, user: bool, safety: bool, fatigue: float = 0.0) -> list[str]:
    return [sys.executable, "-m", "agents.worker", agent.kind, "--id", agent.id, "--zenoh-connect", endpoint,
            "--speed", "max" if speed <= 0 else str(speed), "--seed", str(seed),
            *(["--zenoh-user", agent.id] if user else []),
            *(["--fatigue", f"{fatigue:g}"] if fatigue > 0 and agent.kind == "human" else []),
            *(["--no-safety"] if agent.kind == "manipulator" and not safety else [])]


def _workers() -> Iterable[tuple[psutil.Process, dict[str, str]]]:
    """Every live `agents.worker` process, with its flags, and every `agents.observer` (as `--id
    observer`) and `agents.safety` (as `--id safety`)."""
    for proc in psutil.process_iter(["cmdline"]):
        cmdline = proc.info["cmdline"] or []
        if "agents.worker" in cmdline:
            yield proc, dict(zip(cmdline, cmdline[1:]))
        elif "agents.observer" in cmdline:
            yield proc, {**dict(zip(cmdline, cmdline[1:])), "--id": OBSERVER}
        elif "agents.safety" in cmdline:
            yield proc, {**dict(zip(cmdline, cmdline[1:])), "--id": SAFETY}


def pool_workers(logs: Path) -> dict[str, psutil.Process]:
    """The live workers spawned into this pool, by agent id."""
    pool = str(logs.resolve())
    found = {}
    for proc, flags in _workers():
        try:
            if proc.environ().get(POOL_VARIABLE) == pool and "--id" in flags:
                found[flags["--id"]] = proc
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return found


def running_worker(endpoint: str, agent_id: str) -> int | None:
    """The pid of a live worker process for this agent connected to this router endpoint (one an
    earlier run of the planner started and that outlived it), or None."""
    for proc, flags in _workers():
        if flags.get("--id") == agent_id and flags.get("--zenoh-connect") == endpoint:
            return proc.pid
    return None


def _environment(logs: Path) -> dict[str, str]:
    base = {k: v for k, v in os.environ.items() if k != PASSWORD_ENV}
    base["PYTHONPATH"] = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    base[POOL_VARIABLE] = str(logs.resolve())
    return base


def spawn_observer(endpoint: str, logs: Path, *, die_with_parent: bool = False,
                   password: str | None = None) -> subprocess.Popen:
    """The simulation's sensing (`python -m agents.observer`), logging to logs/observer.log; with
    `password`, it joins as the Zenoh user `observer`."""
    logs.mkdir(parents=True, exist_ok=True)
    env = {**_environment(logs), **({PASSWORD_ENV: password} if password is not None else {})}
    command = [sys.executable, "-m", "agents.observer", "--zenoh-connect", endpoint,
               *(["--zenoh-user", OBSERVER] if password is not None else [])]
    with open(logs / f"{OBSERVER}.log", "a") as log:
        return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                preexec_fn=_die_with_parent if die_with_parent else None)


def spawn_safety(endpoint: str, logs: Path, *, die_with_parent: bool = False,
                 password: str | None = None) -> subprocess.Popen:
    """The safety monitor (`python -m agents.safety`), logging to logs/safety.log; with `password`,
    it joins as the Zenoh user `safety`."""
    logs.mkdir(parents=True, exist_ok=True)
    env = {**_environment(logs), **({PASSWORD_ENV: password} if password is not None else {})}
    command = [sys.executable, "-m", "agents.safety", "--zenoh-connect", endpoint,
               *(["--zenoh-user", SAFETY] if password is not None else [])]
    with open(logs / f"{SAFETY}.log", "a") as log:
        return subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                preexec_fn=_die_with_parent if die_with_parent else None)


def spawn_workers(agents: Iterable[Agent], endpoint: str, speed: float, seed: int, logs: Path, *,
                  die_with_parent: bool = False, passwords: Mapping[str, str] | None = None,
                  safety: bool = True, fatigue: float = 0.0) -> dict[str, subprocess.Popen]:
    """One process per agent, logging to logs/{agent}.log. The demo's workers die with it; the
    service's outlive a crash of the service on purpose, so that a restarted service finds them
    (`running_worker`) and resumes their work. With `passwords` (agent id -> password), each
    joins as the Zenoh user of its own id. Arms obey the safety monitor unless `safety` is False
    (`--no-safety`: they run without one, and say so in their logs). `fatigue`: the simulated
    people tire at this rate (agents/fatigue.py)."""
    logs.mkdir(parents=True, exist_ok=True)
    base = _environment(logs)
    procs = {}
    for i, agent in enumerate(agents):
        env = {**base, PASSWORD_ENV: passwords[agent.id]} if passwords is not None else base
        with open(logs / f"{agent.id}.log", "a") as log:
            procs[agent.id] = subprocess.Popen(_command(agent, endpoint, speed, seed + i, passwords is not None, safety, fatigue),
                                               stdout=log,
                                               stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                               preexec_fn=_die_with_parent if die_with_parent else None)
    return procs


def stop_workers(procs: dict[str, subprocess.Popen], grace_s: float = 5.0) -> None:
    """SIGTERM each worker (and anything it started), SIGKILL what is left after `grace_s`."""
    _terminate([p.pid for p in procs.values()], grace_s)
    for p in procs.values():
        p.poll()  # reap, so no zombie is left behind


def stop_pool_workers(logs: Path, grace_s: float = 5.0) -> list[tuple[str, int]]:
    """Stop the live workers of this pool (`tessera stop-workers`); (agent id, pid) of each."""
    found = sorted((agent, proc.pid) for agent, proc in pool_workers(logs).items())
    _terminate([pid for _, pid in found], grace_s)
    return found


def _terminate(pids: list[int], grace_s: float) -> None:
    targets: list[psutil.Process] = []
    for pid in pids:
        try:
            proc = psutil.Process(pid)
            targets += [proc, *proc.children(recursive=True)]
        except psutil.NoSuchProcess:
            continue
    for proc in targets:
        try:
            proc.terminate()
        except psutil.NoSuchProcess:
            pass
    _, alive = psutil.wait_procs(targets, timeout=grace_s)
    for proc in alive:
        try:
            proc.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(alive, timeout=2)
