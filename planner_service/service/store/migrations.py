"""The store's schema, as an ordered list of versioned migrations, one list for both backends.

Each migration has its statements in each dialect; opening a store applies those past its version,
in order, all in one transaction, and records the new version in the same transaction (SQLite:
`PRAGMA user_version`, where every SQLite store has kept it since schema 1; PostgreSQL: a row per
migration in `schema_version`). A crash half-way leaves the database as it was; a database of a
newer version is refused, not guessed at. Two services opening one database at once migrate it
once: the second waits for the first's transaction (SQLite `BEGIN IMMEDIATE`; PostgreSQL
`pg_advisory_xact_lock`), then finds nothing to do.

Why not Alembic: it migrates through SQLAlchemy, which the store does not use (it speaks SQL to
sqlite3 and psycopg directly) and which would be a dependency of its own for five tables; its
autogenerate compares SQLAlchemy models we would have to write first; and its revision files sit
outside the package. What it would give, ordered versions applied once in a transaction and
recorded, is these forty lines; the SQLite side must also keep reading the user_version of the
stores already out there. A new version is one more `Migration` here, in both dialects, and a
test that a store of the version before it opens (tests/test_store_contract.py runs the list on
both backends).

The versions:
  1  conversations, messages, missions, the event log, the table (table_poses); a SQLite store of
     schema 0 (poses per mission, in block_poses) has each block's latest pose moved into the table
  2  conversations have an owner (the caller that started them; NULL: older, anyone with the id)
  3  people's observed task durations (duration_observations)
  4  a conversation's pending question (`pending`: what its last answer offered, service/pending.py;
     NULL in an older store: nothing pending)
  5  people's preferences said in the chat (`preferences`, service/preferences.py: numbered by
     `seq`, withdrawn ones kept with when), and the person a conversation speaks for
     (`conversations.agent_id`; NULL in an older store: no one said)
  6  the dispatch leases (`leases`: which replica dispatches a mission, under which epoch, until
     when; interface.py's LeaseStore). Not copied by `tessera db copy`: a lease is of running
     replicas, and a copy is made with none running. On PostgreSQL, two triggers notify
     NOTIFY_CHANNEL of each entry logged and each status changed, which feeds the SSE streams of
     every replica, whichever wrote it

The dialects differ only where they must: SQLite's INTEGER PRIMARY KEY AUTOINCREMENT is an
identity column in PostgreSQL (BY DEFAULT, so that `tessera db copy` keeps every sequence number);
REAL is DOUBLE PRECISION (SQLite's REAL is eight bytes too); INTEGER is BIGINT (SQLite's is
64-bit); JSON stays TEXT, kept as written, since nothing queries inside it. PostgreSQL's missions
have a `rowid` identity column, the insertion order SQLite's implicit rowid gives, so that one SQL
text orders both. messages.conversation_id names its conversation without a foreign key in
PostgreSQL: SQLite never enforced it (foreign_keys is off), so a store may hold such rows, and a
copy must take them as they are.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Callable
from dataclasses import dataclass

from .errors import StoreError

__all__ = ["MIGRATIONS", "NOTIFY_CHANNEL", "SCHEMA_VERSION", "TABLES", "Migration", "pending"]

SqliteStep = str | Callable[[sqlite3.Connection], None]
# PostgreSQL's channel of the missions' changes (schema 6): "<mission> <seq>" for an entry logged,
# "<mission> status" for a new status.
NOTIFY_CHANNEL = "tessera_missions"


@dataclass(frozen=True)
class Migration:
    version: int
    summary: str
    sqlite: tuple[SqliteStep, ...]
    postgresql: tuple[str, ...]


def _has_table(db: sqlite3.Connection, name: str) -> bool:
    return db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?", (name,)).fetchone() is not None


def _poses_per_mission_to_table(db: sqlite3.Connection) -> None:
    """Schema 0 to 1: each block's pose as the mission updated most recently stored it (a mission
    since deleted counts as the oldest) becomes the table's; then block_poses goes."""
    if not _has_table(db, "block_poses"):
        return
    rows = db.execute(
        "SELECT p.block_id, p.pose, p.mission_id, m.updated FROM block_poses p LEFT JOIN missions m ON m.id = p.mission_id "
        "ORDER BY m.updated IS NOT NULL, m.updated, m.rowid"
    ).fetchall()
    latest = {r["block_id"]: r for r in rows}  # ordered oldest first: the last row of a block wins
    for block_id, r in latest.items():
        try:
            moved_by = json.loads(r["pose"]).get("moved_by")
        except (ValueError, AttributeError):  # kept as it was stored, read or not
            moved_by = None
        db.execute(
            "INSERT OR REPLACE INTO table_poses(block_id, pose, moved_by, mission_id, version, updated) VALUES (?, ?, ?, ?, 0, ?)",
            (block_id, r["pose"], moved_by, r["mission_id"], r["updated"] or 0.0),
        )
    db.execute("DROP TABLE block_poses")


