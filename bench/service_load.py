"""`python -m bench.service_load`: the HTTP service under load, on loopback, bounded.

It starts `tessera serve --spawn-workers` (one simulated worker process per agent of the world, so
every plan asks the connected team for its estimates first, as in use; `--no-workers` for reading
and planning alone) on free 127.0.0.1 ports with a fresh database, waits until every agent is
connected, then:

0. warms up: by default two messages that are read and plan nothing, so that the first messages
   meet a service that has kept no estimate and no plan yet (`--warm plan`: the L planned twice);
1. sends N concurrent first messages (`POST /v1/chat`, each a new conversation: the L, or with
   --varied 13 letters in turn), while a prober asks `/healthz` every 50 ms;
2. sends the hostile messages of issue 14 one after the other, the prober still running.

It writes each request's status and latency, the quantiles, the chats answered per second, the
service's CPU (its worker processes and the agents' included), the load average before and after,
and the machine to service_load.json (service_load_varied.json with --varied, ..._no_workers.json
with --no-workers), in bench/results/ with --save, else in eval-results/bench/.
Goal on 2 cores: chat p99 <= 3 s for 50, /healthz <= 0.5 s.

`--db sqlite|postgresql [--replicas N]`: the same workload on a deployment instead (issue 26,
bench/replica_harness.py, as `python -m bench failover` builds it): a `tessera router`, N `tessera
serve` on one store (`--replica` when N > 1; PostgreSQL: a throwaway cluster, bench/pg_cluster.py),
a `tessera worker` per agent unless --no-workers. The first messages go to the replicas in turn
and each replica is probed; the CPU counted is the replicas', the workers', the router's and the
database server's. Written to service_load_{db}_x{N}.json (..._no_workers too). Side by side:
`--db sqlite` (one service, the embedded default) and `--db postgresql --replicas 2`.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import platform
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx

from bench.replica_harness import AGENTS, Api, Deployment, Host, free_port, wait_ready
from bench.results_dir import add_save_flag, results_dir

ROOT = Path(__file__).resolve().parent.parent
LETTERS = "LTEHUCFIJOPSZ"
HOSTILE = [
    "me  " * 14 + "x",
    "Build the letter L; the human places at most 10000000000000000000000000 blocks",
    "Build the letter L within 100000000000000000000 seconds",
    "Build the letter L within 0 seconds",
    "Build the letter L within -5 seconds",
    "Build the letter L with 1000 robots",
    "Spell ABCDEFGHIJKLMNOPQRSTUVWXYZ",
]


def _tree_cpu_s(root: int) -> float:
    """User + system CPU seconds of a process and all its descendants now (Linux /proc): what the
    service spends, whatever else the machine runs meanwhile."""
    parents: dict[int, int] = {}
    times: dict[int, float] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(entry.name)] = int(fields[1])
        times[int(entry.name)] = (int(fields[11]) + int(fields[12])) / tick
    family, grew = {root}, True
    while grew:
        more = {pid for pid, parent in parents.items() if parent in family} - family
        family |= more
        grew = bool(more)
    return sum(times.get(pid, 0.0) for pid in family)


def _quantiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {}
    ordered = sorted(values)

    def q(p: float) -> float:
        return ordered[min(len(ordered) - 1, max(0, round(p * (len(ordered) - 1))))]

    return {"n": len(ordered), "p50_s": round(q(0.5), 4), "p90_s": round(q(0.9), 4), "p99_s": round(q(0.99), 4),
            "max_s": round(ordered[-1], 4), "mean_s": round(statistics.fmean(ordered), 4)}


async def _probe(client: httpx.AsyncClient, stop: asyncio.Event, out: list[float]) -> None:  # one per replica
    while not stop.is_set():
        t0 = time.perf_counter()
        r = await client.get("/healthz", timeout=10)
        out.append(time.perf_counter() - t0)
        assert r.status_code == 200
        await asyncio.sleep(0.05)


async def _chat(client: httpx.AsyncClient, message: str) -> dict:
    t0 = time.perf_counter()
    r = await client.post("/v1/chat", json={"message": message}, timeout=60)
    latency = time.perf_counter() - t0
    body = r.json()
    schedule = (body.get("plan") or {}).get("schedule") or {}
    return {"message": message[:60], "status": r.status_code, "latency_s": round(latency, 4),
            "kind": (body.get("error") or {}).get("kind") or ("plan" if body.get("plan") else "reply"),
            "solver": schedule.get("status"), "solve_time_s": schedule.get("solve_time_s")}


async def _phase(clients: list[httpx.AsyncClient], messages: list[str], concurrent: bool) -> tuple[list[dict], list[float]]:
    """The messages, the i-th to replica i mod N (any replica answers for any conversation), while
    each replica's /healthz is probed."""
    health: list[float] = []
    stop = asyncio.Event()
    probers = [asyncio.create_task(_probe(c, stop, health)) for c in clients]
    if concurrent:
        answers = await asyncio.gather(*(_chat(clients[i % len(clients)], m) for i, m in enumerate(messages)))
    else:
        answers = [await _chat(clients[i % len(clients)], m) for i, m in enumerate(messages)]
    stop.set()
    await asyncio.gather(*probers)
    return list(answers), health


