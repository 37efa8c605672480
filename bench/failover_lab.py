"""Failover across network boundaries: hosts made of network namespaces (bench/netns.py), a Zenoh
router in each, meshed with `tessera router --connect`, and three failures, each ending with the
mission verified and every task done exactly once (bench/replica_harness.py's `outcome`).

    bus 10.233.0.0/24 (routers, HTTP)             db 10.233.1.0/24 (PostgreSQL)
    ┌──────────────────────────┐                  ┌──────────────┐
    │ cell  .1  router-cell    │── workers r1, h1 │ db  .1  PG   │
    │ a     .2  router-a ──> cell    replica a ───┤ a   .2       │
    │ b     .3  router-b ──> cell, a  replica b ──┤ b   .3       │
    │ ops   .9  the harness: HTTP, the store, the agents' progress            .9 │
    └──────────────────────────┘                  └──────────────┘

Each host is a namespace; each network a bridge in a switch namespace, so nothing is added to this
machine's own. The workers join their cell's router; each replica its own host's router; the
replicas' HTTP binds to their bus address with an API token. The bus is under a users file
(`tessera router --new-users`): each router's links sign in as that router (`--mesh-users`,
`--zenoh-user`), the replicas as `planner`, each worker as its agent, the harness as `observer`;
nothing runs --insecure (`users=False` makes the open variant). PostgreSQL listens on the db
network only, with a password (scram-sha-256).

Scenarios (`SCENARIOS`):
- kill: the dispatching replica killed (SIGKILL) mid-mission; the other takes its lease (timed, as
  `python -m bench failover` does on loopback), the killed one is started again;
- cut: the workers' host cut off the bus (its switch port down) for CUT_S seconds mid-mission:
  shorter than Zenoh's link lease, so the links stall and resume, nothing is undeclared;
- restart: the dispatching replica's own router stopped and started again mid-mission: its session
  loses its router, an outage the dispatcher rides out (link_watch.py) and catches up after;
- restart-cell: the workers' router restarted instead: the dispatcher keeps its own router, and
  the agents' tokens drop and come back through the mesh.
"""

from __future__ import annotations

import os
import random
import secrets
import subprocess
import sys
import time
from pathlib import Path

from bench.netns import Lab, in_netns
from bench.replica_harness import AGENTS, ROOT, Api, Deployment, Host, outcome, progress, start_mission, take_over, wait_done, wait_lease, wait_ready

__all__ = ["CUT_S", "NETWORKS", "SCENARIOS", "FailoverLab", "markdown", "run_scenarios"]

BUS, DB = "bus", "db"
HOSTS = {"cell": {BUS: 1}, "a": {BUS: 2, DB: 2}, "b": {BUS: 3, DB: 3}, "db": {DB: 1}, "ops": {BUS: 9, DB: 9}}
SUBNET = {BUS: "10.233.0", DB: "10.233.1"}
NETWORKS = tuple(f"{prefix}.0/24" for prefix in SUBNET.values())
ROUTER_PORT, HTTP_PORT, PG_PORT = 7447, 8000, 5432
CUT_S = 3.0
ROUTERS = ("router-cell", "router-a", "router-b")  # the mesh's users: each router's links sign in as its name
SCENARIOS = ("kill", "cut", "restart", "restart-cell")
MISSIONS = ("Build the letter L within the grid", "Build the letter T")


