"""People's observed durations in the store, on real SQLite files: kept once per task, surviving
reopening, rebuilt into the learned model, reset on request; a schema-2 database gains the table."""

from __future__ import annotations

import sqlite3

import pytest

from planner_service.domain.world import default_world
from planner_service.service.people import agent_view, duration_models, learned_world
from planner_service.service.store import SCHEMA_VERSION, SQLiteStore


def test_durations_are_kept_once_and_survive_a_reopen(tmp_path):
    path = tmp_path / "t.db"
    store = SQLiteStore(path)
    assert store.add_duration("h1", 5.0, 3.5, mission_id="m1", task_id="place_1_2", start_s=0.0, end_s=5.0)
    assert not store.add_duration("h1", 5.0, 3.5, mission_id="m1", task_id="place_1_2")  # a resumed mission's repeat
    assert store.add_duration("h1", 4.8, 3.4, mission_id="m2", task_id="place_1_2")
    store.close()
    store = SQLiteStore(path)
    rows = store.durations("h1")
    assert [(r.mission_id, r.took_s, r.mean_s) for r in rows] == [("m1", 5.0, 3.5), ("m2", 4.8, 3.4)]
    assert rows[0].start_s == 0.0 and rows[1].start_s is None
    assert store.reset_durations("h1") == 2 and store.durations() == []
    store.close()


def test_the_model_is_the_worlds_prior_updated_by_the_store(tmp_path):
    world = default_world()
    store = SQLiteStore(tmp_path / "t.db")
    empty = agent_view(world, store, "h1")
    assert empty is not None and empty["model"]["observations"] == 0 and empty["preferences"] == []
    assert empty["model"]["prior"] == empty["model"]["posterior"]
    for i in range(6):
        store.add_duration("h1", 7.0, 5.0, mission_id="m1", task_id=f"t{i}")
    store.add_duration("r1", 7.0, 5.0, mission_id="m1", task_id="t0")  # an arm's: not learned
    models = duration_models(store, world)
    assert set(models) == {"h1"} and len(models["h1"].observations) == 6
    assert models["h1"].pace() == pytest.approx(1.4, rel=0.1)
    view = agent_view(world, store, "h1")
    assert view is not None and view["model"]["observations"] == 6
    assert view["model"]["posterior"]["mu"] > view["model"]["prior"]["mu"] + 0.2
    arm = agent_view(world, store, "r1")
    assert arm is not None and arm["kind"] == "manipulator" and arm["model"]["posterior"] is None
    assert agent_view(world, store, "nobody") is None
    assert learned_world(world, store).agent("h1").duration_model.learned
    store.close()


def test_a_schema_2_database_gains_the_durations_and_keeps_the_rest(tmp_path):
    path = tmp_path / "v2.db"
    store = SQLiteStore(path)
    store.ensure_conversation("c1", "alice")
    store.close()
    db = sqlite3.connect(path)
    db.execute("DROP TABLE duration_observations")
    db.execute("PRAGMA user_version = 2")
    db.commit()
    db.close()
    store = SQLiteStore(path)
    assert store.conversation_owners(["c1"]) == {"c1": "alice"}
    assert store.add_duration("h1", 4.0, 3.5, mission_id="m", task_id="t")
    store.close()
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION == 6
    db.close()
