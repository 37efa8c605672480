"""`python -m bench failover`: the dispatching replica killed at a random moment, 20 times.

One deployment on this machine's loopback (bench/replica_harness.py, as tests/test_replicas_failover.py
builds it): a `tessera router`, two `tessera serve --replica` on one database of a throwaway
PostgreSQL cluster (bench/pg_cluster.py), a MuJoCo worker per agent at speed 8, lease TTL 2 s.
Each run plans a mission on one replica and executes it through the other (the L and the T in
turn, each on the table the last one left), waits a random, seeded share (10-60 %) of the plan's
wall makespan after a replica took its lease, and kills that replica with SIGKILL. Measured from
the kill: until another replica holds the lease (a new epoch), and until an agent accepted the new
holder's first assignment. Then the mission must end verified with every task done exactly once
(harness `outcome`), and the killed replica is started again, as a supervisor would, for the next
run. p99 of 20 runs is their largest (nearest rank).

With `--failover-netns` (root, `ip`), the scenarios across network namespaces run too, each
`--failover-netns-runs` times (bench/failover_lab.py): the dispatching replica killed, a router's
link cut for a few seconds, a router restarted, each ending verified with every task done once.
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import random
import statistics
import tempfile
import time
from pathlib import Path

from bench.replica_harness import (
    AGENTS,
    LEASE_TTL_S,
    SPEED,
    Api,
    Deployment,
    Host,
    free_port,
    outcome,
    progress,
    start_mission,
    take_over,
    wait_lease,
    wait_ready,
)

__all__ = ["GOAL_P99_S", "MISSIONS", "bench_failover", "markdown", "percentiles"]

MISSIONS = ("Build the letter L within the grid", "Build the letter T")
GOAL_P99_S = 5.0
KILL_SHARE = (0.1, 0.6)  # of the plan's wall makespan, after the lease was taken


def percentiles(values: list[float]) -> dict:
    """p50 (median) and p99 by nearest rank (of 20 values: the largest), None when there are none."""
    if not values:
        return {"p50": None, "p99": None, "n": 0}
    ordered = sorted(values)
    return {"p50": round(statistics.median(ordered), 3), "p99": ordered[math.ceil(0.99 * len(ordered)) - 1], "n": len(ordered)}


def _run_loopback(runs: int, seed: int, workdir: Path) -> list[dict]:
    from bench.pg_cluster import Cluster
    from planner_service.service.store import open_store

    cluster = Cluster().start()
    here = Host()
    rng = random.Random(seed)
    rows: list[dict] = []
    try:
        db = cluster.create_database()
        with Deployment(workdir) as deployment:
            endpoint = deployment.router("router", here, free_port())
            apis = {name: Api(deployment.replica(name, here, db, endpoint, free_port())) for name in ("a", "b")}
            for agent, kind in AGENTS:
                deployment.worker(agent, kind, here, endpoint)
            for api in apis.values():
                wait_ready(api)
            store = open_store(db)
            for i in range(runs):
                planner, executor = ("a", "b") if i % 2 == 0 else ("b", "a")
                began = time.monotonic()
                mission, plan = start_mission(apis[planner], apis[executor], MISSIONS[i % len(MISSIONS)])
                lease = wait_lease(store, mission)
                wall_makespan_s = plan["schedule"]["makespan_s"] / SPEED
                share = rng.uniform(*KILL_SHARE)
                time.sleep(share * wall_makespan_s)
                lease = store.lease(mission)
                row = {"run": i + 1, "mission": mission, "text": MISSIONS[i % len(MISSIONS)], "kill_after_s": round(share * wall_makespan_s, 2),
                       "wall_makespan_s": round(wall_makespan_s, 2)}  # fmt: skip
                if not lease.holder:  # it ended before the moment came: nothing to fail over
                    row.update(killed=None, **outcome(apis[executor], mission, lambda: progress((), endpoint)))
                    rows.append(row)
                    continue
                victim = deployment.holder_of(lease.holder)
                survivor = "b" if victim == "a" else "a"
                failover = take_over(store, mission, lease, deployment.kill(victim))
                # Started again at once, as a supervisor would: it joins while the survivor finishes.
                deployment.restart(victim)
                row.update(killed=victim, took_over=deployment.holder_of(failover["holder"]), **failover)
                row.update(outcome(apis[survivor], mission, lambda: progress((), endpoint)))
                wait_ready(apis[victim])
                row["wall_s"] = round(time.monotonic() - began, 1)
                rows.append(row)
                print(
                    f"[{i + 1}/{runs}] {row['text']}: {victim} killed {row['kill_after_s']:.1f} s in; lease taken after "
                    f"{row['took_lease_s']:.2f} s, first assignment accepted after {row['first_accepted_s']} s; "
                    f"{row['status']}, {'ok' if row['ok'] else 'FAILED: ' + ', '.join(row['failed'])}",
                    flush=True,
                )
            store.close()
    finally:
        cluster.stop()
    return rows


def bench_failover(folder: Path, *, runs: int = 20, seed: int = 0, netns: bool = False, netns_runs: int = 1) -> dict:
    """`folder` takes the figures (through __main__); the processes' logs go to a temporary folder,
    named in them."""
    workdir = Path(tempfile.mkdtemp(prefix="tessera-failover-"))
    started = time.monotonic()
    rows = _run_loopback(runs, seed, workdir)
    killed = [r for r in rows if r.get("killed")]
    result = {
        "command": f"python -m bench failover --failover-runs {runs} --seed {seed}" + (" --failover-netns" if netns else ""),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": {
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
            "platform": platform.platform(),
            "load_average": list(os.getloadavg()),
        },
        "lease_ttl_s": LEASE_TTL_S,
        "speed": SPEED,
        "kill_share": list(KILL_SHARE),
        "runs": rows,
        "killed": len(killed),
        "took_lease_s": percentiles([r["took_lease_s"] for r in killed]),
        "first_accepted_s": percentiles([r["first_accepted_s"] for r in killed if r["first_accepted_s"] is not None]),
        "sent_nothing": sum(1 for r in killed if r["first_accepted_s"] is None),
        "verified": sum(1 for r in rows if r["checks"]["done and verified"]),
        "done_twice": sum(r["done_twice"] for r in rows),
        # A mission planned on the replica that did not dispatch the one before found its cells changed
        # when it started (that replica's table was stale; missions.py takes the stored one now).
        "cell_changed": sum(1 for r in rows if any(p.startswith("cell_changed/") for p in r.get("replans", []))),
        "all_ok": all(r["ok"] for r in rows),
        "workdir": str(workdir),
    }
    if netns:
        from bench.failover_lab import run_scenarios

        result["netns"] = run_scenarios(workdir / "netns", runs=netns_runs)
    result["wall_s"] = round(time.monotonic() - started, 1)
    result["goal_met"] = (
        result["first_accepted_s"]["p99"] is not None
        and result["first_accepted_s"]["p99"] <= GOAL_P99_S
        and result["verified"] == len(rows)
        and result["done_twice"] == 0
    )
    return result


def _s(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def markdown(r: dict) -> list[str]:
    lease, first = r["took_lease_s"], r["first_accepted_s"]
    lines = [
        "## Failover (`python -m bench failover`)",
        "",
        f"`{r['command']}`, {r['date']}, {r['machine']['cpus']} cores: a router, two `serve --replica` on PostgreSQL, two "
        f"MuJoCo workers at speed {r['speed']:g}, lease TTL {r['lease_ttl_s']:g} s; the dispatching replica killed (SIGKILL) "
        f"{r['kill_share'][0]:.0%}-{r['kill_share'][1]:.0%} of the plan's wall makespan into each of {len(r['runs'])} missions; "
        f"{r['wall_s']:.0f} s in all. Goal: p99 of the first accepted assignment <= {GOAL_P99_S:g} s, every mission verified, "
        f"no task done twice: {'met' if r['goal_met'] else 'NOT met'}.",
        "",
        "| from the kill until | p50 s | p99 s | runs |",
        "|---|---|---|---|",
        f"| another replica holds the lease | {_s(lease['p50'])} | {_s(lease['p99'])} | {lease['n']} |",
        f"| an agent accepted its first assignment | {_s(first['p50'])} | {_s(first['p99'])} | {first['n']} |",
        "",
        f"Killed {r['killed']} of {len(r['runs'])} (the others ended before their moment); "
        f"{r['sent_nothing']} new holders had nothing left to assign; verified {r['verified']}/{len(r['runs'])}; "
        f"tasks done twice: {r['done_twice']}"
        + (f"; missions re-planned for a cell found changed: {r['cell_changed']}." if "cell_changed" in r else "."),
        "",
    ]
    if "netns" in r:
        from bench.failover_lab import markdown as lab_markdown

        lines += lab_markdown(r["netns"])
    return lines
