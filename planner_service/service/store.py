"""Persistence: one SQLite file in WAL mode.

Conversations and their messages, missions with their spec, plan and status, an append-only event
log (each task event stored exactly once, whatever the bus delivers twice), and the table: the last
accepted pose of every block, whatever mission (or none) moved it, kept as long as the table
stands, not as long as a mission; and every task a person finished, with how long it took and the
world model's mean for it (`duration_observations`), from which their learned duration model is
rebuilt (domain/duration_model.py), kept across missions until `tessera agents reset`; and the
preferences people said in the chat (`preferences`, domain/preferences.py), with their scope, kept
withdrawn too (with when). A restarted service reads everything back from here.

The schema has a version (`PRAGMA user_version`). Opening a database of an older version migrates
it in one transaction, so a crash half-way leaves it as it was; a database of a newer Tessera is
refused, not guessed at.

It fails safe, in one line that names the file, never with a traceback:
- a path that cannot be opened or created (a read-only mount, a directory, no permission):
  StoreError, with the operating system's reason;
- a damaged file: `PRAGMA quick_check` at every open, and StoreError with SQLite's first finding
  (a damaged database is never served, so nothing more is written to it);
- a full disk on a write: StoreFull (the HTTP service answers it with 507 and these words); the
  write is rolled back by SQLite, and nothing stored before is lost;
- `Store(path, exclusive=True)` (what `tessera serve` opens) takes an exclusive lock on a lock
  file beside the database (`<db>.lock`, with `flock`): a second service on the same file gets
  StoreLocked, naming the file and the pid that holds it (two Stores of one file in one process
  share the lock). The kernel lets go of the lock when its
  process ends, however it ends (kill -9 included), so a crash never leaves a stale lock. A lock
  file rather than SQLite's `locking_mode=EXCLUSIVE`: that would also lock out the readers that
  may share the file (`tessera plan --db`), and only from the first write on. flock holds on a
  local disk; over NFS it may not, and a database on NFS is not one SQLite supports anyway.
"""

from __future__ import annotations

import fcntl
import json
import os
import sqlite3
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planner_service.domain.status import MissionStatus
from planner_service.errors import TesseraError

__all__ = ["SCHEMA_VERSION", "DurationRow", "MissionRow", "PreferenceRow", "Store", "StoreError", "StoreFull", "StoreLocked",
           "TablePose", "lock_path"]

# 0: no version (poses in block_poses, one set per mission); 1: the table outlives missions (table_poses);
# 2: conversations have an owner (the caller that started them; NULL: older, anyone with the id);
# 3: people's observed task durations (duration_observations), for their learned duration models;
# 4: people's preferences said in the chat (preferences), and the person a conversation speaks for.
SCHEMA_VERSION = 4

SCHEMA = """
CREATE TABLE IF NOT EXISTS conversations (
    id TEXT PRIMARY KEY,
    created REAL NOT NULL,
    current_mission TEXT,
    owner TEXT,
    agent_id TEXT
);
CREATE TABLE IF NOT EXISTS messages (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    conversation_id TEXT NOT NULL REFERENCES conversations(id),
    role TEXT NOT NULL,
    content TEXT NOT NULL,
    mission_id TEXT,
    created REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS missions (
    id TEXT PRIMARY KEY,
    conversation_id TEXT,
    text TEXT NOT NULL,
    status TEXT NOT NULL,
    message TEXT NOT NULL DEFAULT '',
    spec TEXT,
    plan TEXT,
    created REAL NOT NULL,
    updated REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS events (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    mission_id TEXT NOT NULL,
    kind TEXT NOT NULL,
    task_id TEXT NOT NULL DEFAULT '',
    agent_id TEXT NOT NULL DEFAULT '',
    event TEXT NOT NULL DEFAULT '',
    payload TEXT NOT NULL,
    created REAL NOT NULL
);
CREATE UNIQUE INDEX IF NOT EXISTS events_once ON events(mission_id, kind, task_id, agent_id, event)
    WHERE kind = 'task';
CREATE TABLE IF NOT EXISTS table_poses (
    block_id TEXT PRIMARY KEY,
    pose TEXT NOT NULL,
    moved_by TEXT,
    mission_id TEXT,
    version INTEGER NOT NULL DEFAULT 0,
    updated REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS duration_observations (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    agent_id TEXT NOT NULL,
    mission_id TEXT NOT NULL DEFAULT '',
    task_id TEXT NOT NULL DEFAULT '',
    took_s REAL NOT NULL,
    mean_s REAL NOT NULL,
    start_s REAL,
    end_s REAL,
    created REAL NOT NULL
);
CREATE UNIQUE INDEX IF NOT EXISTS duration_once ON duration_observations(agent_id, mission_id, task_id);
CREATE TABLE IF NOT EXISTS preferences (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    agent_id TEXT NOT NULL,
    kind TEXT NOT NULL,
    rule TEXT,
    effort REAL,
    words TEXT NOT NULL,
    scope TEXT NOT NULL,
    mission_id TEXT,
    conversation_id TEXT,
    created REAL NOT NULL,
    withdrawn REAL
);
CREATE INDEX IF NOT EXISTS preferences_of ON preferences(agent_id, withdrawn);
"""


