"""What the table means for a target: the cells it already fills, the blocks to take away first, and
the blocks a place task may take.

A mission is planned for the table as it is (domain/table.py's `TableState`), not for the world's
empty start:
- a target cell that holds a block of the right colour is *kept*: it needs no task;
- every other block resting on a cell (outside the target, a second one on a target cell, or one
  of the wrong colour) gets a *clear* task that takes it to a free stock slot, the slot nearest to
  it that an agent reaching the block reaches too (chosen here, so that the plan knows where the
  block will be); a wrong-coloured block's cell is placed only after its clear;
- place tasks draw from the blocks lying free (where they lie) and from the cleared ones (at their
  slot), each cleared block in a source of its own that is available only after its clear ends
  (cp_models' `Source.available_after`).
Grounding a new mission and repairing a running one use this same reading of the table.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from agents.task_ref import TaskRef
from planner_service.domain.table import TableState
from planner_service.domain.world import PICK_AND_PLACE, Agent, Block, Cell, Point, World

__all__ = ["LOOSE", "Clear", "TablePlan", "plan_table"]

LOOSE = "loose"  # the `stock` of a block lying free outside every stock area


def _row_major(cell: Cell) -> tuple[int, int]:
    return (cell[1], cell[0])


@dataclass(frozen=True)
class Clear:
    """A block on a cell it should not be on, and the stock slot it goes back to."""

    task_id: str
    block_id: str
    cell: Cell
    from_m: Point         # where the block is now
    stock_id: str
    destination_m: Point  # the free stock slot it goes to

    def to_json(self) -> dict:
        return {"task_id": self.task_id, "block_id": self.block_id, "cell": list(self.cell), "from_m": list(self.from_m),
                "stock_id": self.stock_id, "destination_m": list(self.destination_m)}

    @classmethod
    def from_json(cls, data: dict) -> Clear:
        return cls(data["task_id"], data["block_id"], tuple(data["cell"]), tuple(data["from_m"]), data["stock_id"],
                   tuple(data["destination_m"]))


@dataclass(frozen=True)
class TablePlan:
    kept: dict[Cell, str]        # target cell -> the block already on it
    clears: list[Clear]
    blocks: list[Block]          # what place tasks may take, each where it will be taken from
    after: dict[str, str]        # block id -> the clear task that must end before it is taken
    cells: list[Cell]            # the target cells still to fill, in the target's order
    before: dict[Cell, str] = field(default_factory=dict)  # cell -> the clear that must end before it is placed
    stuck: list[tuple[str, Cell]] = field(default_factory=list)  # (block, cell) nobody can take off

    @property
    def untouched(self) -> bool:
        return not self.kept and not self.clears and not self.stuck

    def describe(self, what: str = "the target") -> str:
        """'3 blocks already stand where the L needs them; 5 go back to a stock first', or ''."""
        parts = []
        if self.kept:
            n = len(self.kept)
            parts.append(f"{n} block{'s' if n > 1 else ''} already stand{'' if n > 1 else 's'} where {what} needs "
                         f"{'them' if n > 1 else 'it'}")
        if self.clears:
            n = len(self.clears)
            parts.append(f"{n} {'are' if n > 1 else 'is'} taken back to a stock first" if self.kept
                         else f"{n} block{'s' if n > 1 else ''} on the grid {'go' if n > 1 else 'goes'} back to a stock first")
        return "; ".join(parts)


def _liftable_by(agents: list[Agent], block: Block, xy: Point) -> list[Agent]:
    return [a for a in agents if PICK_AND_PLACE in a.skills and a.reaches(xy) and block.mass_kg <= a.payload_kg]


def plan_table(world: World, table: TableState, target: Iterable[Cell], colour: dict[Cell, str | None],
               agents: list[Agent], *, busy: Iterable[str] = (), clear_id: Callable[[str], str] | None = None,
               taken_slots: Iterable[Point] = ()) -> TablePlan:
    """The table read against `target`. `busy` are blocks someone is moving now (a repair's tasks
    under way): neither cleared nor taken. `clear_id` names the clear of a block (default its
    TaskRef); `taken_slots` are stock slots already promised to clears under way."""
    target = list(dict.fromkeys(target))
    busy = set(busy)
    blocks = {b.id: b for b in world.blocks}
    name = clear_id or (lambda block_id: TaskRef.clear(block_id).task_id)
    kept: dict[Cell, str] = {}
    strays: list[tuple[str, Cell]] = []
    for cell, on in sorted(table.on_cells().items(), key=lambda kv: _row_major(kv[0])):
        on = [b for b in on if b not in busy]
        fits = [b for b in on if colour.get(cell) is None or blocks[b].color == colour[cell]]
        if cell in colour and fits:
            kept[cell] = fits[0]
        strays += [(b, cell) for b in on if b != kept.get(cell)]
    slots = table.free_slots(world, taken_slots)
    clears, stuck, supply, after, before = [], [], [], {}, {}
    for block_id in table.free():
        if block_id not in busy:
            spot = table.spots[block_id]
            supply.append(blocks[block_id].model_copy(update={"position_m": spot.xy, "stock": spot.stock or LOOSE}))
    for block_id, cell in strays:
        block, xy = blocks[block_id], table.spots[block_id].xy
        able = _liftable_by(agents, block, xy)
        reachable = [(stock, slot) for stock, slot in slots if any(a.reaches(slot) for a in able)]
        if not reachable:
            stuck.append((block_id, cell))
            continue
        stock, slot = min(reachable, key=lambda s: (math.dist(s[1], xy), s[1]))
        slots.remove((stock, slot))
        clear = Clear(name(block_id), block_id, cell, xy, stock, slot)
        clears.append(clear)
        supply.append(block.model_copy(update={"position_m": slot, "stock": stock}))
        after[block_id] = clear.task_id
        if cell in colour:
            before[cell] = clear.task_id  # a wrong-coloured block: the cell is free only once it is gone
    cells = [c for c in target if c not in kept]
    return TablePlan(kept, clears, supply, after, cells, before, stuck)
