"""The world as the protocol's WorldLayout: what the planner serves to the agents on the bus, on
the queryable tessera/world/layout. Asked in version 3 (a `layout_request`), the answer carries
the live table too (`table`: every block's last pose), so that a worker that joins late starts from
where the blocks are; an empty query gets the version 2 layout, stock positions only."""

from __future__ import annotations

from collections.abc import Callable

from pydantic import ValidationError

from agents.protocol import (
    SUPPORTED_VERSIONS,
    LayoutAgent,
    LayoutBlock,
    LayoutRequest,
    LayoutStock,
    WorldLayout,
    common_version,
    encode,
    read,
)
from planner_service.domain.world import World

__all__ = ["layout_server", "world_layout"]


def world_layout(world: World, table=None) -> WorldLayout:
    """The world's layout; with a LiveTable, where its blocks are now too."""
    g = world.grid
    return WorldLayout(
        cols=g.cols, rows=g.rows, cell_pitch_m=g.cell_pitch_m, origin_m=g.origin_m,
        blocks=[LayoutBlock(id=b.id, color=b.color, position_m=b.position_m, size_m=b.size_m, mass_kg=b.mass_kg)
                for b in world.blocks],
        stocks=[LayoutStock(id=s.id, center_m=s.center_m, size_m=s.size_m) for s in world.stocks],
        agents=[
            LayoutAgent(
                id=a.id, kind=a.kind, base_m=a.base_m, home_m=a.home_m, reach_m=a.reach_m, payload_kg=a.payload_kg,
                model=(a.kinematics or a.timing).model_dump(mode="json") if (a.kinematics or a.timing) else {},
            )
            for a in world.agents
        ],
        protocol_versions=list(SUPPORTED_VERSIONS),
        table=[] if table is None else [table.poses[b.id] for b in world.blocks if table.poses[b.id].moved_by != "world"],
    )


def layout_server(world: World, table) -> Callable[[bytes], bytes]:
    """The queryable's handler: the layout in the version the asker speaks, with the live table."""
    def answer(payload: bytes) -> bytes:
        version = "2"
        if payload:
            try:
                version = common_version(read(LayoutRequest, payload).protocol_versions)
            except (ValidationError, ValueError):
                version = "2"
        return encode(world_layout(world, table), version)
    return answer