class FailoverLab:
    """The namespaces, PostgreSQL and the deployment; `with FailoverLab(folder) as lab:` removes
    all of it on the way out, failure or not. The harness's own calls (HTTP, the store) must run
    under `lab.ops()`, the operator's host."""

    def __init__(self, folder: Path, *, users: bool = True):
        self.folder = folder
        self.users = users  # the bus under a users file, the mesh's links signed in (else open, --insecure)
        self.token = secrets.token_hex(16)
        self.net: Lab | None = None
        self.cluster = None
        self.deployment: Deployment | None = None

    def address(self, host: str, net: str = BUS) -> str:
        return f"{SUBNET[net]}.{HOSTS[host][net]}"

    def host(self, name: str) -> Host:
        assert self.net is not None
        return Host(name, self.address(name) if BUS in HOSTS[name] else self.address(name, DB), tuple(self.net.prefix(name)))

    def ops(self):
        assert self.net is not None
        return in_netns(self.net.name("ops"))

    def __enter__(self) -> FailoverLab:
        from bench.pg_cluster import Cluster

        self.folder.mkdir(parents=True, exist_ok=True)
        try:
            self.net = Lab()
            for net in (BUS, DB):
                self.net.network(net)
            for name, nets in HOSTS.items():
                self.net.host(name)
                for net, last in nets.items():
                    self.net.plug(name, net, f"{SUBNET[net]}.{last}/24")
            self.cluster = Cluster(
                listen=(self.address("db", DB),), prefix=tuple(self.net.prefix("db")), port=PG_PORT, clients=(f"{SUBNET[DB]}.0/24",)
            ).start()
            self.db = self.cluster.create_database()
            keys = None
            if self.users:
                keys = self.folder / "keys"
                done = subprocess.run(
                    [sys.executable, "-m", "planner_service.cli", "router", "--new-users", str(keys), "--mesh-users", ",".join(ROUTERS)],
                    env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=ROOT, capture_output=True, text=True, timeout=60,
                )  # fmt: skip
                assert done.returncode == 0, done.stderr
            self.keys = keys
            self.deployment = d = Deployment(self.folder, token=self.token, keys=keys)
            cell = d.router("router-cell", self.host("cell"), ROUTER_PORT, (), ROUTERS)
            router_a = d.router("router-a", self.host("a"), ROUTER_PORT, (cell,), ROUTERS)
            router_b = d.router("router-b", self.host("b"), ROUTER_PORT, (cell, router_a), ROUTERS)
            self.endpoints = {"cell": cell, "a": router_a, "b": router_b}
            self.apis = {name: Api(d.replica(name, self.host(name), self.db, self.endpoints[name], HTTP_PORT), self.token) for name in ("a", "b")}
            for agent, kind in AGENTS:
                d.worker(agent, kind, self.host("cell"), cell)
            with self.ops():
                for api in self.apis.values():
                    wait_ready(api, timeout_s=120, alive=d.check_alive)
        except BaseException:
            self.close()
            raise
        return self

    def close(self) -> None:
        try:
            if self.deployment is not None:
                self.deployment.stop()
        finally:
            try:
                if self.cluster is not None:
                    self.cluster.stop()
            finally:
                if self.net is not None:
                    self.net.close()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def progress(self) -> list[dict]:
        return progress(self.host("ops").prefix, self.endpoints["cell"], keys=self.keys)

    def scenario(self, kind: str, text: str, store, rng: random.Random) -> dict:
        """One mission through `kind`'s failure, and what it came to. Under `ops()`."""
        d = self.deployment
        assert d is not None and self.net is not None
        planner, executor = ("a", "b") if rng.random() < 0.5 else ("b", "a")
        began = time.monotonic()
        mission, plan = start_mission(self.apis[planner], self.apis[executor], text)
        wait_done(self.apis[executor], mission, 2)
        lease = wait_lease(store, mission)
        dispatcher = d.holder_of(lease.holder)
        other = "b" if dispatcher == "a" else "a"
        row: dict = {
            "scenario": kind,
            "mission": mission,
            "text": text,
            "dispatcher": dispatcher,
            "tasks_planned": len(plan["schedule"]["assignments"]),
        }
        if kind == "kill":
            row.update(take_over(store, mission, lease, d.kill(dispatcher)))
            row["took_over"] = d.holder_of(row["holder"])
            d.restart(dispatcher)
            row.update(outcome(self.apis[other], mission, self.progress))
            wait_ready(self.apis[dispatcher], timeout_s=120, alive=d.check_alive)
        elif kind == "cut":
            self.net.cut("cell", BUS)
            time.sleep(CUT_S)
            self.net.mend("cell", BUS)
            row["cut_s"] = CUT_S
            row.update(outcome(self.apis[other], mission, self.progress))
        elif kind in ("restart", "restart-cell"):
            router = f"router-{dispatcher}" if kind == "restart" else "router-cell"
            routing = d.said(router).count("routing on")
            stopped = time.monotonic()
            d.restart(router)
            while d.said(router).count("routing on") == routing:  # it says so once it listens
                d.check_alive()
                time.sleep(0.02)
            row["router"], row["router_down_s"] = router, round(time.monotonic() - stopped, 2)
            row.update(outcome(self.apis[other], mission, self.progress))
        else:
            raise ValueError(f"no scenario {kind!r}: {', '.join(SCENARIOS)}")
        row["lease_epochs"] = store.lease(mission).epoch - lease.epoch + 1
        row["wall_s"] = round(time.monotonic() - began, 1)
        return row


def run_scenarios(folder: Path, *, runs: int = 1, seed: int = 0, scenarios: tuple[str, ...] = SCENARIOS, users: bool = True) -> dict:
    """Each scenario `runs` times, in one lab (its processes' logs in `folder`)."""
    from planner_service.service.store import open_store

    rng = random.Random(seed)
    rows = []
    started = time.monotonic()
    with FailoverLab(folder, users=users) as lab, lab.ops():
        store = open_store(lab.db)
        for i in range(runs * len(scenarios)):
            kind = scenarios[i % len(scenarios)]
            row = lab.scenario(kind, MISSIONS[i % len(MISSIONS)], store, rng)
            rows.append(row)
            print(
                f"[netns {i + 1}/{runs * len(scenarios)}] {kind}: {row['status']}, "
                + ("ok" if row["ok"] else "FAILED: " + ", ".join(row["failed"]))
                + (f"; lease taken after {row['took_lease_s']:.2f} s, first accepted after {row['first_accepted_s']} s" if kind == "kill" else ""),
                flush=True,
            )
        store.close()
    wall_s = round(time.monotonic() - started, 1)
    return {
        "users_file": users,
        "rows": rows,
        "ok": all(r["ok"] for r in rows),
        "done_twice": sum(r["done_twice"] for r in rows),
        "wall_s": wall_s,
        "logs": str(folder),
    }


def _detail(row: dict) -> str:
    if row["scenario"] == "kill":
        return f"lease after {row['took_lease_s']:.2f} s, first accepted after {row['first_accepted_s']} s"
    if row["scenario"] == "cut":
        return f"the cell's link down {row['cut_s']:g} s"
    return f"{row['router']} routing again {row['router_down_s']:.2f} s after its stop"


def markdown(r: dict) -> list[str]:
    lines = [
        "### Across network namespaces (`--failover-netns`)",
        "",
        "Hosts as network namespaces (bench/failover_lab.py): the workers' cell, two replica hosts, PostgreSQL's, a router in each "
        f"of the first three, meshed; API token on every replica. {r['wall_s']:.0f} s in all; "
        f"{'every mission verified, every task done once' if r['ok'] else 'some FAILED'}; tasks done twice: {r['done_twice']}.",
        "",
        "| scenario | mission | tasks | status | lease epochs | detail | re-plans | failed checks |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in r["rows"]:
        lines.append(
            f"| {row['scenario']} | {row['text']} | {row['tasks']} | {row['status']} | {row['lease_epochs']} | {_detail(row)} | "
            f"{', '.join(row.get('replans', [])) or '-'} | {', '.join(row['failed']) or '-'} |"
        )
    return lines + [""]
