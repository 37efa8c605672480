"""`tessera stop-workers`: stop the simulated workers that `tessera serve --spawn-workers` started.

Only that service's workers: the ones spawned into its worker pool, the worker-logs folder beside
its database (each worker carries its pool in its environment). Workers of other services, demos or
users are never touched, even when they share a router.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from planner_service.settings import Settings

from .options import EXIT_OK, add_command, emit_json

__all__ = ["add_parser", "run"]


def add_parser(sub, settings: Settings) -> None:
    p = add_command(sub, "stop-workers", help="stop the workers a `tessera serve --spawn-workers` started",
                    description="Stop the simulated workers spawned by the service that uses this database "
                                "(its pool is worker-logs/ beside it). Other workers are left alone.",
                    examples="examples:\n  tessera stop-workers\n  tessera stop-workers --db var/other.db --json\n")
    p.add_argument("--db", type=Path, default=None, metavar="PATH",
                   help=f"the service's SQLite file (default {settings.db_path})")
    p.add_argument("--json", action="store_true", help="print what was stopped as JSON")
    p.set_defaults(run=run, settings=settings)


def run(args: argparse.Namespace, console: Console) -> int:
    from planner_service.service.worker_pool import stop_pool_workers

    logs = (args.db or args.settings.db_path).parent / "worker-logs"
    stopped = stop_pool_workers(logs)
    if args.json:
        emit_json({"stopped": [{"agent_id": a, "pid": pid} for a, pid in stopped], "logs": str(logs)})
    elif stopped:
        console.print("stopped " + ", ".join(f"{a} (pid {pid})" for a, pid in stopped))
    else:
        console.print(f"no running worker in the pool {logs}")
    return EXIT_OK
