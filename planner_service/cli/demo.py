"""`tessera demo [MISSION]`: plan, start a router and simulated workers, build it, verify."""

from __future__ import annotations

import argparse

from rich.console import Console

from planner_service.cli.demo_run import DEFAULT_REPLAN_THRESHOLD, run_demo
from planner_service.errors import WorldError
from planner_service.execution.stored_plan import load_plan
from planner_service.interpret.llm.cassette import cassette_name

from .options import parameters, world
from .output import EXIT_CANNOT, EXIT_OK, emit_json
from .parsers import DEFAULT_MISSION
from .session import AdapterSession

__all__ = ["run"]


def _store(path):
    """A service database (made if new): the people book with what it learned, and it learns more."""
    from planner_service.service.store import StoreError, open_store

    try:
        return open_store(path)
    except StoreError as exc:
        raise WorldError(str(exc)) from None


def run(args: argparse.Namespace, console: Console) -> int:
    saved = None
    if args.plan_file is not None:
        if args.mission is not None:
            raise WorldError("give either a MISSION or --plan PLAN.json, not both")
        if any(getattr(args, f) is not None for f in ("world", "grid", "blocks", "humans", "robots", "p_min")):
            raise WorldError("a --plan carries its own world: leave out --world, --grid, --blocks, --humans, "
                             "--robots and --p-min")
        saved = load_plan(args.plan_file)
    the_world = saved.world if saved else world(args)
    threshold = next(t for t in (args.replan_threshold, args.settings.replan_threshold, the_world.replan_threshold,
                                 DEFAULT_REPLAN_THRESHOLD) if t is not None)
    mission = args.mission or DEFAULT_MISSION
    # The adapter that reads the mission (a saved plan needs none): with --adapter local, the shipped model.
    session = AdapterSession(args) if saved is None else None
    store = _store(args.db) if args.db is not None else None
    try:
        demo = run_demo(mission, the_world, out_dir=args.out, speed=args.speed,
                        listen=args.zenoh_listen, parameters=parameters(args), seed=args.seed, console=console,
                        quiet=args.json, saved_plan=saved, faults=args.fault, replan_threshold=threshold, store=store,
                        model=session.model if session is not None else None, fatigue=args.fatigue,
                        safety=not args.no_safety)
    finally:
        if store is not None:
            store.close()
        if session is not None:
            session.close()
            session.save(cassette_name(mission, suffix=the_world.model_dump_json()), mission)
    if args.json:
        emit_json(demo.to_json())
    # A rule broken on the trace fails the run as surely as a wrong table (trace_monitor).
    rules_ok = demo.rules is None or demo.rules.ok
    return EXIT_OK if demo.verified and rules_ok else EXIT_CANNOT
