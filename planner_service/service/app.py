"""The HTTP service: `create_app(settings)` builds it from its routers.

Chat (`/v1/chat`, and the OpenAI chat-completions protocol in openai_api.py), missions as
resources with an SSE event stream, the live agents from Zenoh liveliness, health and readiness.
Every error is JSON: `{"error": {"kind", "message"}}`, or OpenAI's shape on the OpenAI router
(http_errors.py). The lifespan opens the store and the bus, starts the mission manager, and spawns
the simulated workers when asked.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field
from subprocess import Popen

from fastapi import FastAPI

import cp_models as cp
from agents.bus import Bus
from agents.credentials import Credentials
from agents.errors import AgentsError
from agents.protocol import Keys
from planner_service import package_version
from planner_service.domain.world import World, default_world, load_world
from planner_service.execution.planner_bus import open_planner_bus, worker_passwords
from planner_service.execution.world_layout import layout_server
from planner_service.interpret.llm import make_model
from planner_service.settings import Settings
from planner_service.suggestions.search import BUDGET_MARGIN_S as SUGGESTIONS_MARGIN_S

from . import openai_api
from .chat import ChatService
from .exposure import api_token, db_password, what_is_open
from .headers import SecurityHeaders
from .http_errors import install_error_handlers
from .limits import BodyLimit
from .missions import MissionManager
from .offload import Offload
from .routes import agents, chat, console, docs, health, missions
from .routes import world as world_routes
from .store import Store, open_store
from .worker_pool import (
    OBSERVER,
    SAFETY,
    running_worker,
    safety_runs_at,
    spawn_observer,
    spawn_safety,
    spawn_workers,
    stop_workers,
)

__all__ = ["Running", "create_app"]

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"
log = logging.getLogger("tessera.service")


@dataclass
class Running:
    """What the lifespan started, for the routes (app.state) and for the start-up report."""

    store: Store
    bus: Bus
    manager: MissionManager
    world: World
    zenoh: str
    offload: Offload
    workers: dict[str, Popen] = field(default_factory=dict)
    team: frozenset[str] = frozenset()  # with --spawn-workers, the agents that must be alive for /readyz


def _start(settings: Settings, bus: Bus | None, world: World | None) -> Running:
    # One service per database (a second refuses), or one of several replicas, under leases.
    db_password(settings)
    store = open_store(settings.store_location(), exclusive=not settings.replica)
    restarted = not store.fresh  # a previous run's workers may be reconnecting
    the_world = world or (load_world(settings.world_file) if settings.world_file else default_world())
    endpoint = settings.zenoh_connect or settings.zenoh_listen or DEFAULT_ROUTER
    the_bus, users, observer_password, safety_password = bus, None, None, None
    monitored = settings.spawn_workers and settings.safety and safety_runs_at(settings.worker_speed)
    try:
        if the_bus is None:
            the_bus, users = open_planner_bus(the_world, listen=endpoint, connect=settings.zenoh_connect,
                                              users_file=settings.zenoh_users)
        # Each agent a worker may be spawned for needs credentials: known now, before anything starts.
        passwords = (worker_passwords(users, the_world.agents, f"Zenoh users file {settings.zenoh_users}")
                     if settings.spawn_workers else None)
        observer_password = (Credentials.of(users, OBSERVER, f"Zenoh users file {settings.zenoh_users}").password
                             if settings.spawn_workers and users is not None else None)
        safety_password = (Credentials.of(users, SAFETY, f"Zenoh users file {settings.zenoh_users}").password
                           if monitored and users is not None else None)
    except AgentsError:
        if the_bus is not None and the_bus is not bus:
            the_bus.close()
        store.close()
        raise
    parameters = cp.SolveParameters(time_limit_s=settings.time_limit_s, workers=settings.workers, seed=settings.seed)
    offload = Offload(settings.offload_workers)
    # Reading, then CP-SAT within its own limit, then, for a mission this world cannot do, the search
    # for suggestions (the time limit plus its margin, suggestions/search.py), then a margin for
    # moving the plan between processes.
    plan_budget_s = settings.read_budget_s + 2 * settings.time_limit_s + SUGGESTIONS_MARGIN_S + 2.0
    manager = MissionManager(store, the_bus, the_world, model_factory=lambda: make_model(settings.adapter, settings.llm),
                             parameters=parameters, offload=offload, plan_budget_s=plan_budget_s,
                             speed=settings.worker_speed, max_repairs=settings.llm.max_repairs,
                             keep_missions=settings.keep_missions, replan_threshold=settings.replan_threshold,
                             worker_connect=_reachable(endpoint), worker_credentials=settings.zenoh_users is not None,
                             replica=settings.replica, lease_ttl_s=settings.lease_ttl_s)
    manager.start()
    # The world, and the live table: a worker that joins late starts from where the blocks are.
    the_bus.serve(Keys.LAYOUT, layout_server(the_world, manager.table))
    the_bus.declare_token(Keys.PLANNER_ALIVE)
    running = Running(store, the_bus, manager, the_world, endpoint, offload)
    _report(running, settings)
    if settings.spawn_workers:
        # Workers a previous run started (and that outlived it) reconnect to this router by
        # themselves, and so do workers started by hand, whatever endpoint they were given: no agent
        # gets a process while a worker process of ours runs for it, and, on a restart, none before
        # the grace period has passed without it (clients reconnect about 1.5 s after a router comes
        # back). A second session that still claims an agent is refused (execution/sessions.py).
        logs = settings.store_state_dir() / "worker-logs"
        candidates = [a for a in the_world.agents if running_worker(endpoint, a.id) is None]
        if restarted and candidates:
            _wait_for(lambda: all(a.id in manager.alive() for a in candidates), settings.spawn_grace_s)
        missing = [a for a in candidates if a.id not in manager.alive()]
        running.workers = spawn_workers(missing, endpoint, settings.worker_speed, settings.seed, logs,
                                        passwords=passwords, safety=monitored)
        # The simulation's table sensing (agents/observer.py), unless one of ours still runs.
        if running_worker(endpoint, OBSERVER) is None:
            running.workers[OBSERVER] = spawn_observer(endpoint, logs, password=observer_password)
        # The safety monitor the arms obey (agents/safety/), paced simulations only (docs/safety.md).
        if monitored and running_worker(endpoint, SAFETY) is None:
            running.workers[SAFETY] = spawn_safety(endpoint, logs, password=safety_password)
        survivors = {a.id: running_worker(endpoint, a.id) for a in the_world.agents if a not in missing}
        running.team = frozenset(a.id for a in the_world.agents)
        _report_workers(running.workers, survivors, logs, settings)
    return running


def _wait_for(done: Callable[[], bool], timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        time.sleep(0.05)


def _reachable(endpoint: str) -> str:
    """The endpoint a worker on this machine connects to: a router listening on every address
    (0.0.0.0, [::]) is reached on loopback."""
    return endpoint.replace("/0.0.0.0:", "/127.0.0.1:").replace("/[::]:", "/[::1]:")


def _report(running: Running, settings: Settings) -> None:
    """Where the service listens, on start: the first thing an operator needs."""
    base = f"http://{settings.host}:{settings.port}"
    log.info("HTTP on %s: console %s/, API docs %s/docs; database %s", base, base, base, settings.store_location())
    how = "connected to the router at" if settings.zenoh_connect else "Zenoh router listening on"
    log.info("%s %s; world: %s", how, running.zenoh, running.world.describe())
    for part in what_is_open(settings, api_token(settings)):  # served open on purpose (--insecure): said loudly
        log.warning("INSECURE (--insecure): %s", part)


def _report_workers(spawned: dict[str, Popen], survivors: dict[str, int | None], logs, settings: Settings) -> None:
    for agent, proc in spawned.items():
        log.info("spawned worker %s (pid %d), log %s", agent, proc.pid, logs / f"{agent}.log")
    for agent, pid in survivors.items():
        log.info("worker %s %s", agent, f"already running (pid {pid})" if pid else "already connected")
    log.info("stop this service's workers with: tessera stop-workers %s", _stop_workers_flags(settings))


def _stop_workers_flags(settings: Settings) -> str:
    """The flags that find this service's pool again: a URL with its password masked works as it is
    printed, since the pool's folder is named after the server and the database only."""
    flags = f"--db {settings.store_location()}"
    return flags + (f" --state-dir {settings.state_dir}" if settings.state_dir is not None else "")