class StoreError(TesseraError):
    """A database this Tessera cannot use: one that cannot be opened, not SQLite, damaged, or
    written by a newer version. The message is one line that names the file.

    StoreError
     +-- StoreLocked   another service holds the database's lock
     +-- StoreFull     a write found the disk full
    """


class StoreLocked(StoreError):
    pass


class StoreFull(StoreError):
    pass


def lock_path(db_path: str | Path) -> Path:
    """The lock file a service holds beside its database."""
    return Path(f"{db_path}.lock")


@dataclass(frozen=True)
class TablePose:
    """A block's last accepted pose (a BlockPose's JSON), who moved it, under which mission (None:
    outside any), and the table's version once it held."""

    block_id: str
    pose: dict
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
    spec: dict | None
    plan: dict | None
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
    """A preference a person said (domain/preferences.py reads it): its rule or effort weight as
    stored, its scope and the mission it holds for, and when it was withdrawn (None: it holds)."""

    id: int
    agent_id: str
    kind: str
    rule: dict | None
    effort: float | None
    words: str
    scope: str
    mission_id: str | None
    conversation_id: str | None
    created: float
    withdrawn: float | None


class Store:
    def __init__(self, path: str | Path, *, exclusive: bool = False):
        self.path = Path(path)
        self._lock = threading.RLock()
        self._held: Path | None = None  # the lock this Store holds (exclusive)
        memory = str(path) == ":memory:"
        try:
            if not memory:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            if exclusive and not memory:
                self._held = _take_lock(self.path)
            self._db = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None)
        except OSError as exc:
            self._unlock()
            raise StoreError(f"cannot open the database {path}: {exc.strerror or exc}"
                             f"{f' ({exc.filename})' if exc.filename and str(exc.filename) != str(path) else ''}") from None
        except sqlite3.Error as exc:
            self._unlock()
            raise StoreError(f"cannot open the database {path}: {exc}") from None
        self._db.row_factory = sqlite3.Row
        try:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._check()
            self._migrate()
        except sqlite3.DatabaseError as exc:
            self._db.close()
            self._unlock()
            raise StoreError(f"cannot use the database {path}: {exc}") from None
        except StoreError:
            self._db.close()
            self._unlock()
            raise

    def _check(self) -> None:
        """`PRAGMA quick_check`: the pages, indexes and records well formed (not the slower
        integrity_check's cross-checks); a damaged database is refused with SQLite's first finding."""
        findings = [row[0] for row in self._db.execute("PRAGMA quick_check(5)").fetchall()]
        if findings != ["ok"]:
            raise StoreError(f"the database {self.path} is damaged (PRAGMA quick_check: {findings[0]}"
                             f"{f'; and {len(findings) - 1} more findings' if len(findings) > 1 else ''}): "
                             "restore it from a backup, or start with another --db")

    def _unlock(self) -> None:
        if self._held is not None:
            _let_go(self._held)
            self._held = None

    def _migrate(self) -> None:
        """Bring the schema to SCHEMA_VERSION, all of it or nothing. IMMEDIATE: a second service
        opening the same file waits, then finds it migrated."""
        db = self._db
        db.execute("BEGIN IMMEDIATE")
        try:
            version = db.execute("PRAGMA user_version").fetchone()[0]
            if version > SCHEMA_VERSION:
                raise StoreError(f"the database {self.path} has schema version {version}, newer than this "
                                 f"Tessera's ({SCHEMA_VERSION}): use the Tessera that wrote it, or another --db")
            if version < SCHEMA_VERSION:
                # executescript would commit the transaction first: one statement at a time instead.
                for statement in filter(str.strip, SCHEMA.split(";")):
                    db.execute(statement)
                if _has_table(db, "block_poses"):
                    _poses_per_mission_to_table(db)
                columns = {row[1] for row in db.execute("PRAGMA table_info(conversations)")}
                if "owner" not in columns:
                    db.execute("ALTER TABLE conversations ADD COLUMN owner TEXT")  # older ones: no owner
                if "agent_id" not in columns:
                    db.execute("ALTER TABLE conversations ADD COLUMN agent_id TEXT")  # older ones: no one bound
                db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    def close(self) -> None:
        with self._lock:
            self._db.close()
            self._unlock()

    def _exec(self, sql: str, args: tuple = ()) -> sqlite3.Cursor:
        with self._lock, self._writing():
            return self._db.execute(sql, args)

    @contextmanager
    def _writing(self) -> Iterator[None]:
        """A write that finds the disk full raises StoreFull, in words (SQLite rolled it back)."""
        try:
            yield
        except sqlite3.OperationalError as exc:
            if getattr(exc, "sqlite_errorcode", None) != sqlite3.SQLITE_FULL:
                raise
            raise StoreFull(f"the database {self.path} cannot be written: its disk is full ({exc}); nothing stored "
                            "is lost, but nothing new is kept until space is freed") from None

    # --- conversations ------------------------------------------------------------------------

    def ensure_conversation(self, conversation_id: str, owner: str | None = None) -> None:
        """The conversation, made now if new, owned by `owner` (its first caller) for good."""
        self._exec("INSERT OR IGNORE INTO conversations(id, created, owner) VALUES (?, ?, ?)",
                   (conversation_id, time.time(), owner))

    def conversation_exists(self, conversation_id: str) -> bool:
        return self._exec("SELECT 1 FROM conversations WHERE id = ?", (conversation_id,)).fetchone() is not None

    def conversation_owners(self, conversation_ids: list[str]) -> dict[str, str | None]:
        """The owner of each of these conversations that exists (None: made before owners were kept)."""
        marks = ",".join("?" * len(conversation_ids))
        rows = self._exec(f"SELECT id, owner FROM conversations WHERE id IN ({marks})", tuple(conversation_ids)).fetchall()
        return {row["id"]: row["owner"] for row in rows}

    def add_message(self, conversation_id: str, role: str, content: str, mission_id: str | None = None) -> None:
        self._exec(
            "INSERT INTO messages(conversation_id, role, content, mission_id, created) VALUES (?, ?, ?, ?, ?)",
            (conversation_id, role, content, mission_id, time.time()),
        )

    def messages(self, conversation_id: str) -> list[dict[str, Any]]:
        rows = self._exec("SELECT role, content, mission_id FROM messages WHERE conversation_id = ? ORDER BY seq",
                          (conversation_id,)).fetchall()
        return [dict(r) for r in rows]

    def current_mission(self, conversation_id: str) -> str | None:
        row = self._exec("SELECT current_mission FROM conversations WHERE id = ?", (conversation_id,)).fetchone()
        return row["current_mission"] if row else None

    def set_current_mission(self, conversation_id: str, mission_id: str) -> None:
        self._exec("UPDATE conversations SET current_mission = ? WHERE id = ?", (mission_id, conversation_id))

    # --- missions -------------------------------------------------------------------------------

    def add_mission(self, mission_id: str, conversation_id: str | None, text: str, status: MissionStatus,
                    spec: dict | None, plan: dict | None, message: str = "") -> None:
        now = time.time()
        self._exec(
            "INSERT INTO missions(id, conversation_id, text, status, message, spec, plan, created, updated) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (mission_id, conversation_id, text, status, message, json.dumps(spec) if spec else None,
             json.dumps(plan) if plan else None, now, now),
        )

    def update_plan(self, mission_id: str, text: str, spec: dict, plan: dict) -> None:
        self._exec("UPDATE missions SET text = ?, spec = ?, plan = ?, updated = ? WHERE id = ?",
                   (text, json.dumps(spec), json.dumps(plan), time.time(), mission_id))

    def set_status(self, mission_id: str, status: MissionStatus, message: str = "") -> None:
        self._exec("UPDATE missions SET status = ?, message = ?, updated = ? WHERE id = ?",
                   (status, message, time.time(), mission_id))

    def mission(self, mission_id: str) -> MissionRow | None:
        row = self._exec("SELECT * FROM missions WHERE id = ?", (mission_id,)).fetchone()
        return self._row(row) if row else None

    def missions(self, status: MissionStatus | None = None) -> list[MissionRow]:
        """Every mission (or those in `status`), oldest first."""
        if status is None:
            rows = self._exec("SELECT * FROM missions ORDER BY created").fetchall()
        else:
            rows = self._exec("SELECT * FROM missions WHERE status = ? ORDER BY created", (status,)).fetchall()
        return [self._row(r) for r in rows]

    def mission_page(self, limit: int, offset: int = 0) -> tuple[list[MissionRow], int]:
        """One page of missions, newest first, and how many there are in all."""
        rows = self._exec("SELECT * FROM missions ORDER BY created DESC, rowid DESC LIMIT ? OFFSET ?",
                          (limit, offset)).fetchall()
        total = self._exec("SELECT COUNT(*) FROM missions").fetchone()[0]
        return [self._row(r) for r in rows], total

    def prune(self, keep: int) -> int:
        """Keep the newest `keep` missions (and any queued or executing one): the others go, with
        their event log. The table stays as it stands: blocks do not move back when the mission
        that moved them is forgotten. Returns how many went."""
        with self._lock, self._writing():
            old = [r["id"] for r in self._db.execute(
                "SELECT id FROM missions WHERE status NOT IN (?, ?) AND id NOT IN "
                "(SELECT id FROM missions ORDER BY created DESC, rowid DESC LIMIT ?)",
                (MissionStatus.QUEUED, MissionStatus.EXECUTING, keep)).fetchall()]
            self._db.execute("BEGIN")
            try:
                for table in ("events", "missions"):
                    column = "id" if table == "missions" else "mission_id"
                    self._db.executemany(f"DELETE FROM {table} WHERE {column} = ?", [(m,) for m in old])
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")
        return len(old)

    @staticmethod
    def _row(row: sqlite3.Row) -> MissionRow:
        return MissionRow(
            id=row["id"], conversation_id=row["conversation_id"], text=row["text"], status=MissionStatus(row["status"]),
            message=row["message"], spec=json.loads(row["spec"]) if row["spec"] else None,
            plan=json.loads(row["plan"]) if row["plan"] else None, created=row["created"], updated=row["updated"],
        )

    # --- the event log --------------------------------------------------------------------------

    def append_event(self, mission_id: str, kind: str, payload: dict, *, task_id: str = "", agent_id: str = "",
                     event: str = "") -> int | None:
        """The event's sequence number, or None if this task event was already logged."""
        cur = self._exec(
            "INSERT OR IGNORE INTO events(mission_id, kind, task_id, agent_id, event, payload, created) "
            "VALUES (?, ?, ?, ?, ?, ?, ?)",
            (mission_id, kind, task_id, agent_id, event, json.dumps(payload), time.time()),
        )
        return cur.lastrowid if cur.rowcount else None

    def events(self, mission_id: str, after: int = 0) -> list[dict[str, Any]]:
        rows = self._exec("SELECT seq, kind, payload FROM events WHERE mission_id = ? AND seq > ? ORDER BY seq",
                          (mission_id, after)).fetchall()
        return [{"seq": r["seq"], "kind": r["kind"], **json.loads(r["payload"])} for r in rows]

    # --- the table ------------------------------------------------------------------------------

    def set_table_pose(self, pose: dict, *, mission_id: str | None, version: int) -> None:
        """A block's new pose (a BlockPose's JSON), accepted at table version `version`, under
        `mission_id` (None: no mission was executing)."""
        self._exec(
            "INSERT OR REPLACE INTO table_poses(block_id, pose, moved_by, mission_id, version, updated) "
            "VALUES (?, ?, ?, ?, ?, ?)",
            (pose["block_id"], json.dumps(pose), pose.get("moved_by"), mission_id, version, time.time()),
        )

    def delete_table_poses(self, block_ids: list[str]) -> None:
        """Forget these blocks' poses (ones the world cannot hold): each is then where the world starts it."""
        with self._lock, self._writing():
            self._db.executemany("DELETE FROM table_poses WHERE block_id = ?", [(b,) for b in block_ids])

    def table_poses(self, mission_id: str | None = None) -> dict[str, TablePose]:
        """Every block's last pose, by block id; with `mission_id`, only those that mission moved last."""
        if mission_id is None:
            rows = self._exec("SELECT * FROM table_poses ORDER BY block_id").fetchall()
        else:
            rows = self._exec("SELECT * FROM table_poses WHERE mission_id = ? ORDER BY block_id",
                              (mission_id,)).fetchall()
        return {r["block_id"]: TablePose(r["block_id"], json.loads(r["pose"]), r["moved_by"], r["mission_id"],
                                         r["version"], r["updated"]) for r in rows}

    # --- people's durations ---------------------------------------------------------------------

    def add_duration(self, agent_id: str, took_s: float, mean_s: float, *, mission_id: str = "", task_id: str = "",
                     start_s: float | None = None, end_s: float | None = None) -> bool:
        """Keep one observed task duration; False if this (agent, mission, task) was already kept
        (a resumed mission reports its done tasks again)."""
        cur = self._exec(
            "INSERT OR IGNORE INTO duration_observations(agent_id, mission_id, task_id, took_s, mean_s, start_s, end_s, "
            "created) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (agent_id, mission_id, task_id, took_s, mean_s, start_s, end_s, time.time()))
        return bool(cur.rowcount)

    def durations(self, agent_id: str | None = None) -> list[DurationRow]:
        """The observed durations, oldest first; of one agent, or of everyone."""
        if agent_id is None:
            rows = self._exec("SELECT * FROM duration_observations ORDER BY seq").fetchall()
        else:
            rows = self._exec("SELECT * FROM duration_observations WHERE agent_id = ? ORDER BY seq",
                              (agent_id,)).fetchall()
        return [DurationRow(r["agent_id"], r["mission_id"], r["task_id"], r["took_s"], r["mean_s"], r["start_s"],
                            r["end_s"], r["created"]) for r in rows]

    def reset_durations(self, agent_id: str) -> int:
        """Forget what was observed of this agent (its model is the world's again); how many went."""
        return self._exec("DELETE FROM duration_observations WHERE agent_id = ?", (agent_id,)).rowcount

    # --- people's preferences -------------------------------------------------------------------

    def conversation_agent(self, conversation_id: str) -> str | None:
        """The person this conversation speaks for ("I'm h1", or a chat request's agent_id)."""
        row = self._exec("SELECT agent_id FROM conversations WHERE id = ?", (conversation_id,)).fetchone()
        return row["agent_id"] if row else None

    def set_conversation_agent(self, conversation_id: str, agent_id: str) -> None:
        self._exec("UPDATE conversations SET agent_id = ? WHERE id = ?", (agent_id, conversation_id))

    def add_preference(self, agent_id: str, kind: str, words: str, scope: str, *, rule: dict | None = None,
                       effort: float | None = None, mission_id: str | None = None,
                       conversation_id: str | None = None) -> PreferenceRow:
        cur = self._exec(
            "INSERT INTO preferences(agent_id, kind, rule, effort, words, scope, mission_id, conversation_id, created) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (agent_id, kind, json.dumps(rule) if rule is not None else None, effort, words, scope, mission_id,
             conversation_id, time.time()))
        row = self._exec("SELECT * FROM preferences WHERE id = ?", (cur.lastrowid,)).fetchone()
        return self._preference(row)

    def preferences(self, agent_id: str | None = None, *, withdrawn: bool = False) -> list[PreferenceRow]:
        """The preferences said, oldest first; of one person or everyone; those withdrawn too if asked."""
        where, args = [], []
        if agent_id is not None:
            where.append("agent_id = ?")
            args.append(agent_id)
        if not withdrawn:
            where.append("withdrawn IS NULL")
        sql = "SELECT * FROM preferences" + (" WHERE " + " AND ".join(where) if where else "") + " ORDER BY id"
        return [self._preference(r) for r in self._exec(sql, tuple(args)).fetchall()]

    def withdraw_preferences(self, ids: list[int]) -> int:
        """Withdraw these preferences (those still holding); how many were."""
        if not ids:
            return 0
        marks = ",".join("?" * len(ids))
        return self._exec(f"UPDATE preferences SET withdrawn = ? WHERE withdrawn IS NULL AND id IN ({marks})",
                          (time.time(), *ids)).rowcount

    def bind_preferences(self, ids: list[int], mission_id: str) -> None:
        """Preferences of scope mission said for the next mission: this is it."""
        if ids:
            marks = ",".join("?" * len(ids))
            self._exec(f"UPDATE preferences SET mission_id = ? WHERE mission_id IS NULL AND id IN ({marks})",
                       (mission_id, *ids))

    @staticmethod
    def _preference(r: sqlite3.Row) -> PreferenceRow:
        return PreferenceRow(r["id"], r["agent_id"], r["kind"], json.loads(r["rule"]) if r["rule"] else None, r["effort"],
                             r["words"], r["scope"], r["mission_id"], r["conversation_id"], r["created"], r["withdrawn"])


