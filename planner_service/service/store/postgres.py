"""The PostgreSQL store (`--db postgresql://...`), with psycopg 3: the operations of sql.py on a
PostgreSQL database, for a service whose store must outlive its host (and, later, be shared by
replicas: interface.py says what a lease adds).

One connection, in autocommit (each operation is its own transaction, as on SQLite; the few that
are several statements run in one), used by one statement at a time from the service's threads. A
connection that the server dropped (a restart, a failover, a network cut) fails the call it was in
with StoreUnavailable, in words (the server rolled back its write, so nothing half-done is
kept), and the next call connects again.

It fails safe, in one line that names the database (the URL with its password masked), never
with a traceback: a server that cannot be reached, a refused password, a database that does not
exist, or one of a newer schema, all StoreError at open; a full disk on a write, StoreFull (507).

`PostgresStore(url, exclusive=True)` (what `tessera serve` opens) holds a session advisory lock
on the database (`pg_try_advisory_lock`) on a connection of its own, for the life of the store:
a second service on the same database gets StoreLocked, naming the holder (its
application_name: `tessera pid N on HOST`). The server lets go of the lock when that connection
ends, however the process ended (kill -9 included), so a crash leaves no stale lock. Readers
(`tessera plan --db`, `tessera agents`) take no lock.
"""

from __future__ import annotations

import functools
import logging
import os
import socket
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

import psycopg
from psycopg.rows import DictRow, dict_row

from planner_service.store_location import StoreLocation

from .errors import StoreError, StoreFull, StoreLocked, StoreUnavailable
from .migrations import NOTIFY_CHANNEL, SEQUENCES, pending
from .sql import Row, SqlStore

__all__ = ["CONNECT_TIMEOUT_S", "PostgresStore"]

# How long a connection attempt may take, unless the URL sets connect_timeout: an unreachable host
# is a clear error in seconds, not in libpq's default of waiting for ever.
CONNECT_TIMEOUT_S = 5
# The advisory locks' keys (pg_advisory_lock(int, int)): this application's, then which lock.
_LOCK_SPACE = 0x7E55E4A
_MIGRATING, _SERVING = 1, 2

Connection = psycopg.Connection[DictRow]
log = logging.getLogger("tessera.store")


