"""A plan for people: terminal views (summary, grid, allocation table, Gantt chart) and plain words."""

from __future__ import annotations

from collections import defaultdict

from rich.console import Group
from rich.table import Table
from rich.text import Text

import cp_models as cp
from agents.task_ref import TaskRef
from planner_service.domain.world import World
from planner_service.pipeline import PlanResult
from planner_service.suggestions import Suggestion

__all__ = ["describe_plan", "plan_view", "schedule_view", "suggestion_words", "suggestions_view", "understood_view"]

_STYLES = ("bold cyan", "bold magenta", "bold green", "bold yellow", "bold blue", "bold red")


def _styles(agent_ids: list[str]) -> dict[str, str]:
    return {a: _STYLES[i % len(_STYLES)] for i, a in enumerate(agent_ids)}


def _who(world: World, agent_id: str) -> str:
    agent = world.agent(agent_id)
    if agent is None:
        return agent_id
    return f"{agent_id} ({'person' if agent.kind == 'human' else 'arm'})"


def _is_clear(task_id: str) -> bool:
    ref = TaskRef.parse_or_none(task_id)
    return ref is not None and ref.kind == "clear"


def summary_line(result: PlanResult) -> Text:
    s = result.schedule
    counts = defaultdict(int)
    clears = defaultdict(int)
    for a in s.assignments:
        (clears if _is_clear(a.task_id) else counts)[a.agent_id] += 1
    who = ", ".join(f"{_who(result.world, a)} {counts[a]}" + (f" (and {clears[a]} to clear)" if clears[a] else "")
                    for a in sorted(set(counts) | set(clears)))
    idle = [a.id for a in result.world.agents if a.id not in counts and a.id not in clears]
    if idle:
        who += f"; idle: {', '.join(idle)}"
    t = result.target
    line = Text()
    line.append("Plan: ", style="bold")
    line.append(f"{t.describe()}. ")
    placed = sum(counts.values())
    line.append(f"{len(t.cells)} blocks" + (f", {placed} to place," if placed != len(t.cells) else "") + f" by {who}. ")
    line.append(f"Makespan {s.makespan_s:.1f} s, {s.status.value}.", style="bold")
    return line


def grid_view(result: PlanResult) -> Text:
    grid = result.world.grid
    places = [a for a in result.schedule.assignments if a.cell is not None
              and (ref := TaskRef.parse_or_none(a.task_id)) is not None and ref.kind == "place"]
    by_cell = {tuple(a.cell): a.agent_id for a in places}
    cleared = {tuple(c["cell"]) for c in result.clears}
    kept = set(result.kept)
    styles = _styles([a.id for a in result.world.agents])
    width = max(2, max((len(a) for a in by_cell.values()), default=2))
    text = Text()
    text.append("   " + "".join(f"{c:>{width + 1}}" for c in range(grid.cols)) + "\n", style="dim")
    for r in range(grid.rows):
        text.append(f"{r:>3}", style="dim")
        for c in range(grid.cols):
            agent = by_cell.get((c, r))
            text.append(" ")
            if agent:
                text.append(f"{agent:>{width}}", style=styles.get(agent, "bold"))
            elif (c, r) in kept:
                text.append(f"{'ok':>{width}}", style="green")
            elif (c, r) in cleared:
                text.append(f"{'x':>{width}}", style="red")
            else:
                text.append(f"{'·':>{width}}", style="dim")
        text.append("\n")
    text.append("   cells are [col, row]; row 0 is the top row, seen from the front of the table", style="dim")
    if kept or cleared:
        text.append("\n   ok: its block already stands there; x: its block is taken back to a stock first", style="dim")
    return text


def allocation_table(result: PlanResult) -> Table:
    colours = {b.id: b.color for b in result.world.blocks}
    styles = _styles([a.id for a in result.world.agents])
    table = Table(title="Allocation", title_justify="left", show_edge=False, pad_edge=False)
    for name, justify in (("#", "right"), ("cell", "left"), ("agent", "left"), ("block", "left"),
                          ("start s", "right"), ("end s", "right"), ("dur s", "right")):
        table.add_column(name, justify=justify)
    for i, a in enumerate(sorted(result.schedule.assignments, key=lambda a: (a.start_s, a.agent_id)), start=1):
        block = f"{a.block_id} {colours.get(a.block_id, '')}".strip() if a.block_id else "-"
        if _is_clear(a.task_id):
            ref = TaskRef.parse(a.task_id)
            block = f"clear {ref.block} {colours.get(ref.block, '')}".strip()
        cell = f"[{a.cell[0]}, {a.cell[1]}]" if a.cell else a.task_id
        table.add_row(
            str(i), cell, Text(_who(result.world, a.agent_id), style=styles.get(a.agent_id, "")), block,
            f"{a.start_s:.1f}", f"{a.end_s:.1f}", f"{a.end_s - a.start_s:.1f}",
        )
    return table