def _wait_ready(base: str, server: subprocess.Popen, agents: bool, timeout_s: float = 90.0) -> list[str]:
    """Wait for /readyz, and with agents until every agent of the world is connected; their ids."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            r = httpx.get(f"{base}/readyz", timeout=1)
            if r.status_code == 200:
                connected = r.json()["agents"]
                world = [a["id"] for a in httpx.get(f"{base}/v1/world", timeout=5).json()["layout"]["agents"]]
                if not agents or set(world) <= set(connected):
                    return connected
        except httpx.HTTPError:
            pass
        if time.monotonic() > deadline or server.poll() is not None:
            raise SystemExit("the service did not start" + (" with its workers connected" if agents else ""))
        time.sleep(0.2)


WARM_UPS = {
    # Read, not planned: the worker processes have run, and the service has planned nothing, so
    # every first message meets empty memories (no estimate kept, no plan): the hardest case.
    "read": ["status", "hello"],
    # The L planned twice first: what the service knows after its first missions.
    "plan": ["Build the letter L"] * 2,
}


async def _run(bases: list[str], n: int, varied: bool, pids: list[int], warm: str) -> dict:
    def cpu_s() -> float:
        return sum(_tree_cpu_s(pid) for pid in pids)

    async with contextlib.AsyncExitStack() as stack:
        clients = [await stack.enter_async_context(httpx.AsyncClient(base_url=b, limits=httpx.Limits(max_connections=n + 8)))
                   for b in bases]
        for client in clients:  # each replica warmed up alike
            await _phase([client], WARM_UPS[warm], concurrent=False)
        firsts = ([f"Build the letter {LETTERS[i % len(LETTERS)]}" for i in range(n)] if varied
                  else ["Build the letter L within the grid"] * n)
        t0, cpu0 = time.perf_counter(), cpu_s()
        chats, health = await _phase(clients, firsts, concurrent=True)
        wall, cpu = time.perf_counter() - t0, cpu_s() - cpu0
        hostile, hostile_health = await _phase(clients[:1], HOSTILE, concurrent=False)
    return {
        "concurrent_first_messages": {
            "n": n, "missions": "13 letters in turn" if varied else "Build the letter L within the grid",
            "wall_s": round(wall, 3),
            # All N sent at once, so: how many the service answers a second when it is saturated.
            "chats_per_s": round(n / wall, 3),
            # The service's own CPU: on 2 cores of its own, the last answer would come after about
            # cpu_s / 2 seconds, whatever the wall-clock figures say on a machine shared with others.
            "service_cpu_s": round(cpu, 3), "service_cpu_s_per_message": round(cpu / n, 4),
            "cpu_bound_wall_on_2_free_cores_s": round(cpu / 2, 3), "latency": _quantiles([c["latency_s"] for c in chats]),
            "statuses": sorted({c["status"] for c in chats}), "kinds": sorted({c["kind"] for c in chats}),
            "solver_statuses": sorted({c["solver"] for c in chats if c["solver"]}),
            "solve_time": _quantiles([c["solve_time_s"] for c in chats if c["solve_time_s"] is not None]),
            "healthz": _quantiles(health),
        },
        "hostile": {"answers": hostile, "healthz": _quantiles(hostile_health)},
    }


def _one_service(args: argparse.Namespace, settings: dict[str, str], stack: contextlib.ExitStack) -> tuple[list[str], list[int], list[str]]:
    """`tessera serve --spawn-workers` on a fresh SQLite file, listening for its own bus (its
    spawned workers its children, so their CPU is the service's): the base URL, the pid, the agents."""
    port, zport = free_port(), free_port()
    db = Path(tempfile.mkdtemp(prefix="tessera-load-")) / "tessera.db"
    env = {**os.environ, "PYTHONPATH": str(ROOT), **settings}
    server = subprocess.Popen(
        [sys.executable, "-m", "planner_service.cli", "serve", "--host", "127.0.0.1", "--port", str(port),
         "--zenoh-listen", f"tcp/127.0.0.1:{zport}", "--db", str(db), *([] if args.no_workers else ["--spawn-workers"])],
        env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=open(args.server_log, "w") if args.server_log else subprocess.DEVNULL)

    @stack.callback
    def _stop() -> None:
        server.send_signal(signal.SIGTERM)
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()

    base = f"http://127.0.0.1:{port}"
    return [base], [server.pid], _wait_ready(base, server, agents=not args.no_workers)


def _deployment(args: argparse.Namespace, settings: dict[str, str], stack: contextlib.ExitStack) -> tuple[list[str], list[int], list[str]]:
    """A router, `--replicas` services on one store, a worker per agent (bench/replica_harness.py):
    their base URLs, the pids whose CPU counts (the database server's too), the agents."""
    folder = Path(tempfile.mkdtemp(prefix="tessera-load-"))
    pids: list[int] = []
    if args.db == "postgresql":
        from bench.pg_cluster import Cluster, unavailable

        if why := unavailable():
            raise SystemExit(f"no PostgreSQL here: {why}")
        cluster = Cluster().start()
        stack.callback(cluster.stop)
        db = cluster.create_database()
        pids.append(int((cluster.data / "postmaster.pid").read_text().split()[0]))  # its backends are its children
    else:
        db = str(folder / "tessera.db")
    deployment = stack.enter_context(Deployment(folder, settings=settings))
    here = Host()
    endpoint = deployment.router("router", here, free_port())
    bases = [deployment.replica(f"replica-{i}", here, db, endpoint, free_port(), replica=args.replicas > 1) for i in range(args.replicas)]
    agents = () if args.no_workers else tuple(a for a, _ in AGENTS)
    for agent, kind in () if args.no_workers else AGENTS:
        deployment.worker(agent, kind, here, endpoint)
    for base in bases:
        wait_ready(Api(base), agents=agents, alive=deployment.check_alive)
    if args.server_log:
        stack.callback(lambda: args.server_log.write_text("".join(deployment.said(n) for n in deployment.procs if n.startswith("replica"))))
    pids += [p.pid for p in deployment.procs.values()]
    return bases, pids, list(agents)


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.service_load", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--concurrent", type=int, default=50, help="first messages sent at once (default 50)")
    parser.add_argument("--time-limit", type=float, default=10.0, help="CP-SAT seconds per solve (default 10)")
    parser.add_argument("--varied", action="store_true",
                        help="13 different letters in turn, not the L 50 times (each letter takes its own solve time)")
    parser.add_argument("--solver-workers", type=int, default=2, help="CP-SAT search workers per solve (default 2)")
    parser.add_argument("--offload-workers", type=int, default=2, help="the service's worker processes (default 2)")
    parser.add_argument("--warm", choices=sorted(WARM_UPS), default="read",
                        help="before the load: 'read' two messages that plan nothing (default: the service "
                             "knows no estimate and no plan yet), or 'plan' the L twice")
    parser.add_argument("--server-log", type=Path, default=None, help="keep the service's log (stderr) in this file")
    parser.add_argument("--no-workers", action="store_true",
                        help="no spawned workers: nobody to ask for estimates (reading and planning alone)")
    parser.add_argument("--db", choices=["sqlite", "postgresql"], default=None,
                        help="run a deployment on this store instead (a router, --replicas services, a worker per "
                             "agent): PostgreSQL a throwaway cluster; default: one `serve --spawn-workers` on SQLite")
    parser.add_argument("--replicas", type=int, default=None, metavar="N",
                        help="with --db: N `serve --replica` on the one store, the first messages to each in turn (default 1)")
    parser.add_argument("--output", type=Path, default=None,
                        help="results JSON (default service_load.json, or service_load_varied.json, in the folder "
                             "--save chooses)")
    add_save_flag(parser)
    args = parser.parse_args()
    deployed = args.db is not None
    args.replicas = args.replicas or 1
    if args.replicas > 1 and not deployed:
        parser.error("--replicas needs --db (sqlite or postgresql): several replicas are a deployment on one store")
    if deployed:
        stem = f"service_load_{args.db}_x{args.replicas}" + ("_varied" if args.varied else "") + ("_no_workers" if args.no_workers else "")
    else:
        stem = "service_load" + ("_varied" if args.varied else "") + ("_no_workers" if args.no_workers else "")
    args.output = args.output or results_dir(args.save) / f"{stem}.json"
    load_before = os.getloadavg()
    settings = {"TESSERA_TIME_LIMIT_S": str(args.time_limit), "TESSERA_WORKERS": str(args.solver_workers), "TESSERA_SEED": "0",
                "TESSERA_OFFLOAD_WORKERS": str(args.offload_workers)}
    with contextlib.ExitStack() as stack:
        bases, pids, connected = (_deployment if deployed else _one_service)(args, settings, stack)
        figures = asyncio.run(asyncio.wait_for(_run(bases, args.concurrent, args.varied, pids, args.warm), timeout=300))
    result = {
        "command": f"python -m bench.service_load --concurrent {args.concurrent} --time-limit {args.time_limit:g} "
                   f"--solver-workers {args.solver_workers} --offload-workers {args.offload_workers}"
                   + (" --varied" if args.varied else "") + (" --no-workers" if args.no_workers else "")
                   + f" --warm {args.warm}" + (f" --db {args.db} --replicas {args.replicas}" if deployed else ""),
        "deployment": ({"db": args.db, "replicas": args.replicas, "router": True,
                        "offload_workers_per_replica": args.offload_workers} if deployed
                       else {"db": "sqlite", "replicas": 1, "router": False, "spawned_workers": not args.no_workers}),
        "load_average_before": load_before, "load_average_after": os.getloadavg(),
        "agents_connected": connected,
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()},
        "solver": {"time_limit_s": args.time_limit, "workers": args.solver_workers, "seed": 0},
        "offload_workers": args.offload_workers,
        "goal": {"chat_p99_s": 3.0, "healthz_max_s": 0.5},
        **figures,
    }
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps(result, indent=2) + "\n")
    print(f"figures written to {args.output}")
    c = figures["concurrent_first_messages"]
    print(f"{c['n']} concurrent first messages: {c['chats_per_s']} chats/s, p50 {c['latency']['p50_s']} s, p99 {c['latency']['p99_s']} s, "
          f"max {c['latency']['max_s']} s; /healthz max {c['healthz']['max_s']} s; statuses {c['statuses']}; "
          f"solver {c['solver_statuses']}, solve time p99 {c['solve_time'].get('p99_s')} s; service CPU "
          f"{c['service_cpu_s']} s ({c['service_cpu_s_per_message']} s a message), load average {os.getloadavg()[0]:.1f}")
    h = figures["hostile"]
    print(f"hostile: max {max(a['latency_s'] for a in h['answers'])} s, statuses "
          f"{sorted({a['status'] for a in h['answers']})}; /healthz max {h['healthz'].get('max_s')} s")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
