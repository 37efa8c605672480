"""`tessera serve --spawn-workers` as a real subprocess: a mission from /v1/chat to done, its SSE
stream, and a kill -9 of the service in the middle of a run."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from contextlib import contextmanager

import httpx
from conftest import ROOT

from agents.bus import ZenohBus
from agents.protocol import AgentProgress, Keys, decode

ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(db, port, zport, speed="4"):
    return subprocess.Popen(
        [sys.executable, "-m", "planner_service.cli", "serve", "--spawn-workers", "--port", str(port),
         "--zenoh-listen", f"tcp/127.0.0.1:{zport}", "--db", str(db), "--worker-speed", speed,
         "--no-safety"],  # promises kept to 25%: the safety monitor's cost is tests/test_safety_e2e.py's
        env={**ENV, "TESSERA_TIME_LIMIT_S": "5"}, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )


def wait_ready(base, agents=("h1", "r1"), timeout_s=60) -> list[dict]:
    """Until /readyz says ready, which with --spawn-workers means the spawned team is alive (issue
    22: it said ready with `agents: []` while the workers were still starting). The 503s seen."""
    deadline, starting = time.monotonic() + timeout_s, []
    while time.monotonic() < deadline:
        try:
            r = httpx.get(f"{base}/readyz", timeout=2)
        except httpx.HTTPError:
            time.sleep(0.3)
            continue
        if r.status_code == 200:
            assert set(agents) <= set(r.json()["agents"]) and r.json()["agents_missing"] == 0, r.json()
            return starting
        starting.append(r.json())
        if "agents_missing" in starting[-1]:  # the service is up, its team is not yet
            missing = starting[-1]["missing"]
            assert starting[-1]["agents_missing"] == len(missing) >= 1 and set(missing) <= set(agents), starting[-1]
        time.sleep(0.3)
    raise AssertionError("the service never became ready with its agents")


def kill_workers(zport):
    subprocess.run(["pkill", "-f", f"agents.worker .* tcp/127.0.0.1:{zport}"], check=False)


@contextmanager
def service(tmp_path, speed="4"):
    port, zport = free_port(), free_port()
    proc = start(tmp_path / "tessera.db", port, zport, speed)
    try:
        yield proc, f"http://127.0.0.1:{port}", port, zport
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
        kill_workers(zport)


def wait_status(base, mission, timeout_s=120):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        view = httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json()
        if view["status"] in ("done", "failed", "cancelled"):
            return view
        time.sleep(0.5)
    raise AssertionError(f"mission {mission} did not finish: {view}")


def run_through_the_stream(base, mission) -> list[dict]:
    assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
    events = []
    with httpx.stream("GET", f"{base}/v1/missions/{mission}/events", timeout=240) as stream:
        for line in stream.iter_lines():
            if line.startswith("data:"):
                events.append(json.loads(line[5:]))
                if "status" in events[-1] and events[-1].get("kind") is None:
                    break
    return events


def actual_makespan_s(events, speed: float) -> float:
    """From the first task event to the last done, by the agents' own wall clocks, in plan seconds."""
    tasks = [e for e in events if e.get("type") == "task_event"]
    return (max(e["wall_time_s"] for e in tasks if e["event"] == "done") - min(e["wall_time_s"] for e in tasks)) * speed


def test_two_missions_from_the_chat_each_planned_for_the_table_the_last_one_left(tmp_path):
    """One world, one clock: missions in a row through /v1/chat on the same spawned workers, a small
    L (7 blocks) and then a small T on the L's table (2 blocks kept, 5 cleared, 5 placed). Each reply's
    plan accounts for the blocks already on the table (it keeps those on its cells and clears the
    others first, and says so), no execution starts with a repair, and each actual makespan is within
    25% of the promise (worker speed 4: plan seconds are wall seconds x 4). The full-size L, T, digit 7
    and L again, one after another with the same checks, and their figures: `python -m bench
    missions_in_a_row`."""
    with service(tmp_path) as (proc, base, port, zport):
        wait_ready(base)
        conversation, on_grid = None, set()
        for text in ("Build a small L", "Build a small T"):
            r = httpx.post(f"{base}/v1/chat", json={"message": text, "conversation_id": conversation}, timeout=60).json()
            conversation, mission, plan = r["conversation_id"], r["mission_id"], r["plan"]
            target = set(map(tuple, plan["target_cells"]))
            assert set(map(tuple, plan["kept_cells"])) == target & on_grid, (text, r["reply"])
            assert {tuple(c["cell"]) for c in plan["clears"]} == on_grid - target, (text, r["reply"])
            if plan["kept_cells"]:
                assert "already stand where" in r["reply"], r["reply"]
            events = run_through_the_stream(base, mission)
            assert events[-1]["status"] == "done", (text, events[-1])
            # The mission's rules and the planner's safety rules, judged again on the trace (trace_monitor).
            assert not [e for e in events if e.get("kind") == "rule_violation"], (text, events)
            view = wait_status(base, mission)
            assert view["status"] == "done" and view["message"].startswith("verified"), (text, view["message"])
            assert not any(p["reason"] == "cell_changed" for p in view["replans"]), (text, view["replans"])
            promise, actual = plan["schedule"]["makespan_s"], actual_makespan_s(events, 4.0)
            assert abs(actual - promise) <= 0.25 * promise, (text, promise, actual)
            table = httpx.get(f"{base}/v1/world", timeout=5).json()["table"]
            on_grid = {tuple(b["cell"]) for b in table["blocks"] if b["cell"]}
            assert on_grid == target  # GET /v1/world's table: where the blocks are, not the configured layout


