"""Conversations for LLM adapters, built from the data in prompts/."""

from __future__ import annotations

import copy
import functools
import json
import string
import sys
from pathlib import Path

import prompts
from planner_service.domain.spec import MissionSpec
from planner_service.domain.world import World

from .llm.base import Message

__all__ = ["SCHEMA_LEFT_OUT", "PromptTemplate", "infeasible_message", "mission_messages", "render", "repair_message",
           "schema_text", "spec_schema", "world_summary"]

# What stands in the system prompt for the schema when a small context has no room for it
# (prompt_fit.py): the server's constrained decoder holds the answer to the schema anyway.
SCHEMA_LEFT_OUT = "(left out to fit the model's context; the answer is decoded under it)"


class PromptTemplate(string.Template):
    """A prompt file with `{name}` placeholders. Strict: a placeholder left without a value is a
    KeyError, not a prompt sent with `{world}` in it. JSON in the prompts (`{"type": ...}`) is not a
    placeholder: only a bare lowercase name in braces is."""

    pattern = r"""
    \{(?:
      (?P<named>[a-z_]+) |
      (?P<braced>(?!)) |
      (?P<escaped>(?!)) |
      (?P<invalid>(?!))
    )\}
    """
    flags = 0  # no IGNORECASE: `{Word}` in prose stays as it is


def render(name: str, **values: str) -> str:
    """The prompt file `name` with its placeholders filled."""
    return PromptTemplate(prompts.read(name)).substitute(values)


def spec_schema() -> dict:
    # A fresh copy of the one generated schema: generating it is a good part of a plan's CPU time.
    return copy.deepcopy(_spec_schema())


@functools.cache
def _spec_schema() -> dict:
    return MissionSpec.model_json_schema()


def _spans(values: list[int]) -> str:
    """[0, 1, 2, 5] -> '0-2, 5'"""
    spans: list[str] = []
    for v in sorted(values):
        if spans and int(spans[-1].split("-")[-1]) == v - 1:
            spans[-1] = f"{spans[-1].split('-')[0]}-{v}"
        else:
            spans.append(str(v))
    return ", ".join(spans)


def _reach(agent, world: World) -> str:
    """Which grid cells an agent reaches, by row: what an LLM needs to place people and arms."""
    grid = world.grid
    full, partial, none = [], [], []
    for row in range(grid.rows):
        cols = [c for c in range(grid.cols) if agent.reaches(grid.cell_center_m((c, row)))]
        (full if len(cols) == grid.cols else none if not cols else partial).append((row, cols))
    if not partial and not none:
        return "reaches every cell"
    parts = []
    if full:
        parts.append(f"reaches {_rows([r for r, _ in full])} fully")
    parts += [f"row {r} only in cols {_spans(cols)}" for r, cols in partial]
    if none:
        parts.append(f"cannot reach {_rows([r for r, _ in none])}")
    return "; ".join(parts)


def _rows(rows: list[int]) -> str:
    return f"row {rows[0]}" if len(rows) == 1 else f"rows {_spans(rows)}"


def _without_titles(node):
    # Titles only repeat the property names; dropping them keeps the prompt a third shorter.
    if isinstance(node, dict):
        return {k: _without_titles(v) for k, v in node.items() if not (k == "title" and isinstance(v, str))}
    if isinstance(node, list):
        return [_without_titles(v) for v in node]
    return node


def world_summary(world: World) -> str:
    """The live world in words: grid, blocks, stocks, and each agent's kind, skills, payload and reach."""
    grid = world.grid
    colours = sorted({b.color for b in world.blocks})
    by_colour = ", ".join(f"{sum(b.color == c for b in world.blocks)} {c}" for c in colours) or "none"
    lines = [
        f"- {world.describe()}.",
        f"- Grid: {grid.cols} columns (0-{grid.cols - 1}) x {grid.rows} rows (0-{grid.rows - 1}), "
        f"{grid.cell_pitch_m * 100:g} cm cells.",
        f"- Blocks: {len(world.blocks)} ({by_colour}); one block per target cell, so a goal needs at most "
        f"{len(world.blocks)} cells.",
    ]
    for stock in world.stocks:
        count = sum(b.stock == stock.id for b in world.blocks)
        lines.append(f"- Stock {stock.id}: on the {stock.side} side, {count} blocks.")
    for a in world.agents:
        lines.append(
            f"- Agent {a.id} ({a.name or a.id}): {a.kind}; skills {', '.join(a.skills) or 'none'}; "
            f"lifts up to {a.payload_kg:g} kg; {_reach(a, world)}."
        )
    if not world.agents_of("human"):
        lines.append("- There are no people: no rule can give work to a human.")
    if not world.agents_of("manipulator"):
        lines.append("- There are no arms: no rule can give work to a manipulator.")
    return "\n".join(lines)


@functools.cache
def schema_text() -> str:
    """The schema as the system prompt shows it: compact JSON without titles."""
    return json.dumps(_without_titles(prompts.schema()), separators=(",", ":"), sort_keys=True)


def mission_messages(mission: str, world: World) -> list[Message]:
    system = render("system.md", world=world_summary(world), schema=schema_text())
    messages = [Message("system", system)]
    for example in prompts.examples():
        messages.append(Message("user", f"MISSION: {example['mission']}"))
        messages.append(Message("assistant", json.dumps(example["spec"])))
    messages.append(Message("user", f"MISSION: {mission}"))
    return messages


def repair_message(errors: list[str]) -> Message:
    return Message("user", render("repair.md", errors="\n".join(f"- {e}" for e in errors)))


def infeasible_message(explanation: str, conflicts: list[str]) -> Message:
    """CP-SAT's (or grounding's) explanation of why the spec cannot be planned, for one repair round."""
    listed = "".join(f"- {c}\n" for c in conflicts)
    return Message("user", render("infeasible.md", explanation=explanation,
                                  conflicts=f"What conflicts:\n{listed}" if listed else ""))


if __name__ == "__main__":
    # `python -m planner_service.interpret.prompting --write-schema` refreshes prompts/mission_spec.schema.json.
    if sys.argv[1:] == ["--write-schema"]:
        target = Path(prompts.__file__).with_name("mission_spec.schema.json")
        target.write_text(json.dumps(spec_schema(), indent=2, sort_keys=True) + "\n")
        print(f"wrote {target}")