def create_app(settings: Settings | None = None, *, bus: Bus | None = None, world: World | None = None) -> FastAPI:
    """The app. `bus` and `world` replace the Zenoh router and the world file (tests do that)."""
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        running = _start(settings, bus, world)
        app.state.running = running
        app.state.store, app.state.bus, app.state.manager = running.store, running.bus, running.manager
        app.state.world = running.world
        app.state.chat = ChatService(running.manager, running.store, running.offload, adapter=settings.adapter,
                                     read_budget_s=settings.read_budget_s)
        app.state.ready = True
        try:
            yield
        finally:
            app.state.ready = False
            running.manager.stop()
            running.offload.close()
            stop_workers(running.workers)
            if bus is None:
                running.bus.close()
            running.store.close()

    app = FastAPI(title="Tessera", version=package_version(), lifespan=lifespan, docs_url=None, redoc_url=None,
                  description="Mission planning for teams of people and robot arms. The console is at `/`.")
    app.state.ready = False
    app.state.settings = settings
    app.state.token = api_token(settings)
    app.add_middleware(BodyLimit, max_bytes=settings.max_message_bytes)
    app.add_middleware(SecurityHeaders)
    install_error_handlers(app)
    for router in (health.router, chat.router, openai_api.router, missions.router, agents.router,
                   world_routes.router, console.router, docs.router):
        app.include_router(router)
    app.mount("/console", console.assets(), name="console")
    app.mount(docs.PREFIX, docs.assets(), name="docs-assets")
    return app
