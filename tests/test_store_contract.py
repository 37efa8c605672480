"""The store's contract (service/store/interface.py), the same tests on both backends: a real
SQLite file, and a real PostgreSQL database on the session's throwaway cluster (conftest.py,
bench/pg_cluster.py). Every operation the service uses, what survives a close and reopen (what a
restarted service resumes from), many threads on one store and two connections on one database,
the exclusive open of a service (a second process refused, a killed holder leaving no lock), the
schema's versions from each older one, and the errors in one line."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from planner_service.domain.status import MissionStatus
from planner_service.service.store import (
    SCHEMA_VERSION,
    StoreError,
    StoreLocked,
    StoreUnavailable,
    open_store,
)
from planner_service.service.store import sql as sql_module
from planner_service.service.store.migrations import MIGRATIONS
from planner_service.store_location import StoreLocation

BACKENDS = ["sqlite", "postgresql"]


@pytest.fixture(params=BACKENDS)
def where(request, tmp_path) -> str:
    """Where a new store goes: a file that does not exist yet, or an empty PostgreSQL database."""
    if request.param == "sqlite":
        return str(tmp_path / "tessera.db")
    return request.getfixturevalue("postgres_url")


@pytest.fixture
def store(where):
    s = open_store(where)
    yield s
    s.close()


def schema_version(where: str) -> int:
    """The version the database records, read past the store."""
    if StoreLocation.parse(where).is_postgres:
        import psycopg

        with psycopg.connect(where) as db:
            return db.execute("SELECT MAX(version) FROM schema_version").fetchone()[0]
    with sqlite3.connect(where) as db:
        return db.execute("PRAGMA user_version").fetchone()[0]


def at_version(where: str, version: int) -> None:
    """A database as a Tessera of schema `version` left it: the first `version` migrations applied,
    and a conversation in it from then."""
    if StoreLocation.parse(where).is_postgres:
        import psycopg

        with psycopg.connect(where, autocommit=True) as db:
            db.execute("CREATE TABLE schema_version (version INTEGER PRIMARY KEY, summary TEXT NOT NULL, applied TIMESTAMPTZ NOT NULL DEFAULT now())")
            for m in MIGRATIONS[:version]:
                for statement in m.postgresql:
                    db.execute(statement)
                db.execute("INSERT INTO schema_version(version, summary) VALUES (%s, %s)", (m.version, m.summary))
            if version >= 1:
                db.execute("INSERT INTO conversations(id, created) VALUES ('c-old', 1.0)")
        return
    db = sqlite3.connect(where, isolation_level=None)
    db.row_factory = sqlite3.Row
    for m in MIGRATIONS[:version]:
        for step in m.sqlite:
            step(db) if callable(step) else db.execute(step)
    db.execute(f"PRAGMA user_version = {version}")
    if version >= 1:
        db.execute("INSERT INTO conversations(id, created) VALUES ('c-old', 1.0)")
    db.close()


# --- every operation ---------------------------------------------------------------------------------


def test_conversations_and_their_messages(store):
    store.ensure_conversation("c1", "alice")
    store.ensure_conversation("c1", "bob")  # made once, owned by its first caller for good
    store.ensure_conversation("c2")
    assert store.conversation_exists("c1") and not store.conversation_exists("c3")
    assert store.conversation_owners(["c1", "c2", "c3"]) == {"c1": "alice", "c2": None}
    assert store.conversation_owners([]) == {}
    assert store.pending("c1") is None, "nothing asked yet"
    store.set_pending("c1", {"offers": [{"change": "a smaller L", "mission": "Build a small L"}]})
    assert store.pending("c1") == {"offers": [{"change": "a smaller L", "mission": "Build a small L"}]}
    store.set_pending("c1", None)  # every answer replaces what is pending
    assert store.pending("c1") is None and store.pending("c3") is None
    for i, role in enumerate(["user", "assistant", "user"]):
        store.add_message("c1", role, f"turn {i} — ünïcode ✓", mission_id="m1" if i else None)
    assert store.messages("c1") == [
        {"role": "user", "content": "turn 0 — ünïcode ✓", "mission_id": None},
        {"role": "assistant", "content": "turn 1 — ünïcode ✓", "mission_id": "m1"},
        {"role": "user", "content": "turn 2 — ünïcode ✓", "mission_id": "m1"},
    ]
    assert store.messages("c2") == []
    assert store.current_mission("c1") is None and store.current_mission("nope") is None
    store.set_current_mission("c1", "m1")
    assert store.current_mission("c1") == "m1"


def test_missions_their_plans_statuses_and_order(store, monkeypatch):
    spec, plan = {"target": {"text": "L"}, "cells": [[1, 2], [1, 3]]}, {"schedule": {"makespan_s": 12.5}, "x": 1 / 3}
    store.add_mission("m1", "c1", "Build the letter L", MissionStatus.PLANNED, spec, plan)
    store.add_mission("m2", None, "Build the letter T", MissionStatus.QUEUED, None, None, message="waiting")
    row = store.mission("m1")
    assert (row.id, row.conversation_id, row.text, row.status, row.message) == ("m1", "c1", "Build the letter L", MissionStatus.PLANNED, "")
    assert row.spec == spec and row.plan == plan and row.created == row.updated
    assert store.mission("m2").spec is None and store.mission("m2").message == "waiting"
    assert store.mission("nope") is None
    store.update_plan("m1", "Build the letter L, slowly", {"v": 2}, {"v": 2})
    store.set_status("m1", MissionStatus.EXECUTING, "running")
    row = store.mission("m1")
    assert (row.text, row.spec, row.plan, row.status, row.message) == (
        "Build the letter L, slowly",
        {"v": 2},
        {"v": 2},
        MissionStatus.EXECUTING,
        "running",
    )
    assert row.updated >= row.created
    assert [m.id for m in store.missions(MissionStatus.EXECUTING)] == ["m1"]
    assert [m.id for m in store.missions(MissionStatus.DONE)] == []
    # Ties of the clock: the order they were added, oldest first, or newest first in a page.
    monkeypatch.setattr(sql_module, "_now", lambda: 2e9)
    for i in range(3, 8):
        store.add_mission(f"m{i}", None, "Build an I", MissionStatus.DONE, None, None)
    assert [m.id for m in store.missions()] == ["m1", "m2", "m3", "m4", "m5", "m6", "m7"]
    page, total = store.mission_page(3)
    assert [m.id for m in page] == ["m7", "m6", "m5"] and total == 7
    page, total = store.mission_page(3, offset=5)
    assert [m.id for m in page] == ["m2", "m1"] and total == 7


def test_prune_keeps_the_newest_and_the_running_and_never_the_table(store):
    statuses = [MissionStatus.EXECUTING, MissionStatus.QUEUED, MissionStatus.DONE, MissionStatus.FAILED, MissionStatus.DONE, MissionStatus.PLANNED]
    for i, status in enumerate(statuses):
        store.add_mission(f"m{i}", None, "Build an L", status, None, None)
        store.append_event(f"m{i}", "status", {"status": status.value})
        store.set_table_pose({"block_id": f"b{i}", "moved_by": "r1"}, mission_id=f"m{i}", version=i + 1)
        time.sleep(0.002)  # distinct clock readings on any machine
    assert store.prune(keep=2) == 2  # m2 and m3 go; m0 executing and m1 queued stay, m4 and m5 are the newest
    assert [m.id for m in store.missions()] == ["m0", "m1", "m4", "m5"]
    assert store.events("m2") == [] and store.events("m3") == [] and len(store.events("m4")) == 1
    assert set(store.table_poses()) == {f"b{i}" for i in range(6)}
    assert store.prune(keep=10) == 0


def test_the_event_log_keeps_each_task_event_once_and_counts_on(store):
    first = store.append_event("m1", "task", {"event": "done", "n": 1}, task_id="place_1_2", agent_id="r1", event="done")
    again = store.append_event("m1", "task", {"event": "done", "n": 2}, task_id="place_1_2", agent_id="r1", event="done")
    assert isinstance(first, int) and again is None, "a task event the bus delivered twice is logged once"
    other = store.append_event("m2", "task", {"event": "done"}, task_id="place_1_2", agent_id="r1", event="done")
    plans = [store.append_event("m1", "plan_update", {"revision": 1}, event="revision 1") for _ in range(2)]
    assert all(isinstance(s, int) for s in [other, *plans]), "other missions' events, and every other kind, are new"
    assert first < other < plans[0] < plans[1]
    log = store.events("m1")
    assert [(e["kind"], e["seq"]) for e in log] == [("task", first), ("plan_update", plans[0]), ("plan_update", plans[1])]
    assert log[0] == {"seq": first, "kind": "task", "event": "done", "n": 1}, "the payload as first logged"
    assert [e["seq"] for e in store.events("m1", after=plans[0])] == [plans[1]]
    assert store.events("nope") == []


def test_the_table_takes_each_blocks_last_pose(store):
    pose = {"block_id": "b01", "position_m": [0.1, -0.2, 0.02], "moved_by": "r1"}
    store.set_table_pose(pose, mission_id="m1", version=1)
    store.set_table_pose({**pose, "block_id": "b02"}, mission_id="m1", version=2)
    store.set_table_pose({**pose, "position_m": [0.3, 0.3, 0.02], "moved_by": "observer"}, mission_id=None, version=2**40)
    poses = store.table_poses()
    assert list(poses) == ["b01", "b02"]
    b01 = poses["b01"]
    assert (b01.pose["position_m"], b01.moved_by, b01.mission_id, b01.version) == ([0.3, 0.3, 0.02], "observer", None, 2**40)
    assert set(store.table_poses("m1")) == {"b02"}, "a mission's poses are those it moved last"
    store.delete_table_poses(["b02", "b99"])
    assert set(store.table_poses()) == {"b01"}
    store.delete_table_poses([])


def test_durations_are_kept_once_per_task(store):
    assert store.add_duration("h1", 1 / 3, 3.5, mission_id="m1", task_id="t1", start_s=0.0, end_s=1 / 3)
    assert not store.add_duration("h1", 9.0, 9.0, mission_id="m1", task_id="t1"), "a resumed mission's repeat"
    assert store.add_duration("h1", 4.8, 3.4, mission_id="m2", task_id="t1")
    assert store.add_duration("h2", 2.0, 2.5)
    rows = store.durations("h1")
    assert [(r.mission_id, r.task_id, r.took_s, r.mean_s, r.start_s, r.end_s) for r in rows] == [
        ("m1", "t1", 1 / 3, 3.5, 0.0, 1 / 3),
        ("m2", "t1", 4.8, 3.4, None, None),
    ], "floats exactly as written"
    assert [r.agent_id for r in store.durations()] == ["h1", "h1", "h2"]
    assert store.reset_durations("h1") == 2 and store.reset_durations("h1") == 0
    assert [r.agent_id for r in store.durations()] == ["h2"]


def test_the_person_a_conversation_speaks_for(store):
    store.ensure_conversation("c1")
    assert store.conversation_agent("c1") is None and store.conversation_agent("nope") is None
    store.set_conversation_agent("c1", "h1")
    store.set_conversation_agent("c1", "h2")  # "I'm h2" later: the last one said
    assert store.conversation_agent("c1") == "h2"
    store.set_pending("c1", {"kind": "question"})
    assert store.conversation_agent("c1") == "h2" and store.pending("c1") == {"kind": "question"}, "apart from what is pending"


def test_preferences_are_numbered_kept_withdrawn_with_when_and_bound_once(store, monkeypatch):
    rule = {"type": "assign", "agent": "h1", "selector": {"kind": "corners"}, "note": "ünïcode ✓"}
    corners = store.add_preference("h1", "part", "I'd rather do the corners", "standing", rule=rule, conversation_id="c1")
    tired = store.add_preference("h1", "tired", "I'm tired", "mission", effort=3.0, mission_id="m1")
    other = store.add_preference("h2", "fewer", "give me fewer blocks", "mission")
    assert corners.id < tired.id < other.id, "numbers only grow"
    assert (corners.agent_id, corners.kind, corners.rule, corners.effort, corners.words, corners.scope) == (
        "h1",
        "part",
        rule,
        None,
        "I'd rather do the corners",
        "standing",
    )
    assert (corners.mission_id, corners.conversation_id, corners.withdrawn) == (None, "c1", None)
    assert (tired.rule, tired.effort, tired.mission_id) == (None, 3.0, "m1")
    assert store.preferences("h1") == [corners, tired], "as added, oldest first"
    assert [p.id for p in store.preferences()] == [corners.id, tired.id, other.id]
    assert store.preferences("nobody") == []
    store.bind_preferences([other.id, tired.id], "m2")  # the next mission: only one not bound yet takes it
    store.bind_preferences([], "m3")
    assert [p.mission_id for p in store.preferences()] == [None, "m1", "m2"]
    monkeypatch.setattr(sql_module, "_now", lambda: 2e9)
    assert store.withdraw_preferences([tired.id, other.id, 10**9]) == 2
    assert store.withdraw_preferences([tired.id]) == 0, "withdrawn once"
    assert store.withdraw_preferences([]) == 0
    assert store.preferences("h1") == [corners] and store.preferences("h2") == []
    kept = store.preferences(withdrawn=True)
    assert [(p.id, p.withdrawn) for p in kept] == [(corners.id, None), (tired.id, 2e9), (other.id, 2e9)], "withdrawn, not deleted"
    again = store.add_preference("h1", "tired", "I'm tired", "mission", effort=3.0)
    assert again.id > other.id, "a number is never given twice"


# --- what a restarted service reads back -------------------------------------------------------------


def test_everything_written_is_there_after_a_reopen_and_on_another_connection(where):
    store = open_store(where, exclusive=True)
    assert store.fresh, "a new store: nothing of a previous run to resume"
    store.ensure_conversation("c1", "alice")
    store.add_message("c1", "user", "Build the letter L")
    store.set_current_mission("c1", "m1")
    store.add_mission("m1", "c1", "Build the letter L", MissionStatus.EXECUTING, {"s": 1}, {"p": 1})
    store.add_mission("m2", "c1", "Build the letter T", MissionStatus.QUEUED, {"s": 2}, {"p": 2})
    seq = store.append_event("m1", "task", {"event": "started"}, task_id="t1", agent_id="r1", event="started")
    store.set_table_pose({"block_id": "b01", "moved_by": "r1"}, mission_id="m1", version=7)
    store.add_duration("h1", 5.0, 3.5, mission_id="m1", task_id="t2")
    store.set_conversation_agent("c1", "h1")
    said = store.add_preference("h1", "tired", "I'm tired", "mission", effort=3.0, mission_id="m1", conversation_id="c1")
    reader = open_store(where, create=False)  # `tessera plan --db` beside the running service
    assert not reader.fresh and [m.id for m in reader.missions(MissionStatus.EXECUTING)] == ["m1"]
    reader.close()
    store.close()
    store = open_store(where, exclusive=True)
    try:
        assert not store.fresh, "a previous run's store: its workers may be reconnecting"
        assert [m.id for m in store.missions(MissionStatus.EXECUTING)] == ["m1"], "what the restart resumes"
        assert [m.id for m in store.missions(MissionStatus.QUEUED)] == ["m2"]
        assert store.conversation_owners(["c1"]) == {"c1": "alice"} and store.current_mission("c1") == "m1"
        assert store.messages("c1") == [{"role": "user", "content": "Build the letter L", "mission_id": None}]
        assert store.events("m1") == [{"seq": seq, "kind": "task", "event": "started"}]
        assert store.append_event("m1", "task", {}, task_id="t1", agent_id="r1", event="started") is None
        assert store.append_event("m1", "task", {}, task_id="t1", agent_id="r1", event="done") > seq
        assert store.table_poses()["b01"].version == 7
        assert not store.add_duration("h1", 5.0, 3.5, mission_id="m1", task_id="t2")
        assert store.conversation_agent("c1") == "h1" and store.preferences("h1") == [said]
    finally:
        store.close()
    assert schema_version(where) == SCHEMA_VERSION


def test_many_threads_on_one_store_and_two_connections_on_one_database(where):
    """The service's HTTP and mission threads share one store; `tessera agents reset` or a reader
    may write beside it on a connection of its own."""
    one, two = open_store(where), open_store(where)
    seqs: list[int | None] = []
    errors: list[BaseException] = []
    lock = threading.Lock()

    def work(store, n: int) -> None:
        try:
            for i in range(40):
                got = store.append_event("m1", "task", {"i": i}, task_id=f"t{i % 20}", agent_id="r1", event="done")
                store.append_event("m1", "plan_update", {"n": n, "i": i}, event=f"{n}-{i}")
                store.ensure_conversation("c-shared", f"owner-{n}")
                store.add_duration("h1", 1.0, 1.0, mission_id="m1", task_id=f"t{i % 10}")
                with lock:
                    seqs.append(got)
        except BaseException as exc:  # noqa: BLE001 (reported below, with the thread's error)
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(one if n % 2 else two, n)) for n in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    try:
        assert not errors, errors[:3]
        kept = [s for s in seqs if s is not None]
        assert len(kept) == 20 and len(set(kept)) == 20, "each of the 20 task events once, whoever logged it first"
        log = one.events("m1")
        assert len(log) == 20 + 6 * 40 and len({e["seq"] for e in log}) == len(log)
        assert [e["seq"] for e in log] == sorted(e["seq"] for e in log)
        assert len(two.durations("h1")) == 10
        assert len(one.conversation_owners(["c-shared"])) == 1
    finally:
        one.close()
        two.close()


# --- one service per database ------------------------------------------------------------------------

HOLDER = """
import sys, time
from planner_service.service.store import open_store
store = open_store(sys.argv[1], exclusive=True)
print("held", flush=True)
time.sleep(120)
"""


def child_env() -> dict[str, str]:
    """This test's own import path, for the processes it starts (the package, and psycopg wherever it is)."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}


