"""Persistence: one store interface, two backends (docs/store.md).

- `interface`: `Store`, the Protocol every part of Tessera uses (and what it promises);
- `sql`: the operations, written once in the SQL both backends speak;
- `sqlite`: `SQLiteStore`, the embedded default, one file in WAL mode;
- `postgres`: `PostgresStore`, psycopg 3 (the `postgres` extra), imported only for a URL;
- `migrations`: the schema as an ordered list of versions, one list for both;
- `copy`: `tessera db copy`, a store into an empty one;
- `errors`, `rows`: what the store raises and hands back.

`open_store(where)` opens the one `where` names: a path (SQLite) or a `postgresql://` URL
(planner_service/store_location.py parses it, for the settings and the flags too).
"""

from __future__ import annotations

from pathlib import Path

from planner_service.store_location import StoreLocation

from .errors import StoreError, StoreFull, StoreLocked, StoreUnavailable
from .interface import LeaseStore, Store
from .migrations import SCHEMA_VERSION
from .rows import DurationRow, Lease, MissionRow, PreferenceRow, TablePose
from .sqlite import SQLiteStore, lock_path

__all__ = [
    "SCHEMA_VERSION",
    "DurationRow",
    "Lease",
    "LeaseStore",
    "MissionRow",
    "PreferenceRow",
    "SQLiteStore",
    "Store",
    "StoreError",
    "StoreFull",
    "StoreLocked",
    "StoreLocation",
    "StoreUnavailable",
    "TablePose",
    "lock_path",
    "open_store",
]


def open_store(where: str | Path | StoreLocation, *, exclusive: bool = False, create: bool = True) -> Store:
    """The store at `where`, migrated to this Tessera's schema. `exclusive`: this process is the
    one service of the database (StoreLocked if another is); `create=False`: a database that holds
    no store yet is a StoreError, not made (readers: `tessera plan --db`, `tessera agents`)."""
    try:
        location = StoreLocation.parse(where)
    except ValueError as exc:
        raise StoreError(str(exc)) from None
    if location.is_postgres:
        from .postgres import PostgresStore  # psycopg only when a URL asks for it (the postgres extra)

        return PostgresStore(location, exclusive=exclusive, create=create)
    return SQLiteStore(location, exclusive=exclusive, create=create)
