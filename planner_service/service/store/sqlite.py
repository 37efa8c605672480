"""The embedded store: one SQLite file in WAL mode (the default, `--db var/tessera.db`).

Conversations and their messages, missions with their spec, plan and status, an append-only event
log (each task event stored exactly once, whatever the bus delivers twice), and the table: the last
accepted pose of every block, whatever mission (or none) moved it, kept as long as the table
stands, not as long as a mission; and every task a person finished, with how long it took and the
world model's mean for it (`duration_observations`), from which their learned duration model is
rebuilt (domain/duration_model.py), kept across missions until `tessera agents reset`; and the
preferences people said in the chat (`preferences`, domain/preferences.py), with their scope, kept
withdrawn too (with when). A restarted service reads everything back from here. The operations are sql.py's, shared with PostgreSQL.

The schema has a version (`PRAGMA user_version`). Opening a database of an older version migrates
it (migrations.py) in one transaction, so a crash half-way leaves it as it was; a database of a
newer Tessera is refused, not guessed at.

It fails safe, in one line that names the file, never with a traceback:
- a path that cannot be opened or created (a read-only mount, a directory, no permission):
  StoreError, with the operating system's reason;
- a damaged file: `PRAGMA quick_check` at every open, and StoreError with SQLite's first finding
  (a damaged database is never served, so nothing more is written to it);
- a full disk on a write: StoreFull (the HTTP service answers it with 507 and these words); the
  write is rolled back by SQLite, and nothing stored before is lost;
- `SQLiteStore(path, exclusive=True)` (what `tessera serve` opens) takes an exclusive lock on a lock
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
import os
import sqlite3
import threading
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from planner_service.store_location import StoreLocation

from .errors import StoreError, StoreFull, StoreLocked
from .migrations import SEQUENCES, pending
from .sql import Row, SqlStore, clock_s

__all__ = ["SQLiteStore", "lock_path"]


def lock_path(db_path: str | Path) -> Path:
    """The lock file a service holds beside its database."""
    return Path(f"{db_path}.lock")


class SQLiteStore(SqlStore):
    def __init__(self, path: str | Path | StoreLocation, *, exclusive: bool = False, create: bool = True):
        try:
            location = StoreLocation.parse(path)
        except ValueError as exc:
            raise StoreError(str(exc)) from None
        if location.is_postgres:  # never a file named after a URL
            raise StoreError(f"{location} is a PostgreSQL URL, not a SQLite file: open it with open_store")
        super().__init__(location)
        path = location.text
        self.path = Path(path)
        self._held: Path | None = None  # the lock this Store holds (exclusive)
        memory = location.memory
        if not memory and not create and not self.path.exists():
            raise StoreError(f"there is no database {path} (a service's, from `tessera serve --db PATH`)")
        self.fresh = memory or not self.path.exists()
        try:
            if not memory:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            if exclusive and not memory:
                self._held = _take_lock(self.path)
            self._db = sqlite3.connect(str(path), check_same_thread=False, isolation_level=None)
        except OSError as exc:
            self._unlock()
            raise StoreError(
                f"cannot open the database {path}: {exc.strerror or exc}"
                f"{f' ({exc.filename})' if exc.filename and str(exc.filename) != str(path) else ''}"
            ) from None
        except sqlite3.Error as exc:
            self._unlock()
            raise StoreError(f"cannot open the database {path}: {exc}") from None
        self._db.row_factory = sqlite3.Row
        self._db.create_function("tessera_now", 0, clock_s)  # the leases' clock (sql.py)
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
            raise StoreError(
                f"the database {self.path} is damaged (PRAGMA quick_check: {findings[0]}"
                f"{f'; and {len(findings) - 1} more findings' if len(findings) > 1 else ''}): "
                "restore it from a backup, or start with another --db"
            )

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
            todo = pending(version, str(self.path))
            for migration in todo:
                for step in migration.sqlite:
                    # executescript would commit the transaction first: one statement at a time instead.
                    step(db) if callable(step) else db.execute(step)
            if todo:
                db.execute(f"PRAGMA user_version = {todo[-1].version}")
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    def close(self) -> None:
        with self._lock:
            self._db.close()
            self._unlock()

    # --- the primitives of sql.py ---------------------------------------------------------------

    def _rows(self, sql: str, args: Sequence[Any] = ()) -> list[Row]:
        with self._lock, self._writing():
            return self._db.execute(sql, tuple(args)).fetchall()

    def _run(self, sql: str, args: Sequence[Any] = ()) -> int:
        with self._lock, self._writing():
            return self._db.execute(sql, tuple(args)).rowcount

    def _many(self, sql: str, rows: Iterable[Sequence[Any]]) -> None:
        with self._lock, self._writing():
            self._db.executemany(sql, rows)

    def _insert_seq(self, sql: str, args: Sequence[Any]) -> int | None:
        with self._lock, self._writing():
            cur = self._db.execute(sql, tuple(args))
            return cur.lastrowid if cur.rowcount else None

    @contextmanager
    def _transaction(self) -> Iterator[None]:
        with self._lock:
            if self._db.in_transaction:  # inside another: part of it
                yield
                return
            with self._writing():
                self._db.execute("BEGIN")
            try:
                yield
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            with self._writing():
                self._db.execute("COMMIT")

    @contextmanager
    def _writing(self) -> Iterator[None]:
        """A write that finds the disk full raises StoreFull, in words (SQLite rolled it back)."""
        try:
            yield
        except sqlite3.OperationalError as exc:
            if getattr(exc, "sqlite_errorcode", None) != sqlite3.SQLITE_FULL:
                raise
            raise StoreFull(
                f"the database {self.path} cannot be written: its disk is full ({exc}); nothing stored "
                "is lost, but nothing new is kept until space is freed"
            ) from None

    # --- sequences, for tessera db copy -----------------------------------------------------------

    def sequence(self, table: str) -> int:
        column = SEQUENCES[table]
        high = self._one("SELECT seq FROM sqlite_sequence WHERE name = ?", (table,)) if _autoincrement(table) else None
        top = self._one(f"SELECT COALESCE(MAX({column}), 0) AS n FROM {table}")
        return max(int(high["seq"]) if high else 0, int(top["n"]) if top else 0)

    def advance_sequence(self, table: str, value: int) -> None:
        if not _autoincrement(table):  # the missions' rowid: SQLite takes the highest one plus one by itself
            return
        if self._run("UPDATE sqlite_sequence SET seq = MAX(seq, ?) WHERE name = ?", (value, table)) == 0:
            self._run("INSERT INTO sqlite_sequence(name, seq) VALUES (?, ?)", (table, value))


def _autoincrement(table: str) -> bool:
    return SEQUENCES[table] == "seq"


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
            raise StoreLocked(
                f"the database {db_path} is in use by another Tessera service (pid {holder}, lock "
                f"{lock_path(db_path)}): stop it, or give this one another --db"
            ) from None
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
