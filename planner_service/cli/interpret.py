"""`tessera interpret MISSION`: the MissionSpec alone, validated against the world."""

from __future__ import annotations

import argparse

from rich.console import Console

from planner_service.interpret.interpreter import interpret

from .output import EXIT_OK, emit_json
from .session import with_mission_adapter

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    interpretation = with_mission_adapter(args, lambda model, the_world, max_repairs: interpret(
        args.mission, the_world, model, max_repairs=max_repairs))
    if args.json:
        emit_json(interpretation.spec.model_dump(mode="json"))
        return EXIT_OK
    console.print(f"[bold]{interpretation.grounded.target.describe()}[/bold]")
    for rule in interpretation.spec.rules:
        console.print(f"  rule: {rule.describe()}")
    for block_rule in interpretation.spec.blocks:
        console.print(f"  blocks: {block_rule.selector.describe()} in {block_rule.color}")
    console.print(f"  objective: {interpretation.spec.objective.model_dump()}")
    console.print(f"[dim]adapter {interpretation.adapter}, prompts {interpretation.prompt_version}[/dim]")
    return EXIT_OK
