"""The store's operations, written once, in the SQL that SQLite and PostgreSQL both speak.

`SqlStore` holds every operation of the Store interface (interface.py) as one SQL text each, with
`?` for its parameters; a backend gives it five primitives (run a statement for its rows, its first
row, its row count; run one for many parameter rows; a transaction) and the few statements that
differ (what an insert's new sequence number is, and the sequences `tessera db copy` carries over).
So the two backends cannot drift apart in what an operation means, and the contract tests
(tests/test_store_contract.py) check that each backend's primitives do what they say.

The portable subset: `INSERT ... ON CONFLICT DO NOTHING` (for SQLite's INSERT OR IGNORE) and
`ON CONFLICT (key) DO UPDATE SET col = excluded.col` (for INSERT OR REPLACE), both SQLite 3.24 on;
named columns only (SQLite's rows and psycopg's dict rows are both read by name); and `rowid`, the
missions' insertion order (SQLite's implicit rowid; a column of that name in PostgreSQL).
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import AbstractContextManager
from typing import Any

from planner_service.domain.status import MissionStatus
from planner_service.store_location import StoreLocation

from .migrations import SEQUENCES, TABLES
from .rows import DurationRow, Lease, MissionRow, PreferenceRow, TablePose

__all__ = ["SqlStore", "clock_s"]

Row = Mapping[str, Any]

# The wall clock of every row's created/updated (seconds); the contract tests set it to make ties.
_now = time.time
# Rows read per round trip when a whole table is read out (tessera db copy).
COPY_BATCH_ROWS = 2000


def clock_s() -> float:
    """SQLite's `tessera_now()` (sqlite.py registers it): this process's clock, read through `_now`
    so that a test that sets the clock sets the leases' too."""
    return _now()


