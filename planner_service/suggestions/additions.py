"""What the world lacks for a mission as it was asked: facts for the operator, since the planner
cannot add blocks, agents or cells itself ("3 more red blocks", "an arm that reaches row 7", "a
grid of at least 19x5 cells").

Each is counted on the glyph the mission asks for at its smallest allowed size (the size the
mission fixes, else the smallest there is), placed as the mission places it: what is missing is
what even the least demanding drawing of it would need. They are necessary, not sufficient: a
mission may lack several things, and each is said.

`needs_words` says the same for a mission that became impossible while it ran
(execution/repairs.py): who would have to reach which cells, how many more blocks of a colour.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable

from planner_service.domain import glyphs
from planner_service.domain.spec import AssignRule, GlyphGoal, MissionSpec, MostRule
from planner_service.domain.targets import Target, place_goal
from planner_service.domain.world import Agent, AgentKind, Cell, World
from planner_service.errors import InvalidMission
from planner_service.grounding.rules import allowed_agents, colour_of_cells

from .suggestion import Suggestion

__all__ = ["additions", "agent_words", "blocks_words", "reach_words"]

_KIND = {"human": "a person", "manipulator": "an arm"}
_MORE = {"human": ("person", "people"), "manipulator": ("arm", "arms")}


def _sizes(goal: GlyphGoal) -> list[tuple[str, int]]:
    """The (font, scale) the goal allows, smallest first."""
    fonts = ["3x5", "5x7"] if goal.font == "auto" else [goal.font]
    scales = [goal.scale] if goal.scale else list(range(1, 9))
    options = [(f, s) for f in fonts for s in scales if not goal.height_cells or glyphs.FONTS[f].height * s == goal.height_cells]
    return sorted(options, key=lambda fs: (glyphs.FONTS[fs[0]].height * fs[1], fs[0]))


def reach_words(cells: Iterable[Cell]) -> str:
    """'row 7', 'column 0', 'cells [1, 4] and [2, 4]': the cells as a person names them."""
    cells = sorted(set(cells), key=lambda c: (c[1], c[0]))
    rows, cols = {r for _, r in cells}, {c for c, _ in cells}
    if len(rows) == 1 and len(cells) > 1:
        return f"row {next(iter(rows))}"
    if len(cols) == 1 and len(cells) > 1:
        return f"column {next(iter(cols))}"
    shown = [f"[{c}, {r}]" for c, r in cells[:4]]
    joined = shown[0] if len(shown) == 1 else ", ".join(shown[:-1]) + " and " + shown[-1]
    return f"cell{'s' if len(cells) > 1 else ''} {joined}{' and more' if len(cells) > 4 else ''}"


def agent_words(kinds: set[str], cells: Iterable[Cell]) -> str:
    """'an arm that reaches row 7', 'a person who can reach column 0', 'an agent that reaches ...'."""
    where = reach_words(cells)
    if kinds == {"human"}:
        return f"a person who can reach {where}"
    if kinds == {"manipulator"}:
        return f"an arm that reaches {where}"
    return f"an agent that reaches {where}"


def blocks_words(n: int, colour: str | None = None, where: str = "") -> str:
    """'3 more red blocks', '1 more block within the arm's reach'."""
    what = f"{colour} block" if colour else "block"
    return f"{n} more {what}{'s' if n != 1 else ''}{where}"


def _smallest_target(goal: GlyphGoal, world: World) -> Target | None:
    """The goal at the smallest size it allows, placed as it says, if it fits the grid at all."""
    smallest = goal.model_copy(update={"size": "smallest"}) if not goal.scale and not goal.height_cells else goal
    try:
        # The blocks may be what is lacking; they are counted apart (_grid_and_count), so the glyph
        # is placed as if there were enough: place_goal reads only how many blocks there are.
        roomy = world.model_copy(update={"blocks": world.blocks * 64})
        return place_goal(smallest, roomy)
    except InvalidMission:
        return None


