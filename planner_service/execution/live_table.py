"""The one live model of the table in the planner: where every block is, as the block poses say.

It is fed only by `block_pose` messages (from the agents, a person's tablet or the table's sensing)
and starts from the world's stock positions. It outlives a mission: the dispatcher, the repairs,
the verification, the next mission's grounding, `GET /v1/world` and the world layout served to
the workers all read it, and none keeps its own copy. Whoever plans takes a `snapshot()` (a
`TableState`). Completion is judged from where the blocks really are, not from what the agents say
they did; the geometry is domain/table.py's.

It holds only poses the world can hold (domain/poses.py): `update` refuses any other, whoever
offers it, so that no path (the bus, a worker's progress report, the store) can put NaN or a block
a kilometre away on the table. The bus's poses are checked, logged and counted before they get here
(execution/pose_gate.py); this is the last line.

`version` counts the poses the table has taken (it starts where the caller says, so that a table
restored from storage goes on counting): a reader holding a copy tells fresh from stale by it.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from agents.protocol import BlockPose
from planner_service.domain import table as geometry
from planner_service.domain.poses import impossible
from planner_service.domain.table import TableState
from planner_service.domain.world import Block, Cell, Point, World

__all__ = ["LiveTable", "Verification", "cells_phrase"]


@dataclass(frozen=True)
class Verification:
    verified: bool
    target_cells: list[Cell]
    final_cells: list[Cell]
    missing: list[Cell]
    unexpected: list[Cell]
    stacked: list[Cell]
    message: str


def _row_major(cells) -> list[Cell]:
    return sorted(cells, key=lambda c: (c[1], c[0]))


def cells_phrase(cells, limit: int = 6) -> str:
    shown = ", ".join(f"[{c}, {r}]" for c, r in _row_major(cells)[:limit])
    return shown + (" ..." if len(cells) > limit else "")


class LiveTable:
    def __init__(self, world: World, poses: dict[str, BlockPose] | None = None, *, version: int = 0):
        self.world = world
        self.version = version
        self._blocks: dict[str, Block] = {b.id: b for b in world.blocks}
        self._lock = threading.RLock()
        self.poses: dict[str, BlockPose] = {}
        for b in world.blocks:  # every block where the world says it starts, until a pose says otherwise
            self.poses[b.id] = BlockPose(block_id=b.id, position_m=(b.position_m[0], b.position_m[1], b.size_m / 2),
                                         quaternion_wxyz=(1.0, 0.0, 0.0, 0.0), moved_by="world")
        self.poses.update({k: v for k, v in (poses or {}).items() if k == v.block_id and self.possible(v)})

    def copy(self) -> LiveTable:
        """A snapshot: the poses and the version they make, taken together."""
        with self._lock:
            copy = LiveTable(self.world, version=self.version)
            copy.poses = dict(self.poses)  # checked when they came in
            return copy

    def snapshot(self) -> TableState:
        """Where every block is now, as plain data, with the version it was taken at."""
        with self._lock:
            return TableState.from_poses(self.world, {b: (p.position_m, p.quaternion_wxyz) for b, p in self.poses.items()},
                                         self.version)

    def possible(self, pose: BlockPose) -> bool:
        """A pose of a block of this world that the world can hold (domain/poses.py)."""
        return impossible(self.world, pose.block_id, pose.position_m, pose.quaternion_wxyz, pose.sim_time_s) is None

    def update(self, pose: BlockPose) -> BlockPose | None:
        """Record a pose; the block's previous pose, or None (nothing recorded) for a block the world
        does not have or a pose it cannot hold."""
        with self._lock:
            if not self.possible(pose):
                return None
            previous = self.poses[pose.block_id]
            self.poses[pose.block_id] = pose
            self.version += 1
            return previous

    # --- where a block is ---------------------------------------------------------------------

    def xy(self, block_id: str) -> Point:
        x, y, _ = self.poses[block_id].position_m
        return (x, y)

    def resting(self, pose: BlockPose) -> bool:
        """Flat on the table: centre at half its size above it, upright within the tolerance."""
        block = self._blocks.get(pose.block_id) or Block(id=pose.block_id, stock="", position_m=(0.0, 0.0))
        return geometry.resting(block, pose.position_m, pose.quaternion_wxyz)

    def cell_of_pose(self, pose: BlockPose) -> Cell | None:
        """The cell a block rests on, upright and flat on the table, or None."""
        if not self.resting(pose):
            return None
        x, y, _ = pose.position_m
        return self.world.grid.cell_at((x, y))

    def cell_of(self, block_id: str) -> Cell | None:
        with self._lock:
            return self.cell_of_pose(self.poses[block_id])

    def occupied(self) -> dict[Cell, list[str]]:
        with self._lock:
            out: dict[Cell, list[str]] = {}
            for block_id, pose in self.poses.items():
                if (cell := self.cell_of_pose(pose)) is not None:
                    out.setdefault(cell, []).append(block_id)
            return out

    def free_blocks(self) -> list[str]:
        """Blocks lying flat on the table and on no cell: in a stock, or loose beside the grid."""
        with self._lock:
            return [b for b, pose in self.poses.items() if self.resting(pose) and self.cell_of_pose(pose) is None]

    def stock_of(self, block_id: str) -> str | None:
        """The stock area the block lies in, if any."""
        return geometry.stock_of(self.world, self.xy(block_id))

    def free_slots(self, taken: list[Point] = ()) -> list[tuple[str, Point]]:
        """Stock slots (where the world's blocks start) with no block on them and not in `taken`."""
        with self._lock:
            centres = [pose.position_m[:2] for pose in self.poses.values()] + list(taken)
        return geometry.free_slots(self.world, centres)

    # --- the verdict --------------------------------------------------------------------------

    def verify(self, target: list[Cell]) -> Verification:
        occupied = self.occupied()
        missing = _row_major(set(target) - set(occupied))
        unexpected = _row_major(set(occupied) - set(target))
        stacked = _row_major(c for c, blocks in occupied.items() if len(blocks) > 1)
        ok = not missing and not unexpected and not stacked
        if ok:
            message = f"verified: all {len(target)} target cells hold a block, and no other cell does"
        else:
            parts = []
            if missing:
                parts.append(f"{len(missing)} target cells are empty ({cells_phrase(missing)})")
            if unexpected:
                parts.append(f"{len(unexpected)} cells outside the target hold blocks ({cells_phrase(unexpected)})")
            if stacked:
                parts.append(f"cells with more than one block: {cells_phrase(stacked)}")
            message = "not verified: " + "; ".join(parts)
        return Verification(ok, list(target), _row_major(occupied), missing, unexpected, stacked, message)
