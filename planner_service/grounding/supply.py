"""Block supply: can every target cell still to fill get its own block, of the right colour, from
where the blocks are (table_plan.py: free ones where they lie, cleared ones at their slot), that an
agent allowed to place that cell can reach? A max flow from cells through interchangeable block
groups answers it; when the answer is no, the reason is said physically ("the arm reaches only the
15 blocks of its stock; the word HI needs 28"), not only by the rule that led there.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable

from ortools.graph.python import max_flow

from planner_service.domain.world import Agent, Block, Cell, World

__all__ = ["Supply", "shortfall"]

KIND_WORDS = {"human": ("person", "people"), "manipulator": ("arm", "arms")}

# Who may place a cell (rules and preferences), and who is physically able to (reach, skill).
Placers = Callable[[Cell], set[str]]


class Supply:
    """The blocks a mission may take, grouped by colour and by the agents that can fetch them."""

    def __init__(self, world: World, agents: list[Agent], blocks: list[Block]):
        self.world = world
        self.agents = {a.id: a for a in agents}
        groups: dict[tuple[str, frozenset[str]], list[Block]] = defaultdict(list)
        for b in blocks:
            fetch = frozenset(a.id for a in agents if a.reaches(b.position_m) and b.mass_kg <= a.payload_kg)
            if fetch:
                groups[(b.color, fetch)].append(b)
        self.groups = list(groups.items())

    def usable(self, placers: set[str], colour: str | None) -> list[Block]:
        return [b for (c, fetch), blocks in self.groups if fetch & placers and (colour is None or c == colour)
                for b in blocks]

    def enough(self, cells: list[Cell], placers: Placers, colour: dict[Cell, str | None]) -> bool:
        """Can every one of these cells get its own block?"""
        flow = max_flow.SimpleMaxFlow()
        cells = list(cells)
        sink = len(cells) + len(self.groups) + 1
        for i, cell in enumerate(cells, start=1):
            flow.add_arc_with_capacity(0, i, 1)
            who = placers(cell)
            for g, ((c, fetch), _) in enumerate(self.groups):
                if fetch & who and (colour[cell] is None or c == colour[cell]):
                    flow.add_arc_with_capacity(i, len(cells) + 1 + g, 1)
        for g, (_, blocks) in enumerate(self.groups):
            flow.add_arc_with_capacity(len(cells) + 1 + g, sink, len(blocks))
        return flow.solve(0, sink) == flow.OPTIMAL and flow.optimal_flow() == len(cells)


def shortfall(supply: Supply, cells: list[Cell], placers: Placers, colour: dict[Cell, str | None],
              what: str) -> str:
    """Why the blocks do not go round, in physical terms: who reaches how many, and how many are needed."""
    allowed: set[str] = set()
    for cell in cells:
        allowed |= placers(cell)
    colours = sorted({colour[c] for c in cells if colour.get(c)})
    needed = len(cells)
    agents = [supply.agents[a] for a in sorted(allowed) if a in supply.agents]
    if not agents:
        return f"no agent is allowed to place {what}"
    kinds = {a.kind for a in agents}
    if len(kinds) == 1:
        one, many = KIND_WORDS[next(iter(kinds))]
        who = f"the {one}" if len(agents) == 1 else f"the {len(agents)} {many}"
    else:
        who = "the agents allowed to place it"
    verb = "reaches" if len(agents) == 1 else "reach"
    parts = []
    for c in colours or [None]:
        usable = supply.usable(allowed, c)
        need = sum(1 for cell in cells if colour.get(cell) == c) if c else needed
        if len(usable) >= need:
            continue
        own = {f"stock_{a.id}" for a in agents}
        stock = " of its stock" if len(agents) == 1 and usable and all(b.stock in own for b in usable) else \
            (" of their stocks" if usable and all(b.stock in own for b in usable) else "")
        shade = f"{c} " if c else ""
        parts.append(f"{who} {verb} only {'the ' if stock else ''}{len(usable)} {shade}blocks{stock}; "
                     f"{what} needs {need}{' ' + shade.strip() if c else ''}")
    if not parts:
        # Enough blocks in total, but not for the cells each agent may place.
        return (f"{who} cannot fetch a block for every cell {'it' if len(agents) == 1 else 'they'} may place: "
                f"{what} needs {needed} blocks")
    return "; ".join(parts)