class PostgresStore(SqlStore):
    # The server's clock: every replica's lease is compared with one clock, whatever its own says.
    _NOW_SQL = "EXTRACT(EPOCH FROM clock_timestamp())::double precision"

    def __init__(self, url: str | StoreLocation, *, exclusive: bool = False, create: bool = True):
        try:
            location = StoreLocation.parse(url)
        except ValueError as exc:
            raise StoreError(str(exc)) from None
        if not location.is_postgres:
            raise StoreError(f"{location} is not a PostgreSQL URL")
        super().__init__(location)
        self._held: tuple[str, ...] | None = None
        self._depth = 0  # transactions open on the connection (no reconnecting inside one)
        try:
            self._conn = _connect(location)
        except psycopg.Error as exc:
            raise StoreError(f"cannot open the database {location}: {_words(exc)}") from None
        try:
            if exclusive:
                self._held = _take_lock(location, self._conn)
            self._migrate(create)
        except psycopg.Error as exc:
            self.close()
            raise StoreError(f"cannot use the database {location}: {_words(exc)}") from None
        except StoreError:
            self.close()
            raise

    def _migrate(self, create: bool) -> None:
        """Bring the schema to SCHEMA_VERSION (migrations.py), all of it or nothing, once: a second
        service opening the database waits for the first's transaction, then finds it done."""
        conn = self._conn
        with conn.transaction():
            conn.execute("SELECT pg_advisory_xact_lock(%s, %s)", (_LOCK_SPACE, _MIGRATING))
            if _value(conn, "SELECT to_regclass('schema_version') IS NOT NULL AS v"):
                version = _value(conn, "SELECT COALESCE(MAX(version), 0) AS v FROM schema_version")
            else:
                version = 0
            if version == 0 and not create:
                raise StoreError(f"the database {self.location} holds no Tessera store (a service's, from `tessera serve --db URL`)")
            todo = pending(version, str(self.location))
            if todo and version == 0:
                conn.execute(
                    "CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, "
                    "summary TEXT NOT NULL, applied TIMESTAMPTZ NOT NULL DEFAULT now())"
                )
            for migration in todo:
                for statement in migration.postgresql:
                    conn.execute(statement)
                conn.execute("INSERT INTO schema_version(version, summary) VALUES (%s, %s)", (migration.version, migration.summary))
        self.fresh = version == 0

    def close(self) -> None:
        with self._lock:
            self._conn.close()
            if self._held is not None:
                _let_go(self._held)
                self._held = None

    # --- the primitives of sql.py ---------------------------------------------------------------

    def _rows(self, sql: str, args: Sequence[Any] = ()) -> list[Row]:
        with self._lock, self._calling():
            cur = self._connection().execute(_marks(sql), tuple(args))
            return list(cur.fetchall()) if cur.description is not None else []

    def _run(self, sql: str, args: Sequence[Any] = ()) -> int:
        with self._lock, self._calling():
            return self._connection().execute(_marks(sql), tuple(args)).rowcount

    def _many(self, sql: str, rows: Iterable[Sequence[Any]]) -> None:
        with self._lock, self._calling(), self._connection().cursor() as cur:
            cur.executemany(_marks(sql), [tuple(r) for r in rows])

    def _insert_seq(self, sql: str, args: Sequence[Any]) -> int | None:
        with self._lock, self._calling():
            row = self._connection().execute(_marks(sql + " RETURNING seq"), tuple(args)).fetchone()
            return row["seq"] if row else None

    @contextmanager
    def _transaction(self) -> Iterator[None]:
        with self._lock, self._calling(), self._connection().transaction():
            self._depth += 1
            try:
                yield
            finally:
                self._depth -= 1

    def _connection(self) -> Connection:
        """The connection, made again if the server dropped it (never inside a transaction: that
        one is lost with its connection, and its statements fail)."""
        if (self._conn.closed or self._conn.broken) and self._depth == 0:
            try:
                self._conn = _connect(self.location)
            except psycopg.OperationalError as exc:
                raise StoreUnavailable(
                    f"the database {self.location} cannot be reached: {_words(exc)}; nothing stored is lost, and the next call tries again"
                ) from None
        return self._conn

    @contextmanager
    def _calling(self) -> Iterator[None]:
        """A server that went away, or a full disk, in words; any other error (a bug) as it is."""
        try:
            yield
        except psycopg.errors.DiskFull as exc:
            raise StoreFull(
                f"the database {self.location} cannot be written: its disk is full ({_words(exc)}); "
                "nothing stored is lost, but nothing new is kept until space is freed"
            ) from None
        except psycopg.OperationalError as exc:
            raise StoreUnavailable(
                f"the database {self.location} went away during a call ({_words(exc)}): its "
                "write was rolled back by the server, and the next call connects again"
            ) from None

    # --- the missions' changes, for every replica's SSE streams -------------------------------

    def watch(self, changed: Callable[[str, int | None], None]) -> Callable[[], None]:
        """Call `changed(mission_id, seq)` for each entry logged, and `changed(mission_id, None)`
        for each status set, by any writer of this database (LISTEN on the triggers' channel,
        migrations.py), on a connection and a thread of their own, connecting again after a drop
        (what was logged meanwhile is read by the stream's next read after its last seq). Returns
        the function that stops it."""
        stop = threading.Event()

        def listen() -> None:
            while not stop.is_set():
                try:
                    with _connect(self.location) as conn:
                        conn.execute(f"LISTEN {NOTIFY_CHANNEL}")
                        while not stop.is_set():
                            for note in conn.notifies(timeout=0.5):
                                mission_id, _, what = note.payload.rpartition(" ")
                                changed(mission_id, None if what == "status" else int(what))
                except psycopg.Error as exc:
                    log.warning("the database %s: its notifications stopped (%s); listening again", self.location, _words(exc))
                    stop.wait(1.0)

        thread = threading.Thread(target=listen, daemon=True, name="store-notifications")
        thread.start()

        def close() -> None:
            stop.set()
            thread.join(timeout=2.0)

        return close

    # --- sequences, for tessera db copy -----------------------------------------------------------

    def sequence(self, table: str) -> int:
        column = SEQUENCES[table]
        row = self._one(
            f"SELECT GREATEST(COALESCE(MAX({column}), 0), COALESCE((SELECT last_value FROM pg_sequences WHERE "
            "quote_ident(schemaname) || '.' || quote_ident(sequencename) = pg_get_serial_sequence(?, ?)), 0)) AS n "
            f"FROM {table}",
            (table, column),
        )
        return int(row["n"]) if row else 0

    def advance_sequence(self, table: str, value: int) -> None:
        column = SEQUENCES[table]
        value = max(value, self.sequence(table))
        if value >= 1:  # setval(..., true): the next number handed out is value + 1
            self._rows("SELECT setval(pg_get_serial_sequence(?, ?), ?, true) AS n", (table, column, value))


