"""Issue 23, finding 6: the store fails safe. `tessera serve` as a real subprocess on a real SQLite
file: a damaged copy, a read-only mount (the tests run as root, so a chmod would not stop them: a
tmpfs or a bind mount remounted read-only, in a private mount namespace of the service's own, via
`unshare -m`), a full tmpfs, and two services on one file. Each refusal is one line that names the
file, never a traceback; a full disk answers 507 in words and loses nothing stored."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest
from conftest import ROOT

from planner_service.domain.status import MissionStatus
from planner_service.service.store import SQLiteStore, StoreError, StoreLocked, lock_path

ENV = {**os.environ, "PYTHONPATH": str(ROOT), "TESSERA_TIME_LIMIT_S": "2", "TESSERA_OFFLOAD_WORKERS": "1"}
TESSERA = [sys.executable, "-m", "planner_service.cli"]
EXIT_CANNOT = 2


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve_args(db: Path | str) -> list[str]:
    return [*TESSERA, "serve", "--port", str(free_port()), "--db", str(db),
            "--zenoh-listen", f"tcp/127.0.0.1:{free_port()}"]


def refused(command: list[str], timeout_s: float = 60) -> str:
    """The one line a start that must fail printed (it must fail, on stderr, with exit code 2)."""
    done = subprocess.run(command, env=ENV, cwd=ROOT, capture_output=True, text=True, timeout=timeout_s)
    assert done.returncode == EXIT_CANNOT, (done.returncode, done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    return lines[0]


def wait_up(base: str, proc: subprocess.Popen, timeout_s: float = 60) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, f"the service exited: {proc.communicate(timeout=5)}"
        try:
            if httpx.get(f"{base}/readyz", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise AssertionError("the service never became ready")


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


def _namespaces_work() -> str | None:
    """Why a private mount namespace with a tmpfs cannot be had here, or None."""
    if shutil.which("unshare") is None or shutil.which("nsenter") is None:
        return "unshare or nsenter (util-linux) is not installed"
    probe = subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt"],
                           capture_output=True, text=True)
    return None if probe.returncode == 0 else f"this machine forbids mount namespaces: {probe.stderr.strip()}"


NO_NAMESPACE = _namespaces_work()
needs_namespace = pytest.mark.skipif(NO_NAMESPACE is not None, reason=str(NO_NAMESPACE))


def in_namespace(mounts: str, command: list[str]) -> list[str]:
    """`command` run in a private mount namespace after the shell lines `mounts`."""
    return ["unshare", "-m", "--propagation", "private", "sh", "-c", f'{mounts} && exec "$@"', "sh", *command]


def a_used_database(path: Path) -> None:
    store = SQLiteStore(path)
    for i in range(40):  # a few pages of rows
        store.add_mission(f"m-{i:08d}", None, "Build the letter L " + "x" * 400, MissionStatus.DONE, {"n": i}, None)
    store.close()


# --- a damaged file -----------------------------------------------------------------------------------


def test_a_damaged_database_is_refused_at_start_in_one_line_naming_the_file(tmp_path):
    good = tmp_path / "good.db"
    a_used_database(good)
    with sqlite3.connect(good) as db:  # every row in the main file, none left in the WAL
        db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        page = db.execute("PRAGMA page_size").fetchone()[0]
        pages = db.execute("PRAGMA page_count").fetchone()[0]
    assert pages >= 4
    damaged = tmp_path / "damaged.db"
    shutil.copy(good, damaged)
    with open(damaged, "r+b") as f:  # a page of the missions table overwritten with junk
        f.seek(page * (pages - 2))
        f.write(bytes(range(256)) * (page // 256))
    line = refused(serve_args(damaged))
    assert line.startswith("cannot serve: ") and str(damaged) in line, line
    with pytest.raises(StoreError, match=str(damaged)):
        SQLiteStore(damaged)
    SQLiteStore(good).close()  # the original is fine


# --- a path that cannot be opened ----------------------------------------------------------------------


@needs_namespace
def test_a_database_on_a_read_only_mount_is_refused_in_one_line_naming_the_path(tmp_path):
    mount = tmp_path / "ro"
    mount.mkdir()
    # A read-only tmpfs: the database's folder cannot even be made.
    line = refused(in_namespace(f"mount -t tmpfs -o ro,size=1m tmpfs {mount}", serve_args(mount / "var" / "tessera.db")))
    assert line.startswith("cannot serve: ") and str(mount / "var" / "tessera.db") in line, line
    assert "Read-only file system" in line, line
    # A database that exists, on a bind mount remounted read-only: it cannot be locked or written.
    data = tmp_path / "data"
    data.mkdir()
    a_used_database(data / "tessera.db")
    binds = f"mount --bind {data} {mount} && mount -o remount,bind,ro {mount}"
    line = refused(in_namespace(binds, serve_args(mount / "tessera.db")))
    assert line.startswith("cannot serve: ") and str(mount / "tessera.db") in line and "Read-only" in line, line
    assert SQLiteStore(data / "tessera.db").missions()[0].id == "m-00000000", "nothing was lost"


def test_a_database_path_that_is_a_folder_is_refused_in_one_line(tmp_path):
    folder = tmp_path / "tessera.db"
    folder.mkdir()
    line = refused(serve_args(folder))
    assert line.startswith("cannot serve: ") and str(folder) in line, line


# --- a full disk ---------------------------------------------------------------------------------------


@needs_namespace
def test_a_full_disk_answers_507_in_words_and_loses_nothing(tmp_path):
    mount = tmp_path / "small"
    mount.mkdir()
    port = free_port()
    command = [*TESSERA, "serve", "--port", str(port), "--db", str(mount / "tessera.db"),
               "--zenoh-listen", f"tcp/127.0.0.1:{free_port()}"]
    proc = subprocess.Popen(in_namespace(f"mount -t tmpfs -o size=2m tmpfs {mount}", command), env=ENV, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    base = f"http://127.0.0.1:{port}"
    try:
        wait_up(base, proc)
        first = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter L within the grid"}, timeout=60)
        assert first.status_code == 200, first.text
        # Fill the service's tmpfs from inside its namespace.
        subprocess.run(["nsenter", "-t", str(proc.pid), "-m", "sh", "-c", f"dd if=/dev/zero of={mount}/filler bs=64k"],
                       capture_output=True, check=False)
        answers = []
        for _ in range(30):
            r = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter T"}, timeout=60)
            answers.append(r.status_code)
            if r.status_code != 200:
                break
        assert answers[-1] == 507 and 500 not in answers, answers
        error = r.json()["error"]
        assert error["kind"] == "insufficient_storage", error
        assert "disk is full" in error["message"] and str(mount / "tessera.db") in error["message"], error
        # Space again: the service goes on, and what it stored before is there.
        subprocess.run(["nsenter", "-t", str(proc.pid), "-m", "rm", f"{mount}/filler"], check=True)
        again = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter T"}, timeout=60)
        assert again.status_code == 200, again.text
        listed = {m["id"] for m in httpx.get(f"{base}/v1/missions", timeout=10).json()["missions"]}
        assert first.json()["mission_id"] in listed and again.json()["mission_id"] in listed
    finally:
        stop(proc)
    err = proc.stderr.read() if proc.stderr else ""
    assert "Traceback" not in err, err


# --- two services, one file ------------------------------------------------------------------------------


def test_a_second_service_on_the_same_database_refuses_in_one_line_and_a_killed_one_leaves_no_lock(tmp_path):
    db = tmp_path / "tessera.db"
    args = serve_args(db)
    port = args[args.index("--port") + 1]
    first = subprocess.Popen(args, env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_up(f"http://127.0.0.1:{port}", first)
        line = refused(serve_args(db))
        assert line.startswith("cannot serve: ") and str(db) in line and f"pid {first.pid}" in line, line
        with pytest.raises(StoreLocked):
            SQLiteStore(db, exclusive=True)
        SQLiteStore(db).close()  # a reader (tessera plan --db) is not locked out
        first.send_signal(signal.SIGKILL)  # a crash: the kernel lets go of the lock
        first.wait(timeout=10)
        assert lock_path(db).exists()
        SQLiteStore(db, exclusive=True).close()
    finally:
        stop(first)
    second_args = serve_args(db)
    second = subprocess.Popen(second_args, env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_up(f"http://127.0.0.1:{second_args[second_args.index('--port') + 1]}", second)
    finally:
        stop(second)


def follow_to_the_end(base: str, mission: str) -> dict:
    """The mission's SSE stream, read in a thread: its last event, `status`, lands in the dict (with
    the thread under "thread", to join). It returns once the stream is open and has sent the log so
    far, so that it hears what happens next (a failure that cannot be stored is only told)."""
    ended: dict = {}
    opened = threading.Event()

    def read() -> None:
        try:
            with httpx.stream("GET", f"{base}/v1/missions/{mission}/events", timeout=120) as stream:
                event = None
                for line in stream.iter_lines():
                    opened.set()
                    if line.startswith("event:"):
                        event = line[6:].strip()
                    elif line.startswith("data:") and event == "status":
                        ended.update(json.loads(line[5:]))
                        return
        finally:
            opened.set()

    ended["thread"] = threading.Thread(target=read, daemon=True)
    ended["thread"].start()
    assert opened.wait(30), "the mission's stream never opened"
    return ended


@needs_namespace
def test_a_full_disk_in_a_mission_thread_fails_the_mission_in_words_and_keeps_the_service(tmp_path):
    """The disk fills while a mission executes (its events cannot be logged): the mission stops,
    failed with the store's words, not an internal error; the HTTP answers meanwhile are 507s; once
    there is room, the failure is stored and the service plans and executes again."""
    mount = tmp_path / "small"
    mount.mkdir()
    port, zport = free_port(), free_port()
    endpoint = f"tcp/127.0.0.1:{zport}"
    command = [*TESSERA, "serve", "--port", str(port), "--db", str(mount / "tessera.db"), "--zenoh-listen", endpoint]
    proc = subprocess.Popen(in_namespace(f"mount -t tmpfs -o size=2m tmpfs {mount}", command), env=ENV, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    base = f"http://127.0.0.1:{port}"
    workers = []
    try:
        wait_up(base, proc)
        # Workers outside the service's namespace: their logs are not on the full disk.
        for kind, agent in (("manipulator", "r1"), ("human", "h1")):
            workers.append(subprocess.Popen([sys.executable, "-m", "agents.worker", kind, "--id", agent,
                                             "--zenoh-connect", endpoint, "--speed", "2", "--no-safety"], env=ENV, cwd=ROOT,
                                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 90
        while {"r1", "h1"} - {a["id"] for a in httpx.get(f"{base}/v1/agents", timeout=10).json()["agents"]
                             if a.get("profile")}:
            assert time.monotonic() < deadline, "the workers never joined"
            time.sleep(0.5)
        mission = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter L within the grid"},
                             timeout=60).json()["mission_id"]
        assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
        while httpx.get(f"{base}/v1/missions/{mission}", timeout=10).json()["progress"]["done"] < 1:
            assert time.monotonic() < deadline + 60, "the mission never got going"
            time.sleep(0.3)
        ended = follow_to_the_end(base, mission)  # opened before the disk fills
        subprocess.run(["nsenter", "-t", str(proc.pid), "-m", "sh", "-c", f"dd if=/dev/zero of={mount}/filler bs=64k"],
                       capture_output=True, check=False)
        r = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter T"}, timeout=60)
        assert r.status_code == 507 and "disk is full" in r.json()["error"]["message"], r.text
        # The mission's next events find the disk full: it stops, and its stream says so in words,
        # though the failure itself cannot be stored yet.
        ended["thread"].join(timeout=60)
        assert ended.get("status") == MissionStatus.FAILED and "disk is full" in ended["message"], ended
        subprocess.run(["nsenter", "-t", str(proc.pid), "-m", "rm", f"{mount}/filler"], check=True)
        deadline = time.monotonic() + 30
        while (view := httpx.get(f"{base}/v1/missions/{mission}", timeout=10).json())["status"] != "failed":
            assert time.monotonic() < deadline, view["status"]
            time.sleep(0.5)
        assert "disk is full" in view["message"] and "internal error" not in view["message"], view["message"]
        again = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter T"}, timeout=60)
        assert again.status_code == 200, again.text
    finally:
        for w in workers:
            w.terminate()
        for w in workers:
            w.wait(timeout=20)
        stop(proc)
    err = proc.stderr.read() if proc.stderr else ""
    assert "Traceback" not in err, err[-3000:]
