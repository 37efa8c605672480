"""The service and the commands on either store: `--db` (and TESSERA_DB, TESSERA_DB_PATH) take a
path or a postgresql:// URL. In-process (FastAPI's TestClient, an in-memory bus, paced instant
agents in threads) on a real SQLite file and a real PostgreSQL database of the session's cluster:
a mission executing when the service stops resumes when it starts again, every task done once;
`tessera plan --db` and `tessera agents` read a URL; what lives beside the database (the worker
pool that `tessera stop-workers --db` finds) has a folder for a URL too; and a database that
cannot be used is one line and exit code 2, never a traceback or a folder named `postgresql:`."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from scripted import ScriptedAgent

from agents.bus import InMemoryBus
from planner_service.cli import main
from planner_service.domain.status import MissionStatus
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.service.store import open_store
from planner_service.settings import Settings
from planner_service.store_location import StoreLocation

EXIT_CANNOT = 2


@pytest.fixture(params=["sqlite", "postgresql"])
def where(request, tmp_path) -> str:
    if request.param == "sqlite":
        return str(tmp_path / "tessera.db")
    return request.getfixturevalue("postgres_url")


def client_of(where: str, hub, world) -> TestClient:
    return TestClient(create_app(Settings(db_path=where, time_limit_s=5), bus=InMemoryBus(hub), world=world))


def wait_for(check, timeout_s: float = 60, step_s: float = 0.05):
    deadline = time.monotonic() + timeout_s
    while not (got := check()):
        assert time.monotonic() < deadline, "timed out"
        time.sleep(step_s)
    return got


def test_a_mission_executing_when_the_service_stops_resumes_when_it_starts_again(where):
    hub, world, stop = InMemoryBus.Hub(), default_world(), threading.Event()
    team = [ScriptedAgent(InMemoryBus(hub), a.id, a.kind, speed=8.0) for a in world.agents]  # ~0.7 s a task
    for agent in team:
        threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
    try:
        with client_of(where, hub, world) as client:
            wait_for(lambda: set(client.get("/readyz").json().get("agents", [])) >= {"r1", "h1"})
            r = client.post("/v1/chat", json={"message": "Build the letter L within the grid"}).json()
            conversation, mission = r["conversation_id"], r["mission_id"]
            client.post("/v1/chat", json={"message": "go", "conversation_id": conversation})
            wait_for(lambda: client.get(f"/v1/missions/{mission}").json()["progress"]["done"] >= 2)
        assert open_store(where).mission(mission).status == MissionStatus.EXECUTING, "left to resume"
        with client_of(where, hub, world) as client:
            view = wait_for(
                lambda: (v := client.get(f"/v1/missions/{mission}").json())["status"] in ("done", "failed", "cancelled") and v, timeout_s=120
            )
            assert view["status"] == "done", view["message"]
            events = [json.loads(line[5:]) for line in client.get(f"/v1/missions/{mission}/events").text.splitlines() if line.startswith("data:")]
            r = client.post("/v1/chat", json={"message": "status", "conversation_id": conversation})
            assert r.status_code == 200, "the conversation is there too"
    finally:
        stop.set()
    task_events = [(e["task_id"], e["event"]) for e in events if e.get("kind") == "task"]
    assert len(task_events) == len(set(task_events)), "every event is in the log once"
    assigned = {a["task_id"] for a in view["schedule"]["assignments"]}
    assert {t for t, e in task_events if e == "done"} == assigned
    done = [t for agent in team for t in agent.done]
    assert sorted(done) == sorted(assigned), "no task was executed twice, none was left out"


# --- the commands ------------------------------------------------------------------------------------


def run(argv: list[str], capsys) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(text: str) -> str:
    """The one line a refusal printed on stderr (print: never wrapped)."""
    lines = text.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in text, text
    return lines[0]


def said_in_words(text: str) -> str:
    """What the console printed (rich wraps it at the width of a pipe), as one line, and no traceback."""
    assert text.strip() and "Traceback" not in text, text
    return " ".join(text.split())


def a_served_store(where: str) -> None:
    store = open_store(where)
    store.set_table_pose(
        {"block_id": "b01", "position_m": [0.0, 0.0, 0.02], "quaternion_wxyz": [1, 0, 0, 0], "moved_by": "r1"}, mission_id=None, version=1
    )
    for i in range(4):
        store.add_duration("h1", 6.0, 4.0, mission_id="m1", task_id=f"t{i}")
    store.close()


def test_plan_and_agents_read_a_services_store_by_url_or_path(where, capsys):
    a_served_store(where)
    code, out, err = run(["plan", "Build the letter T", "--db", where, "--time-limit", "2", "--json"], capsys)
    assert code == 0, err
    assert json.loads(out)["target"]["text"] == "T"
    code, out, err = run(["agents", "show", "h1", "--db", where, "--json"], capsys)
    assert code == 0 and json.loads(out)["model"]["observations"] == 4, out + err
    code, out, err = run(["agents", "reset", "h1", "--db", where, "--json"], capsys)
    assert code == 0 and json.loads(out)["observations_forgotten"] == 4, out + err


def test_a_reader_of_a_database_without_a_store_says_so_and_makes_none(where, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(["plan", "Build the letter T", "--db", where, "--time-limit", "2"], capsys)
    assert code == EXIT_CANNOT
    said = said_in_words(out + err)
    assert "there is no database" in said or "holds no Tessera store" in said, said
    assert not Path(where).exists() or StoreLocation.parse(where).is_postgres


def test_a_database_that_cannot_be_used_is_one_line_and_exit_2(postgres_cluster, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where a URL taken for a path would make its folder
    serve = ["serve", "--port", "1", "--zenoh-listen", "tcp/127.0.0.1:1"]
    for url, why in (
        (postgres_cluster.url(password="wrong-password"), "password authentication failed"),
        (postgres_cluster.url(port=1), "Connection refused"),
        (postgres_cluster.url("no_such_database"), "does not exist"),
    ):
        code, out, err = run([*serve, "--db", url], capsys)
        said = one_line(out + err)
        assert code == EXIT_CANNOT and said.startswith("cannot serve: cannot open the database postgresql://"), said
        assert why in said and "wrong-password" not in said, said
        code, out, err = run(["agents", "show", "h1", "--db", url], capsys)
        assert code == EXIT_CANNOT and why in said_in_words(out + err)
    for bad, why in (
        ("mysql://tessera@127.0.0.1/tessera", "mysql:// is not a database Tessera can use"),
        ("postgresql:/tessera", "is not a PostgreSQL URL"),
        ("postgresql://127.0.0.1:port/tessera", "is not a number"),
    ):
        for argv in (
            [*serve, "--db", bad],
            ["plan", "Build an L", "--db", bad],
            ["stop-workers", "--db", bad],
            ["db", "copy", "--from", "a.db", "--to", bad],
        ):
            code, out, err = run_usage(argv, capsys)
            assert code == EXIT_CANNOT and why in err and "Traceback" not in err, (argv, err)
        monkeypatch.setenv("TESSERA_DB", bad)
        code, out, err = run(["stop-workers"], capsys)
        assert code == EXIT_CANNOT and one_line(err).startswith("bad environment setting: TESSERA_DB=") and why in err
        monkeypatch.delenv("TESSERA_DB")
    assert list(tmp_path.iterdir()) == [], "nothing was made here: no folder named postgresql: or mysql:"


def run_usage(argv: list[str], capsys) -> tuple[int, str, str]:
    """A usage error: argparse says it and exits 2."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exited:
        main(argv)
    out = capsys.readouterr()
    return exited.value.code, out.out, out.err