def _task_label(a: cp.Assignment) -> str:
    return f"{a.cell[0]},{a.cell[1]}" if a.cell is not None else a.task_id


def gantt(schedule: cp.Schedule, agent_ids: list[str], width: int = 64, unit: str = "s") -> Text:
    """One row per agent; each task a bar, labelled with its cell (col,row) or its task id where the
    bar is wide enough. `unit` names the time unit (an FJSP file's own, not seconds)."""
    span = max(schedule.makespan_s, 1e-9)
    styles = _styles(agent_ids)
    label = max((len(a) for a in agent_ids), default=2)
    by_agent = defaultdict(list)
    for a in schedule.assignments:
        by_agent[a.agent_id].append(a)
    text = Text()
    for agent in agent_ids:
        style = styles.get(agent, "")
        on = f"bold black on {style.split()[-1]}" if style else "reverse"
        row: list[tuple[str, str]] = [(" ", "")] * width
        for k, a in enumerate(sorted(by_agent[agent], key=lambda a: a.start_s)):
            lo, hi = int(a.start_s / span * width), max(int(a.start_s / span * width) + 1, int(a.end_s / span * width))
            hi = min(hi, width)
            for x in range(lo, hi):
                row[x] = ("█" if k % 2 == 0 else "▓", style)
            name = _task_label(a)
            if hi - lo >= len(name) + 1:  # room for the label and a cell of bar either side of it, at least one
                first = lo + (hi - lo - len(name)) // 2
                for i, ch in enumerate(name):
                    row[first + i] = (ch, on)
        text.append(f"{agent:>{label}} │", style="bold")
        for ch, ch_style in row:
            text.append(ch, style=ch_style)
        busy = sum(a.end_s - a.start_s for a in by_agent[agent])
        text.append(f"│ {len(by_agent[agent])} tasks, busy {busy:.1f} {unit}\n")
    ticks = f"{0:<{width // 2}}{span / 2:<{width - width // 2}.1f}{span:.1f} {unit}"
    text.append(" " * (label + 2) + ticks + "\n", style="dim")
    cells = any(a.cell is not None for a in schedule.assignments)
    text.append(" " * (label + 2) + f"█/▓ alternate from one task to the next; labels: "
                f"{'cells col,row' if cells else 'task ids'}, where they fit", style="dim")
    return text


def status_line(schedule: cp.Schedule) -> Text:
    p = schedule.parameters
    text = Text()
    text.append(f"status {schedule.status.value}", style="bold green" if schedule.status == cp.SolveStatus.OPTIMAL else "bold yellow")
    text.append(
        f" · objective {schedule.objective:.3f} · bound {schedule.bound:.3f} · gap {schedule.gap:.1%}"
        f" · solve time {schedule.solve_time_s:.2f} s"
        f" (time limit {p.time_limit_s:g} s, {p.workers} workers, seed {p.seed}; {schedule.solution_source})"
    )
    if schedule.stopped_by is not None:
        text.append(f" · {_ended_by(schedule)}", style="yellow" if not schedule.reproducible and p.reproducible else "")
    if schedule.message:
        text.append(f"\n{schedule.message}", style="yellow")
    return text


def _ended_by(schedule: cp.Schedule) -> str:
    """Which bound ended the search, and what that means for a rerun."""
    if schedule.stopped_by == cp.StopReason.PROOF:
        return "ended by proof"
    if schedule.stopped_by == cp.StopReason.WORK_LIMIT:
        return "ended by the work limit (reproducible)"
    return "ended by the time limit" + (": not reproducible" if schedule.parameters.reproducible else "")


def understood_view(result: PlanResult) -> Text:
    """What the mission was read as, then the typos and corrections read and the words ignored: the
    chat's words (MissionSpec.understood), one per line, so that a misread is never silent (issue 20)."""
    spec = result.interpretation.spec
    text = Text()
    text.append("Understood: ", style="bold")
    text.append("; ".join(spec.meaning()))
    for note in spec.reading_notes():
        text.append("\n" + note[0].upper() + note[1:])
    return text


def plan_view(result: PlanResult) -> Group:
    agents = [a.id for a in result.world.agents]
    interp = result.interpretation
    footer = Text(
        f"interpreted by the {interp.adapter} adapter (prompts {interp.prompt_version}); "
        f"effort {result.schedule.effort_points:.1f} points",
        style="dim",
    )
    table = result.interpretation.grounded.table
    on_table = [] if table is None or table.untouched else [
        Text("The table: " + table.describe(result.target.describe().split(" in the ")[0]) + ".")]
    return Group(
        summary_line(result), understood_view(result), *on_table, Text(), grid_view(result), Text(),
        allocation_table(result), Text(), Text("Gantt", style="italic"), gantt(result.schedule, agents), Text(),
        status_line(result.schedule), footer,
    )


