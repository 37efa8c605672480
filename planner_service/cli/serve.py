"""`tessera serve`: the HTTP service (console, chat, missions, agents) and its Zenoh router."""

from __future__ import annotations

import argparse
import sys

import uvicorn
from rich.console import Console
from uvicorn.config import LOGGING_CONFIG

from agents.credentials import load_users
from agents.errors import CredentialsError
from planner_service.domain.world import default_world, load_world
from planner_service.execution.planner_bus import worker_passwords
from planner_service.service.app import create_app
from planner_service.service.store import Store, StoreError
from planner_service.settings import Settings

from .options import world
from .output import EXIT_CANNOT, EXIT_OK

__all__ = ["log_config", "run"]


def log_config() -> dict:
    """uvicorn's logging, plus an access log and Tessera's own lines, all on stderr."""
    config = {**LOGGING_CONFIG, "loggers": dict(LOGGING_CONFIG["loggers"])}
    config["formatters"] = {**LOGGING_CONFIG["formatters"],
                            "tessera": {"format": "%(asctime)s %(levelname)s %(name)s: %(message)s"}}
    config["handlers"] = {**LOGGING_CONFIG["handlers"],
                          "tessera": {"class": "logging.StreamHandler", "formatter": "tessera",
                                      "stream": "ext://sys.stderr"}}
    config["handlers"]["access"] = {**config["handlers"]["access"], "stream": "ext://sys.stderr"}
    config["loggers"]["tessera"] = {"handlers": ["tessera"], "level": "INFO", "propagate": False}
    return config


def run(args: argparse.Namespace, console: Console) -> int:
    overrides = {
        "host": args.host, "port": args.port, "db_path": args.db, "world_file": args.world,
        "spawn_workers": args.spawn_workers, "worker_speed": args.worker_speed, "zenoh_users": args.zenoh_users,
    }
    if args.zenoh_connect:
        overrides.update(zenoh_connect=args.zenoh_connect, zenoh_listen=None)
    elif args.zenoh_listen:
        overrides.update(zenoh_listen=args.zenoh_listen, zenoh_connect=None)
    settings = Settings(**{k: v for k, v in overrides.items() if v is not None})
    # The world flags of `tessera plan`; without any, the world file of the settings or the lab.
    flagged = args.world or any(getattr(args, f) is not None for f in ("grid", "blocks", "humans", "robots", "p_min"))
    the_world = world(args) if flagged else None  # a bad file or size is a clear error now, not a failed start
    if the_world is None and settings.world_file is not None:
        the_world = load_world(settings.world_file)
    if settings.zenoh_users is not None:
        try:
            users = load_users(settings.zenoh_users)
            if settings.spawn_workers:
                worker_passwords(users, (the_world or default_world()).agents, f"Zenoh users file {settings.zenoh_users}")
        except CredentialsError as exc:
            print(f"cannot serve: {exc}", file=sys.stderr)
            return EXIT_CANNOT
    try:  # a database this version cannot use is a clear error now, not a failed start (this migrates it)
        Store(settings.db_path).close()
    except StoreError as exc:
        print(f"cannot serve: {exc}", file=sys.stderr)
        return EXIT_CANNOT
    uvicorn.run(create_app(settings, world=the_world), host=settings.host, port=settings.port,
                log_config=log_config(), log_level="info", access_log=True)
    return EXIT_OK