class SqlStore:
    """The operations; a backend subclasses it with the primitives below."""

    location: StoreLocation
    fresh: bool
    # The database's clock in seconds, in SQL: every lease compares and sets against one clock, the
    # server's (PostgreSQL), not each replica's; SQLite's is this process's (one machine).
    _NOW_SQL = "tessera_now()"

    def __init__(self, location: StoreLocation) -> None:
        self.location = location
        self.fresh = False
        # One connection, used from the service's many threads: one statement (or transaction) at a time.
        self._lock = threading.RLock()

    # --- what a backend provides -------------------------------------------------------------

    def _rows(self, sql: str, args: Sequence[Any] = ()) -> list[Row]:
        raise NotImplementedError

    def _run(self, sql: str, args: Sequence[Any] = ()) -> int:
        """Run a statement; how many rows it changed."""
        raise NotImplementedError

    def _many(self, sql: str, rows: Iterable[Sequence[Any]]) -> None:
        raise NotImplementedError

    def _insert_seq(self, sql: str, args: Sequence[Any]) -> int | None:
        """Run an INSERT ... ON CONFLICT DO NOTHING into a table keyed by `seq`: the new row's seq,
        or None when nothing was inserted."""
        raise NotImplementedError

    def _transaction(self) -> AbstractContextManager[None]:
        """The statements inside, all or none (and no other thread's in between)."""
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def _one(self, sql: str, args: Sequence[Any] = ()) -> Row | None:
        rows = self._rows(sql, args)
        return rows[0] if rows else None

    # --- conversations ------------------------------------------------------------------------

    def ensure_conversation(self, conversation_id: str, owner: str | None = None) -> None:
        self._run("INSERT INTO conversations(id, created, owner) VALUES (?, ?, ?) ON CONFLICT DO NOTHING", (conversation_id, _now(), owner))

    def conversation_exists(self, conversation_id: str) -> bool:
        return self._one("SELECT 1 AS one FROM conversations WHERE id = ?", (conversation_id,)) is not None

    def conversation_owners(self, conversation_ids: list[str]) -> dict[str, str | None]:
        if not conversation_ids:  # `IN ()` is not SQL PostgreSQL takes
            return {}
        marks = ",".join("?" * len(conversation_ids))
        rows = self._rows(f"SELECT id, owner FROM conversations WHERE id IN ({marks})", tuple(conversation_ids))
        return {row["id"]: row["owner"] for row in rows}

    def add_message(self, conversation_id: str, role: str, content: str, mission_id: str | None = None) -> None:
        self._run(
            "INSERT INTO messages(conversation_id, role, content, mission_id, created) VALUES (?, ?, ?, ?, ?)",
            (conversation_id, role, content, mission_id, _now()),
        )

    def messages(self, conversation_id: str) -> list[dict[str, Any]]:
        rows = self._rows("SELECT role, content, mission_id FROM messages WHERE conversation_id = ? ORDER BY seq", (conversation_id,))
        return [dict(r) for r in rows]

    def current_mission(self, conversation_id: str) -> str | None:
        row = self._one("SELECT current_mission FROM conversations WHERE id = ?", (conversation_id,))
        return row["current_mission"] if row else None

    def set_current_mission(self, conversation_id: str, mission_id: str) -> None:
        self._run("UPDATE conversations SET current_mission = ? WHERE id = ?", (mission_id, conversation_id))

    def pending(self, conversation_id: str) -> dict[str, Any] | None:
        row = self._one("SELECT pending FROM conversations WHERE id = ?", (conversation_id,))
        return json.loads(row["pending"]) if row and row["pending"] else None

    def set_pending(self, conversation_id: str, pending: dict[str, Any] | None) -> None:
        text = json.dumps(pending) if pending is not None else None
        self._run("UPDATE conversations SET pending = ? WHERE id = ?", (text, conversation_id))

    def conversation_agent(self, conversation_id: str) -> str | None:
        row = self._one("SELECT agent_id FROM conversations WHERE id = ?", (conversation_id,))
        return row["agent_id"] if row else None

    def set_conversation_agent(self, conversation_id: str, agent_id: str) -> None:
        self._run("UPDATE conversations SET agent_id = ? WHERE id = ?", (agent_id, conversation_id))

    # --- missions -------------------------------------------------------------------------------

    def add_mission(
        self,
        mission_id: str,
        conversation_id: str | None,
        text: str,
        status: MissionStatus,
        spec: dict[str, Any] | None,
        plan: dict[str, Any] | None,
        message: str = "",
    ) -> None:
        now = _now()
        self._run(
            "INSERT INTO missions(id, conversation_id, text, status, message, spec, plan, created, updated) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                mission_id,
                conversation_id,
                text,
                MissionStatus(status).value,
                message,
                json.dumps(spec) if spec else None,
                json.dumps(plan) if plan else None,
                now,
                now,
            ),
        )

    def update_plan(self, mission_id: str, text: str, spec: dict[str, Any], plan: dict[str, Any]) -> None:
        self._run(
            "UPDATE missions SET text = ?, spec = ?, plan = ?, updated = ? WHERE id = ?",
            (text, json.dumps(spec), json.dumps(plan), _now(), mission_id),
        )

    def set_status(self, mission_id: str, status: MissionStatus, message: str = "") -> None:
        self._run("UPDATE missions SET status = ?, message = ?, updated = ? WHERE id = ?", (MissionStatus(status).value, message, _now(), mission_id))

    def mission(self, mission_id: str) -> MissionRow | None:
        row = self._one(f"SELECT {_MISSION} FROM missions WHERE id = ?", (mission_id,))
        return _mission(row) if row else None

    def missions(self, status: MissionStatus | None = None) -> list[MissionRow]:
        if status is None:
            rows = self._rows(f"SELECT {_MISSION} FROM missions ORDER BY created, rowid")
        else:
            rows = self._rows(f"SELECT {_MISSION} FROM missions WHERE status = ? ORDER BY created, rowid", (MissionStatus(status).value,))
        return [_mission(r) for r in rows]

    def mission_page(self, limit: int, offset: int = 0) -> tuple[list[MissionRow], int]:
        with self._transaction():  # the page and the count of one state of the store
            rows = self._rows(f"SELECT {_MISSION} FROM missions ORDER BY created DESC, rowid DESC LIMIT ? OFFSET ?", (limit, offset))
            total = self._rows("SELECT COUNT(*) AS n FROM missions")[0]["n"]
        return [_mission(r) for r in rows], total

    def prune(self, keep: int) -> int:
        with self._transaction():
            old = [
                r["id"]
                for r in self._rows(
                    "SELECT id FROM missions WHERE status NOT IN (?, ?) AND id NOT IN "
                    "(SELECT id FROM missions ORDER BY created DESC, rowid DESC LIMIT ?)",
                    (MissionStatus.QUEUED.value, MissionStatus.EXECUTING.value, keep),
                )
            ]
            self._many("DELETE FROM events WHERE mission_id = ?", [(m,) for m in old])
            self._many("DELETE FROM missions WHERE id = ?", [(m,) for m in old])
        return len(old)

    # --- the event log --------------------------------------------------------------------------

    def append_event(
        self, mission_id: str, kind: str, payload: dict[str, Any], *, task_id: str = "", agent_id: str = "", event: str = ""
    ) -> int | None:
        return self._insert_seq(
            "INSERT INTO events(mission_id, kind, task_id, agent_id, event, payload, created) VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT DO NOTHING",
            (mission_id, kind, task_id, agent_id, event, json.dumps(payload), _now()),
        )

    def events(self, mission_id: str, after: int = 0) -> list[dict[str, Any]]:
        rows = self._rows("SELECT seq, kind, payload FROM events WHERE mission_id = ? AND seq > ? ORDER BY seq", (mission_id, after))
        return [{"seq": r["seq"], "kind": r["kind"], **json.loads(r["payload"])} for r in rows]

    # --- the table ------------------------------------------------------------------------------

    def set_table_pose(self, pose: dict[str, Any], *, mission_id: str | None, version: int) -> None:
        """A block's new pose (a BlockPose's JSON), accepted at table version `version`, under
        `mission_id` (None: no mission was executing)."""
        self._run(
            "INSERT INTO table_poses(block_id, pose, moved_by, mission_id, version, updated) VALUES (?, ?, ?, ?, ?, ?) "
            "ON CONFLICT (block_id) DO UPDATE SET pose = excluded.pose, moved_by = excluded.moved_by, "
            "mission_id = excluded.mission_id, version = excluded.version, updated = excluded.updated",
            (pose["block_id"], json.dumps(pose), pose.get("moved_by"), mission_id, version, _now()),
        )

    def delete_table_poses(self, block_ids: list[str]) -> None:
        """Forget these blocks' poses (ones the world cannot hold): each is then where the world starts it."""
        with self._transaction():
            self._many("DELETE FROM table_poses WHERE block_id = ?", [(b,) for b in block_ids])

    def table_poses(self, mission_id: str | None = None) -> dict[str, TablePose]:
        """Every block's last pose, by block id; with `mission_id`, only those that mission moved last."""
        if mission_id is None:
            rows = self._rows(f"SELECT {_POSE} FROM table_poses ORDER BY block_id")
        else:
            rows = self._rows(f"SELECT {_POSE} FROM table_poses WHERE mission_id = ? ORDER BY block_id", (mission_id,))
        return {
            r["block_id"]: TablePose(r["block_id"], json.loads(r["pose"]), r["moved_by"], r["mission_id"], r["version"], r["updated"]) for r in rows
        }

    # --- people's durations ---------------------------------------------------------------------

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
        return bool(
            self._run(
                "INSERT INTO duration_observations(agent_id, mission_id, task_id, took_s, mean_s, start_s, end_s, created) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT DO NOTHING",
                (agent_id, mission_id, task_id, took_s, mean_s, start_s, end_s, _now()),
            )
        )

    def durations(self, agent_id: str | None = None) -> list[DurationRow]:
        if agent_id is None:
            rows = self._rows(f"SELECT {_DURATION} FROM duration_observations ORDER BY seq")
        else:
            rows = self._rows(f"SELECT {_DURATION} FROM duration_observations WHERE agent_id = ? ORDER BY seq", (agent_id,))
        return [
            DurationRow(r["agent_id"], r["mission_id"], r["task_id"], r["took_s"], r["mean_s"], r["start_s"], r["end_s"], r["created"]) for r in rows
        ]

    def reset_durations(self, agent_id: str) -> int:
        return self._run("DELETE FROM duration_observations WHERE agent_id = ?", (agent_id,))

    # --- people's preferences -------------------------------------------------------------------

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
        seq = self._insert_seq(
            "INSERT INTO preferences(agent_id, kind, rule, effort, words, scope, mission_id, conversation_id, created) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (agent_id, kind, json.dumps(rule) if rule is not None else None, effort, words, scope, mission_id, conversation_id, _now()),
        )
        row = self._one(f"SELECT {_PREFERENCE} FROM preferences WHERE seq = ?", (seq,))
        assert row is not None, "a preference just inserted"
        return _preference(row)

    def preferences(self, agent_id: str | None = None, *, withdrawn: bool = False) -> list[PreferenceRow]:
        where, args = [], []
        if agent_id is not None:
            where.append("agent_id = ?")
            args.append(agent_id)
        if not withdrawn:
            where.append("withdrawn IS NULL")
        sql = f"SELECT {_PREFERENCE} FROM preferences" + (" WHERE " + " AND ".join(where) if where else "") + " ORDER BY seq"
        return [_preference(r) for r in self._rows(sql, tuple(args))]

    def withdraw_preferences(self, ids: list[int]) -> int:
        if not ids:  # `IN ()` is not SQL PostgreSQL takes
            return 0
        marks = ",".join("?" * len(ids))
        return self._run(f"UPDATE preferences SET withdrawn = ? WHERE withdrawn IS NULL AND seq IN ({marks})", (_now(), *ids))

    def bind_preferences(self, ids: list[int], mission_id: str) -> None:
        if ids:
            marks = ",".join("?" * len(ids))
            self._run(f"UPDATE preferences SET mission_id = ? WHERE mission_id IS NULL AND seq IN ({marks})", (mission_id, *ids))

    # --- the dispatch leases (interface.py, LeaseStore) -----------------------------------------

    def take_lease(self, mission_id: str, holder: str, ttl_s: float) -> Lease | None:
        now = self._NOW_SQL
        row = self._one(
            f"INSERT INTO leases(mission_id, holder, epoch, expires) VALUES (?, ?, 1, {now} + ?) "
            "ON CONFLICT (mission_id) DO UPDATE SET holder = excluded.holder, epoch = leases.epoch + 1, "
            f"expires = excluded.expires WHERE leases.expires < {now} RETURNING mission_id, holder, epoch, expires",
            (mission_id, holder, ttl_s),
        )
        return _lease(row) if row else None

    def renew_lease(self, lease: Lease, ttl_s: float) -> Lease | None:
        now = self._NOW_SQL
        row = self._one(
            f"UPDATE leases SET expires = {now} + ? WHERE mission_id = ? AND holder = ? AND epoch = ? AND expires >= {now} "
            "RETURNING mission_id, holder, epoch, expires",
            (ttl_s, lease.mission_id, lease.holder, lease.epoch),
        )
        return _lease(row) if row else None

    def release_lease(self, lease: Lease) -> bool:
        return bool(
            self._run(
                "UPDATE leases SET holder = '', expires = 0 WHERE mission_id = ? AND holder = ? AND epoch = ?",
                (lease.mission_id, lease.holder, lease.epoch),
            )
        )

    def lease(self, mission_id: str) -> Lease | None:
        row = self._one("SELECT mission_id, holder, epoch, expires FROM leases WHERE mission_id = ?", (mission_id,))
        return _lease(row) if row else None

    def clock(self) -> float:
        row = self._one(f"SELECT {self._NOW_SQL} AS now")
        assert row is not None
        return float(row["now"])

    # --- whole tables, for `tessera db copy` (copy.py) -------------------------------------------

    def row_counts(self) -> dict[str, int]:
        with self._transaction():
            return {table: self._rows(f"SELECT COUNT(*) AS n FROM {table}")[0]["n"] for table in TABLES}

    def export_rows(self, table: str) -> Iterator[list[tuple[Any, ...]]]:
        """Every row of `table` (TABLES' columns, in their order), in batches, by its first column."""
        columns = TABLES[table]
        key, listed = columns[0], ", ".join(columns)
        rows = self._rows(f"SELECT {listed} FROM {table} ORDER BY {key} LIMIT ?", (COPY_BATCH_ROWS,))
        while rows:
            yield [tuple(r[c] for c in columns) for r in rows]
            if len(rows) < COPY_BATCH_ROWS:
                return
            rows = self._rows(f"SELECT {listed} FROM {table} WHERE {key} > ? ORDER BY {key} LIMIT ?", (rows[-1][key], COPY_BATCH_ROWS))

    def import_rows(self, table: str, rows: list[tuple[Any, ...]]) -> None:
        """Insert these rows as they are (keys and sequence numbers included); inside a transaction."""
        columns = TABLES[table]
        self._many(f"INSERT INTO {table}({', '.join(columns)}) VALUES ({', '.join('?' * len(columns))})", rows)

    def sequence(self, table: str) -> int:
        """The highest number `table`'s sequence (SEQUENCES) has handed out, used or since deleted."""
        raise NotImplementedError

    def advance_sequence(self, table: str, value: int) -> None:
        """The next number `table`'s sequence hands out is above `value` (and above every row's)."""
        raise NotImplementedError


