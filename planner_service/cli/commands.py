"""The commands `tessera` has, each with its one line of help, and the examples under `tessera --help`.

Apart from `parsers` (every command's flags) so that the list of commands (`tessera`, `tessera
--help`) is printed without building the flags, whose defaults come from the settings: reading them
imports pydantic and pydantic-settings, most of the CLI's start-up.
"""

from __future__ import annotations

__all__ = ["COMMAND_HELP", "DESCRIPTION", "PLAN_EXAMPLES"]

DESCRIPTION = "Plan missions for teams of people and robot arms that build letters out of blocks."

COMMAND_HELP = {
    "plan": "interpret a mission and print the optimal team plan",
    "interpret": "print the MissionSpec the interpreter makes of a mission",
    "solve": "schedule a saved SchedulingProblem or an FJSP instance",
    "eval": "score an adapter on a mission corpus",
    "demo": "plan a mission and build it with simulated workers over Zenoh",
    "worker": "run one simulated agent connected over Zenoh",
    "observer": "run the simulation's table sensing",
    "safety": "run the safety monitor the arms obey (speed and separation)",
    "serve": "run the HTTP service (console, chat, missions, agents)",
    "stop-workers": "stop the workers a `tessera serve --spawn-workers` started",
    "agents": "show or reset what a service database learned of an agent, or withdraw its preferences",
    "db": "copy a service's store into a new one (SQLite to PostgreSQL)",
    "world": "reset a running service's table from the table's sensing",
    "router": "run a Zenoh router (for tests and small deployments)",
    "protocol": "the Zenoh protocol's JSON Schema",
}

PLAN_EXAMPLES = """examples:
  tessera plan "Build the letter L within the grid"
  tessera plan "Build the letter E using only the robot" --json
  tessera plan "Spell HI" --grid 12x8 --blocks 30
  tessera plan "Build the letter U" --robots 2 --humans 1 --blocks 20
  tessera plan "Build a T. Place the top bar before the stem." --time-limit 5 --workers 2 --seed 1
  tessera plan "Build an L" --world my_lab.yaml
  tessera plan "Build the letter T" --db var/tessera.db   # for the table as the service left it
  tessera plan "Build an L using only red blocks" --accept 1   # refused: plan its first suggestion instead
"""
