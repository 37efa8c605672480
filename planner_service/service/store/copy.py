"""`tessera db copy --from A --to B`: every row of one store into another, empty one; moving a
service from its SQLite file to PostgreSQL (or back, or to a second file as a backup).

What it promises:
- every table of the schema (migrations.TABLES), each row as it is: ids, sequence numbers, times,
  the JSON as written; and each sequence carried on, so that the target never hands out a number
  the source already did (an SSE client that saw event 812 sees 813 next, on either);
- the source is opened as its service would open it (migrated to this version first, as a
  service start would) and held exclusively, so no service writes to it meanwhile: a running
  service is named, and nothing is copied;
- the target is held exclusively too, and must hold no row (a new, empty database): a copy never
  mixes two stores or overwrites one, so running it twice refuses the second time, in words;
- all rows are written in one transaction: a copy that fails half-way leaves the target empty,
  and the source is only read. The counts are checked on both sides at the end.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planner_service.store_location import StoreLocation

from .errors import StoreError
from .migrations import SEQUENCES, TABLES
from .sql import SqlStore

__all__ = ["CopyReport", "copy_store"]

# How a row of each table is said in the report.
WORDS = {
    "conversations": "conversation",
    "messages": "message",
    "missions": "mission",
    "events": "event",
    "table_poses": "block pose",
    "duration_observations": "duration observation",
    "preferences": "preference",
}


def _counted(rows: dict[str, int]) -> str:
    return ", ".join(f"{n} {WORDS[t]}{'' if n == 1 else 's'}" for t, n in rows.items())


@dataclass(frozen=True)
class CopyReport:
    source: str
    target: str
    rows: dict[str, int]  # by table, in TABLES' order

    def words(self) -> str:
        return f"copied {self.source} to {self.target}: {_counted(self.rows)}"

    def to_json(self) -> dict[str, Any]:
        return {"source": self.source, "target": self.target, "rows": self.rows}


def copy_store(source: str | Path | StoreLocation, target: str | Path | StoreLocation) -> CopyReport:
    from . import open_store

    try:
        src, dst = StoreLocation.parse(source), StoreLocation.parse(target)
    except ValueError as exc:
        raise StoreError(str(exc)) from None
    if _same(src, dst):
        raise StoreError(f"--from and --to are the same database ({src}): copy into another, empty one")
    reader = open_store(src, exclusive=True, create=False)
    try:
        writer = open_store(dst, exclusive=True)
        try:
            assert isinstance(reader, SqlStore) and isinstance(writer, SqlStore)
            return _copy(reader, writer)
        finally:
            writer.close()
    finally:
        reader.close()


def _copy(reader: SqlStore, writer: SqlStore) -> CopyReport:
    held = {t: n for t, n in writer.row_counts().items() if n}
    if held:
        raise StoreError(
            f"the target {writer.location} is not empty ({_counted(held)}): a copy goes into a new, empty database "
            "only, so that nothing in one is overwritten or mixed with another; nothing was copied"
        )
    with reader._transaction():  # one state of the source, read whole
        expected = reader.row_counts()
        with writer._transaction():  # all of it, or nothing
            for table in TABLES:
                for batch in reader.export_rows(table):
                    writer.import_rows(table, batch)
            for table in SEQUENCES:
                writer.advance_sequence(table, reader.sequence(table))
            copied = writer.row_counts()
            if copied != expected:
                raise StoreError(
                    f"the copy into {writer.location} has {copied} rows where the source has {expected}: rolled back, nothing was copied"
                )
    return CopyReport(str(reader.location), str(writer.location), copied)


def _same(a: StoreLocation, b: StoreLocation) -> bool:
    if a.is_postgres or b.is_postgres:
        return a.text == b.text
    return not a.memory and Path(a.text).resolve() == Path(b.text).resolve()