assert set(SEQUENCES) <= set(TABLES)

_MISSION = "id, conversation_id, text, status, message, spec, plan, created, updated"
_POSE = "block_id, pose, moved_by, mission_id, version, updated"
_DURATION = "agent_id, mission_id, task_id, took_s, mean_s, start_s, end_s, created"
_PREFERENCE = "seq, agent_id, kind, rule, effort, words, scope, mission_id, conversation_id, created, withdrawn"


def _preference(r: Row) -> PreferenceRow:
    return PreferenceRow(
        r["seq"],
        r["agent_id"],
        r["kind"],
        json.loads(r["rule"]) if r["rule"] else None,
        r["effort"],
        r["words"],
        r["scope"],
        r["mission_id"],
        r["conversation_id"],
        r["created"],
        r["withdrawn"],
    )


def _lease(row: Row) -> Lease:
    return Lease(row["mission_id"], row["holder"], int(row["epoch"]), float(row["expires"]))


def _mission(row: Row) -> MissionRow:
    return MissionRow(
        id=row["id"],
        conversation_id=row["conversation_id"],
        text=row["text"],
        status=MissionStatus(row["status"]),
        message=row["message"],
        spec=json.loads(row["spec"]) if row["spec"] else None,
        plan=json.loads(row["plan"]) if row["plan"] else None,
        created=row["created"],
        updated=row["updated"],
    )
