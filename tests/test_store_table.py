"""The store's table of block poses, which outlives missions, on real SQLite files: a database of
the old schema (poses per mission, in block_poses) is migrated once, in one transaction, keeping each
block's pose from the mission updated last; poses survive closing and reopening; retention leaves
the table alone; a database this version cannot use is a clear error."""

from __future__ import annotations

import json
import sqlite3

import pytest

from planner_service.domain.status import MissionStatus
from planner_service.service.store import SCHEMA_VERSION, SQLiteStore, StoreError

# The schema before the table outlived missions (planner_service/service/store.py, schema version 0),
# as it was written: databases made by it exist and must open.
OLD_SCHEMA = """
CREATE TABLE IF NOT EXISTS conversations (
    id TEXT PRIMARY KEY,
    created REAL NOT NULL,
    current_mission TEXT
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
CREATE TABLE IF NOT EXISTS block_poses (
    mission_id TEXT NOT NULL,
    block_id TEXT NOT NULL,
    pose TEXT NOT NULL,
    PRIMARY KEY (mission_id, block_id)
);
"""


def pose(block_id: str, x: float, moved_by: str) -> dict:
    return {"schema_version": "2", "type": "block_pose", "block_id": block_id, "position_m": [x, 0.1, 0.02],
            "quaternion_wxyz": [1.0, 0.0, 0.0, 0.0], "moved_by": moved_by, "cell": None, "sim_time_s": 0.0}


def old_database(path) -> None:
    """Three missions that each moved some blocks, the one updated last being m2 (not the newest)."""
    db = sqlite3.connect(path)
    db.executescript(OLD_SCHEMA)
    db.execute("INSERT INTO conversations(id, created) VALUES ('c-old', 1.0)")
    for mission, created, updated in (("m1", 10.0, 100.0), ("m2", 20.0, 300.0), ("m3", 30.0, 200.0)):
        db.execute("INSERT INTO missions(id, text, status, created, updated) VALUES (?, 'Build an L', 'done', ?, ?)",
                   (mission, created, updated))
        db.execute("INSERT INTO events(mission_id, kind, task_id, agent_id, event, payload, created) "
                   "VALUES (?, 'task', 't1', 'r1', 'done', '{}', ?)", (mission, updated))
    rows = [("m1", "b01", pose("b01", 0.1, "r1")), ("m2", "b01", pose("b01", 0.2, "h1")),
            ("m3", "b01", pose("b01", 0.3, "r1")), ("m1", "b02", pose("b02", 0.4, "r1")),
            ("m3", "b02", pose("b02", 0.5, "observer")), ("m1", "b03", pose("b03", 0.6, "h1"))]
    db.executemany("INSERT INTO block_poses(mission_id, block_id, pose) VALUES (?, ?, ?)",
                   [(m, b, json.dumps(p)) for m, b, p in rows])
    db.commit()
    db.close()


