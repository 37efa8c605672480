"""The agents' estimates asked once and kept, asked all at once, and never waited on past 0.5 s.

Real Zenoh sessions on loopback: the planner is a router, each agent a client session of its own,
running the in-repo agent client (`AgentClient`, which answers estimates on the bus) with a
recorded, optionally slow, answer; the agent that never answers is a raw zenoh session whose
queryable keeps every question and replies to none.
"""

from __future__ import annotations

import socket
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import pytest
import zenoh
from fastapi.testclient import TestClient

from agents.bus import ZenohBus
from agents.client import AgentClient
from agents.protocol import AgentProfile, EstimateReply, EstimateRequest, Keys, encode, read
from planner_service.domain.world import default_world
from planner_service.execution.estimates import ESTIMATE_TIMEOUT_S, EstimateGatherer, EstimateScope
from planner_service.grounding import EstimateQuery, EstimateTable, ground, ground_with_estimates
from planner_service.interpret.grammar import parse_mission
from planner_service.service.app import create_app
from planner_service.settings import Settings

L = "Build the letter L within the grid"


def free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


class RecordingAgent(AgentClient):
    """An agent that answers every estimate within its reach with `duration_s`, after `delay_s`,
    and records when each question arrived and when it answered (monotonic seconds)."""

    def __init__(self, bus, agent, *, duration_s: float, delay_s: float = 0.0, reach_m: float | None = None):
        super().__init__(bus, AgentProfile(agent_id=agent.id, kind=agent.kind, base_m=agent.base_m,
                                           reach_m=reach_m if reach_m is not None else agent.reach_m,
                                           payload_kg=agent.payload_kg, simulated=False))
        self.duration_s, self.delay_s = duration_s, delay_s
        self.asked: list[tuple[float, float, EstimateRequest]] = []
        self._lock = threading.Lock()

    def estimate(self, request: EstimateRequest) -> EstimateReply:
        arrived = time.monotonic()
        time.sleep(self.delay_s)
        reply = super().estimate(request)  # the reach check
        if reply.feasible:
            reply = reply.model_copy(update={"duration_s": self.duration_s, "reason": ""})
        with self._lock:
            self.asked.append((arrived, time.monotonic(), request))
        return reply


@contextmanager
def agent_session(endpoint: str, planner: ZenohBus, agent, **answer):
    with ZenohBus(connect=endpoint) as bus:
        client = RecordingAgent(bus, agent, **answer)
        client.start()
        try:
            wait_until(lambda: planner.alive(Keys.alive_any(agent.id)), f"{agent.id} never came alive")
            yield client
        finally:
            client.close()


@dataclass
class Held:
    """The questions a silent agent took and never answered."""

    estimates: list = field(default_factory=list)
    profiles: list = field(default_factory=list)


@contextmanager
def silent_agent(endpoint: str, planner: ZenohBus, agent_id: str, profile: AgentProfile | None = None):
    """A real session that takes every estimate question and never replies (it keeps the query
    objects: a dropped query would end at once, with no reply, rather than time out). With a
    `profile` it answers profile questions; without, it keeps those too."""
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", f'["{endpoint}"]')
    config.insert_json5("scouting/multicast/enabled", "false")
    held = Held()
    with zenoh.open(config) as session:
        on_profile = ((lambda q: q.reply(q.key_expr, encode(profile))) if profile is not None
                      else held.profiles.append)
        handles = [session.declare_queryable(Keys.estimate(agent_id), held.estimates.append),
                   session.declare_queryable(Keys.profile(agent_id), on_profile),
                   session.liveliness().declare_token(Keys.alive(agent_id))]
        try:
            wait_until(lambda: planner.alive(Keys.alive_any(agent_id)), f"{agent_id} never came alive")
            yield held
        finally:
            held.estimates.clear()
            held.profiles.clear()
            for handle in reversed(handles):
                handle.undeclare()


