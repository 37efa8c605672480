"""Missions as resources: planned against the live team, executed one at a time, persisted.

Status (MissionStatus): planned -> queued -> executing -> done | failed | cancelled. Execution runs
on one thread per world (one mission at a time); every task event and block pose goes to the store
as it arrives, so a restarted service resumes an executing mission from the log, corrected by what
the agents report about the time it was away, and never has a task done twice.

The live table (`table`) outlives the missions: it is loaded from the store at start, and every
pose the service accepts goes to the store as it arrives, whether a mission executes (its
dispatcher updates the table, and says so through `on_pose`) or none does (the manager updates it).

Listeners (the SSE streams) are told of everything as it happens: `{"kind": "logged", "seq"}` when
the log gained an entry (read it from the store: the log is the source), `{"kind": "pose", ...}`
for a block's new pose, and `{"kind": "status", "status", "message"}` when the status changed.
The table's listeners (`listen_table`) get `{"kind": "table", "version"}` after each pose the
table took: the table is the source, read it then.

Replicas (`replica=True`, `tessera serve --replica`): several services on one database, each
answering HTTP for any mission. The missions still run one at a time, oldest first, executing
before queued; which replica runs the next one is the one that takes its dispatch lease
(dispatch_lease.py). Every replica tries, every LEASE_POLL_S, the lease of that one mission, so
when its holder dies the lease expires and another replica takes it and resumes the mission as a
restarted service does (from the log, the stored table and the agents' progress), under a new
epoch that fences the old holder's messages off at the agents. While a mission executes anywhere,
the table is its dispatcher's: the other replicas take no poses from the bus, and read the table
from the store when they take a mission over.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import dataclasses
import hashlib
import json
import logging
import os
import queue
import socket
import threading
import time
import uuid
from collections import defaultdict
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

import cp_models as cp
from agents.bus import Bus
from agents.inbound import DropLog
from agents.protocol import AgentProfile, AgentProgress, BlockPose, Keys, PlanUpdate, Replan, SafetyCommand, SafetySummary, TaskEvent, read
from planner_service.domain.poses import impossible
from planner_service.domain.spec import MissionSpec
from planner_service.domain.status import ExecutionOutcome, MissionStatus, TaskStatus
from planner_service.domain.table import TableState
from planner_service.domain.world import World
from planner_service.errors import MissionError, TesseraError
from planner_service.execution.claims import SENSING_TIMEOUT_S, Claims, Judged, agrees, sensed_table
from planner_service.execution.dispatcher import DEFAULT_REPLAN_THRESHOLD, Dispatcher, new_mission_id
from planner_service.execution.estimates import ESTIMATE_TIMEOUT_S, EstimateGatherer, EstimateScope
from planner_service.execution.link_watch import ask_progress
from planner_service.execution.live_table import LiveTable
from planner_service.execution.pose_gate import WRONG_KEY, PoseGate
from planner_service.execution.progress import mission_tasks
from planner_service.execution.safety_watch import SafetyWatch
from planner_service.execution.sessions import AgentSessions
from planner_service.execution.stored_plan import StoredPlan
from planner_service.grounding.consult import MAX_ROUNDS
from planner_service.interpret.interpreter import MAX_REPAIRS
from planner_service.interpret.llm.answers import AnswerError, drop_nulls, extract_json
from planner_service.pipeline import PlanResult, plan_async
from planner_service.suggestions.search import BUDGET_MARGIN_S as SUGGESTIONS_MARGIN_S
from planner_service.trace_monitor import judge, trace_from_run
from planner_service.trace_monitor.pose_recorder import PoseRecorder, with_bodies

from .cpu_tasks import EstimatesNeeded, KnownEstimates, Reading, plan_mission, suggestions_of
from .dispatch_lease import LEASE_TTL_S, DispatchLease
from .offload import Offload, Priority
from .people import keep_observation, learned_world
from .plan_memo import PlanMemo
from .safety_report import ask_summary, over_mission
from .store import LeaseStore, MissionRow, Store, StoreError, StoreFull, StoreUnavailable, TablePose

__all__ = ["FEEDBACK_ANSWER_S", "FollowUpRepair", "MissionManager", "MissionStateError", "NoSensing", "UnknownMission"]

log = logging.getLogger("tessera.missions")
STATUS_RETRY_S = 2.0     # how often a mission's final status is tried again on a full disk (or a database away)
# A store that cannot take a write now, for a reason of the operator's: a full disk, a database
# server gone (PostgreSQL). Either way the mission fails in the store's words, never as a bug.
STORE_DOWN = (StoreFull, StoreUnavailable)
PROFILE_TIMEOUT_S = 1.0  # listing the agents (GET /v1/agents); planning waits ESTIMATE_TIMEOUT_S at most
# How long a follow-up to a running mission waits for its repair's words: a repair takes at most
# its 1 s limit halved on each of MAX_RECOMPUTES recomputes, then the greedy one, plus the loop's turn.
FEEDBACK_ANSWER_S = 10.0
LEASE_POLL_S = 0.5  # how often a replica tries the lease of the mission due next (a takeover's wait, beyond the lease's)


@dataclass(frozen=True)
class FollowUpRepair:
    """A follow-up to a mission that executes: what it said and was read as, and the repair's
    revision (its detail says what changed), or why there is none, or None if it is not made yet."""

    said: str
    answer: Replan | str | None


async def _within(answer: concurrent.futures.Future, timeout_s: float) -> Replan | str | None:
    try:
        return await asyncio.wait_for(asyncio.shield(asyncio.wrap_future(answer)), timeout_s)
    except TimeoutError:
        return None


class AdjustedModel:
    """A language model whose every answer that is a mission spec is passed through `adjust` (people's
    preferences put in) before the interpreter validates and grounds it; any other answer as it came."""

    def __init__(self, model, adjust: Callable[[MissionSpec], MissionSpec]):
        self.model, self.adjust, self.name = model, adjust, model.name

    async def complete(self, messages, *, response_schema=None):
        completion = await self.model.complete(messages, response_schema=response_schema)
        try:
            spec = MissionSpec.model_validate(drop_nulls(extract_json(completion.content)))
        except (AnswerError, ValidationError):
            return completion  # the interpreter says what is wrong with it, and asks again
        return dataclasses.replace(completion, content=self.adjust(spec).model_dump_json(exclude_none=True))


class MissionStateError(TesseraError):
    """The mission exists but cannot do that now (execute a running mission, say)."""


class NoSensing(TesseraError):
    """The table's sensing did not answer (no `tessera observer` on the bus, or none in time)."""


