"""`tessera plan MISSION`: interpret, ground, solve, check, and print the team plan; with `--db`, for
the table a service's database has (the blocks where they stand), not for an empty table, and with
the people's durations it learned (service/people.py), not the world's priors. A mission this world
cannot do is refused with its suggestions; `--accept N` plans the N-th of them instead."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from planner_service.errors import MissionError
from planner_service.pipeline import plan_async

from .options import open_service_store, parameters, world
from .output import EXIT_OK, emit_json
from .session import with_mission_adapter

if TYPE_CHECKING:
    from rich.console import Console

    from planner_service.suggestions import Suggestion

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


def _offered(error: MissionError, number: int) -> Suggestion:
    """The refusal's suggestion `number` (1-based, among those with a mission), or the refusal again,
    saying that it offers no such suggestion."""
    from planner_service.suggestions import Suggestion  # here, not at the top: not for the plans that succeed

    offered = [s for s in error.suggestions if isinstance(s, Suggestion) and s.mission is not None]
    if 1 <= number <= len(offered):
        return offered[number - 1]
    which = "no suggestion with a mission" if not offered else \
        f"{len(offered)} suggestion{'s' if len(offered) != 1 else ''} with a mission"
    error.message = f"{error.message}; --accept {number} takes none: the refusal offers {which}"
    raise error


def run(args: argparse.Namespace, console: Console) -> int:
    table, learned = None, None
    if args.db is not None:
        table, learned = stored_table(args.db, world(args))
    taken: list[tuple[Suggestion, MissionError]] = []
    the_parameters = parameters(args, from_launch=True)

    async def work(model, the_world, max_repairs):
        try:
            return await plan_async(args.mission, learned or the_world, model=model, parameters=the_parameters,
                                    max_repairs=max_repairs, table=table)
        except MissionError as exc:
            if args.accept is None:
                raise
            offer = _offered(exc, args.accept)
            taken.append((offer, exc))
            # Its text as it was planned before it was offered: read by the offline grammar.
            return await plan_async(offer.mission or "", learned or the_world, parameters=the_parameters, table=table)

    result = with_mission_adapter(args, work)
    if args.json:
        data = result.to_json()
        if taken:
            offer, refusal = taken[0]
            data["accepted"] = {"suggestion": args.accept, "change": offer.change, "refused": args.mission,
                                "error": refusal.to_json()["error"]}
        emit_json(data)
    else:
        from rich.markup import escape

        from planner_service.render import plan_view  # rich's tables: not for --json

        if taken:
            offer, refusal = taken[0]
            console.print(f"[bold]Refused:[/bold] {escape(refusal.message)}\n"
                          f"[bold]Taking suggestion {args.accept}:[/bold] {escape(offer.change)}")
        console.print(plan_view(result))
    return EXIT_OK
