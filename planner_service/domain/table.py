"""Where the blocks are: a snapshot of the table, and the geometry that reads it.

The planner's live table (execution/live_table.py) keeps the last pose of every block; a
`TableState` is what it hands to everyone who plans with it (grounding a new mission, a repair):
each block's position, the cell it rests on, the stock area it lies in. A table nobody has moved
anything on is `TableState.initial(world)`: every block at its stock position.

The rules, in one place so that the live table, grounding and the verification agree:
- a block *rests* when its centre is half its size above the table (within TABLE_TOLERANCE_M)
  and it stands upright (within UPRIGHT_TOLERANCE_DEG); only a resting block can be picked;
- it is *on a cell* when it rests within a quarter pitch of the cell's centre;
- it *lies in a stock* when its centre is within the stock area's rectangle (plus STOCK_MARGIN_M);
- a stock *slot* (where a block of the world starts) is *free* when no block's centre is within
  SLOT_CLEARANCE_M of it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from .world import Block, Cell, Point, World

__all__ = ["SLOT_CLEARANCE_M", "TABLE_TOLERANCE_M", "UPRIGHT_TOLERANCE_DEG", "BlockSpot", "TableState",
           "free_slots", "resting", "stock_of"]

UPRIGHT_TOLERANCE_DEG = 15.0
TABLE_TOLERANCE_M = 0.015  # a block resting on the table has its centre within this of half its size
SLOT_CLEARANCE_M = 0.03    # a stock slot is free when no block's centre is this close to it
STOCK_MARGIN_M = 0.02      # a block this far outside a stock area's rectangle still lies in it

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


def _tilt_deg(q: Quat) -> float:
    """Angle between the block's z axis and the world's, from a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    norm = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
    x, y = x / norm, y / norm
    zz = 1 - 2 * (x * x + y * y)
    return math.degrees(math.acos(max(-1.0, min(1.0, zz))))


def resting(block: Block, position_m: Vec3, quaternion_wxyz: Quat) -> bool:
    """Flat on the table: centre at half its size above it, upright within the tolerance."""
    return (abs(position_m[2] - block.size_m / 2) <= TABLE_TOLERANCE_M
            and _tilt_deg(quaternion_wxyz) <= UPRIGHT_TOLERANCE_DEG)


def stock_of(world: World, xy: Point) -> str | None:
    """The stock area a point lies in, if any."""
    for stock in world.stocks:
        (cx, cy), (w, d) = stock.center_m, stock.size_m
        if abs(xy[0] - cx) <= w / 2 + STOCK_MARGIN_M and abs(xy[1] - cy) <= d / 2 + STOCK_MARGIN_M:
            return stock.id
    return None


def free_slots(world: World, centres: Iterable[Point]) -> list[tuple[str, Point]]:
    """Stock slots (where the world's blocks start) with no block centre near them, in world order."""
    centres = list(centres)
    return [(b.stock, b.position_m) for b in world.blocks
            if all(math.dist(b.position_m, c) > SLOT_CLEARANCE_M for c in centres)]


@dataclass(frozen=True)
class BlockSpot:
    """Where one block is: its table position, the cell it rests on (None: on none), the stock area
    it lies in (None: loose, or on the grid), and whether it rests flat (only then can it be picked)."""

    xy: Point
    cell: Cell | None
    stock: str | None
    resting: bool


@dataclass(frozen=True)
class TableState:
    """Every block of a world, where the table has it; `version` counts the changes the live table saw."""

    spots: Mapping[str, BlockSpot]
    version: int = 0

    @classmethod
    def initial(cls, world: World) -> TableState:
        return cls({b.id: BlockSpot(b.position_m, None, b.stock, True) for b in world.blocks})

    @classmethod
    def from_poses(cls, world: World, poses: Mapping[str, tuple[Vec3, Quat]], version: int = 0) -> TableState:
        """The table from each block's last pose (position, quaternion); a block with none is where the
        world starts it."""
        spots = {}
        for b in world.blocks:
            if b.id not in poses:
                spots[b.id] = BlockSpot(b.position_m, None, b.stock, True)
                continue
            position, quaternion = poses[b.id]
            xy = (position[0], position[1])
            flat = resting(b, position, quaternion)
            cell = world.grid.cell_at(xy) if flat else None
            spots[b.id] = BlockSpot(xy, cell, None if cell is not None else stock_of(world, xy), flat)
        return cls(spots, version)

    def on_cells(self) -> dict[Cell, list[str]]:
        """The blocks resting on each cell that holds any."""
        out: dict[Cell, list[str]] = {}
        for block_id, spot in sorted(self.spots.items()):
            if spot.cell is not None:
                out.setdefault(spot.cell, []).append(block_id)
        return out

    def free(self) -> list[str]:
        """Blocks resting flat off the grid (in a stock, or loose): the ones a task can take now."""
        return [b for b, spot in sorted(self.spots.items()) if spot.resting and spot.cell is None]

    def free_slots(self, world: World, taken: Iterable[Point] = ()) -> list[tuple[str, Point]]:
        return free_slots(world, [s.xy for s in self.spots.values()] + list(taken))

    def is_initial(self, world: World) -> bool:
        """Is every block at its stock position, lying flat?"""
        return all(self.spots[b.id].resting and self.spots[b.id].cell is None
                   and math.dist(self.spots[b.id].xy, b.position_m) <= SLOT_CLEARANCE_M for b in world.blocks)