def _grid_and_count(goal: GlyphGoal, world: World) -> list[Suggestion]:
    sizes = _sizes(goal)
    try:
        dims = {fs: glyphs.text_size(goal.text.upper(), *fs) for fs in sizes}
        counts = {fs: glyphs.block_count(goal.text.upper(), *fs) for fs in sizes}
    except glyphs.GlyphError:
        return []
    if not sizes:
        return []
    grid = world.grid
    out = []
    fitting = [fs for fs in sizes if dims[fs][0] <= grid.cols and dims[fs][1] <= grid.rows]
    if not fitting:
        least = min(sizes, key=lambda fs: dims[fs][0] * dims[fs][1])
        cols, rows = dims[least]
        out.append(Suggestion(kind="grid", change=f"a grid of at least {cols}x{rows} cells (this one is {grid.cols}x{grid.rows})"))
        fitting = [least]
    need = min(counts[fs] for fs in fitting)
    if need > len(world.blocks):
        out.append(
            Suggestion(
                kind="blocks",
                change=blocks_words(need - len(world.blocks))
                + f" (the smallest {glyph_text(goal.text)} needs {need}; the world has {len(world.blocks)})",
            )
        )
    return out


def glyph_text(text: str) -> str:
    """'L', 'word HI': how the additions name the glyph after 'the smallest'."""
    return text.upper() if len(text) == 1 else f"word {text.upper()}"


def _agents_lacking(spec: MissionSpec, world: World) -> list[Suggestion]:
    out = []
    for kind, n in sorted((spec.team or {}).items()):
        have = len(world.agents_of(kind))
        if n > have:
            one, many = _MORE[kind]
            out.append(
                Suggestion(kind="agent", change=f"{n - have} more {one if n - have == 1 else many} (the mission asks for {n}; the world has {have})")
            )
    wanted: set[AgentKind] = set()
    for rule in spec.rules:
        if ((isinstance(rule, AssignRule) and rule.mode == "only") or isinstance(rule, MostRule)) and rule.agent_kind:
            wanted.add(rule.agent_kind)
    for kind in sorted(wanted):
        if not world.agents_of(kind) and not any(s.kind == "agent" and _MORE[kind][0] in s.change for s in out):
            out.append(Suggestion(kind="agent", change=f"{_KIND[kind]} (the rules need one; the world has none)"))
    return out


def _colours(spec: MissionSpec, world: World, target: Target) -> list[Suggestion]:
    colour = colour_of_cells(spec, target)
    need: dict[str, int] = defaultdict(int)
    for c in colour.values():
        if c:
            need[c] += 1
    out = []
    for c, n in sorted(need.items()):
        have = sum(1 for b in world.blocks if b.color == c)
        if n > have:
            out.append(Suggestion(kind="blocks", change=blocks_words(n - have, c) + f" (the plan needs {n}; the world has {have})"))
    return out


def _reach(spec: MissionSpec, world: World, target: Target) -> list[Suggestion]:
    """Cells no agent the rules allow reaches, grouped by who is allowed; and blocks out of reach of
    the agents allowed to place every cell."""
    agents = list(world.agents)
    if not agents:
        return []
    _, allowed = allowed_agents(spec, target, agents, world)
    by_id: dict[str, Agent] = {a.id: a for a in agents}
    lacking: dict[frozenset[str], list[Cell]] = defaultdict(list)
    for cell in target.cells:
        point = world.grid.cell_center_m(cell)
        who = allowed.get(cell, set())
        if who and not any(by_id[a].reaches(point) for a in who):
            lacking[frozenset(who)].append(cell)
    out = [
        Suggestion(kind="agent", change=agent_words({by_id[a].kind for a in who}, cells))
        for who, cells in sorted(lacking.items(), key=lambda kv: sorted(kv[0]))
    ]
    placers = {frozenset(allowed.get(cell, set())) for cell in target.cells}
    if len(placers) == 1 and not lacking:
        (who,) = placers
        if who and who != {a.id for a in agents}:
            reachable = sum(1 for b in world.blocks if any(by_id[a].reaches(b.position_m) for a in who))
            short = len(target.cells) - reachable
            if short > 0 and reachable < len(world.blocks):
                kinds = {by_id[a].kind for a in who}
                whose = "the arm's" if kinds == {"manipulator"} else "the person's" if kinds == {"human"} else "their"
                out.append(Suggestion(kind="blocks", change=blocks_words(short, where=f" within {whose} reach")))
    return out


def additions(spec: MissionSpec, world: World) -> list[Suggestion]:
    """What the world would need for the mission as asked, most basic first: cells, blocks, agents."""
    goal = spec.goal
    if not isinstance(goal, GlyphGoal):
        return []
    out = _grid_and_count(goal, world) + _agents_lacking(spec, world)
    target = _smallest_target(goal, world)
    if target is not None:
        out += _colours(spec, world, target) + _reach(spec, world, target)
    return list({s.change: s for s in out}.values())  # one of each fact, in order