class UnknownMission(TesseraError):
    """No mission has this id (never planned, or removed by the retention setting). Its own
    class, not a KeyError, so that a bug's KeyError is never answered as a missing mission."""


class MissionManager:
    def __init__(self, store: Store, bus: Bus, world: World, *, model_factory, parameters: cp.SolveParameters,
                 offload: Offload, plan_budget_s: float, speed: float = 1.0, max_repairs: int = MAX_REPAIRS,
                 keep_missions: int | None = None, replan_threshold: float | None = None,
                 worker_connect: str = "tcp/127.0.0.1:7447", worker_credentials: bool = False,
                 replica: bool = False, lease_ttl_s: float = LEASE_TTL_S):
        self.store, self.bus, self.world = store, bus, world
        # One of several services on this database: missions are run under a dispatch lease.
        self.replica, self.lease_ttl_s = replica, lease_ttl_s
        self._executing_somewhere = replica  # until the replica loop has read the store
        self.holder = f"{socket.gethostname()} pid {os.getpid()} {uuid.uuid4().hex[:6]}"[:120]
        if replica and not isinstance(store, LeaseStore):
            raise TypeError(f"a replica needs a store with leases, not {type(store).__name__}")
        # How a worker joins this service's router, for the command that execute's 409 prints.
        self.worker_connect, self.worker_credentials = worker_connect, worker_credentials
        self.drops = DropLog(log)
        # Every pose from the bus passes it, mission or not (execution/pose_gate.py): counted per sender.
        self.gate = PoseGate(world, log, self.drops)
        # Poses that are claims, confirmed against the table's sensing first (execution/claims.py).
        self.claims = Claims(bus, log, self.drops)
        # One live table for every mission on these workers, and between them: each starts from the
        # table as it is, as it was stored last if the service restarted meanwhile.
        stored = store.table_poses()
        self.table = LiveTable(world, self._heal(stored),
                               version=max((p.version for p in stored.values()), default=0))
        self.replan_threshold = next(t for t in (replan_threshold, world.replan_threshold, DEFAULT_REPLAN_THRESHOLD)
                                     if t is not None)
        self.model_factory = model_factory
        self.parameters = parameters
        self.offload, self.plan_budget_s = offload, plan_budget_s
        self.speed = speed
        self.max_repairs = max_repairs
        self.keep_missions = keep_missions  # the newest this many missions are kept (None: all)
        self._queue: queue.Queue[tuple[str, bool]] = queue.Queue()
        self._active: dict[str, Dispatcher] = {}
        self._alive: set[str] = set()
        self._lock = threading.Lock()
        self._listeners: dict[str, list[tuple[asyncio.AbstractEventLoop, asyncio.Queue]]] = defaultdict(list)
        self._table_listeners: list[tuple[asyncio.AbstractEventLoop, asyncio.Queue]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._execute_loop, daemon=True, name="missions")
        self._watch = None
        self._unwatch = None
        # Which session holds each agent id, one for every mission: a second process claiming an
        # id is refused, and the missions send work to the holder only.
        self.sessions = AgentSessions(bus)
        # The live agents' estimates, asked once and kept for every mission while they hold
        # (execution/estimates.py says what they are kept under).
        self.estimates = EstimateGatherer(bus)
        # Rounds of questions wait on the agents (at most 0.5 s), in threads of their own: never
        # behind the store's work in the event loop's default executor, nor holding it up.
        self._asking = ThreadPoolExecutor(max_workers=32, thread_name_prefix="estimates")
        self._memo: PlanMemo[tuple[PlanResult, dict]] = PlanMemo()

    # --- lifecycle ------------------------------------------------------------------------------

    def start(self) -> None:
        self._watch = self.sessions.start().listen(self._on_alive)
        # Missions a previous run left executing resume first, in their order; queued ones follow.
        # (A replica finds them by itself: the next one due, under its lease.)
        for row in [] if self.replica else self.store.missions(MissionStatus.EXECUTING):
            self._queue.put((row.id, True))
        for row in [] if self.replica else self.store.missions(MissionStatus.QUEUED):
            self._queue.put((row.id, False))
        self._poses = self.bus.subscribe(Keys.BLOCKS_ALL, self._on_pose)
        # A replica's streams hear what any replica logs (PostgreSQL's notifications, postgres.py);
        # without them (SQLite) a replica's stream reads the log every second (event_stream.py).
        watch = getattr(self.store, "watch", None) if self.replica else None
        self._unwatch = watch(self._on_stored) if watch is not None else None
        self._thread.start()

    @property
    def streams_poll(self) -> bool:
        """A replica without the database's notifications: its streams read the log every second."""
        return self.replica and self._unwatch is None

    def _on_stored(self, mission_id: str, seq: int | None) -> None:
        """Something another replica (or this one) stored: the mission's listeners are told, as of
        this replica's own writes."""
        with self._lock:
            listened = bool(self._listeners.get(mission_id))
        if not listened:
            return
        if seq is not None:
            self._notify(mission_id, {"kind": "logged", "seq": seq})
            return
        row = self.store.mission(mission_id)
        if row is not None:
            self._notify(mission_id, {"kind": "status", "status": row.status, "message": row.message})

    def stop(self) -> None:
        self._stop.set()
        if getattr(self, "_unwatch", None) is not None:
            self._unwatch()
        with self._lock:
            active = list(self._active.values())
        for dispatcher in active:
            dispatcher.shutdown()
        self._thread.join(timeout=10)
        self._asking.shutdown(wait=False, cancel_futures=True)
        if self._watch is not None:
            self._watch()
            self.sessions.close()
            self._poses.close()

    def _on_pose(self, key: str, payload: bytes) -> None:
        with self._lock:
            executing = bool(self._active) or self._elsewhere()
        if executing:  # while a mission runs, its dispatcher keeps the table (and tells on_pose)
            return
        # One the world cannot hold is dropped, counted, never stored; the sensing's is taken; any
        # other is a claim, taken only as the sensing has it (execution/claims.py).
        if (heard := self.gate.receive(key, payload)) is None:
            return
        if heard.sender == Keys.OBSERVER:
            self._take_sensed(heard.pose)
        else:
            self.claims.judge(heard, self._on_judged)

    def _on_judged(self, judged: Judged) -> None:
        with self._lock:
            executing = bool(self._active) or self._elsewhere()
        if judged.sensed is not None and not executing:
            self._take_sensed(judged.sensed)

    def _take_sensed(self, pose: BlockPose) -> bool:
        """The sensing's pose of a block onto the table (and the store) if it differs from the table's."""
        if agrees(self.table.poses[pose.block_id], pose):
            return False
        if self.table.update(pose) is None:
            return False
        self._keep_pose(pose.block_id, None)
        return True

    def reset_table(self) -> dict[str, Any]:
        """Read the whole table again from the sensing's queryable (tessera/world/sensing): every
        block as the sensing has it. Refused while a mission executes (its dispatcher keeps the
        table then); NoSensing when no sensing answers."""
        with self._lock:
            if self._active:
                raise MissionStateError(f"mission {next(iter(self._active))} is executing: reset the table when it has ended")
        table = sensed_table(self.bus.query(Keys.SENSING, b"", timeout_s=2 * SENSING_TIMEOUT_S))
        if table is None:
            raise NoSensing(f"no sensing answered {Keys.SENSING} within {2 * SENSING_TIMEOUT_S:g} s: is "
                            "`tessera observer` running on this bus?")
        changed, refused = [], []
        for pose in table.poses:
            if not self.gate.admit(Keys.block(pose.block_id, Keys.OBSERVER), pose, Keys.OBSERVER):
                refused.append(pose.block_id)
            elif self._take_sensed(pose):
                changed.append(pose.block_id)
        log.info("table reset from the sensing: %d block(s) sensed, %d changed%s", len(table.poses), len(changed),
                 f", {len(refused)} refused" if refused else "")
        return {"sensed": len(table.poses), "changed": sorted(changed), "refused": sorted(refused),
                "version": self.table.copy().version}

    def _keep_pose(self, block_id: str, mission_id: str | None) -> None:
        """The table took a pose of this block: store it, with the version it made, and tell the
        table's listeners. From a snapshot, so that the pose and its version go together."""
        snapshot = self.table.copy()
        pose = snapshot.poses[block_id]
        self.store.set_table_pose(pose.model_dump(mode="json"), mission_id=mission_id, version=snapshot.version)
        self._notify_table({"kind": "table", "version": snapshot.version})

    def _take_stored_table(self) -> None:
        """A replica's table as the store has it. While a mission executes on another replica, this
        one hears no pose (that replica's dispatcher keeps the table and stores each pose): planned
        on its own table, the next mission would start from the blocks as they were before, and the
        replica that runs it would find the cells changed and re-plan (or find nothing to do)."""
        stored = self.store.table_poses()
        self.table.version = max(self.table.version, max((p.version for p in stored.values()), default=0))
        for pose in self._stored_poses(stored).values():
            if self.table.poses.get(pose.block_id) != pose:
                self.table.update(pose)

    def _stored_poses(self, stored: dict[str, TablePose]) -> dict[str, BlockPose]:
        """The store's poses that this world and protocol can read and the world can hold."""
        return {block_id: pose for block_id, (pose, why) in self._read_stored(stored).items() if why is None}

    def _read_stored(self, stored: dict[str, TablePose]) -> dict[str, tuple[BlockPose | None, str | None]]:
        """Each stored pose, read, and why the table cannot take it (None: it can)."""
        out: dict[str, tuple[BlockPose | None, str | None]] = {}
        for block_id, row in stored.items():
            try:
                pose = _stored(BlockPose, row.pose)
            except ValidationError as exc:
                out[block_id] = (None, f"unreadable: {exc.errors()[0]['msg']}")
                continue
            why = WRONG_KEY if pose.block_id != block_id else impossible(
                self.world, pose.block_id, pose.position_m, pose.quaternion_wxyz, pose.sim_time_s)
            out[block_id] = (pose, why)
        return out

    def _heal(self, stored: dict[str, TablePose]) -> dict[str, BlockPose]:
        """At start: the stored poses the table can take. Those it cannot (NaN, a block off the
        table, one the world does not have: stored by an older Tessera, or by hand) go from the
        store, said in one line with how many; the table has those blocks at their stock slots."""
        read = self._read_stored(stored)
        bad = {block_id: why for block_id, (_, why) in read.items() if why is not None}
        if bad:
            self.store.delete_table_poses(sorted(bad))
            reasons = "; ".join(f"{b}: {why}" for b, why in sorted(bad.items())[:5]) + ("; ..." if len(bad) > 5 else "")
            log.warning("the store held %d block pose%s this world cannot hold, dropped from it and the table "
                        "(those blocks count as at their stock slots until a pose says otherwise): %s",
                        len(bad), "" if len(bad) == 1 else "s", reasons)
        return {block_id: pose for block_id, (pose, why) in read.items() if why is None and pose is not None}

    def _on_alive(self, agent: str, up: bool) -> None:
        with self._lock:
            (self._alive.add if up else self._alive.discard)(agent)
        self.estimates.forget(agent)  # whoever comes back under that id may be another arm

    # --- the live team ----------------------------------------------------------------------------

    def alive(self) -> set[str]:
        with self._lock:
            return set(self._alive)

    def _profiles(self, agent_ids: list[str], timeout_s: float = PROFILE_TIMEOUT_S) -> dict[str, AgentProfile | None]:
        """Each agent's profile (None when it gave none in time), all asked at once."""
        answers = self.bus.query_each([(Keys.profile(a), b"") for a in agent_ids], timeout_s=timeout_s)
        return {agent: _first_profile(replies) for agent, replies in zip(agent_ids, answers)}

    def profiles(self) -> dict[str, Any]:
        """The world's agents alive now, with their profiles; and, apart, any other id holding a
        liveliness token: not an agent of this world, never planned with, never asked anything."""
        alive = self.alive()
        known = {a.id for a in self.world.agents}
        profiles = self._profiles(sorted(alive & known))
        # `session`: the Zenoh session the agent's work goes to ("" for an agent of protocol 2 or 3);
        # `sessions_refused`: other sessions that claimed the id while it was held (one process too many).
        agents = [{"id": agent, "in_world": True, "profile": profile.model_dump(mode="json") if profile else None,
                   "session": self.sessions.holder(agent), "sessions_refused": self.sessions.refused.get(agent, 0)}
                  for agent, profile in profiles.items()]
        return {"agents": agents, "unknown": sorted(alive - known), "refused_poses": self.gate.refused(),
                "claims": self.claims.counts()}

    def live_world(self) -> tuple[World, str, dict[str, AgentProfile | None]]:
        """The world restricted to the agents alive now, with their reported reach and payload; a
        note on the team; and the profiles they reported (None: no profile within 0.5 s, the
        longest planning waits on an agent)."""
        alive = self.alive() & {a.id for a in self.world.agents}
        if not alive:
            return self.world, "no agent of the world is connected; the plan assumes its whole team", {}
        profiles = self._profiles([a.id for a in self.world.agents if a.id in alive], ESTIMATE_TIMEOUT_S)
        agents = []
        for agent in self.world.agents:
            if agent.id not in alive:
                continue
            profile = profiles[agent.id]
            if profile is not None:
                agent = agent.model_copy(update={"reach_m": profile.reach_m, "payload_kg": profile.payload_kg})
            agents.append(agent)
        missing = sorted({a.id for a in self.world.agents} - alive)
        note = f"planned with the connected agents {', '.join(sorted(alive))}" + (
            f" ({', '.join(missing)} not connected)" if missing else "")
        return self.world.model_copy(update={"agents": agents}), note, profiles

    # --- planning -------------------------------------------------------------------------------

    async def plan(self, text: str, *, conversation_id: str | None = None, reading: Reading | None = None,
                   replace: str | None = None, follow_up: str | None = None,
                   adjust: Callable[[MissionSpec], MissionSpec] | None = None) -> tuple[str, PlanResult, str | FollowUpRepair, dict]:
        """Plan a mission: its id, the plan, a note on the team (or, for a mission executing now,
        what its repair changed), and the plan's JSON. Raises MissionError (nothing is stored then).
        `reading` carries the interpreter's answer when it was made already (offline); otherwise
        the adapter is asked (its spec passed through `adjust`, which puts people's preferences in:
        service/preferences.py). `replace` re-plans a mission still in status planned under the same
        id; for a mission executing now, the new plan's rules and objective re-plan its remaining
        work (its log records the repair, said as `follow_up`, the words that asked for it). Nothing
        here blocks the event loop."""
        world, note, profiles = await asyncio.to_thread(self.live_world)  # Zenoh queries
        # Its people book with what the store learned of them (service/people.py): SQLite, off the loop.
        world = await asyncio.to_thread(learned_world, world, self.store)
        with self._lock:
            keeps_table = bool(self._active)
        if self.replica and not keeps_table:
            await asyncio.to_thread(self._take_stored_table)
        table = self.table.snapshot()  # the mission is planned for the blocks where they are now
        adapter = self.model_factory()
        # Before allocating, the connected agents say what they can do and how long it takes; one
        # that gave no profile in time is not waited on again for its estimates.
        scope = EstimateScope.of(world, profiles) if profiles else None
        silent = frozenset(agent for agent, profile in profiles.items() if profile is None)
        if reading is not None and reading.answer is not None:
            key = self._plan_key(text, world, reading, adapter.name, scope, table)
            result, plan_json = await self._memo.plan(
                key, lambda: self._plan_offloaded(text, world, reading, adapter.name, scope, table, silent))
        else:  # a language model: waiting on its server, bounded by the adapter's own timeouts
            if adjust is not None:
                adapter = AdjustedModel(adapter, adjust)
            try:
                result = await plan_async(text, world, model=adapter, parameters=self.parameters,
                                          max_repairs=self.max_repairs, table=table, suggest=False,
                                          estimator=self.estimates.estimator(scope, silent) if scope else None)
            except MissionError as exc:
                await self._suggest(exc, world, table)
                raise
            plan_json = await asyncio.to_thread(result.to_json)
        with self._lock:
            running = self._active.get(replace) if replace else None
        if running is not None:  # a follow-up while it executes: the rest of the work is re-planned with it
            said = await asyncio.to_thread(self._said, replace, follow_up or text, result)
            answer = await _within(running.feedback(result.problem, said), FEEDBACK_ANSWER_S)
            return replace, result, FollowUpRepair(said, answer), plan_json
        mission_id = await asyncio.to_thread(self._keep_plan, text, conversation_id, plan_json, replace)
        return mission_id, result, note, plan_json

    async def _suggest(self, refused: MissionError, world: World, table: TableState) -> None:
        """The suggestions of a refusal a language model's reading met. They are CPU work (the grammar
        reads each text, CP-SAT plans it): in a worker process, within the search's own budget, never
        on the event loop. A search that cannot finish leaves the refusal without them."""
        try:
            refused.suggestions = await self.offload.run_when_free(
                self.parameters.time_limit_s + SUGGESTIONS_MARGIN_S + 2.0, "suggesting what would plan",
                suggestions_of, lambda: (refused, world, self._solver_now(), table), priority=Priority.PLANNING)
        except TesseraError as exc:
            log.warning("no suggestions for a refused mission: %s", exc)

    def _plan_key(self, text: str, world: World, reading: Reading, adapter: str, scope: EstimateScope | None,
                  table: TableState) -> str:
        """Everything a plan made from this reading depends on (plan_memo.py)."""
        agents = [a.id for a in world.agents]
        inputs = [text, reading.intent, reading.new_mission, reading.answer, reading.deterministic, adapter,
                  self.max_repairs, world.model_dump(mode="json"), self.parameters.model_dump(mode="json"),
                  table.version, repr(sorted(table.spots.items())),
                  sorted(scope.fingerprints.items()) if scope else None, self.estimates.sessions(agents),
                  # not in the world's dump: a person's learned model changes their bookings, not the world
                  sorted((a, m.to_json()) for a, m in world.duration_models().items())]
        return hashlib.sha256(json.dumps(inputs, sort_keys=True, default=repr).encode()).hexdigest()
    def _said(self, mission_id: str, words: str, result: PlanResult) -> str:
        """The follow-up and what it adds to the mission as it stood: the why of its repair."""
        row = self.store.mission(mission_id)
        before = MissionSpec.model_validate(row.spec).meaning() if row and row.spec else []
        added = [m for m in result.interpretation.spec.meaning() if m not in before]
        return f"'{words}'" + (f", read as {'; '.join(added)}" if added else "")

    async def _plan_offloaded(self, text: str, world: World, reading: Reading, adapter: str,
                              scope: EstimateScope | None, table: TableState,
                              silent: frozenset[str] = frozenset()) -> tuple[tuple[PlanResult, dict], bool]:
        """Grounding and CP-SAT: CPU work, in a worker process, within the budget. That process
        cannot reach the bus: it starts with the answers kept already, the questions it has beyond
        them come back (EstimatesNeeded), are asked here, and it plans again with the answers, for
        as many rounds as grounding asks. An agent silent in one round is not asked in the next.
        Returns the plan and its JSON, and whether a new planning would make it again (kept by
        the memo, plan_memo.py)."""
        known = KnownEstimates() if scope is not None else None

        def arguments() -> tuple:
            estimates = known.with_kept(self.estimates.known(scope)) if known is not None else None
            return text, world, self._solver_now(), reading, adapter, self.max_repairs, estimates, table

        while True:
            try:
                result, plan_json = await self.offload.run_when_free(
                    self.plan_budget_s, "planning this mission", plan_mission, arguments, priority=Priority.PLANNING)
                schedule = result.schedule
                again = (schedule.status == cp.SolveStatus.OPTIMAL and schedule.reproducible and not silent
                         and (known is None or known.rounds < MAX_ROUNDS))
                return (result, plan_json), again
            except EstimatesNeeded as need:
                gathered = await asyncio.get_running_loop().run_in_executor(
                    self._asking, self.estimates.gather, scope, need.queries, silent)
                silent |= gathered.silent
                known = known.answered(need.queries, gathered.table)

    def _solver_now(self) -> cp.SolveParameters:
        """The solver's parameters for a plan starting now: under load (other plans want the cores
        too), no more CP-SAT workers than its share of the cores, so that plans side by side do
        not thrash. A proven schedule is the same for any number of workers (cp_models/solver.py);
        the plan records the parameters it was made with."""
        workers = min(self.parameters.workers, self.offload.threads_per_call())
        return self.parameters if workers == self.parameters.workers else self.parameters.model_copy(
            update={"workers": workers})

    def _keep_plan(self, text: str, conversation_id: str | None, plan_json: dict, replace: str | None) -> str:
        if replace and (row := self.store.mission(replace)) and row.status == MissionStatus.PLANNED:
            self.store.update_plan(replace, text, plan_json["spec"], plan_json)
            return replace
        mission_id = new_mission_id()
        self.store.add_mission(mission_id, conversation_id, text, MissionStatus.PLANNED, plan_json["spec"], plan_json)
        if self.keep_missions:
            self.store.prune(self.keep_missions)
        return mission_id

    # --- execution ------------------------------------------------------------------------------

    def execute(self, mission_id: str) -> str:
        row = self._row(mission_id)
        if row.status in (MissionStatus.QUEUED, MissionStatus.EXECUTING):
            raise MissionStateError(f"mission {mission_id} is already {row.status}")
        if row.status.terminal:
            raise MissionStateError(f"mission {mission_id} is {row.status}; plan it again to run it again")
        needed = {a["agent_id"] for a in row.plan["schedule"]["assignments"]}
        missing = sorted(needed - self.alive())
        if missing:
            kinds = {a["id"]: a["kind"] for a in row.plan["world"]["agents"]}
            how = "; ".join(self.worker_command(kinds.get(a, "manipulator"), a) for a in missing)
            raise MissionStateError(
                f"the plan needs {', '.join(missing)}, which {'is' if len(missing) == 1 else 'are'} not connected "
                f"(connected: {', '.join(sorted(self.alive())) or 'none'}); start {'it' if len(missing) == 1 else 'them'} with: {how}"
            )
        busy = [r.id for r in self.store.missions(MissionStatus.EXECUTING)] + [
            r.id for r in self.store.missions(MissionStatus.QUEUED)]
        self._set_status(mission_id, MissionStatus.QUEUED, f"waiting for {len(busy)} mission(s) before it" if busy else "")
        if not self.replica:  # a replica's loop finds it in the store, as every other replica's does
            self._queue.put((mission_id, False))
        return "queued behind " + ", ".join(busy) if busy else "queued"

    def cancel(self, mission_id: str) -> str:
        row = self._row(mission_id)
        if row.status.terminal:
            raise MissionStateError(f"mission {mission_id} is already {row.status}")
        with self._lock:
            dispatcher = self._active.get(mission_id)
        if dispatcher is not None:
            dispatcher.cancel("cancelled by request")
            return "cancelling: tasks not yet started are withdrawn"
        if self.replica and row.status == MissionStatus.EXECUTING:
            # Dispatched by another replica: it reads the status at its next renewal and withdraws.
            self._set_status(mission_id, MissionStatus.CANCELLED, "cancelled by request")
            return "cancelling: the replica that dispatches it withdraws the tasks not yet started"
        self._set_status(mission_id, MissionStatus.CANCELLED, "cancelled before it started")
        return "cancelled"

    def _row(self, mission_id: str) -> MissionRow:
        row = self.store.mission(mission_id)
        if row is None:
            raise UnknownMission(f"no mission {mission_id}")
        return row

    def _execute_loop(self) -> None:
        if self.replica:
            self._replica_loop()
            return
        while not self._stop.is_set():
            try:
                mission_id, resuming = self._queue.get(timeout=0.2)
            except queue.Empty:
                continue
            row = self.store.mission(mission_id)
            if row is None or row.status.terminal:
                continue
            try:
                self._run(row, resuming)
            except STORE_DOWN as exc:  # the operator's to fix, said in words (the HTTP answer is a 507 or 503)
                self._fail_in_words(mission_id, f"stopped: {exc}")
            except Exception as exc:  # never lose the thread: the mission fails with the reason
                self._fail_in_words(mission_id, f"internal error: {type(exc).__name__}: {exc}")

    def _replica_loop(self) -> None:
        """Take the lease of the mission due next (the oldest executing, else the oldest queued) when
        it is free, and run it; every replica does, so one of them does. A store away is waited out."""
        while not self._stop.wait(LEASE_POLL_S):
            try:
                due = self._due()
                if due is None:
                    continue
                asked = time.monotonic()
                lease = self.store.take_lease(due.id, self.holder, self.lease_ttl_s)  # type: ignore[attr-defined]
            except StoreError as exc:
                self._executing_somewhere = True  # not known: leave the table to whoever may be dispatching
                log.warning("replica %s: the store did not answer (%s); trying again", self.holder, exc)
                continue
            if lease is None:
                continue  # another replica runs it
            row = self.store.mission(due.id)
            if row is None or row.status.terminal:  # it ended between the look and the lease
                self.store.release_lease(lease)  # type: ignore[attr-defined]
                continue
            log.info("replica %s: took the lease of mission %s (epoch %d)%s", self.holder, row.id, lease.epoch,
                     ", resuming it" if row.status == MissionStatus.EXECUTING else "")
            try:
                self._run(row, row.status == MissionStatus.EXECUTING, (lease, asked))
            except STORE_DOWN as exc:
                self._fail_in_words(row.id, f"stopped: {exc}")
            except Exception as exc:
                self._fail_in_words(row.id, f"internal error: {type(exc).__name__}: {exc}")

    def _due(self) -> MissionRow | None:
        executing = self.store.missions(MissionStatus.EXECUTING)
        self._executing_somewhere = bool(executing)
        if executing:
            return executing[0]
        queued = self.store.missions(MissionStatus.QUEUED)
        return queued[0] if queued else None

    def _elsewhere(self) -> bool:
        """A replica's: a mission executes, maybe on another replica, whose dispatcher keeps the
        table (as the replica loop last read the store: no query per pose)."""
        return self.replica and self._executing_somewhere

    def _fail_in_words(self, mission_id: str, message: str) -> None:
        """The mission failed: stored if the disk lets it, and told to its listeners either way, so
        that neither a full disk nor a bug takes the mission thread with it."""
        try:
            self._set_status(mission_id, MissionStatus.FAILED, message)
        except STORE_DOWN as exc:
            log.error("mission %s failed (%s); its status is stored once the store takes writes again: %s", mission_id, message, exc)
            self._notify(mission_id, {"kind": "status", "status": MissionStatus.FAILED, "message": message})
            threading.Thread(target=self._store_status_later, args=(mission_id, message), daemon=True,
                             name=f"status-{mission_id}").start()

    def _store_status_later(self, mission_id: str, message: str) -> None:
        """Until the disk has room again (or the service stops): the mission then reads failed, in
        words, rather than executing for ever."""
        while not self._stop.wait(STATUS_RETRY_S):
            try:
                self.store.set_status(mission_id, MissionStatus.FAILED, message)
            except STORE_DOWN:
                continue
            log.info("mission %s: its failure is stored now", mission_id)
            return

    def _run(self, row: MissionRow, resuming: bool, leased: tuple | None = None) -> None:
        plan = StoredPlan.from_json(row.plan)
        mission_id = row.id
        lease = self._hold(mission_id, *leased) if leased is not None else None
        try:
            self._dispatch(row, plan, resuming, lease)
        finally:
            if lease is not None:
                lease.release()

    def _hold(self, mission_id: str, lease, asked: float) -> DispatchLease:
        """The lease as its dispatcher's fence: renewed, and read after each renewal for a cancel
        asked of another replica."""
        def lost(why: str) -> None:
            with self._lock:
                dispatcher = self._active.get(mission_id)
            if dispatcher is not None:
                dispatcher.lose_lease(why)

        def renewed() -> None:
            row = self.store.mission(mission_id)
            with self._lock:
                dispatcher = self._active.get(mission_id)
            if row is not None and row.status == MissionStatus.CANCELLED and dispatcher is not None:
                dispatcher.cancel(row.message or "cancelled by request")

        return DispatchLease(self.store, lease, self.lease_ttl_s, asked_at=asked,  # type: ignore[arg-type]
                             on_lost=lost, on_renewed=renewed)

    def _dispatch(self, row: MissionRow, plan: StoredPlan, resuming: bool, lease: DispatchLease | None) -> None:
        mission_id = row.id

        def on_event(event: TaskEvent) -> None:
            data = event.model_dump(mode="json")
            self._log(mission_id, "task", data, task_id=event.task_id, agent_id=event.agent_id, event=event.event)

        def on_pose(pose: BlockPose) -> None:  # the dispatcher has put it on the table already (it was possible)
            self._keep_pose(pose.block_id, mission_id)
            self._notify(mission_id, {"kind": "pose", **pose.model_dump(mode="json")})

        def on_plan(update: PlanUpdate) -> None:
            data = update.model_dump(mode="json")
            # The log keeps each task event once; every plan update is a new entry.
            self._log(mission_id, "plan_update", data, event=f"revision {update.revision} {uuid.uuid4().hex[:8]}")

        def on_quarantine(agent: str, reason: str) -> None:  # on the mission's stream, as a `quarantine` event
            self._log(mission_id, "quarantine", {"agent_id": agent, "reason": reason}, agent_id=agent,
                      event=f"quarantine {uuid.uuid4().hex[:8]}")

        def on_done(record, took_s: float) -> None:
            keep_observation(self.store, plan.world, mission_id, record, took_s)

        def on_safety(command: SafetyCommand) -> None:  # an arm slowed, stopped or resumed: a `safety` event
            data = command.model_dump(mode="json", include={"arm_id", "mode", "speed_scale", "person", "separation_m",
                                                            "protective_distance_m", "reason"})
            self._log(mission_id, "safety", data, agent_id=command.arm_id, event=f"safety {uuid.uuid4().hex[:8]}")

        def on_ask(person: str, text: str) -> None:  # a lasting stop nobody can take over: a `step_back` event
            self._log(mission_id, "step_back", {"agent_id": person, "detail": text}, agent_id=person,
                      event=f"step_back {uuid.uuid4().hex[:8]}")

        # The bodies, for the trace's second judge of separation (trace_monitor/poses.py): paced
        # missions only (flat out, no monitor runs), from the dispatcher's start; a resumed mission's
        # clock began before this process, so it is judged without them.
        started_wall: list[float] = []
        bodies = PoseRecorder(self.bus, DropLog(log)) if self.speed > 0 and not resuming else None

        dispatcher = Dispatcher(self.bus, plan, mission_id=mission_id, speed=self.speed, on_event=on_event,
                                on_pose=on_pose, on_plan=on_plan, on_done=on_done, table=self.table, gate=self.gate,
                                claims=self.claims, on_quarantine=on_quarantine,
                                replan_threshold=self.replan_threshold,
                                repair_parameters=self.parameters.model_copy(update={"time_limit_s": 1.0}),
                                sessions=self.sessions, fence=lease, safety=SafetyWatch(self.bus),
                                on_safety=on_safety, on_ask=on_ask, on_start=lambda: started_wall.append(time.time()))
        if lease is not None:  # the table as the replica before this one left it in the store
            self._take_stored_table()
        try:
            if resuming:
                log_entries = self.store.events(mission_id)
                events = [_stored(TaskEvent, e) for e in log_entries if e["kind"] == "task"]
                updates = [_stored(PlanUpdate, e) for e in log_entries if e["kind"] == "plan_update"]
                poses = list(self._stored_poses(self.store.table_poses()).values())
                # The agents are asked once the dispatcher hears the mission: a task one had in hand
                # and ends after answering is heard (issue 26: lost, it left the mission waiting).
                dispatcher.resume(events, poses, lambda: self._progress(plan), updates[-1] if updates else None)
            with self._lock:
                self._active[mission_id] = dispatcher
            took_over = "taken over by replica " + self.holder if lease is not None and lease.epoch > 1 else ""
            self._set_status(mission_id, MissionStatus.EXECUTING, took_over or ("resumed after a restart" if resuming else ""))
        except BaseException:  # it never runs: nothing may stay registered or subscribed for it
            with self._lock:
                self._active.pop(mission_id, None)
            dispatcher.stop_listening()
            raise
        safety_before = ask_summary(self.bus)  # the monitor counts from its start: the mission's is the difference
        if bodies is not None:
            bodies.start()
        try:
            report = dispatcher.run(wait_for_agents_s=30.0)
        finally:
            with self._lock:
                self._active.pop(mission_id, None)
            if bodies is not None:
                bodies.close()
        if report.outcome in (ExecutionOutcome.SHUTDOWN, ExecutionOutcome.LEASE_LOST):
            # The service is stopping, or another replica dispatches it now: it stays executing.
            return
        monitored = dispatcher.safety is not None and dispatcher.safety.heard_at is not None
        if monitored:
            self._report_safety(mission_id, safety_before)
        self._judge_trace(row, plan, report, (bodies, started_wall[0]) if monitored and bodies and started_wall else None)
        status = MissionStatus.DONE if report.ok else (
            MissionStatus.CANCELLED if report.outcome == ExecutionOutcome.CANCELLED else MissionStatus.FAILED)
        self._set_status(mission_id, status, report.message)

    def _report_safety(self, mission_id: str, before: SafetySummary | None) -> None:
        """What the safety monitor measured over the mission (safety_report.py), an event
        `safety_summary` on its stream before its final status (the mission heard a monitor)."""
        after = ask_summary(self.bus)
        if after is not None:
            self._log(mission_id, "safety_summary", over_mission(before, after), event="safety summary")

    def _judge_trace(self, row: MissionRow, plan: StoredPlan, report,
                     bodies: tuple[PoseRecorder, float] | None = None) -> None:
        """The mission's rules checked again on what happened (trace_monitor), and with `bodies`
        (the recorder and the mission's wall start) the separation on them: each violation an event
        `rule_violation` on the mission's stream, before its final status."""
        spec = MissionSpec.model_validate(row.spec) if row.spec else None
        trace = trace_from_run(report, plan, spec=spec)
        if bodies is not None:
            trace = with_bodies(trace, bodies[0], bodies[1], self.speed)  # the monitor serve spawns runs with its defaults
        verdict = judge(trace)
        for k, violation in enumerate(verdict.violations):
            self._log(row.id, "rule_violation", violation.to_json(), event=f"rule {k}")

    def _progress(self, plan: StoredPlan) -> list[AgentProgress]:
        deadline = time.monotonic() + 10.0
        agents = {a.agent_id for a in plan.schedule.assignments}
        # Agents reconnect to a restarted router within a couple of seconds: wait for them a little.
        while agents - self.alive() and time.monotonic() < deadline:
            time.sleep(0.2)
        return ask_progress(self.bus, sorted(agents))

    def worker_command(self, kind: str, agent_id: str) -> str:
        """The exact command that starts a simulated worker for this service: its router, its speed
        (the dispatcher converts wall time to plan time with it) and, with credentials, its user."""
        command = f"tessera worker {kind} --id {agent_id} --zenoh-connect {self.worker_connect}"
        if self.speed != 1.0:
            command += f" --speed {'max' if self.speed <= 0 else f'{self.speed:g}'}"
        if self.worker_credentials:
            command += f" --zenoh-user {agent_id} (its password in TESSERA_ZENOH_PASSWORD)"
        return command

    # --- reading -------------------------------------------------------------------------------

    def view(self, mission_id: str) -> dict[str, Any]:
        row = self._row(mission_id)
        log_entries = self.store.events(mission_id)
        events = [e for e in log_entries if e["kind"] == "task"]
        updates = [e for e in log_entries if e["kind"] == "plan_update"]
        tasks = mission_tasks(row.plan["schedule"]["assignments"] if row.plan else [], updates, events,
                              ended=row.status.terminal)
        per_agent: dict[str, dict[str, int]] = defaultdict(lambda: {"done": 0, "total": 0})
        # Places build the target; clears take stray blocks off it first: counted apart, so that "9 of
        # 9 blocks placed" is never read off 14 tasks.
        per_kind: dict[str, dict[str, int]] = {"place": {"done": 0, "total": 0}, "clear": {"done": 0, "total": 0}}
        for t in tasks:
            if t["status"] != TaskStatus.CANCELLED:
                done = t["status"] == TaskStatus.DONE
                per_agent[t["agent_id"]]["total"] += 1
                per_agent[t["agent_id"]]["done"] += done
                kind = per_kind["clear" if t["kind"] == "clear" else "place"]
                kind["total"] += 1
                kind["done"] += done
        return {
            "id": row.id, "conversation_id": row.conversation_id, "mission": row.text, "status": row.status,
            "message": row.message, "spec": row.spec, "schedule": row.plan["schedule"] if row.plan else None,
            "target_cells": row.plan["target_cells"] if row.plan else [],
            "progress": {"done": sum(a["done"] for a in per_agent.values()),
                         "total": sum(a["total"] for a in per_agent.values()), "agents": dict(per_agent),
                         "places": per_kind["place"], "clears": per_kind["clear"]},
            "replans": [u["replan"] for u in updates], "tasks": tasks,
            "events": len(events), "created": row.created, "updated": row.updated,
        }

    def listen(self, mission_id: str) -> asyncio.Queue:
        q: asyncio.Queue = asyncio.Queue()
        with self._lock:
            self._listeners[mission_id].append((asyncio.get_running_loop(), q))
        return q

    def unlisten(self, mission_id: str, q: asyncio.Queue) -> None:
        with self._lock:
            self._listeners[mission_id] = [(loop, x) for loop, x in self._listeners[mission_id] if x is not q]

    def listen_table(self) -> asyncio.Queue:
        """Told after each pose the table took, mission or not."""
        q: asyncio.Queue = asyncio.Queue()
        with self._lock:
            self._table_listeners.append((asyncio.get_running_loop(), q))
        return q

    def unlisten_table(self, q: asyncio.Queue) -> None:
        with self._lock:
            self._table_listeners = [(loop, x) for loop, x in self._table_listeners if x is not q]

    def _log(self, mission_id: str, kind: str, payload: dict, **keys: str) -> int | None:
        """Append to the mission's event log and tell the listeners; None if it was logged already."""
        seq = self.store.append_event(mission_id, kind, payload, **keys)
        if seq is not None:
            self._notify(mission_id, {"kind": "logged", "seq": seq})
        return seq

    def _set_status(self, mission_id: str, status: MissionStatus, message: str = "") -> None:
        self.store.set_status(mission_id, status, message)
        self._notify(mission_id, {"kind": "status", "status": status, "message": message})

    def _notify(self, mission_id: str, item: dict) -> None:
        with self._lock:
            targets = list(self._listeners.get(mission_id, ()))
        _deliver(targets, item)

    def _notify_table(self, item: dict) -> None:
        with self._lock:
            targets = list(self._table_listeners)
        _deliver(targets, item)


def _deliver(targets: list[tuple[asyncio.AbstractEventLoop, asyncio.Queue]], item: dict) -> None:
    for loop, q in targets:
        try:
            loop.call_soon_threadsafe(q.put_nowait, item)
        except RuntimeError:  # that loop is gone
            pass


def _first_profile(replies: list[bytes]) -> AgentProfile | None:
    for reply in replies:
        try:
            return read(AgentProfile, reply)
        except ValidationError:
            continue
    return None


def _stored(kind, data: dict):
    """A message read back from the log, perhaps stored in protocol 1: the payloads are the same but
    for the version, and for the log's own bookkeeping fields."""
    return read(kind, {k: v for k, v in data.items() if k not in ("seq", "kind", "schema_version")})