def test_a_second_service_is_refused_in_words_and_a_killed_one_leaves_no_lock(where):
    held = open_store(where, exclusive=True)
    second = open_store(where, exclusive=True)  # the same process: an app whose lifespan runs twice shares it
    second.close()
    held.close()
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, where], env=child_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(StoreLocked) as refused:
            open_store(where, exclusive=True)
        said = str(refused.value)
        assert "in use by another Tessera service" in said and f"pid {holder.pid}" in said and "\n" not in said, said
        assert str(StoreLocation.parse(where)) in said and "tessera-test-password" not in said
        reader = open_store(where, create=False)  # readers are never locked out
        reader.close()
        holder.send_signal(signal.SIGKILL)  # a crash: the kernel (or the server, with the session) lets go
        holder.wait(timeout=10)
        deadline = time.monotonic() + 10
        while True:
            try:
                open_store(where, exclusive=True).close()
                break
            except StoreLocked:  # PostgreSQL ends the killed session's backend a moment later
                assert time.monotonic() < deadline, "the killed holder's lock stayed"
                time.sleep(0.05)
    finally:
        holder.kill()
        holder.wait(timeout=10)


# --- the schema --------------------------------------------------------------------------------------


@pytest.mark.parametrize("version", range(SCHEMA_VERSION))
def test_a_store_of_each_older_version_is_migrated_and_keeps_what_it_held(where, version):
    at_version(where, version)
    store = open_store(where)
    try:
        assert not store.fresh or version == 0
        if version >= 1:
            assert store.conversation_exists("c-old") and store.conversation_owners(["c-old"]) == {"c-old": None}
            assert store.pending("c-old") is None and store.conversation_agent("c-old") is None, "nothing pending, no one bound"
            store.set_conversation_agent("c-old", "h1")
            assert store.conversation_agent("c-old") == "h1"
        store.ensure_conversation("c-new", "alice")
        assert store.add_duration("h1", 1.0, 1.0, mission_id="m", task_id="t")
        row = store.add_preference("h1", "tired", "I'm tired", "mission", effort=3.0)
        assert store.preferences("h1") == [row] and store.withdraw_preferences([row.id]) == 1
    finally:
        store.close()
    assert schema_version(where) == SCHEMA_VERSION