def _has_table(db: sqlite3.Connection, name: str) -> bool:
    return db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?", (name,)).fetchone() is not None


def _poses_per_mission_to_table(db: sqlite3.Connection) -> None:
    """Schema 0 to 1: each block's pose as the mission updated most recently stored it (a mission
    since deleted counts as the oldest) becomes the table's; then block_poses goes."""
    rows = db.execute(
        "SELECT p.block_id, p.pose, p.mission_id, m.updated FROM block_poses p LEFT JOIN missions m ON m.id = p.mission_id "
        "ORDER BY m.updated IS NOT NULL, m.updated, m.rowid").fetchall()
    latest = {r["block_id"]: r for r in rows}  # ordered oldest first: the last row of a block wins
    for block_id, r in latest.items():
        try:
            moved_by = json.loads(r["pose"]).get("moved_by")
        except (ValueError, AttributeError):  # kept as it was stored, read or not
            moved_by = None
        db.execute("INSERT OR REPLACE INTO table_poses(block_id, pose, moved_by, mission_id, version, updated) "
                   "VALUES (?, ?, ?, ?, 0, ?)", (block_id, r["pose"], moved_by, r["mission_id"], r["updated"] or 0.0))
    db.execute("DROP TABLE block_poses")


# This process's locks: path -> (descriptor, holders). A second Store of the same file in one
# process (an app whose lifespan runs twice, as tests do) shares the lock; flock would refuse it.
_HELD: dict[Path, tuple[int, int]] = {}
_HELD_LOCK = threading.Lock()


def _take_lock(db_path: Path) -> Path:
    """An exclusive, non-blocking flock on `<db>.lock`, with this process's pid written in it;
    StoreLocked, naming the holder, when another process has it. Returns the key to let go of."""
    path = lock_path(db_path).resolve()
    with _HELD_LOCK:
        if path in _HELD:
            fd, holders = _HELD[path]
            _HELD[path] = (fd, holders + 1)
            return path
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise StoreLocked(f"the database {db_path} is in use by another Tessera service (pid {holder}, lock "
                              f"{lock_path(db_path)}): stop it, or give this one another --db") from None
        except OSError:
            os.close(fd)
            raise
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        _HELD[path] = (fd, 1)
        return path


def _let_go(path: Path) -> None:
    with _HELD_LOCK:
        fd, holders = _HELD.pop(path)
        if holders > 1:
            _HELD[path] = (fd, holders - 1)
        else:
            os.close(fd)  # closing the descriptor lets go of the flock
