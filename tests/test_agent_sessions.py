"""One session per agent id (issue 23, finding 3): two processes that claim one agent are two Zenoh
sessions; the planner gives the id's work to the first and refuses the second, which stops.

Real Zenoh sessions on loopback, real worker processes, and a mission run with a second session
that ignores its refusal: it gets no task."""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import httpx
from conftest import ROOT
from e2e import ENV, free_endpoint
from scripted import ScriptedAgent

import cp_models as cp
from agents.bus import InMemoryBus, ZenohBus
from agents.protocol import Keys, SessionRefused, TaskAssignment, decode
from planner_service.domain.world import default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.live_table import LiveTable
from planner_service.execution.sessions import AgentSessions
from planner_service.execution.world_layout import layout_server
from planner_service.pipeline import plan


def wait_for(condition, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    return condition()


class Heard:
    """Every message on a key, decoded."""

    def __init__(self) -> None:
        self.messages: list = []

    def __call__(self, key: str, payload: bytes) -> None:
        self.messages.append(decode(payload))

    def of(self, kind) -> list:
        return [m for m in self.messages if isinstance(m, kind)]


def test_the_first_session_holds_the_id_and_a_second_is_told_it_is_refused():
    endpoint = free_endpoint()
    with ZenohBus(listen=endpoint) as router:
        changes: list[tuple[str, bool]] = []
        sessions = AgentSessions(router).start()
        sessions.listen(lambda agent, up: changes.append((agent, up)))
        with ZenohBus(connect=endpoint) as first, ZenohBus(connect=endpoint) as second:
            assert first.session_id != second.session_id
            first_heard, second_heard = Heard(), Heard()
            first.subscribe(Keys.tasks("h1", first.session_id), first_heard)
            second.subscribe(Keys.tasks("h1", second.session_id), second_heard)
            first.declare_token(Keys.alive("h1", first.session_id))
            assert wait_for(lambda: sessions.holder("h1") == first.session_id)
            second.declare_token(Keys.alive("h1", second.session_id))
            assert wait_for(lambda: second_heard.of(SessionRefused))
            (refusal,) = second_heard.of(SessionRefused)
            assert (refusal.agent_id, refusal.session, refusal.held_by) == ("h1", second.session_id, first.session_id)
            assert "already connected" in refusal.reason
            assert sessions.holder("h1") == first.session_id and not first_heard.messages
            assert sessions.tasks_key("h1") == f"tessera/agents/h1/sessions/{first.session_id}/tasks"
            assert sessions.refused == {"h1": 1}
            first.close()  # the holder goes: the next live session holds the id, as another process
            assert wait_for(lambda: sessions.holder("h1") == second.session_id)
        assert wait_for(lambda: sessions.holder("h1") is None)
        assert changes == [("h1", True), ("h1", False), ("h1", True), ("h1", False)]
        sessions.close()


def test_an_agent_of_protocol_3_keeps_its_bare_keys():
    hub = InMemoryBus.Hub()
    sessions = AgentSessions(InMemoryBus(hub)).start()
    old = InMemoryBus(hub)
    old.declare_token(Keys.alive("r1"))  # tessera/agents/r1/alive, no session
    assert wait_for(lambda: sessions.holder("r1") == "")
    assert sessions.tasks_key("r1") == "tessera/agents/r1/tasks" and sessions.alive() == {"r1"}


def worker(endpoint: str, agent_id: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "agents.worker", "human", "--id", agent_id, "--zenoh-connect", endpoint,
                             "--speed", "max"], cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_second_worker_process_for_one_agent_exits_with_the_reason():
    """The duplicate of the finding: a worker started by hand beside one that already holds h1."""
    endpoint = free_endpoint()
    world = default_world()
    with ZenohBus(listen=endpoint) as router:
        router.serve(Keys.LAYOUT, layout_server(world, LiveTable(world)))
        router.declare_token(Keys.PLANNER_ALIVE)
        sessions = AgentSessions(router).start()
        first = worker(endpoint, "h1")
        try:
            assert wait_for(lambda: sessions.holder("h1"), 60), "the first h1 never came alive"
            holder = sessions.holder("h1")
            second = worker(endpoint, "h1")
            _, err = second.communicate(timeout=60)
            assert second.returncode == 2, err[-2000:]
            assert "worker h1: stopped: agent h1 is already connected in session" in err
            assert sessions.holder("h1") == holder and first.poll() is None, "the first keeps the id and runs on"
        finally:
            first.terminate()
            first.communicate(timeout=30)
        sessions.close()


class Stubborn:
    """A second session claiming h1 that ignores its refusal: it listens on its own tasks key and on
    the bare one, and would carry out anything it is given."""

    def __init__(self, hub: InMemoryBus.Hub) -> None:
        self.bus = InMemoryBus(hub)
        self.heard = Heard()
        self.bus.subscribe(Keys.tasks("h1", self.bus.session_id), self.heard)
        self.bus.subscribe(Keys.tasks("h1"), self.heard)

    def claim(self) -> None:
        self.bus.declare_token(Keys.alive("h1", self.bus.session_id))


def test_a_mission_gives_an_agents_work_to_one_session_only():
    world = default_world()
    result = plan("Build the letter L within the grid", world, parameters=cp.SolveParameters(time_limit_s=5, workers=2, seed=0))
    hub = InMemoryBus.Hub()
    stop = threading.Event()
    agents = {a.id: ScriptedAgent(InMemoryBus(hub), a.id, a.kind) for a in world.agents}
    for agent in agents.values():
        threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
    planner = InMemoryBus(hub)
    sessions = AgentSessions(planner).start()
    assert wait_for(lambda: sessions.alive() == {"r1", "h1"})
    stubborn = Stubborn(hub)
    stubborn.claim()
    assert wait_for(lambda: stubborn.heard.of(SessionRefused))
    report = Dispatcher(planner, result, speed=0, sessions=sessions).run(wait_for_agents_s=5)
    stop.set()
    hub.drain()
    assert report.ok, report.message
    h1_tasks = [a for a in result.schedule.assignments if a.agent_id == "h1"]
    assert h1_tasks, "the plan gives h1 work"
    assert not stubborn.heard.of(TaskAssignment), "the refused session was given work"
    assert [type(m) for m in stubborn.heard.messages] == [SessionRefused]


def test_a_restarted_service_does_not_spawn_an_agent_a_worker_is_reconnecting_as(tmp_path):
    """The finding itself: `serve --spawn-workers` killed with -9; its h1 gone, an h1 started by hand
    (with another spelling of the endpoint) retrying while the router is down. The restarted service
    waits for it rather than spawning a second h1, and every task runs once."""
    from test_service_e2e import free_port, kill_workers, start, wait_ready, wait_status

    port, zport = free_port(), free_port()
    db, base = tmp_path / "tessera.db", f"http://127.0.0.1:{port}"
    # Workers flat out: the mission only has to run to its end, on whichever h1 holds the id.
    first = start(db, port, zport, speed="max")
    second = by_hand = None
    try:
        wait_ready(base)
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=10)
        subprocess.run(["pkill", "-f", f"agents.worker human --id h1 .*tcp/127.0.0.1:{zport}"], check=False)
        by_hand = worker(f"tcp/localhost:{zport}", "h1")  # no router yet: it retries until one answers
        time.sleep(1)
        second = start(db, port, zport, speed="max")
        wait_ready(base)
        mission = httpx.post(f"{base}/v1/chat", json={"message": "Build a small L"}, timeout=30).json()["mission_id"]
        assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
        view = wait_status(base, mission, timeout_s=150)
        assert view["status"] == "done", view["message"]
        with ZenohBus(connect=f"tcp/127.0.0.1:{zport}") as bus:
            h1_sessions = bus.alive(Keys.alive_any("h1"))
            replies = [decode(r) for r in bus.query(Keys.progress("h1"), timeout_s=3)]
        assert len(h1_sessions) == 1 and len(replies) == 1, f"one h1, not {h1_sessions}"
        assert by_hand.poll() is None, "the hand-started h1 is the one that works"
        runs = [p.runs for p in replies[0].finished if p.mission_id == mission]
        assert runs and set(runs) == {1}
        second.send_signal(signal.SIGTERM)
        log_text = second.communicate(timeout=30)[0]
        assert "spawned worker h1" not in log_text and "worker h1 already connected" in log_text, log_text[-3000:]
    finally:
        for proc in (first, second, by_hand):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.communicate(timeout=10)
        kill_workers(zport)
