"""What the store hands back: frozen rows, the same from every backend."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from planner_service.domain.status import MissionStatus

__all__ = ["DurationRow", "Lease", "MissionRow", "PreferenceRow", "TablePose"]


@dataclass(frozen=True)
class TablePose:
    """A block's last accepted pose (a BlockPose's JSON), who moved it, under which mission (None:
    outside any), and the table's version once it held."""

    block_id: str
    pose: dict[str, Any]
    moved_by: str | None
    mission_id: str | None
    version: int
    updated: float


@dataclass(frozen=True)
class MissionRow:
    id: str
    conversation_id: str | None
    text: str
    status: MissionStatus
    message: str
    spec: dict[str, Any] | None
    plan: dict[str, Any] | None
    created: float
    updated: float


@dataclass(frozen=True)
class DurationRow:
    """One task a person finished: how long it took, the world model's mean for it, and when it
    started and ended on its mission's plan clock (None: not known)."""

    agent_id: str
    mission_id: str
    task_id: str
    took_s: float
    mean_s: float
    start_s: float | None
    end_s: float | None
    created: float


@dataclass(frozen=True)
class PreferenceRow:
    """A preference a person said (domain/preferences.py reads it): its number (`id`, the table's
    sequence), its rule or effort weight as stored, its scope and the mission it holds for (None: the
    next one planned, or any), and when it was withdrawn (None: it holds)."""

    id: int
    agent_id: str
    kind: str
    rule: dict[str, Any] | None
    effort: float | None
    words: str
    scope: str
    mission_id: str | None
    conversation_id: str | None
    created: float
    withdrawn: float | None


@dataclass(frozen=True)
class Lease:
    """Who dispatches a mission (interface.py, `LeaseStore`): the replica `holder` ('' once let go),
    under `epoch` (grows by one at every take, never reused: what the agents fence on), until
    `expires` (seconds of the database's clock; the holder renews it long before)."""

    mission_id: str
    holder: str
    epoch: int
    expires: float
