"""`tessera plan MISSION`: interpret, ground, solve, check, and print the team plan; with `--db`, for
the table a service's database has (the blocks where they stand), not for an empty table, and with
the people's durations it learned (service/people.py), not the world's priors."""

from __future__ import annotations

import argparse

from rich.console import Console

from planner_service.pipeline import plan_async
from planner_service.render import plan_view

from .options import open_service_store, parameters, world
from .output import EXIT_OK, emit_json
from .session import with_mission_adapter

__all__ = ["run", "stored_table"]


def stored_table(where, the_world):
    """The live table as a service stored it, for this world, and the world with what it learned of
    its people; a WorldError says why it cannot be read."""
    from agents.protocol import BlockPose, read
    from planner_service.execution.live_table import LiveTable
    from planner_service.service.people import learned_world

    store = open_service_store(where)
    try:
        table = LiveTable(the_world)
        for row in store.table_poses().values():
            try:
                table.update(read(BlockPose, {k: v for k, v in row.pose.items() if k not in ("schema_version",)}))
            except ValueError:
                continue  # a pose this world cannot hold: the service keeps such poses out of its table too
        return table.snapshot(), learned_world(the_world, store)
    finally:
        store.close()


def run(args: argparse.Namespace, console: Console) -> int:
    table, learned = None, None
    if args.db is not None:
        table, learned = stored_table(args.db, world(args))
    result = with_mission_adapter(args, lambda model, the_world, max_repairs: plan_async(
        args.mission, learned or the_world, model=model, parameters=parameters(args), max_repairs=max_repairs,
        table=table))
    if args.json:
        emit_json(result.to_json())
    else:
        console.print(plan_view(result))
    return EXIT_OK
