"""`tessera plan MISSION`: interpret, ground, solve, check, and print the team plan; with `--db`, for
the table a service's database has (the blocks where they stand), not for an empty table."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from planner_service.pipeline import plan_async
from planner_service.render import plan_view
from planner_service.settings import Settings

from .options import (
    EXIT_OK,
    LLM_EXAMPLES,
    add_command,
    add_mission_args,
    emit_json,
    parameters,
)
from .session import with_mission_adapter

__all__ = ["EXAMPLES", "add_parser", "run"]

EXAMPLES = """examples:
  tessera plan "Build the letter L within the grid"
  tessera plan "Build the letter E using only the robot" --json
  tessera plan "Spell HI" --grid 12x8 --blocks 30
  tessera plan "Build the letter U" --robots 2 --humans 1 --blocks 20
  tessera plan "Build a T. Place the top bar before the stem." --time-limit 5 --workers 2 --seed 1
  tessera plan "Build an L" --world my_lab.yaml
  tessera plan "Build the letter T" --db var/tessera.db   # for the table as the service left it
"""


def add_parser(sub, settings: Settings) -> None:
    p = add_command(sub, "plan", help="interpret a mission and print the optimal team plan",
                    description="Interpret MISSION, allocate and schedule its tasks, and print the plan.",
                    examples=EXAMPLES + LLM_EXAMPLES)
    add_mission_args(p, settings)
    p.add_argument("--json", action="store_true", help="print one JSON object (the documented contract)")
    p.add_argument("--db", type=Path, default=None, metavar="PATH",
                   help="plan for the table this service database holds (where its blocks stand now): blocks on "
                        "the target's cells stay, others are cleared first; without it, every block is in its stock")
    p.set_defaults(run=run)


def stored_table(path: Path, world):
    """The live table as a service stored it, for this world; a WorldError says why it cannot be read."""
    from agents.protocol import BlockPose, read
    from planner_service.errors import WorldError
    from planner_service.execution.live_table import LiveTable
    from planner_service.service.store import Store, StoreError

    if not path.exists():
        raise WorldError(f"there is no database {path} (a service's, from `tessera serve --db PATH`)")
    try:
        store = Store(path)
    except StoreError as exc:
        raise WorldError(str(exc)) from None
    try:
        table = LiveTable(world)
        for row in store.table_poses().values():
            try:
                table.update(read(BlockPose, {k: v for k, v in row.pose.items() if k not in ("schema_version",)}))
            except ValueError:
                continue  # a pose this world cannot hold: the service keeps such poses out of its table too
        return table.snapshot()
    finally:
        store.close()


def run(args: argparse.Namespace, console: Console) -> int:
    table = None
    if args.db is not None:
        from .options import world as world_of

        table = stored_table(args.db, world_of(args))
    result = with_mission_adapter(args, lambda model, the_world, max_repairs: plan_async(
        args.mission, the_world, model=model, parameters=parameters(args), max_repairs=max_repairs, table=table))
    if args.json:
        emit_json(result.to_json())
    else:
        console.print(plan_view(result))
    return EXIT_OK