def test_the_settings_take_a_url_by_either_name(monkeypatch):
    url = "postgresql://tessera:secret@db.example:5433/tessera"
    for name in ("TESSERA_DB", "TESSERA_DB_PATH"):
        monkeypatch.setenv(name, url)
        settings = Settings()
        assert settings.db_path == url and settings.store_location().is_postgres
        assert str(settings.store_location()) == "postgresql://tessera:***@db.example:5433/tessera"
        assert "secret" not in repr(settings.store_location())
        monkeypatch.delenv(name)
    monkeypatch.setenv("TESSERA_DB_PATH", "var/old.db")
    monkeypatch.setenv("TESSERA_DB", url)
    assert Settings().db_path == url, "the new name wins"
    monkeypatch.delenv("TESSERA_DB")
    assert Settings().store_location().path == Path("var/old.db"), "the old name still works"
    assert Settings(db_path=Path("/srv/t.db")).db_path == "/srv/t.db"


def test_stop_workers_finds_the_pool_of_a_service_on_a_url(capsys, tmp_path, monkeypatch):
    """What lives beside the database: for a URL, a folder of its own under var/, named after the
    server and the database (not the user or the password), the same for serve and stop-workers."""
    monkeypatch.chdir(tmp_path)
    url = "postgresql://tessera:secret@db.example:5433/tessera"
    served = Settings(db_path=url).store_state_dir()
    assert served == Path("var/postgresql-db.example_5433-tessera")
    assert Settings(db_path="postgresql://other@db.example:5433/tessera").store_state_dir() == served
    assert Settings(db_path="postgresql://tessera@db.example:5433/elsewhere").store_state_dir() != served
    assert Settings(db_path=str(tmp_path / "x" / "t.db")).store_state_dir() == tmp_path / "x", "SQLite: as before"
    code, out, err = run(["stop-workers", "--db", url, "--json"], capsys)
    assert code == 0, err
    assert json.loads(out) == {"stopped": [], "logs": str(served / "worker-logs")}
    assert not (tmp_path / "var").exists(), "stop-workers makes nothing, and never connects"
    code, out, err = run(["stop-workers", "--db", url, "--state-dir", str(tmp_path / "state"), "--json"], capsys)
    assert code == 0 and json.loads(out)["logs"] == str(tmp_path / "state" / "worker-logs")
    assert Settings(db_path=url, state_dir=tmp_path / "state").store_state_dir() == tmp_path / "state"


