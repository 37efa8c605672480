"""`tessera stop-workers`: stop the simulated workers that `tessera serve --spawn-workers` started.

Only that service's workers: the ones spawned into its worker pool, the worker-logs folder beside
its database (each worker carries its pool in its environment): for a SQLite file, its folder; for
a postgresql:// URL, the folder under var/ named after its server and database; `--state-dir` (or
TESSERA_STATE_DIR) when the service was given one (planner_service/store_location.py). Workers of
other services, demos or users are never touched, even when they share a router. It never
connects to the database.
"""

from __future__ import annotations

import argparse

from rich.console import Console

from planner_service.service.worker_pool import stop_pool_workers

from .output import EXIT_OK, emit_json

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    settings = args.settings
    if args.db is not None:
        settings = settings.model_copy(update={"db_path": args.db.text})
    if args.state_dir is not None:
        settings = settings.model_copy(update={"state_dir": args.state_dir})
    logs = settings.store_state_dir() / "worker-logs"
    stopped = stop_pool_workers(logs)
    if args.json:
        emit_json({"stopped": [{"agent_id": a, "pid": pid} for a, pid in stopped], "logs": str(logs)})
    elif stopped:
        console.print("stopped " + ", ".join(f"{a} (pid {pid})" for a, pid in stopped))
    else:
        console.print(f"no running worker in the pool {logs}")
    return EXIT_OK