@functools.lru_cache(maxsize=256)
def _marks(sql: str) -> str:
    """sql.py's `?` parameters as psycopg's `%s` (no statement of the store has a ? or % of its own)."""
    return sql.replace("%", "%%").replace("?", "%s")


def _words(exc: BaseException) -> str:
    """libpq's message on one line (it spreads a failed connection over several)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _value(conn: Connection, sql: str, args: Sequence[Any] = ()) -> Any:
    """The column `v` of a statement's one row."""
    row = conn.execute(sql, tuple(args)).fetchone()
    assert row is not None, sql
    return row["v"]


def _connect(location: StoreLocation) -> Connection:
    given = psycopg.conninfo.conninfo_to_dict(location.text)
    extra: dict[str, Any] = {}
    if "connect_timeout" not in given:
        extra["connect_timeout"] = CONNECT_TIMEOUT_S
    if "application_name" not in given:  # what a refused second service names as the holder
        extra["application_name"] = f"tessera pid {os.getpid()} on {socket.gethostname()}"[:63]
    return psycopg.Connection.connect(location.text, autocommit=True, row_factory=dict_row, **extra)


# This process's service locks: (server, port, database) -> (connection, holders). A second
# exclusive store of one database in one process shares the lock, as SQLite's flock does.
_HELD: dict[tuple[str, ...], tuple[Connection, int]] = {}
_HELD_LOCK = threading.Lock()


def _take_lock(location: StoreLocation, conn: Connection) -> tuple[str, ...]:
    key = (conn.info.host, str(conn.info.port), conn.info.dbname)
    with _HELD_LOCK:
        if key in _HELD:
            holder, count = _HELD[key]
            _HELD[key] = (holder, count + 1)
            return key
        holder = _connect(location)
        try:
            if _value(holder, "SELECT pg_try_advisory_lock(%s, %s) AS v", (_LOCK_SPACE, _SERVING)):
                _HELD[key] = (holder, 1)
                return key
            other = holder.execute(
                "SELECT a.pid, a.application_name FROM pg_locks l JOIN pg_stat_activity a ON a.pid = l.pid "
                "WHERE l.locktype = 'advisory' AND l.granted AND l.classid::bigint = %s AND l.objid::bigint = %s "
                "AND l.objsubid = 2 AND l.database = (SELECT oid FROM pg_database WHERE datname = current_database())",
                (_LOCK_SPACE, _SERVING),
            ).fetchone()
        finally:
            if key not in _HELD:
                holder.close()
    who = (other["application_name"] or f"server process {other['pid']}") if other else "unknown"
    raise StoreLocked(f"the database {location} is in use by another Tessera service ({who}): stop it, or give this one another --db")


def _let_go(key: tuple[str, ...]) -> None:
    with _HELD_LOCK:
        holder, count = _HELD.pop(key)
        if count > 1:
            _HELD[key] = (holder, count - 1)
        else:
            holder.close()  # the session ends: the server lets go of its advisory lock