def tables(path) -> set[str]:
    db = sqlite3.connect(path)
    try:
        return {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    finally:
        db.close()


def user_version(path) -> int:
    db = sqlite3.connect(path)
    try:
        return db.execute("PRAGMA user_version").fetchone()[0]
    finally:
        db.close()


def test_an_old_database_is_migrated_to_one_table_keeping_each_blocks_latest_pose(tmp_path):
    path = tmp_path / "old.db"
    old_database(path)
    assert user_version(path) == 0 and "block_poses" in tables(path)
    store = SQLiteStore(path)
    poses = store.table_poses()
    store.close()
    # b01: m2 was updated last (300), though m3 is newer; b02: only m1 and m3 moved it, m3 later.
    assert {b: (p.mission_id, p.pose["position_m"][0], p.moved_by) for b, p in poses.items()} == {
        "b01": ("m2", 0.2, "h1"), "b02": ("m3", 0.5, "observer"), "b03": ("m1", 0.6, "h1")}
    assert poses["b01"].updated == 300.0 and poses["b01"].pose == pose("b01", 0.2, "h1")
    assert "block_poses" not in tables(path) and "table_poses" in tables(path)
    assert user_version(path) == SCHEMA_VERSION == 6 and "duration_observations" in tables(path) and "preferences" in tables(path)
    # Everything else is as it was.
    store = SQLiteStore(path)
    assert store.conversation_owners(["c-old"]) == {"c-old": None}, "an older conversation: anyone with its id"
    assert [m.id for m in store.missions()] == ["m1", "m2", "m3"]
    assert all(len(store.events(m)) == 1 for m in ("m1", "m2", "m3"))
    store.close()


def test_a_migrated_database_is_left_alone(tmp_path):
    path = tmp_path / "old.db"
    old_database(path)
    SQLiteStore(path).close()
    # Were the migration run again, it would take this stray table for old poses and drop it.
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE block_poses (mission_id TEXT, block_id TEXT, pose TEXT)")
    db.execute("INSERT INTO block_poses VALUES ('m1', 'b09', '{}')")
    db.commit()
    db.close()
    store = SQLiteStore(path)
    assert set(store.table_poses()) == {"b01", "b02", "b03"}
    store.close()
    assert "block_poses" in tables(path)


def test_a_migration_that_fails_leaves_the_database_as_it_was(tmp_path):
    path = tmp_path / "old.db"
    old_database(path)
    db = sqlite3.connect(path)  # a table_poses of some other shape: the copy into it fails half-way
    db.execute("CREATE TABLE table_poses (block_id TEXT PRIMARY KEY, pose TEXT NOT NULL)")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match="cannot use the database"):
        SQLiteStore(path)
    assert user_version(path) == 0 and "block_poses" in tables(path)
    db = sqlite3.connect(path)
    assert db.execute("SELECT COUNT(*) FROM block_poses").fetchone()[0] == 6
    assert db.execute("SELECT COUNT(*) FROM table_poses").fetchone()[0] == 0
    db.close()


def test_a_fresh_database_starts_at_the_current_version(tmp_path):
    path = tmp_path / "new.db"
    SQLiteStore(path).close()
    assert user_version(path) == SCHEMA_VERSION
    assert "table_poses" in tables(path) and "block_poses" not in tables(path)


def test_table_poses_outlive_the_store_and_the_missions_that_moved_them(tmp_path):
    path = tmp_path / "t.db"
    store = SQLiteStore(path)
    for i in range(3):
        store.add_mission(f"m{i}", None, "Build an L", MissionStatus.DONE, None, None)
    store.set_table_pose(pose("b01", 0.1, "r1"), mission_id="m0", version=1)
    store.set_table_pose(pose("b02", 0.2, "r1"), mission_id="m0", version=2)
    store.set_table_pose(pose("b01", 0.3, "observer"), mission_id=None, version=3)  # moved outside any mission
    store.close()
    store = SQLiteStore(path)
    poses = store.table_poses()
    assert {b: (p.pose["position_m"][0], p.moved_by, p.mission_id, p.version) for b, p in poses.items()} == {
        "b01": (0.3, "observer", None, 3), "b02": (0.2, "r1", "m0", 2)}
    assert set(store.table_poses("m0")) == {"b02"}, "a mission's poses are those it moved last"
    assert store.prune(keep=1) == 2 and [m.id for m in store.missions()] == ["m2"]
    assert store.table_poses() == poses, "the table stays when the missions that moved its blocks go"
    store.close()


def test_a_database_this_version_cannot_use_is_a_clear_error(tmp_path):
    newer = tmp_path / "newer.db"
    db = sqlite3.connect(newer)
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    db.close()
    with pytest.raises(StoreError, match=f"schema version {SCHEMA_VERSION + 1}, newer than this Tessera's"):
        SQLiteStore(newer)
    assert user_version(newer) == SCHEMA_VERSION + 1
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"not a database, just bytes " * 100)
    with pytest.raises(StoreError, match="file is not a database"):
        SQLiteStore(junk)


def test_a_version_1_database_gets_conversation_owners(tmp_path):
    path = tmp_path / "v1.db"
    store = SQLiteStore(path)
    store.ensure_conversation("c-1")
    store.close()
    db = sqlite3.connect(path)
    db.execute("ALTER TABLE conversations DROP COLUMN owner")
    db.execute("PRAGMA user_version = 1")
    db.commit()
    db.close()
    store = SQLiteStore(path)
    store.ensure_conversation("c-2", "caller-a")
    assert store.conversation_owners(["c-1", "c-2", "c-none"]) == {"c-1": None, "c-2": "caller-a"}
    store.close()
    assert user_version(path) == SCHEMA_VERSION
