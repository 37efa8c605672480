"""`tessera serve`: the HTTP service (console, chat, missions, agents) and its Zenoh router."""

from __future__ import annotations

import argparse
import re
import socket
import sys

import uvicorn
from rich.console import Console
from uvicorn.config import LOGGING_CONFIG

from agents.credentials import load_users
from agents.errors import CredentialsError
from planner_service.domain.world import default_world, load_world
from planner_service.execution.planner_bus import worker_passwords
from planner_service.service.app import create_app
from planner_service.service.exposure import ExposureError, api_token, db_password, what_is_open
from planner_service.service.store import StoreError, open_store
from planner_service.settings import Settings

from .options import llm_settings, world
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
        "host": args.host, "port": args.port, "db_path": args.db, "state_dir": args.state_dir, "world_file": args.world,
        "spawn_workers": args.spawn_workers, "worker_speed": args.worker_speed, "zenoh_users": args.zenoh_users,
        "insecure": args.insecure, "replica": args.replica, "safety": False if args.no_safety else None,
    }
    if args.zenoh_connect:
        overrides.update(zenoh_connect=args.zenoh_connect, zenoh_listen=None)
    elif args.zenoh_listen:
        overrides.update(zenoh_listen=args.zenoh_listen, zenoh_connect=None)
    settings = Settings(**{k: v for k, v in overrides.items() if v is not None})
    settings = settings.model_copy(update={"adapter": args.adapter, "llm": llm_settings(args)})
    # The world flags of `tessera plan`; without any, the world file of the settings or the lab.
    flagged = args.world or any(getattr(args, f) is not None for f in ("grid", "blocks", "humans", "robots", "p_min"))
    the_world = world(args) if flagged else None  # a bad file or size is a clear error now, not a failed start
    if the_world is None and settings.world_file is not None:
        the_world = load_world(settings.world_file)
    try:
        token = api_token(settings)
        db_password(settings)  # before the store is opened below
    except ExposureError as exc:
        print(f"cannot serve: {exc}", file=sys.stderr)
        return EXIT_CANNOT
    if (open_parts := what_is_open(settings, token)) and not settings.insecure:
        print(f"cannot serve: {'; and '.join(open_parts)}. Give them, or pass --insecure to serve open anyway "
              "(README, 'Secure by default')", file=sys.stderr)
        return EXIT_CANNOT
    if settings.zenoh_users is not None:
        try:
            users = load_users(settings.zenoh_users)
            if settings.spawn_workers:
                worker_passwords(users, (the_world or default_world()).agents, f"Zenoh users file {settings.zenoh_users}")
        except CredentialsError as exc:
            print(f"cannot serve: {exc}", file=sys.stderr)
            return EXIT_CANNOT
    # A database this version cannot use (damaged, unopenable, newer, or another service's: its
    # lock is taken and let go here) is a clear error now, not a failed start. This migrates it.
    try:
        open_store(settings.store_location(), exclusive=not settings.replica).close()
    except StoreError as exc:
        print(f"cannot serve: {exc}", file=sys.stderr)
        return EXIT_CANNOT
    # The ports first, before anything is announced or started: one line, not a traceback, when one
    # is taken. The HTTP socket bound here is the one uvicorn serves on, so nothing can take it between.
    try:
        sock = bind_http(settings.host, settings.port)
    except OSError as exc:
        print(f"cannot serve: {settings.host}:{settings.port} is not free for HTTP ({exc.strerror or exc}); "
              "is another service running? choose another with --port", file=sys.stderr)
        return EXIT_CANNOT
    taken = None if settings.zenoh_connect else router_port_taken(settings.zenoh_listen)
    if taken:
        sock.close()
        print(f"cannot serve: the Zenoh router endpoint {settings.zenoh_listen} is not free ({taken}); is another "
              "service or demo running? choose another with --zenoh-listen", file=sys.stderr)
        return EXIT_CANNOT
    if settings.adapter == "local":
        # The llama.cpp server starts now, not on the first chat message: a missing extra or a model
        # that does not load is said at start, and every mission's adapter then talks to this one.
        from planner_service.errors import AdapterError
        from planner_service.interpret.llm import make_model

        try:
            local = make_model("local", settings.llm)
        except AdapterError as exc:
            sock.close()
            print(f"cannot serve: {exc.message}", file=sys.stderr)
            return EXIT_CANNOT
        print(f"local model {local.server.model.describe()} on {local.server.base_url}", file=sys.stderr)  # type: ignore[attr-defined]
    config = uvicorn.Config(create_app(settings, world=the_world), host=settings.host, port=settings.port,
                            log_config=log_config(), log_level="info", access_log=True)
    server = uvicorn.Server(config)
    server.run(sockets=[sock])
    return EXIT_OK if server.started else EXIT_CANNOT


def bind_http(host: str, port: int) -> socket.socket:
    """A listening-ready socket on host:port, as uvicorn would bind it; OSError if it is taken."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as uvicorn does: a port in TIME_WAIT is free
    try:
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    return sock


def router_port_taken(endpoint: str | None) -> str | None:
    """Why the router cannot listen on this tcp/tls endpoint ("Address already in use"), or None."""
    match = re.fullmatch(r"(?:tcp|tls)/(.+):(\d+)(?:#.*)?", endpoint or "")
    if match is None:
        return None
    host = match.group(1).strip("[]")
    try:
        bind_http(host, int(match.group(2))).close()
    except OSError as exc:
        return exc.strerror or str(exc)
    return None
