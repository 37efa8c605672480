"""What the shared flags build: the world, the solver parameters and the LLM settings of a command."""

from __future__ import annotations

import argparse

from pydantic import ValidationError

import cp_models as cp
from planner_service.domain.world import World, default_world, load_world
from planner_service.errors import WorldError
from planner_service.interpret.llm.settings import LLMSettings

from .flags import add_world_flags

__all__ = ["llm_settings", "open_service_store", "parameters", "process_age_s", "world", "world_from_args"]

# The least wall clock a launch-counted solve keeps, however slow the start was: enough for the
# greedy first schedule of a small mission, so that a plan is still returned.
MIN_SOLVE_WALL_S = 0.2


def process_age_s() -> float:
    """Seconds since this process was launched (the kernel's start time, not the first import)."""
    import time

    import psutil

    return max(0.0, time.time() - psutil.Process().create_time())


def llm_settings(args: argparse.Namespace) -> LLMSettings:
    flags = {"base_url": args.llm_base_url, "model": args.llm_model, "timeout_s": args.llm_timeout,
             "record_dir": args.record, "cassettes": args.cassettes}
    return args.llm_settings.model_copy(update={k: v for k, v in flags.items() if v is not None})


def world(args: argparse.Namespace) -> World:
    """The world the world flags describe: a file, or the lab regenerated at another size."""
    sized = any(getattr(args, f) is not None for f in ("grid", "blocks", "humans", "robots"))
    if args.world and sized:
        raise WorldError("give either --world FILE or --grid/--blocks/--humans/--robots, not both")
    if args.world:
        the_world = load_world(args.world)
    else:
        cols, rows = args.grid or (8, 8)
        the_world = default_world(
            cols=cols, rows=rows,
            blocks=12 if args.blocks is None else args.blocks,
            humans=1 if args.humans is None else args.humans,
            robots=1 if args.robots is None else args.robots,
        )
    if args.p_min is not None:
        for agent in the_world.agents:
            if agent.timing is not None:
                agent.timing = agent.timing.model_copy(update={"p_min": args.p_min})
    return the_world


def world_from_args(argv: list[str]) -> World:
    """The world that `tessera plan` builds from these world flags (the corpus's `args`)."""
    parser = argparse.ArgumentParser(prog="tessera plan", add_help=False)
    add_world_flags(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit:
        raise WorldError(f"these are not `tessera plan` world flags: {' '.join(argv)}") from None
    return world(args)


def parameters(args: argparse.Namespace, *, from_launch: bool = False) -> cp.SolveParameters:
    """The solver flags as parameters. from_launch: a one-solve command (`plan`, `solve`) counts its
    wall-clock stop from the process's launch, not from the solve's start, so that `--time-limit S`
    bounds what the user waits for: the imports and the reading before the solve (0.3-1.5 s, more
    on a loaded machine; bench/results: `python -m bench startup`) come out of S. An explicit
    `--wall-limit` is taken as given."""
    wall_limit_s = args.wall_limit
    if from_launch and wall_limit_s is None and args.time_limit > 0:
        wall_limit_s = max(min(MIN_SOLVE_WALL_S, args.time_limit), args.time_limit - process_age_s())
    try:
        return cp.SolveParameters(time_limit_s=args.time_limit, workers=args.workers, seed=args.seed,
                                  reproducible=not args.fast, wall_limit_s=wall_limit_s)
    except ValidationError as exc:
        raise WorldError("solver parameters: " + "; ".join(e["msg"] for e in exc.errors())) from None


def open_service_store(where):
    """A service's store (a SQLite file or a postgresql:// URL), opened for a CLI command (`plan
    --db`, `agents`): a missing file, a database that holds no store, or one that cannot be read or
    reached is a WorldError in one line, never a new empty database."""
    from planner_service.service.store import StoreError, open_store

    try:
        return open_store(where, create=False)
    except StoreError as exc:
        raise WorldError(str(exc)) from None
