"""Which block poses the world can hold: the physics and the world's extent, checked before the
planner believes a pose, stores it or plans with it.

A pose on the bus is a claim by whoever published it (docs/protocol.md, "A pose is a claim"). One
that no table can hold would poison every plan made from it: NaN or 1e308 in a position becomes a
distance, a duration, an integer millisecond, and fails there. So a pose is possible when:

- every number in it is finite (position, quaternion, sim time);
- its quaternion is a unit quaternion, within QUATERNION_NORM_TOLERANCE;
- its block lies on or above the table: the centre no lower than half the block's size, less
  TABLE_TOLERANCE_M (a block cannot sink into the top), and no higher above it than the longest
  reach of the world's agents (nobody here lifts a block higher than an arm's length);
- its centre is on the table top (`table_top_m`: the grid, the stocks, the blocks' starting slots
  and the arms' bases, plus TABLE_MARGIN_M, the same extent the simulation builds);
- its centre is within the reach of at least one agent of the world, plus REACH_MARGIN_M (a block
  let go at the edge of an arm's reach can tip or slide that far): a block can only be where
  someone put it or dropped it.

`impossible(...)` names the first rule a pose breaks, in words that carry no ids or numbers, so
that a receiver counts refusals by reason; None for a pose the world can hold. Pure: no logging,
no bus, no store.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .table import TABLE_TOLERANCE_M
from .world import Block, World

__all__ = ["QUATERNION_NORM_TOLERANCE", "REACH_MARGIN_M", "TABLE_MARGIN_M", "impossible", "table_top_m"]

QUATERNION_NORM_TOLERANCE = 0.01  # |q| within 1 % of 1: any serialiser's rounding, not a made-up rotation
TABLE_MARGIN_M = 0.06             # the table top extends this far beyond what stands on it (as sim/scene.py builds it)
ARM_BASE_HALF_M = 0.1             # an arm's base plate, which the table top carries (as sim/scene.py builds it)
REACH_MARGIN_M = 0.05             # a block dropped at the edge of a reach may come to rest this far beyond it


def table_top_m(world: World) -> tuple[float, float, float, float]:
    """x_min, x_max, y_min, y_max of the table top: the grid, the stocks, the blocks' starting slots
    and the arms' bases, plus the margin. The simulation's table (sim/scene.py) has this extent;
    a test holds the two equal."""
    ox, oy = world.grid.origin_m
    width, depth = world.grid.size_m
    xs, ys = [ox - width / 2, ox + width / 2], [oy - depth / 2, oy + depth / 2]
    for stock in world.stocks:
        xs += [stock.center_m[0] - stock.size_m[0] / 2, stock.center_m[0] + stock.size_m[0] / 2]
        ys += [stock.center_m[1] - stock.size_m[1] / 2, stock.center_m[1] + stock.size_m[1] / 2]
    for block in world.blocks:
        xs += [block.position_m[0] - block.size_m, block.position_m[0] + block.size_m]
        ys += [block.position_m[1] - block.size_m, block.position_m[1] + block.size_m]
    for agent in world.agents:
        if agent.kind == "manipulator":
            xs += [agent.base_m[0] - ARM_BASE_HALF_M, agent.base_m[0] + ARM_BASE_HALF_M]
            ys += [agent.base_m[1] - ARM_BASE_HALF_M, agent.base_m[1] + ARM_BASE_HALF_M]
    return min(xs) - TABLE_MARGIN_M, max(xs) + TABLE_MARGIN_M, min(ys) - TABLE_MARGIN_M, max(ys) + TABLE_MARGIN_M


def impossible(world: World, block_id: str, position_m: Sequence[float], quaternion_wxyz: Sequence[float],
               sim_time_s: float = 0.0) -> str | None:
    """Why no table of this world can hold this pose of this block, or None when one can."""
    block: Block | None = next((b for b in world.blocks if b.id == block_id), None)
    if block is None:
        return "a block the world does not have"
    if len(position_m) != 3 or len(quaternion_wxyz) != 4:
        return "a position that is not x, y, z or a quaternion that is not w, x, y, z"
    if not all(math.isfinite(v) for v in (*position_m, *quaternion_wxyz, sim_time_s)):
        return "a number that is not finite (NaN or infinity)"
    if abs(math.sqrt(sum(v * v for v in quaternion_wxyz)) - 1.0) > QUATERNION_NORM_TOLERANCE:
        return "a quaternion that is not a unit quaternion"
    x, y, z = position_m
    if z < block.size_m / 2 - TABLE_TOLERANCE_M:
        return "below the table top"
    highest = max((a.reach_m for a in world.agents), default=0.0)
    if z > block.size_m / 2 + highest:
        return "higher above the table than any agent reaches"
    x0, x1, y0, y1 = table_top_m(world)
    if not (x0 <= x <= x1 and y0 <= y <= y1):
        return "off the table top"
    if world.agents and not any(math.dist(a.base_m, (x, y)) <= a.reach_m + REACH_MARGIN_M for a in world.agents):
        return "out of every agent's reach"
    return None