def schedule_view(problem: cp.SchedulingProblem, schedule: cp.Schedule, unit: str = "s") -> Group:
    """A bare problem's schedule; `unit` is its time unit ("time units" for an FJSP file)."""
    parts = [status_line(schedule)]
    if schedule.has_solution:
        parts = [
            Text(f"{problem.name}: {len(problem.tasks)} tasks on {len(problem.agents)} agents, "
                 f"makespan {schedule.makespan_s:g} {unit}", style="bold"),
            gantt(schedule, [a.id for a in problem.agents], unit=unit),
        ] + parts
    elif schedule.conflicts:
        parts.append(Text("conflicting: " + "; ".join(f"'{c.description}'" for c in schedule.conflicts)))
    return Group(*parts)


def describe_plan(result: PlanResult) -> str:
    """What will be built, who does what, and how long it takes, in plain words."""
    s = result.schedule
    cells: dict[str, list[tuple[int, int]]] = defaultdict(list)
    clears: dict[str, int] = defaultdict(int)
    for a in sorted(s.assignments, key=lambda a: a.start_s):
        ref = TaskRef.parse_or_none(a.task_id)
        if ref is not None and ref.kind == "clear":
            clears[a.agent_id] += 1
        else:
            cells[a.agent_id].append(tuple(a.cell))
    parts = []
    for agent in result.world.agents:
        if agent.id not in cells and agent.id not in clears:
            continue
        who = f"{agent.id} ({'the person' if agent.kind == 'human' else 'the arm'})"
        mine = cells.get(agent.id, [])
        shown = ", ".join(f"[{c}, {r}]" for c, r in mine[:6]) + (" ..." if len(mine) > 6 else "")
        doing = [f"places {len(mine)} block{'s' if len(mine) != 1 else ''} ({shown})"] if mine else []
        if clears.get(agent.id):
            n = clears[agent.id]
            doing.append(f"clears {n} block{'s' if n != 1 else ''} off the grid")
        parts.append(f"{who} {' and '.join(doing)}")
    proof = "proven optimal" if s.status.value == "OPTIMAL" else f"within {s.gap:.0%} of optimal"
    rules = "; ".join(r.describe() for r in result.interpretation.spec.rules)
    text = f"I'll build {result.target.describe()}. "
    table = result.interpretation.grounded.table
    if table is not None and not table.untouched:
        what = result.target.describe().split(" in the ")[0]
        text += table.describe(what)[0].upper() + table.describe(what)[1:] + ". "
    text += "; ".join(parts) + "." if parts else "Nothing is left to do: the table already shows it."
    if rules:
        text += f" Rules: {rules}."
    text += f" It takes {s.makespan_s:.1f} s ({proof})."
    for agent in result.world.agents:  # a person booked from their learned model: said, with what it learned
        model = agent.duration_model
        if (agent.id in cells or agent.id in clears) and model is not None and model.learned:
            seen = len(model.observations)
            text += (f" {agent.id}'s tasks are booked from {seen} task{'s' if seen != 1 else ''} observed of them "
                     f"({model.pace():.2f}x the model's times rested, {model.booked_factor():.2f}x at p_min {model.p_min:g}; "
                     f"tiring {model.fatigue_rate_per_min:.1%} per minute of work, their later tasks booked longer).")
    return text


def _numbered(suggestions: list[Suggestion]) -> list[Suggestion]:
    """The suggestions with a mission: the ones numbered, the ones a 'yes' or --accept N takes."""
    return [s for s in suggestions if s.mission is not None]


def suggestion_words(suggestions: list[Suggestion]) -> str:
    """A refusal's suggestions in plain words, for the chat: the missions that plan, numbered, then
    what the world lacks, then how to take one ('' when there are none)."""
    missions = _numbered(suggestions)
    facts = [s.change for s in suggestions if s.mission is None]
    text = ""
    if missions:
        shown = "; ".join(f"{k}. {s.change}: '{s.mission}'" for k, s in enumerate(missions, 1))
        text += f"I can plan instead: {shown}."
    if facts:
        text += f" {'Or the world would need' if missions else 'The world would need'}: {'; '.join(facts)}."
    if len(missions) == 1:
        text += " Say 'yes' to plan it."
    elif missions:
        text += " Say 'yes' for the first, or 'the second'."
    return text.strip()


def suggestions_view(suggestions: list[Suggestion]) -> Text:
    """A refusal's suggestions for the terminal: numbered missions (what --accept N takes), then facts."""
    out = Text()
    missions = _numbered(suggestions)
    for k, s in enumerate(missions, 1):
        out.append(f"  {k}. ", style="bold")
        out.append(f"{s.change}\n     ")
        out.append(f'"{s.mission}"\n', style="cyan")
    facts = [s for s in suggestions if s.mission is None]
    if facts:
        out.append("  The world would need:\n" if missions else "  What the world lacks:\n")
        for s in facts:
            out.append(f"  - {s.change}\n")
    if missions:
        out.append("  Plan one with --accept N", style="dim")
    return out
