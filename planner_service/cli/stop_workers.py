"""`tessera stop-workers`: stop the simulated workers that `tessera serve --spawn-workers` started.

Only that service's workers: the ones spawned into its worker pool, the worker-logs folder beside
its database (each worker carries its pool in its environment). Workers of other services, demos or
users are never touched, even when they share a router.
"""

from __future__ import annotations

import argparse

from rich.console import Console

from planner_service.service.worker_pool import stop_pool_workers

from .output import EXIT_OK, emit_json

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    logs = (args.db or args.settings.db_path).parent / "worker-logs"
    stopped = stop_pool_workers(logs)
    if args.json:
        emit_json({"stopped": [{"agent_id": a, "pid": pid} for a, pid in stopped], "logs": str(logs)})
    elif stopped:
        console.print("stopped " + ", ".join(f"{a} (pid {pid})" for a, pid in stopped))
    else:
        console.print(f"no running worker in the pool {logs}")
    return EXIT_OK
