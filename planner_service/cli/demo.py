"""`tessera demo [MISSION]`: plan, start a router and simulated workers, build it, verify."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from planner_service.errors import WorldError
from planner_service.settings import Settings

from .options import (
    DEFAULT_ENDPOINT,
    EXIT_CANNOT,
    EXIT_OK,
    add_command,
    add_solver_flags,
    add_world_flags,
    emit_json,
    non_negative_number,
    parameters,
    speed,
    world,
)

__all__ = ["DEFAULT_MISSION", "EXAMPLES", "add_parser", "run"]

DEFAULT_MISSION = "Build the letter L within the grid"

EXAMPLES = """examples:
  tessera demo                                   # builds "Build the letter L within the grid"
  tessera demo "Build the letter E using only the robot" --speed max --out out/e
  tessera demo "Spell HI" --grid 12x8 --blocks 30 --json
  tessera demo --robots 2 --fault kill:r1@3done        # r2 takes over r1's cells
  tessera plan "Build the letter L" --json > l.json && tessera demo --plan l.json --fault takeover:h1:1,2@2done
"""


def add_parser(sub, settings: Settings) -> None:
    p = add_command(sub, "demo", help="plan a mission and build it with simulated workers over Zenoh",
                    description="Plan MISSION, start a Zenoh router, spawn one simulated worker process per agent, "
                                   "dispatch the plan, verify the table and write a rerun recording and a PNG.",
                    examples=EXAMPLES)
    p.add_argument("mission", nargs="?", default=None, help="the mission in plain words (default: build the letter L)")
    p.add_argument("--plan", type=Path, metavar="PLAN.json", dest="plan_file",
                   help="execute a plan saved by `tessera plan --json` (it carries its world) instead of planning")
    p.add_argument("--fault", action="append", type=fault, default=[], metavar="SPEC",
                   help="inject a fault, KIND:ARGS@WHEN (repeatable): kill:AGENT, slow:AGENT:FACTOR, drop:AGENT, "
                        "remove:COL,ROW, takeover:AGENT:COL,ROW, add:COL,ROW; WHEN is Ns or Ndone")
    p.add_argument("--replan-threshold", type=non_negative_number, default=None, metavar="F",
                   help="shift the plan while its makespan stays within (1 + F) of the plan's, else re-allocate "
                        "(default: TESSERA_REPLAN_THRESHOLD, else the world's, else 0.1)")
    add_world_flags(p)
    add_solver_flags(p, settings)
    p.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                   help="where recording.rrd and final.png go (default out/)")
    p.add_argument("--speed", type=speed, default=2.0, metavar="X",
                   help="real-time factor of the workers, or 'max' (default 2)")
    p.add_argument("--zenoh-listen", default=DEFAULT_ENDPOINT, metavar="EP",
                   help=f"router endpoint (default {DEFAULT_ENDPOINT})")
    p.add_argument("--json", action="store_true", help="print the run's summary as JSON")
    p.set_defaults(run=run, settings=settings)


def fault(value: str):
    from agents.faults import parse_fault

    try:
        return parse_fault(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def run(args: argparse.Namespace, console: Console) -> int:
    from planner_service.cli.demo_run import (  # MuJoCo and Zenoh: only when asked for
        DEFAULT_REPLAN_THRESHOLD,
        run_demo,
    )
    from planner_service.execution.stored_plan import load_plan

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
    demo = run_demo(args.mission or DEFAULT_MISSION, the_world, out_dir=args.out, speed=args.speed,
                    listen=args.zenoh_listen, parameters=parameters(args), seed=args.seed, console=console,
                    quiet=args.json, saved_plan=saved, faults=args.fault, replan_threshold=threshold)
    if args.json:
        emit_json(demo.to_json())
    return EXIT_OK if demo.verified else EXIT_CANNOT