def _conversation_owners(db: sqlite3.Connection) -> None:
    if "owner" not in {row[1] for row in db.execute("PRAGMA table_info(conversations)")}:
        db.execute("ALTER TABLE conversations ADD COLUMN owner TEXT")  # older ones: no owner


def _conversation_pending(db: sqlite3.Connection) -> None:
    if "pending" not in {row[1] for row in db.execute("PRAGMA table_info(conversations)")}:
        db.execute("ALTER TABLE conversations ADD COLUMN pending TEXT")  # older ones: nothing pending


def _conversation_agent(db: sqlite3.Connection) -> None:
    if "agent_id" not in {row[1] for row in db.execute("PRAGMA table_info(conversations)")}:
        db.execute("ALTER TABLE conversations ADD COLUMN agent_id TEXT")  # older ones: no one bound


# IF NOT EXISTS on SQLite: a schema-0 store has some of these tables already.
MIGRATIONS: tuple[Migration, ...] = (
    Migration(
        1,
        "conversations, messages, missions, the event log and the table",
        sqlite=(
            """CREATE TABLE IF NOT EXISTS conversations (
            id TEXT PRIMARY KEY,
            created REAL NOT NULL,
            current_mission TEXT
        )""",
            """CREATE TABLE IF NOT EXISTS messages (
            seq INTEGER PRIMARY KEY AUTOINCREMENT,
            conversation_id TEXT NOT NULL REFERENCES conversations(id),
            role TEXT NOT NULL,
            content TEXT NOT NULL,
            mission_id TEXT,
            created REAL NOT NULL
        )""",
            """CREATE TABLE IF NOT EXISTS missions (
            id TEXT PRIMARY KEY,
            conversation_id TEXT,
            text TEXT NOT NULL,
            status TEXT NOT NULL,
            message TEXT NOT NULL DEFAULT '',
            spec TEXT,
            plan TEXT,
            created REAL NOT NULL,
            updated REAL NOT NULL
        )""",
            """CREATE TABLE IF NOT EXISTS events (
            seq INTEGER PRIMARY KEY AUTOINCREMENT,
            mission_id TEXT NOT NULL,
            kind TEXT NOT NULL,
            task_id TEXT NOT NULL DEFAULT '',
            agent_id TEXT NOT NULL DEFAULT '',
            event TEXT NOT NULL DEFAULT '',
            payload TEXT NOT NULL,
            created REAL NOT NULL
        )""",
            """CREATE UNIQUE INDEX IF NOT EXISTS events_once ON events(mission_id, kind, task_id, agent_id, event)
            WHERE kind = 'task'""",
            """CREATE TABLE IF NOT EXISTS table_poses (
            block_id TEXT PRIMARY KEY,
            pose TEXT NOT NULL,
            moved_by TEXT,
            mission_id TEXT,
            version INTEGER NOT NULL DEFAULT 0,
            updated REAL NOT NULL
        )""",
            _poses_per_mission_to_table,
        ),
        postgresql=(
            """CREATE TABLE conversations (
            id TEXT PRIMARY KEY,
            created DOUBLE PRECISION NOT NULL,
            current_mission TEXT
        )""",
            """CREATE TABLE messages (
            seq BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY,
            conversation_id TEXT NOT NULL,
            role TEXT NOT NULL,
            content TEXT NOT NULL,
            mission_id TEXT,
            created DOUBLE PRECISION NOT NULL
        )""",
            """CREATE TABLE missions (
            rowid BIGINT GENERATED BY DEFAULT AS IDENTITY UNIQUE,
            id TEXT PRIMARY KEY,
            conversation_id TEXT,
            text TEXT NOT NULL,
            status TEXT NOT NULL,
            message TEXT NOT NULL DEFAULT '',
            spec TEXT,
            plan TEXT,
            created DOUBLE PRECISION NOT NULL,
            updated DOUBLE PRECISION NOT NULL
        )""",
            """CREATE TABLE events (
            seq BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY,
            mission_id TEXT NOT NULL,
            kind TEXT NOT NULL,
            task_id TEXT NOT NULL DEFAULT '',
            agent_id TEXT NOT NULL DEFAULT '',
            event TEXT NOT NULL DEFAULT '',
            payload TEXT NOT NULL,
            created DOUBLE PRECISION NOT NULL
        )""",
            """CREATE UNIQUE INDEX events_once ON events(mission_id, kind, task_id, agent_id, event) WHERE kind = 'task'""",
            """CREATE TABLE table_poses (
            block_id TEXT PRIMARY KEY,
            pose TEXT NOT NULL,
            moved_by TEXT,
            mission_id TEXT,
            version BIGINT NOT NULL DEFAULT 0,
            updated DOUBLE PRECISION NOT NULL
        )""",
        ),
    ),
    Migration(2, "conversations have an owner", sqlite=(_conversation_owners,), postgresql=("ALTER TABLE conversations ADD COLUMN owner TEXT",)),
    Migration(
        3,
        "people's observed task durations",
        sqlite=(
            """CREATE TABLE IF NOT EXISTS duration_observations (
            seq INTEGER PRIMARY KEY AUTOINCREMENT,
            agent_id TEXT NOT NULL,
            mission_id TEXT NOT NULL DEFAULT '',
            task_id TEXT NOT NULL DEFAULT '',
            took_s REAL NOT NULL,
            mean_s REAL NOT NULL,
            start_s REAL,
            end_s REAL,
            created REAL NOT NULL
        )""",
            "CREATE UNIQUE INDEX IF NOT EXISTS duration_once ON duration_observations(agent_id, mission_id, task_id)",
        ),
        postgresql=(
            """CREATE TABLE duration_observations (
            seq BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY,
            agent_id TEXT NOT NULL,
            mission_id TEXT NOT NULL DEFAULT '',
            task_id TEXT NOT NULL DEFAULT '',
            took_s DOUBLE PRECISION NOT NULL,
            mean_s DOUBLE PRECISION NOT NULL,
            start_s DOUBLE PRECISION,
            end_s DOUBLE PRECISION,
            created DOUBLE PRECISION NOT NULL
        )""",
            "CREATE UNIQUE INDEX duration_once ON duration_observations(agent_id, mission_id, task_id)",
        ),
    ),
    Migration(
        4,
        "a conversation's pending question",
        sqlite=(_conversation_pending,),
        postgresql=("ALTER TABLE conversations ADD COLUMN pending TEXT",),
    ),
    Migration(
        5,
        "people's preferences, and the person a conversation speaks for",
        sqlite=(
            _conversation_agent,
            """CREATE TABLE IF NOT EXISTS preferences (
            seq INTEGER PRIMARY KEY AUTOINCREMENT,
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
        )""",
            "CREATE INDEX IF NOT EXISTS preferences_of ON preferences(agent_id, withdrawn)",
        ),
        postgresql=(
            "ALTER TABLE conversations ADD COLUMN agent_id TEXT",
            """CREATE TABLE preferences (
            seq BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY,
            agent_id TEXT NOT NULL,
            kind TEXT NOT NULL,
            rule TEXT,
            effort DOUBLE PRECISION,
            words TEXT NOT NULL,
            scope TEXT NOT NULL,
            mission_id TEXT,
            conversation_id TEXT,
            created DOUBLE PRECISION NOT NULL,
            withdrawn DOUBLE PRECISION
        )""",
            "CREATE INDEX preferences_of ON preferences(agent_id, withdrawn)",
        ),
    ),
    Migration(
        6,
        "the dispatch leases",
        sqlite=(
            """CREATE TABLE IF NOT EXISTS leases (
            mission_id TEXT PRIMARY KEY,
            holder TEXT NOT NULL,
            epoch INTEGER NOT NULL,
            expires REAL NOT NULL
        )""",
        ),
        postgresql=(
            """CREATE TABLE leases (
            mission_id TEXT PRIMARY KEY,
            holder TEXT NOT NULL,
            epoch BIGINT NOT NULL,
            expires DOUBLE PRECISION NOT NULL
        )""",
            # Every replica's SSE streams are fed from the database (postgres.py, `watch`): an entry
            # logged, or a mission's status changed, is a notification on one channel, whoever wrote it.
            f"""CREATE FUNCTION tessera_notify_event() RETURNS trigger LANGUAGE plpgsql AS $$
            BEGIN PERFORM pg_notify('{NOTIFY_CHANNEL}', NEW.mission_id || ' ' || NEW.seq); RETURN NULL; END $$""",
            "CREATE TRIGGER events_notify AFTER INSERT ON events FOR EACH ROW EXECUTE FUNCTION tessera_notify_event()",
            f"""CREATE FUNCTION tessera_notify_status() RETURNS trigger LANGUAGE plpgsql AS $$
            BEGIN PERFORM pg_notify('{NOTIFY_CHANNEL}', NEW.id || ' status'); RETURN NULL; END $$""",
            "CREATE TRIGGER missions_notify AFTER UPDATE OF status, message ON missions FOR EACH ROW "
            "WHEN (OLD.status IS DISTINCT FROM NEW.status OR OLD.message IS DISTINCT FROM NEW.message) "
            "EXECUTE FUNCTION tessera_notify_status()",
        ),
    ),
)

