"""The store interface: every operation the service, the CLI and the bench use, one Protocol that
both backends implement (sqlite.py, postgres.py, through sql.py), and that the contract tests
(tests/test_store_contract.py) run on each.

What the contract is, beyond the signatures:
- a task event is logged once (mission, kind, task, agent, event), whatever the bus delivers twice;
  every other event is a new entry; sequence numbers only grow, and `events(after=seq)` is what
  came after;
- a duration is kept once per (agent, mission, task);
- missions are listed oldest first (`missions`) or newest first (`mission_page`), ties in the
  order they were added;
- `prune` keeps the newest and every queued or executing mission, and never the table;
- everything written is there after close and reopen, on this or another connection;
- one store may be used from many threads at once (the service's HTTP and mission threads share it).

More than one replica (a later step: issue 26) adds a lease: a table `leases(mission_id, holder,
epoch, expires)` in a new schema version (migrations.py: one entry, in both dialects), and a second
Protocol beside this one (`take_lease`, `renew_lease`, `release_lease`, each compare-and-set in one
statement, the epoch only growing), so that code that only reads and writes missions keeps
depending on `Store` alone. The exclusive open (`exclusive=True`) is then what a single service
uses, and the lease what replicas use.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from planner_service.domain.status import MissionStatus
from planner_service.store_location import StoreLocation

from .rows import DurationRow, MissionRow, TablePose

__all__ = ["Store"]


@runtime_checkable
class Store(Protocol):
    location: StoreLocation
    # True when this open made the store (no schema before): nothing of a previous run to resume.
    fresh: bool

    def close(self) -> None: ...

    # --- conversations
    def ensure_conversation(self, conversation_id: str, owner: str | None = None) -> None:
        """The conversation, made now if new, owned by `owner` (its first caller) for good."""

    def conversation_exists(self, conversation_id: str) -> bool: ...

    def conversation_owners(self, conversation_ids: list[str]) -> dict[str, str | None]:
        """The owner of each of these conversations that exists (None: made before owners were kept)."""

    def add_message(self, conversation_id: str, role: str, content: str, mission_id: str | None = None) -> None: ...

    def messages(self, conversation_id: str) -> list[dict[str, Any]]: ...

    def current_mission(self, conversation_id: str) -> str | None: ...

    def set_current_mission(self, conversation_id: str, mission_id: str) -> None: ...

    def pending(self, conversation_id: str) -> dict[str, Any] | None:
        """What the conversation's last answer offered or asked, waiting on the next message (None: nothing)."""

    def set_pending(self, conversation_id: str, pending: dict[str, Any] | None) -> None:
        """Replace what the conversation waits on: every answer sets it, so only the last one's counts."""

    # --- missions
    def add_mission(
        self,
        mission_id: str,
        conversation_id: str | None,
        text: str,
        status: MissionStatus,
        spec: dict[str, Any] | None,
        plan: dict[str, Any] | None,
        message: str = "",
    ) -> None: ...

    def update_plan(self, mission_id: str, text: str, spec: dict[str, Any], plan: dict[str, Any]) -> None: ...

    def set_status(self, mission_id: str, status: MissionStatus, message: str = "") -> None: ...

    def mission(self, mission_id: str) -> MissionRow | None: ...

    def missions(self, status: MissionStatus | None = None) -> list[MissionRow]:
        """Every mission (or those in `status`), oldest first."""

    def mission_page(self, limit: int, offset: int = 0) -> tuple[list[MissionRow], int]:
        """One page of missions, newest first, and how many there are in all."""

    def prune(self, keep: int) -> int:
        """Keep the newest `keep` missions (and any queued or executing one), with their event log;
        the table stays. How many went."""

    # --- the event log
    def append_event(
        self, mission_id: str, kind: str, payload: dict[str, Any], *, task_id: str = "", agent_id: str = "", event: str = ""
    ) -> int | None:
        """The event's sequence number, or None if this task event was already logged."""

    def events(self, mission_id: str, after: int = 0) -> list[dict[str, Any]]: ...

    # --- the table
    def set_table_pose(self, pose: dict[str, Any], *, mission_id: str | None, version: int) -> None: ...

    def delete_table_poses(self, block_ids: list[str]) -> None: ...

    def table_poses(self, mission_id: str | None = None) -> dict[str, TablePose]: ...

    # --- people's durations
    def add_duration(
        self,
        agent_id: str,
        took_s: float,
        mean_s: float,
        *,
        mission_id: str = "",
        task_id: str = "",
        start_s: float | None = None,
        end_s: float | None = None,
    ) -> bool:
        """Keep one observed task duration; False if this (agent, mission, task) was already kept."""

    def durations(self, agent_id: str | None = None) -> list[DurationRow]: ...

    def reset_durations(self, agent_id: str) -> int: ...