# --- a real service process on PostgreSQL --------------------------------------------------------------


def test_a_service_on_postgresql_killed_mid_mission_resumes_and_its_workers_live_beside_the_url(postgres_url, tmp_path):
    """`tessera serve --spawn-workers --db URL` as a real process: kill -9 in the middle of a mission,
    a new one on the same URL finishes it, every task once; the spawned workers' pool is the URL's
    folder under var/, where `tessera stop-workers --db URL` finds and stops them."""
    import os
    import signal
    import subprocess
    import sys

    import httpx
    from test_service_e2e import free_port, wait_ready, wait_status

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p), "TESSERA_TIME_LIMIT_S": "5"}
    port, zport = free_port(), free_port()
    base = f"http://127.0.0.1:{port}"
    command = [
        sys.executable,
        "-m",
        "planner_service.cli",
        "serve",
        "--spawn-workers",
        "--port",
        str(port),
        "--zenoh-listen",
        f"tcp/127.0.0.1:{zport}",
        "--db",
        postgres_url,
        "--worker-speed",
        "4",
    ]

    def start(log: str) -> subprocess.Popen:
        with open(tmp_path / log, "w") as out:  # a file, not a pipe: the access log must never block the service
            return subprocess.Popen(command, env=env, cwd=tmp_path, stdout=out, stderr=subprocess.STDOUT)

    pool = tmp_path / Settings(db_path=postgres_url).store_state_dir() / "worker-logs"
    first, second = start("first.log"), None
    try:
        wait_ready(base)
        assert {p.stem for p in pool.glob("*.log")} >= {"r1", "h1"}, "the workers' logs are in the URL's folder"
        mission = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter L within the grid"}, timeout=60).json()["mission_id"]
        assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
        wait_for(lambda: httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json()["progress"]["done"] >= 3, timeout_s=90, step_s=0.2)
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=10)
        second = start("second.log")
        wait_ready(base)
        view = wait_status(base, mission, timeout_s=150)
        assert view["status"] == "done" and "verified" in view["message"], view["message"]
        events = [
            json.loads(line[5:])
            for line in httpx.get(f"{base}/v1/missions/{mission}/events", timeout=30).text.splitlines()
            if line.startswith("data:")
        ]
        task_events = [(e["task_id"], e["event"]) for e in events if e.get("kind") == "task"]
        assert len(task_events) == len(set(task_events)), "every event is in the log exactly once"
        assert {t for t, e in task_events if e == "done"} == {a["task_id"] for a in view["schedule"]["assignments"]}
    finally:
        for proc in (first, second):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    proc.kill()
        stopped = subprocess.run(
            [sys.executable, "-m", "planner_service.cli", "stop-workers", "--db", postgres_url, "--json"],
            env=env,
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=60,
        )
    said = (tmp_path / "second.log").read_text()
    assert "Traceback" not in said and "database postgresql://tessera:***@" in said, said[-3000:]
    assert "tessera-test-password" not in said + (tmp_path / "first.log").read_text(), "the password is never logged"
    assert stopped.returncode == 0, stopped.stderr
    assert {w["agent_id"] for w in json.loads(stopped.stdout)["stopped"]} >= {"r1", "h1"}, stopped.stdout
    assert json.loads(stopped.stdout)["logs"] == str(pool.relative_to(tmp_path))