SCHEMA_VERSION = MIGRATIONS[-1].version

# The tables of SCHEMA_VERSION and their columns, in the order `tessera db copy` moves them; each
# table's key (`seq`, or the missions' `rowid`) first, the order rows are read and written in.
TABLES: dict[str, tuple[str, ...]] = {
    "conversations": ("id", "created", "current_mission", "owner", "pending", "agent_id"),
    "messages": ("seq", "conversation_id", "role", "content", "mission_id", "created"),
    "missions": ("rowid", "id", "conversation_id", "text", "status", "message", "spec", "plan", "created", "updated"),
    "events": ("seq", "mission_id", "kind", "task_id", "agent_id", "event", "payload", "created"),
    "table_poses": ("block_id", "pose", "moved_by", "mission_id", "version", "updated"),
    "duration_observations": ("seq", "agent_id", "mission_id", "task_id", "took_s", "mean_s", "start_s", "end_s", "created"),
    "preferences": ("seq", "agent_id", "kind", "rule", "effort", "words", "scope", "mission_id", "conversation_id", "created", "withdrawn"),
}
# The tables whose first column only grows (a sequence), and that column.
SEQUENCES = {"messages": "seq", "missions": "rowid", "events": "seq", "duration_observations": "seq", "preferences": "seq"}

assert [m.version for m in MIGRATIONS] == list(range(1, len(MIGRATIONS) + 1)), "versions are 1, 2, 3, ... in order"


def pending(version: int, where: str) -> tuple[Migration, ...]:
    """The migrations past `version`; a database of a newer Tessera is refused, naming `where`."""
    if version > SCHEMA_VERSION:
        raise StoreError(
            f"the database {where} has schema version {version}, newer than this "
            f"Tessera's ({SCHEMA_VERSION}): use the Tessera that wrote it, or another --db"
        )
    return tuple(m for m in MIGRATIONS if m.version > version)
