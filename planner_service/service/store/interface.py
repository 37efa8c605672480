"""The store interface: every operation the service, the CLI and the bench use, one Protocol that
both backends implement (sqlite.py, postgres.py, through sql.py), and that the contract tests
(tests/test_store_contract.py) run on each.

What the contract is, beyond the signatures:
- a task event is logged once (mission, kind, task, agent, event), whatever the bus delivers twice;
  every other event is a new entry; sequence numbers only grow, and `events(after=seq)` is what
  came after;
- a duration is kept once per (agent, mission, task);
- a preference is numbered once (its id only grows) and never deleted: withdrawing it stamps when,
  and only those not withdrawn are listed unless asked; a preference of scope mission is bound to a
  mission once (the first binding stays);
- missions are listed oldest first (`missions`) or newest first (`mission_page`), ties in the
  order they were added;
- `prune` keeps the newest and every queued or executing mission, and never the table;
- everything written is there after close and reopen, on this or another connection;
- one store may be used from many threads at once (the service's HTTP and mission threads share it).

More than one replica (issue 26) adds the dispatch lease, a second Protocol beside this one
(`LeaseStore`), so that code that only reads and writes missions keeps depending on `Store` alone.
The exclusive open (`exclusive=True`) is what a single service uses; the lease what replicas use
(`tessera serve --replica`). The lease's contract:
- at most one holder of a mission's lease at any moment of the database's clock: `take_lease`
  succeeds only on a lease that is free (never taken, let go, or expired), and each is one
  compare-and-set statement, so two replicas racing for it get one winner;
- the epoch grows by one at every take and is never handed out again (a lease let go keeps its
  row and its epoch): a message fenced with it is newer than every earlier holder's;
- `renew_lease` extends only the holder's own, unexpired lease, of that epoch; once it has
  expired, even if nobody took it yet, the holder has lost it (it must stop dispatching at once,
  and take it again, under a new epoch, to go on);
- the times are the database's clock (PostgreSQL: the server's; SQLite: this machine's), never a
  replica's own.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from planner_service.domain.status import MissionStatus
from planner_service.store_location import StoreLocation

from .rows import DurationRow, Lease, MissionRow, PreferenceRow, TablePose

__all__ = ["LeaseStore", "Store"]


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

    def conversation_agent(self, conversation_id: str) -> str | None:
        """The person this conversation speaks for ("I'm h1", or a chat request's agent_id); None: no one said."""

    def set_conversation_agent(self, conversation_id: str, agent_id: str) -> None: ...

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

    # --- people's preferences
    def add_preference(
        self,
        agent_id: str,
        kind: str,
        words: str,
        scope: str,
        *,
        rule: dict[str, Any] | None = None,
        effort: float | None = None,
        mission_id: str | None = None,
        conversation_id: str | None = None,
    ) -> PreferenceRow:
        """Keep a preference a person said; the row as stored, with its new number."""

    def preferences(self, agent_id: str | None = None, *, withdrawn: bool = False) -> list[PreferenceRow]:
        """The preferences said, oldest first; of one person or everyone; those withdrawn too if asked."""

    def withdraw_preferences(self, ids: list[int]) -> int:
        """Withdraw these preferences (those still holding): how many were."""

    def bind_preferences(self, ids: list[int], mission_id: str) -> None:
        """Preferences of scope mission said for the next mission: this is it (those not bound yet)."""


@runtime_checkable
class LeaseStore(Protocol):
    """Which replica dispatches a mission (the contract is in this module's docstring)."""

    def take_lease(self, mission_id: str, holder: str, ttl_s: float) -> Lease | None:
        """The mission's lease for `holder`, for `ttl_s`, under a new epoch; None if another holds it."""

    def renew_lease(self, lease: Lease, ttl_s: float) -> Lease | None:
        """`lease` extended by `ttl_s` from now; None if it is not held any more (expired, or taken)."""

    def release_lease(self, lease: Lease) -> bool:
        """Let go of `lease` (its mission ended, or the service stops): another may take it at once."""

    def lease(self, mission_id: str) -> Lease | None:
        """The mission's lease as it stands (None: never taken)."""

    def clock(self) -> float:
        """The database's clock, in seconds (what `Lease.expires` is compared with)."""
