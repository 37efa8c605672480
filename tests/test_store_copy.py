"""`tessera db copy`: a used SQLite store into an empty PostgreSQL database (and back), every table,
every row as it was, the sequences carried on; a target that holds anything, a source a service
holds, or the same database twice is refused in words, and nothing is copied. Real files, the
session's real cluster."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys

import pytest
from test_store_contract import HOLDER, child_env
from test_store_table import old_database

from planner_service.cli import main
from planner_service.domain.status import MissionStatus
from planner_service.service.store import SCHEMA_VERSION, open_store
from planner_service.service.store.migrations import TABLES

EXIT_CANNOT = 2


def a_used_store(path) -> None:
    """Some of everything a service keeps, and a pruned mission (its events' numbers are not reused)."""
    store = open_store(path)
    store.ensure_conversation("c1", "alice")
    store.ensure_conversation("c-old")
    store.add_message("c1", "user", "Build the letter L — ✓")
    store.add_message("ghost", "user", "a message of a conversation never made (SQLite never checked)")
    for i, status in enumerate([MissionStatus.DONE, MissionStatus.EXECUTING, MissionStatus.PLANNED]):
        store.add_mission(f"m{i}", "c1", f"Build {i}", status, {"spec": i, "x": 1 / 3}, {"plan": [i, None]})
        for j in range(3):
            store.append_event(f"m{i}", "task", {"n": j}, task_id=f"t{j}", agent_id="r1", event="done")
        store.append_event(f"m{i}", "plan_update", {"revision": 1}, event="revision 1")
    store.set_current_mission("c1", "m2")
    store.set_table_pose({"block_id": "b01", "moved_by": "r1", "position_m": [0.1, 0.2, 0.02]}, mission_id="m1", version=2**33)
    store.add_duration("h1", 1 / 7, 3.5, mission_id="m1", task_id="t1", start_s=0.0, end_s=1 / 7)
    store.add_duration("h1", 4.0, 3.5)
    store.set_conversation_agent("c1", "h1")
    store.add_preference("h1", "part", "I'd rather do the corners — ✓", "standing", rule={"type": "assign", "agent": "h1"}, conversation_id="c1")
    tired = store.add_preference("h1", "tired", "I'm tired", "mission", effort=3.0, mission_id="m1")
    store.withdraw_preferences([tired.id])
    store.add_mission("m9", None, "Build 9", MissionStatus.DONE, None, None)
    store.append_event("m9", "task", {}, task_id="t", agent_id="h1", event="done")
    store.close()
    with sqlite3.connect(path) as db:  # the newest event's mission forgotten: sqlite_sequence stays higher
        db.execute("DELETE FROM events WHERE mission_id = 'm9'")
        db.execute("DELETE FROM missions WHERE id = 'm9'")


def everything(where) -> dict[str, list[tuple]]:
    store = open_store(where, create=False)
    try:
        return {t: [row for batch in store.export_rows(t) for row in batch] for t in TABLES}
    finally:
        store.close()


def copy(capsys, *argv: str) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(["db", "copy", *argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_sqlite_store_is_copied_to_postgresql_whole_and_back(tmp_path, postgres_url, capsys):
    source = tmp_path / "tessera.db"
    a_used_store(source)
    code, out, err = copy(capsys, "--from", str(source), "--to", postgres_url, "--json")
    assert code == 0, err
    report = json.loads(out)
    assert report["rows"] == {
        "conversations": 2,
        "messages": 2,
        "missions": 3,
        "events": 12,
        "table_poses": 1,
        "duration_observations": 2,
        "preferences": 2,
    }
    assert "tessera-test-password" not in out, "the target's password is never printed"
    rows = everything(source)
    assert everything(postgres_url) == rows, "every row as it was: ids, sequence numbers, times, JSON text"
    target = open_store(postgres_url)
    try:
        assert [m.id for m in target.missions(MissionStatus.EXECUTING)] == ["m1"], "what the service resumes"
        assert target.mission("m0").spec == {"spec": 0, "x": 1 / 3} and target.current_mission("c1") == "m2"
        assert target.table_poses()["b01"].version == 2**33
        assert target.conversation_agent("c1") == "h1" and [p.kind for p in target.preferences("h1", withdrawn=True)] == ["part", "tired"]
        assert target.add_preference("h1", "fewer", "fewer", "mission").id == 3, "the preferences' numbers go on"
        # The sequences go on past every number the source handed out (m9's deleted event included).
        highest = max(r[0] for r in rows["events"])
        assert target.append_event("m1", "status", {}) == highest + 2
        target.add_message("c1", "assistant", "next")
        assert target.messages("c1")[-1]["content"] == "next"
        target.add_mission("m10", None, "Build 10", MissionStatus.PLANNED, None, None)
        assert target.mission_page(1)[0][0].id == "m10", "newer than every copied mission"
    finally:
        target.close()
    # And back, into a new file: the same rows again.
    back = tmp_path / "back.db"
    code, out, err = copy(capsys, "--from", postgres_url, "--to", str(back))
    assert code == 0, err
    said = " ".join(out.split())  # the console wraps it at the width of a pipe
    assert said.startswith("copied postgresql://tessera:***@") and said.endswith(
        f"to {back}: 2 conversations, 3 messages, 4 missions, 13 events, 1 block pose, 2 duration observations, 3 preferences"
    ), said
    again = everything(back)
    grown = ("missions", "events", "messages", "preferences")  # what the target was given after the copy
    assert {t: r for t, r in again.items() if t not in grown} == {t: r for t, r in rows.items() if t not in grown}
    assert again["missions"][:3] == rows["missions"] and again["events"][:12] == rows["events"]
    assert again["preferences"][:2] == rows["preferences"]


def test_a_copy_into_a_store_that_holds_anything_is_refused_and_copies_nothing(tmp_path, postgres_url, capsys):
    source = tmp_path / "tessera.db"
    a_used_store(source)
    assert copy(capsys, "--from", str(source), "--to", postgres_url)[0] == 0
    before = everything(postgres_url)
    code, out, err = copy(capsys, "--from", str(source), "--to", postgres_url)
    assert code == EXIT_CANNOT and out == ""
    line = err.strip()
    assert len(line.splitlines()) == 1 and "Traceback" not in err, err
    assert line.startswith("cannot copy: the target postgresql://tessera:***@") and "is not empty (2 conversations" in line
    assert everything(postgres_url) == before, "nothing was copied twice or mixed"


def test_a_source_a_service_holds_or_that_is_not_there_is_refused(tmp_path, postgres_url, capsys):
    source = tmp_path / "tessera.db"
    a_used_store(source)
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(source)], env=child_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        code, _, err = copy(capsys, "--from", str(source), "--to", postgres_url)
        assert code == EXIT_CANNOT and "in use by another Tessera service" in err and f"pid {holder.pid}" in err, err
    finally:
        holder.kill()
        holder.wait(timeout=10)
    code, _, err = copy(capsys, "--from", str(tmp_path / "missing.db"), "--to", postgres_url)
    assert code == EXIT_CANNOT and "there is no database" in err and not (tmp_path / "missing.db").exists()
    code, _, err = copy(capsys, "--from", str(source), "--to", str(source))
    assert code == EXIT_CANNOT and "the same database" in err
    store = open_store(postgres_url)
    assert store.row_counts() == dict.fromkeys(TABLES, 0)
    store.close()


def test_an_old_sqlite_store_is_migrated_then_copied(tmp_path, postgres_url, capsys):
    source = tmp_path / "old.db"
    old_database(source)  # schema 0, poses per mission (tests/test_store_table.py)
    code, out, err = copy(capsys, "--from", str(source), "--to", postgres_url, "--json")
    assert code == 0, err
    assert json.loads(out)["rows"]["table_poses"] == 3 and json.loads(out)["rows"]["missions"] == 3
    with sqlite3.connect(source) as db:
        assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION


@pytest.mark.parametrize("argv", [["--from", "a.db"], ["--to", "b.db"], []])
def test_both_ends_are_needed(argv, capsys):
    with pytest.raises(SystemExit) as exited:
        main(["db", "copy", *argv])
    assert exited.value.code == EXIT_CANNOT and "required" in capsys.readouterr().err
