"""The result of one pick-and-place, shared by the arm and the hand controllers."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

__all__ = ["PHASES", "Failure", "PlaceResult", "place_result"]

# The therbligs of one task, in order; every task starts and ends at the agent's home pose.
PHASES = ("transport_empty", "grasp", "transport_loaded", "release", "return")


class Failure(StrEnum):
    """What kind of failure a pick-and-place met, for the caller to act on (the reason says it in words)."""

    OUT_OF_REACH = "out_of_reach"  # the block or the place is beyond the agent (reach, or no IK solution)
    GRASP_FAILED = "grasp_failed"  # the block slipped or fell out of the grasp
    NOT_FOUND = "not_found"        # no such block, or it is not lying flat to be picked
    BLOCKED = "blocked"            # the place is taken by another block, or off the grid
    MISPLACED = "misplaced"        # the block came to rest elsewhere than asked
    UNFIT = "unfit"                # this hand cannot hold such a block


@dataclass(frozen=True)
class PlaceResult:
    """What happened. `ok` is True only when the block ended on `cell` as asked: flat, within the
    tolerance of the cell's centre. `reason` says what went wrong in words (or what was done).
    `position`/`quaternion` are the block's final pose (wxyz); `cell` is the cell it rests on, if any;
    `phases_s` holds the sim time each executed phase took; `duration_s` their sum; `failure` what
    kind of failure it was, when it was one."""

    ok: bool
    reason: str
    duration_s: float
    block_id: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    cell: tuple[int, int] | None
    phases_s: dict[str, float] = field(default_factory=dict)
    failure: Failure | None = None


def place_result(sim, ok: bool, reason: str, block_id: str, phases: dict[str, float], cell=None,
                 failure: Failure | None = None) -> PlaceResult:
    """The result of a pick-and-place with the block's pose as the simulation has it now. A failed
    one without a kind of its own ended somewhere else than asked."""
    if block_id in sim.block_ids:
        pos, quat = sim.block_pose(block_id)
    else:
        pos, quat = (math.nan,) * 3, (math.nan,) * 4
    phases = {k: round(v, 6) for k, v in phases.items()}
    if not ok and failure is None:
        failure = Failure.MISPLACED
    return PlaceResult(ok, reason, round(sum(phases.values()), 6), block_id, pos, quat, cell, phases,
                       None if ok else failure)
