"""The live table as clients see it: every block where the planner's one model of the table
(`LiveTable`) puts it, with the cell and the stock as the planner judges them, and the version.

`GET /v1/world` answers with it (`table`), and the world's event stream sends it on connect and
then one block at a time. Always built from a snapshot (`LiveTable.copy()`), so that the version
and the poses go together.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from planner_service.domain.world import Block
from planner_service.execution.live_table import LiveTable

__all__ = ["BlockMoved", "TableBlock", "TableView", "block_view", "table_view"]


class _View(BaseModel):
    model_config = ConfigDict(extra="forbid")


class TableBlock(_View):
    id: str
    color: str
    position_m: tuple[float, float, float] = Field(description="the block's centre on the table")
    quaternion_wxyz: tuple[float, float, float, float]
    moved_by: str = Field(description="who moved it last: an agent id, 'observer' (the table's sensing), "
                                      "or 'world' for a block still where the world starts it")
    cell: tuple[int, int] | None = Field(description="[col, row] of the cell it rests on, upright and flat; else null")
    stock: str | None = Field(description="the stock area it lies in; else null")


class TableView(_View):
    version: int = Field(ge=0, description="grows with every pose the table takes; a larger one is fresher")
    blocks: list[TableBlock]


class BlockMoved(_View):
    """One block's new pose, and the table's version once it holds."""

    version: int = Field(ge=0)
    block: TableBlock


def block_view(table: LiveTable, block_id: str) -> TableBlock | None:
    """One block of the snapshot `table` (None for a block the world does not have)."""
    block = next((b for b in table.world.blocks if b.id == block_id), None)
    return _view(table, block) if block is not None else None


def table_view(table: LiveTable) -> TableView:
    """Every block of the snapshot `table`, in the world's order."""
    return TableView(version=table.version, blocks=[_view(table, b) for b in table.world.blocks])


def _view(table: LiveTable, block: Block) -> TableBlock:
    """Every number finite: the live table takes no other pose (domain/poses.py)."""
    pose = table.poses[block.id]
    return TableBlock(id=block.id, color=block.color, position_m=pose.position_m, quaternion_wxyz=pose.quaternion_wxyz,
                      moved_by=pose.moved_by, cell=table.cell_of(block.id), stock=table.stock_of(block.id))