def progress(zport) -> dict[str, AgentProgress]:
    out = {}
    with ZenohBus(connect=f"tcp/127.0.0.1:{zport}") as bus:
        for agent in ("r1", "h1"):
            for reply in bus.query(Keys.progress(agent), timeout_s=3):
                out[agent] = decode(reply)
    return out


def test_kill_9_mid_run_then_restart_completes_without_repeating_work(tmp_path):
    port, zport = free_port(), free_port()
    db = tmp_path / "tessera.db"
    # Workers at 4x, the smallest L (7 blocks): the kill still lands mid-run (3 done) with tasks under
    # way, which finish while the service is down, as the L's 11 at 1x did.
    first = start(db, port, zport, speed="4")
    base = f"http://127.0.0.1:{port}"
    second = None
    try:
        wait_ready(base)
        mission = httpx.post(f"{base}/v1/chat", json={"message": "Build a small L"}, timeout=30).json()["mission_id"]
        assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
        deadline = time.monotonic() + 60
        while httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json()["progress"]["done"] < 3:
            assert time.monotonic() < deadline
            time.sleep(0.3)
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=10)
        time.sleep(2)  # the workers go on without their router
        second = start(db, port, zport, speed="4")
        wait_ready(base)
        view = wait_status(base, mission, timeout_s=150)
        assert view["status"] == "done", view["message"]
        assert "verified" in view["message"]
        events = [json.loads(line[5:]) for line in
                  httpx.get(f"{base}/v1/missions/{mission}/events", timeout=30).text.splitlines() if line.startswith("data:")]
        task_events = [(e["task_id"], e["event"]) for e in events if e.get("kind") == "task"]
        assert len(task_events) == len(set(task_events)), "every event is in the log exactly once"
        assert {t for t, e in task_events if e == "done"} == {a["task_id"] for a in view["schedule"]["assignments"]}
        reports = progress(zport)
        runs = [p.runs for r in reports.values() for p in r.finished if p.mission_id == mission]
        assert len(runs) == len(view["schedule"]["assignments"]) and set(runs) == {1}, \
            f"no task was executed twice: runs {runs}, agents {sorted(reports)}"
        blocks = [p.block_id for r in reports.values() for p in r.finished if p.mission_id == mission]
        assert len(blocks) == len(set(blocks)), "no block was placed twice"
        assert len({p.agent_id for p in reports.values()}) == 2
    finally:
        for proc in (first, second):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
        kill_workers(zport)


def readme_blocks() -> tuple[str, str]:
    text = (ROOT / "README.md").read_text().split("## The service", 1)[1].split("\n## ", 1)[0]
    bash = text.split("```bash\n", 1)[1].split("```", 1)[0]
    python = text.split("```python\n", 1)[1].split("```", 1)[0]
    return bash, python


def test_the_readme_examples_work_as_written(tmp_path):
    bash, python = readme_blocks()
    with service(tmp_path) as (proc, base, port, zport):
        wait_ready(base)
        # Exactly as written, but for the port: the test's service does not take 8000.
        bash = bash.replace("localhost:8000", f"localhost:{port}")
        out = subprocess.run(["bash", "-euo", "pipefail", "-c", bash], capture_output=True, text=True, timeout=180)
        assert out.returncode == 0, out.stderr
        assert out.stdout.startswith("I'll build the letter L")
        assert out.stdout.strip().splitlines()[-1] == "done verified: all 11 target cells hold a block, and no other cell does"
        python = python.replace("127.0.0.1:8000", f"127.0.0.1:{port}")
        out = subprocess.run([sys.executable, "-c", python], capture_output=True, text=True, timeout=120, env=ENV)
        assert out.returncode == 0, out.stderr
        lines = out.stdout.splitlines()
        assert lines[0] == "['tessera']" and lines[1].startswith("I'll build the letter L")
        assert "only the robot places blocks" in out.stdout