def wait_until(condition, message: str, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(message)
        time.sleep(0.02)


def profiles(planner: ZenohBus, *agent_ids: str) -> dict[str, AgentProfile | None]:
    answers = planner.query_each([(Keys.profile(a), b"") for a in agent_ids], timeout_s=2.0)
    return {a: read(AgentProfile, replies[0]) if replies else None for a, replies in zip(agent_ids, answers)}


@pytest.fixture
def router():
    endpoint = free_endpoint()
    with ZenohBus(listen=endpoint) as planner:
        yield endpoint, planner


def test_answers_are_kept_across_plannings_and_asked_again_when_what_they_hold_for_changes(router):
    endpoint, planner = router
    world = default_world()
    spec = parse_mission(L)
    with agent_session(endpoint, planner, world.agent("r1"), duration_s=3.0) as r1, \
            agent_session(endpoint, planner, world.agent("h1"), duration_s=4.0) as h1:
        gatherer = EstimateGatherer(planner)
        scope = EstimateScope.of(world, profiles(planner, "r1", "h1"))
        grounded = ground_with_estimates(spec, world, gatherer.estimator(scope))
        r1_options = [o for t in grounded.problem.tasks for o in t.options if o.agent_id == "r1"]
        assert r1_options and {o.duration_ms for o in r1_options} == {3000}
        first = (len(r1.asked), len(h1.asked))
        assert first[0] == len(r1_options) and first[1] > 0

        # Another planning of the same table and team (another mission): every answer is kept.
        again = ground_with_estimates(spec, world, gatherer.estimator(scope))
        assert (len(r1.asked), len(h1.asked)) == first
        assert again.problem == grounded.problem
        # What a planning that cannot ask (a worker process) starts with: the same answers.
        assert set(gatherer.known(scope).answers) == {q.key for q in grounded.estimate_queries}

        # A block somewhere else is another question, asked; the cell's other answers still hold.
        query = grounded.estimate_queries[0]
        moved = EstimateQuery(query.agent_id, query.source_id, query.cell,
                              (query.block_position_m[0] + 0.04, query.block_position_m[1]), query.cell_position_m)
        assert gatherer.gather(scope, [moved, query]).asked == 1

        # r1 reports another profile (a shorter reach): its answers no longer hold, h1's do.
        shorter = {"r1": profiles(planner, "r1")["r1"].model_copy(update={"reach_m": 0.5}),
                   "h1": profiles(planner, "h1")["h1"]}
        before = (len(r1.asked), len(h1.asked))
        ground_with_estimates(spec, world, gatherer.estimator(EstimateScope.of(world, shorter)))
        assert len(r1.asked) > before[0] and len(h1.asked) == before[1]

        # Another table (a wider grid, the same blocks): nothing said about the old one holds.
        wider = default_world(10, 8)
        before = (len(r1.asked), len(h1.asked))
        gathered = gatherer.gather(EstimateScope.of(wider, profiles(planner, "r1", "h1")), grounded.estimate_queries)
        assert gathered.asked == len(grounded.estimate_queries)
        assert len(r1.asked) + len(h1.asked) == sum(before) + gathered.asked


def test_an_agent_that_never_answers_costs_one_time_out_and_is_not_waited_on_again(router):
    endpoint, planner = router
    world = default_world()
    queries = ground(parse_mission(L), world, estimates=EstimateTable()).estimate_queries
    r1_queries = [q for q in queries if q.agent_id == "r1"]
    assert len(r1_queries) > 10  # many questions: one time-out for all of them, not one each
    with silent_agent(endpoint, planner, "r1") as silent, \
            agent_session(endpoint, planner, world.agent("h1"), duration_s=4.0) as h1:
        held = silent.estimates
        gatherer = EstimateGatherer(planner, answer_window_s=1.5)
        scope = EstimateScope.of(world, profiles(planner, "h1"))
        started = time.monotonic()
        gathered = gatherer.gather(scope, queries)
        waited = time.monotonic() - started
        assert len(held) == len(r1_queries)  # every question went out, none was answered
        assert gathered.silent == {"r1"}
        assert gathered.answered == len(h1.asked) == len(queries) - len(r1_queries)
        # The round ended when its time-out did: about 0.5 s (loosely, for a loaded machine).
        assert ESTIMATE_TIMEOUT_S - 0.05 <= waited < ESTIMATE_TIMEOUT_S + 0.4

        # The same planning's next round does not ask r1 again, and so does not wait on it.
        estimator = gatherer.estimator(scope, silent=["r1"])
        t0 = time.monotonic()
        estimator(r1_queries)
        assert len(held) == len(r1_queries) and time.monotonic() - t0 < ESTIMATE_TIMEOUT_S / 2
        # Plannings started while the questions are still open wait for them (0.5 s at most), and
        # do not ask them again.
        results: list = []
        threads = [threading.Thread(target=lambda: results.append(gatherer.gather(scope, r1_queries)))
                   for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(5)
        assert len(held) == len(r1_queries)
        assert all(r.silent == {"r1"} and r.asked == 0 for r in results)
        assert all(r.seconds < ESTIMATE_TIMEOUT_S + 0.4 for r in results)
        # Once they closed unanswered (answer_window_s), the next planning asks again.
        time.sleep(1.6)
        again = gatherer.gather(scope, r1_queries)
        assert again.asked == len(r1_queries) and len(held) == 2 * len(r1_queries)


def test_an_answer_later_than_the_round_is_kept_for_the_next_planning(router):
    endpoint, planner = router
    world = default_world()
    query = next(q for q in ground(parse_mission(L), world, estimates=EstimateTable()).estimate_queries
                 if q.agent_id == "r1")
    with agent_session(endpoint, planner, world.agent("r1"), duration_s=3.0, delay_s=0.8) as r1:
        gatherer = EstimateGatherer(planner)
        scope = EstimateScope.of(world, profiles(planner, "r1"))
        first = gatherer.gather(scope, [query])
        assert first.silent == {"r1"} and not first.table.answers  # the round did not wait for it
        wait_until(lambda: gatherer.kept() == 1, "the late answer was not kept", timeout_s=5.0)
        second = gatherer.gather(scope, [query])
        assert second.asked == 0 and second.table.get(query).duration_s == 3.0
        assert len(r1.asked) == 1


@pytest.mark.exclusive  # the round's wall time, against one answer's 0.4 s
def test_the_questions_of_a_round_go_out_at_once(router):
    endpoint, planner = router
    base = default_world(12, 8, 30, humans=2, robots=2)
    agents = [a for a in base.agents]
    assert len(agents) == 4
    cell = base.grid.cell_center_m((5, 3))
    queries = [EstimateQuery(a.id, "s", (5, 3), a.base_m, cell) for a in agents]
    with agent_session(endpoint, planner, agents[0], duration_s=1.0, delay_s=0.4) as a0, \
            agent_session(endpoint, planner, agents[1], duration_s=1.0, delay_s=0.4) as a1, \
            agent_session(endpoint, planner, agents[2], duration_s=1.0, delay_s=0.4) as a2, \
            agent_session(endpoint, planner, agents[3], duration_s=1.0, delay_s=0.4) as a3:
        gatherer = EstimateGatherer(planner)
        gathered = gatherer.gather(EstimateScope.of(base), queries)
        recorded = [a.asked for a in (a0, a1, a2, a3)]
    assert gathered.answered == 4 and not gathered.silent
    assert all(len(r) == 1 for r in recorded)
    arrived = [r[0][0] for r in recorded]
    answered = [r[0][1] for r in recorded]
    # Every agent had its question before any of them answered: asked in parallel, not in turn.
    assert max(arrived) < min(answered)
    assert gathered.seconds < 0.4 * 2  # one answer's time, not four (loosely)


@contextmanager
def service(tmp_path, world, endpoint):
    bus = ZenohBus(listen=endpoint)
    try:
        app = create_app(Settings(db_path=tmp_path / "tessera.db", time_limit_s=5, zenoh_listen=endpoint),
                         bus=bus, world=world)
        with TestClient(app) as client:
            yield client, bus
    finally:
        bus.close()


def booked_ms(plan: dict, agent_id: str) -> set[int]:
    return {o["duration_ms"] for t in plan["problem"]["tasks"] for o in t["options"] if o["agent_id"] == agent_id}


def test_the_service_asks_once_for_every_conversation_and_again_after_an_agent_reconnects(tmp_path):
    world = default_world()
    endpoint = free_endpoint()
    with service(tmp_path, world, endpoint) as (client, planner), \
            agent_session(endpoint, planner, world.agent("h1"), duration_s=4.0) as h1:
        with agent_session(endpoint, planner, world.agent("r1"), duration_s=3.0) as r1:
            first = client.post("/v1/chat", json={"message": L}).json()
            asked = (len(r1.asked), len(h1.asked))
            assert asked[0] > 0 and asked[1] > 0 and booked_ms(first["plan"], "r1") == {3000}
            # A first message of another conversation, in other words: a new mission, on the same
            # table and team, with the same options: nobody is asked again.
            second = client.post("/v1/chat", json={"message": "Build the letter L"}).json()
            assert second["conversation_id"] != first["conversation_id"]
            assert second["mission_id"] != first["mission_id"]
            assert (len(r1.asked), len(h1.asked)) == asked
            assert second["plan"]["problem"]["tasks"] == first["plan"]["problem"]["tasks"]
        wait_until(lambda: "r1" not in client.get("/readyz").json()["agents"], "r1 never left")
        # Another arm comes back under the id r1: asked again, and planned with its own answers.
        with agent_session(endpoint, planner, world.agent("r1"), duration_s=5.0) as r1_again:
            wait_until(lambda: "r1" in client.get("/readyz").json()["agents"], "r1 never came back")
            third = client.post("/v1/chat", json={"message": L}).json()
            assert len(r1_again.asked) == asked[0] and len(h1.asked) == asked[1]
            assert booked_ms(third["plan"], "r1") == {5000}


def test_planning_waits_on_a_silent_agent_once_and_plans_with_the_built_in_model(tmp_path):
    world = default_world()
    endpoint = free_endpoint()
    arm = world.agent("r1")
    profile = AgentProfile(agent_id="r1", kind="manipulator", base_m=arm.base_m, reach_m=arm.reach_m,
                           payload_kg=arm.payload_kg, simulated=False)
    with service(tmp_path, world, endpoint) as (client, planner), \
            agent_session(endpoint, planner, world.agent("h1"), duration_s=4.0):
        # r1 answers its profile, never an estimate: one round of questions, 0.5 s, then the model.
        with silent_agent(endpoint, planner, "r1", profile) as silent:
            held = silent.estimates
            started = time.monotonic()
            reply = client.post("/v1/chat", json={"message": L}).json()
            elapsed = time.monotonic() - started
            r1_options = [o for t in reply["plan"]["problem"]["tasks"] for o in t["options"] if o["agent_id"] == "r1"]
            assert len(held) == len(r1_options) > 0  # each of r1's options asked once, in one round
            notes = " ".join(reply["plan"]["problem"]["notes"])
            assert "from the built-in model (no duration from r1 within 0.5 s)" in notes
            assert elapsed < ESTIMATE_TIMEOUT_S + 3.0  # loosely: the plan itself takes well under a second
        wait_until(lambda: "r1" not in client.get("/readyz").json()["agents"], "r1 never left")
        # r1 answers nothing, its profile neither: waited on once (the profile), never asked more.
        with silent_agent(endpoint, planner, "r1") as silent:
            wait_until(lambda: "r1" in client.get("/readyz").json()["agents"], "r1 never came back")
            reply = client.post("/v1/chat", json={"message": L}).json()
            assert "plan" in reply, reply
            assert len(silent.profiles) == 1 and not silent.estimates
            notes = " ".join(reply["plan"]["problem"]["notes"])
            assert "no duration from r1 within 0.5 s" in notes
