"""Where a worker's world comes from: the planner's `world_layout` on the bus (or a file), and its
translation into the simulator's `SimWorld`."""

from __future__ import annotations

import time
from pathlib import Path

from pydantic import ValidationError

from sim.world import AgentSpec, BlockSpec, SimWorld, StockSpec

from .bus import Bus
from .errors import WorldUnavailableError
from .protocol import Keys, LayoutRequest, WorldLayout, encode, read

__all__ = ["fetch_world_layout", "load_world_layout", "sim_world"]


def sim_world(layout: WorldLayout) -> SimWorld:
    return SimWorld(
        cols=layout.cols,
        rows=layout.rows,
        cell_pitch_m=layout.cell_pitch_m,
        origin_m=tuple(layout.origin_m),
        blocks=tuple(BlockSpec(b.id, b.color, tuple(b.position_m), b.size_m, b.mass_kg) for b in layout.blocks),
        stocks=tuple(StockSpec(s.id, tuple(s.center_m), tuple(s.size_m)) for s in layout.stocks),
        agents=tuple(AgentSpec(a.id, a.kind, tuple(a.base_m), tuple(a.home_m), a.reach_m) for a in layout.agents),
    )


def fetch_world_layout(bus: Bus, timeout_s: float = 20.0, stop=None) -> WorldLayout:
    """Ask the planner for the world, retrying until it answers (it may still be starting)."""
    deadline = time.monotonic() + timeout_s
    while True:
        # Asked in version 3, a planner that speaks it answers with the live table too.
        for reply in bus.query(Keys.LAYOUT, encode(LayoutRequest()), timeout_s=1.0):
            try:
                return read(WorldLayout, reply)
            except ValidationError as exc:
                raise WorldUnavailableError(f"the planner's world layout is invalid: {exc.errors()[0]['msg']}") from None
        if time.monotonic() > deadline or (stop is not None and stop.is_set()):
            raise WorldUnavailableError(f"no world layout on {Keys.LAYOUT} within {timeout_s:g} s: is the planner running?")
        time.sleep(0.2)


def load_world_layout(path: str | Path) -> WorldLayout:
    try:
        return read(WorldLayout, Path(path).read_text())
    except OSError as exc:
        raise WorldUnavailableError(f"cannot read {path}: {exc.strerror or exc}") from None
    except ValidationError as exc:
        raise WorldUnavailableError(f"{path} is not a world layout: {exc.errors()[0]['msg']}") from None