def test_a_newer_schema_is_refused_and_left_as_it_was(where):
    open_store(where).close()
    if StoreLocation.parse(where).is_postgres:
        import psycopg

        with psycopg.connect(where, autocommit=True) as db:
            db.execute("INSERT INTO schema_version(version, summary) VALUES (%s, 'from the future')", (SCHEMA_VERSION + 1,))
    else:
        with sqlite3.connect(where) as db:
            db.execute(f"PRAGMA user_version = {SCHEMA_VERSION + 1}")
    with pytest.raises(StoreError, match=f"schema version {SCHEMA_VERSION + 1}, newer than this Tessera's"):
        open_store(where)
    assert schema_version(where) == SCHEMA_VERSION + 1


def test_services_opening_a_new_database_at_once_migrate_it_once(where):
    opened, errors = [], []

    def one() -> None:
        try:
            opened.append(open_store(where))
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    threads = [threading.Thread(target=one) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    for s in opened:
        s.close()
    assert not errors and len(opened) == 4, errors
    assert sum(s.fresh for s in opened) >= 1
    if StoreLocation.parse(where).is_postgres:
        import psycopg

        with psycopg.connect(where) as db:
            assert db.execute("SELECT array_agg(version ORDER BY version) FROM schema_version").fetchone()[0] == list(range(1, SCHEMA_VERSION + 1)), (
                "each migration recorded once"
            )


def test_a_reader_never_makes_a_store(where):
    with pytest.raises(StoreError, match="(there is no database|holds no Tessera store)"):
        open_store(where, create=False)
    if not StoreLocation.parse(where).is_postgres:
        assert not os.path.exists(where)
    open_store(where).close()
    open_store(where, create=False).close()


# --- PostgreSQL: a server that goes away, and one that was never there ---------------------------------


def test_a_dropped_connection_fails_one_call_in_words_and_the_next_connects_again(postgres_url):
    import psycopg

    store = open_store(postgres_url)
    try:
        store.add_mission("m1", None, "Build the letter L", MissionStatus.EXECUTING, None, None)
        with psycopg.connect(postgres_url, autocommit=True) as admin:  # what a server restart does to a session
            admin.execute("SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE datname = current_database() AND pid <> pg_backend_pid()")
        with pytest.raises(StoreUnavailable) as lost:
            store.append_event("m1", "task", {}, task_id="t1", agent_id="r1", event="done")
        assert "went away" in str(lost.value) and "\n" not in str(lost.value)
        assert [m.id for m in store.missions()] == ["m1"], "connected again; nothing stored was lost"
        assert store.append_event("m1", "task", {}, task_id="t1", agent_id="r1", event="done") is not None
    finally:
        store.close()


def test_a_server_that_cannot_be_used_is_one_line_naming_it_password_masked(postgres_cluster):
    cases = {
        postgres_cluster.url(password="not-the-password"): "password authentication failed",
        postgres_cluster.url("no_such_database"): 'database "no_such_database" does not exist',
        postgres_cluster.url(port=1): "Connection refused",
    }
    for url, why in cases.items():
        began = time.monotonic()
        with pytest.raises(StoreError) as refused:
            open_store(url)
        said = str(refused.value)
        assert said.startswith(f"cannot open the database {StoreLocation.parse(url)}: ") and why in said, said
        assert "\n" not in said and "not-the-password" not in said and postgres_cluster.url() not in said
        assert time.monotonic() - began < 10
    with pytest.raises(StoreError, match="mysql:// is not a database Tessera can use"):
        open_store("mysql://tessera:secret@127.0.0.1/tessera")


def test_a_url_is_never_taken_for_a_file(tmp_path, monkeypatch):
    from planner_service.service.store import SQLiteStore

    monkeypatch.chdir(tmp_path)
    for url in (
        "postgresql://tessera@127.0.0.1:1/tessera",
        Path("postgresql://tessera@127.0.0.1:1/tessera"),
        "postgres:tessera",
        "sqlite:///var/tessera.db",
    ):
        with pytest.raises(StoreError):
            SQLiteStore(url)
    assert list(tmp_path.iterdir()) == []
