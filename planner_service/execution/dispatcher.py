"""The dispatcher: the closed loop of one mission. It releases each task to its agent over the bus
when it is safe (release.py), follows the events (acknowledgements.py), repairs the plan while the
team keeps working (adaptation.py decides, repairs.py computes off the loop), and ends when the
table is verified or nobody left can finish it.

One thread, this loop, owns the plan in force; everything else reaches it through the inbox
(inbox.py): the bus's callbacks, its owner (cancel, feedback, shutdown) and the repair worker.
Every revision passes the independent checker before anything is sent (revision_check.py), is
numbered on from the last one persisted, and is published in order. Planned times are advisory: a
late task delays its successors, and when the delay matters the plan is shifted or re-allocated.
The run never hangs: it ends at once when the remaining work cannot be done, and at a deadline
otherwise. A router outage is not an agent lost: the run waits it out and catches up
(link_watch.py, resume.py). A silent safety monitor stops the arms: the run waits for it, then
fails saying why (safety_watch.py); a protective stop is a delay, and a cell a person keeps
reaching for is re-allocated to them (protective_stops.py). What arrives that the run cannot use is
logged and dropped; it never moves the mission. An unexpected exception withdraws every task sent, is logged with its
traceback, and fails the mission with the reason.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field, replace
from typing import Protocol

import cp_models as cp
from agents.bus import Bus
from agents.inbound import DropLog, receive
from agents.protocol import AgentProgress, BlockPose, Keys, PlanUpdate, Replan, SafetyCommand, StepBack, TaskEvent, TaskRef, encode
from planner_service.domain.status import ExecutionOutcome, RepairReason, TaskStatus
from planner_service.domain.world import World
from planner_service.errors import TesseraError

from . import acknowledgements, release, resume
from .adaptation import Adaptation, Change
from .claims import MAX_CONTRADICTED, Claims, Judged, Verdict, agrees
from .clock import PlanClock
from .fence import Fence
from .inbox import (
    AgentAlive,
    CancelRequested,
    ClaimJudged,
    EventReceived,
    FeedbackReceived,
    Inbox,
    InboxItem,
    LeaseLost,
    PoseReceived,
    ProfileReceived,
    RepairFinished,
    ShutdownRequested,
)
from .link_watch import Link, LinkWatch
from .live_table import LiveTable, Verification
from .plan_state import PlanState
from .pose_gate import Heard, PoseGate
from .protective_stops import ProtectiveStops
from .repairs import (
    MAX_RECOMPUTES,
    REPAIR_TIME_LIMIT_S,
    Impossible,
    RepairContext,
    RepairJob,
    RepairRequest,
    RepairWorker,
    compute,
    snapshot,
    still_valid,
)
from .revision_check import check_revision
from .safety_watch import SafetyWatch
from .sessions import AgentSessions
from .tasks import ACTIVE, OPEN, TaskRecord
from .versions import AgentVersions

__all__ = ["DEFAULT_REPLAN_THRESHOLD", "Dispatcher", "ExecutablePlan", "ExecutionReport", "TaskRecord",
           "new_mission_id"]

DEFAULT_REPLAN_THRESHOLD = 0.1
FINAL_REPAIR_ROUNDS = 3  # repairs allowed after every task ended but the table did not verify
TEAM_GRACE_S = 3.0       # how long a mission waits for team members it has no work for yet
log = logging.getLogger("tessera.dispatcher")


class ExecutablePlan(Protocol):
    """What the dispatcher needs of a plan: a PlanResult has it, and so has a plan read back from
    a file or the store (`clears`: the stock slot grounding chose for each clear task)."""

    world: World
    problem: cp.SchedulingProblem
    schedule: cp.Schedule
    target_cells: list[tuple[int, int]]


def new_mission_id() -> str:
    return "m-" + uuid.uuid4().hex[:8]


@dataclass
class ExecutionReport:
    mission_id: str
    outcome: ExecutionOutcome
    message: str
    verification: Verification | None
    tasks: list[TaskRecord]
    planned_makespan_s: float
    actual_makespan_s: float
    events: int
    event_log: list[TaskEvent] = field(default_factory=list)
    replans: list[Replan] = field(default_factory=list)
    executed_makespan_s: float = 0.0  # plan seconds, by the agents' own clocks: comparable with the plan's
    revisions_failed_check: int = 0   # revisions the checker refused (a bug each: the greedy repair stood in)
    blocked_s: list[float] = field(default_factory=list)  # how long the loop took per item it handled
    quarantined: dict[str, str] = field(default_factory=dict)  # agent -> why the mission went on without it
    step_backs: list[dict] = field(default_factory=list)  # people asked to step back: {at_s, agent_id, arm_id, detail}

    @property
    def ok(self) -> bool:
        return self.outcome == ExecutionOutcome.VERIFIED


class _Stop(Exception):
    """Raised inside the loop to end the run with this report."""

    def __init__(self, report: ExecutionReport):
        self.report = report


class Dispatcher:
    def __init__(
        self,
        bus: Bus,
        result: ExecutablePlan,
        *,
        mission_id: str | None = None,
        speed: float = 1.0,
        deadline_s: float | None = None,
        table: LiveTable | None = None,
        replan_threshold: float = DEFAULT_REPLAN_THRESHOLD,
        repair_parameters: cp.SolveParameters | None = None,
        on_update: Callable[[Dispatcher], None] | None = None,
        health: Callable[[], dict[str, str]] | None = None,
        on_event: Callable[[TaskEvent], None] | None = None,
        on_pose: Callable[[BlockPose], None] | None = None,
        on_plan: Callable[[PlanUpdate], None] | None = None,
        on_done: Callable[[TaskRecord, float], None] | None = None,
        on_start: Callable[[], None] | None = None,
        hooks: list[Callable[[Dispatcher], None]] | None = None,
        gate: PoseGate | None = None,
        sessions: AgentSessions | None = None,
        claims: Claims | None = None,
        on_quarantine: Callable[[str, str], None] | None = None,
        fence: Fence | None = None,
        safety: SafetyWatch | None = None,
        on_safety: Callable[[SafetyCommand], None] | None = None,
        on_ask: Callable[[str, str], None] | None = None,
    ):
        self.bus = bus
        # The dispatch lease of a replica (fence.py): its epoch goes on every assignment and cancel.
        self.fence = fence
        self.epoch: int | None = fence.epoch if fence is not None else None
        # Which session holds each agent id: the service's, shared by its missions; else this run's own.
        self.sessions = sessions if sessions is not None else AgentSessions(bus)
        self._own_sessions = sessions is None
        self.result = result
        self.world: World = result.world
        self.mission_id = mission_id or new_mission_id()
        self.clock = PlanClock(speed)
        self.paced = self.clock.paced
        self.speed = self.clock.speed
        self.deadline_s = deadline_s or (60.0 + 3.0 * result.schedule.makespan_s / self.speed)
        self._fixed_deadline = deadline_s is not None
        self.on_update = on_update or (lambda d: None)
        # Beyond liveliness: the caller may know more (a worker process that exited, say): agent -> how.
        self.health = health or (lambda: {})
        # Persistence hooks: every task event, block pose and revised plan, as it happens.
        self.on_event = on_event or (lambda e: None)
        self.on_pose = on_pose or (lambda p: None)
        self.on_plan = on_plan or (lambda u: None)
        # A task confirmed done, with the plan seconds it took: a person's learned model keeps it.
        self.on_done = on_done or (lambda r, took: None)
        self.on_start = on_start or (lambda: None)
        self.hooks = hooks or []
        self.table = table if table is not None else LiveTable(self.world)
        clears = {c["task_id"]: c for c in getattr(result, "clears", None) or []}
        self.state = PlanState.from_schedule(result.problem, result.schedule, self.clock, clears)
        parameters = repair_parameters or cp.SolveParameters(time_limit_s=REPAIR_TIME_LIMIT_S, workers=2, seed=0)
        self.adaptation = Adaptation(RepairContext(self.world, result.problem, parameters), self.state, self.table,
                                     list(result.target_cells), threshold=replan_threshold, clock=self.now)
        self.inbox = Inbox()
        self.versions = AgentVersions(bus)
        self.event_log: list[TaskEvent] = []
        self.cancelled = False
        self.revisions_failed_check = 0
        self.blocked_s: list[float] = []
        self._alive: set[str] = set()
        self._started = False
        self._requests: list[RepairRequest] = []
        self._in_flight: RepairJob | None = None
        self._table_check: str | None = None  # a reason to compare the table with the plan, after this item
        self._observed_at: float | None = None
        self.drops = DropLog(log)  # what arrived that the run cannot use, said and counted
        # Poses pass it before the table takes them: its owner's (counted with every run's), or its own.
        self.gate = gate or PoseGate(self.world, log, self.drops)
        # Poses that are claims are confirmed against the table's sensing first (claims.py).
        self.claims = claims or Claims(bus, log, self.drops)
        self.on_quarantine = on_quarantine or (lambda agent, reason: None)
        # What the arms say of the safety monitor they obey (this run starts and closes the watch).
        self.safety = safety
        self._arms = {a.id for a in self.world.agents if a.kind == "manipulator"}
        # Each change of an arm's mode, as it is heard: a delay, or a cell contested (protective_stops.py).
        self.on_safety = on_safety or (lambda command: None)
        # A person asked to do something (step back from an arm a lasting stop holds): (person, text).
        self.on_ask = on_ask or (lambda person, text: None)
        self.step_backs: list[dict] = []  # each person asked to step back, for the report
        self.protective_stops = ProtectiveStops(self.world, self.adaptation, self.state.now_s)
        self.given: set[tuple[str, str]] = set()       # (agent, block) of every assignment sent in this mission
        self.contradicted: dict[str, int] = {}         # agent -> its claims the sensing contradicted, this mission
        self.quarantined: dict[str, str] = {}          # agent -> why the mission goes on without it
        self.link = LinkWatch(bus.connected)
        self._worker: RepairWorker | None = None
        self._last_update: PlanUpdate | None = None
        self._answers: list[Future] = []          # follow-ups waiting for their repair's words
        self._answers_lock = threading.Lock()
        self._early_feedback: list[FeedbackReceived] = []  # arrived before the run started: applied at its start
        # What the agents reported of their tasks before the run started: a run picked up again
        # (resume) hears them from the moment it asks the agents their progress; applied at its start.
        self._early_events: list[EventReceived] = []
        self._subscriptions: list = []

    @property
    def records(self) -> dict[str, TaskRecord]:
        return self.state.records

    @property
    def replans(self) -> list[Replan]:
        return self.state.replans

    def now(self) -> float:
        """The mission clock (plan seconds when paced; wall seconds flat out)."""
        return self.clock.mission_s()

    # --- the bus's side (any thread) --------------------------------------------------------------

    def _on_event(self, key: str, payload: bytes) -> None:
        if (event := receive(key, payload, TaskEvent, self.drops)) is not None:
            self.inbox.put(EventReceived(event, Keys.sender_of(key)))

    def _on_block(self, key: str, payload: bytes) -> None:
        """Only a pose the world can hold, of one of its blocks, on its key (pose_gate.py): another
        would stand on a cell and fail the verification of a table that is right, or poison the plan."""
        if (heard := self.gate.receive(key, payload)) is not None:
            self.inbox.put(PoseReceived(heard.pose, heard.sender))

    def _on_alive(self, agent: str, alive: bool) -> None:
        self.inbox.put(AgentAlive(agent, alive))

    def _on_profile(self, agent_id: str, versions: tuple[str, ...]) -> None:
        self.inbox.put(ProfileReceived(agent_id, versions))

    def _on_repaired(self, job: RepairJob, result, solve_time_s: float) -> None:
        self.inbox.put(RepairFinished((job, result, solve_time_s)))

    def lose_lease(self, why: str) -> None:
        """Thread-safe: another replica dispatches the mission now; this run sends nothing more."""
        self.inbox.put(LeaseLost(why))

    def fenced(self) -> bool:
        """This run's lease is gone: nothing it would send may go out (release.send checks it)."""
        return self.fence is not None and not self.fence.held()

    def _check_fence(self) -> None:
        if self.fenced():
            raise _Stop(self._lost("its dispatch lease expired before it was renewed"))

    def _lost(self, why: str) -> ExecutionReport:
        """The run ends as it stands: nothing withdrawn, nothing marked, the mission left executing
        for the replica that holds the lease now (it resumes it from the store and the agents)."""
        log.warning("mission %s: this replica stops dispatching it (epoch %s): %s", self.mission_id, self.epoch, why)
        return self._report(ExecutionOutcome.LEASE_LOST, f"another replica dispatches the mission now: {why}", None)

    def cancel(self, reason: str = "cancelled") -> None:
        """Thread-safe: stop releasing tasks; agents drop the ones they have not started."""
        self.inbox.put(CancelRequested(reason))

    def shutdown(self) -> None:
        """Thread-safe: the planner is stopping; the run ends now and the mission stays resumable."""
        self.inbox.put(ShutdownRequested())

    def feedback(self, problem: cp.SchedulingProblem, text: str) -> Future[Replan | str]:
        """Thread-safe: re-plan the remaining work under this problem's rules and objective (the
        mission re-planned with a person's follow-up, such as "I'm tired"; `text` says it, and what
        it was read as). The future gets the repair's Replan once applied, or why there is none."""
        item = FeedbackReceived(problem, text)
        with self._answers_lock:
            self._answers.append(item.answer)
        self.inbox.put(item)
        return item.answer

    def resume(self, events: list[TaskEvent], poses: list[BlockPose], progress: Callable[[], list[AgentProgress]],
               plan: PlanUpdate | None = None) -> None:
        """Pick up a mission a previous run left executing (resume.py). `progress` asks the agents
        theirs: it is called once this run hears the mission, so that a task an agent ends after
        answering (it had it in hand) is heard, not lost between its answer and the run's start;
        such a run must then be run (or `stop_listening`)."""
        self.listen()
        resume.resume(self, events, poses, progress(), plan)

    def listen(self) -> None:
        """From now on, the mission's task events and the blocks' poses go to the inbox (once; the
        run closes them when it ends)."""
        if not self._subscriptions:
            self._subscriptions = [
                self.bus.subscribe(Keys.mission_events(self.mission_id), self._on_event),
                self.bus.subscribe(Keys.BLOCKS_ALL, self._on_block),
            ]

    def stop_listening(self) -> None:
        for handle in self._subscriptions:
            handle.close()
        self._subscriptions = []

    # --- the run --------------------------------------------------------------------------------

    def run(self, *, wait_for_agents_s: float = 30.0) -> ExecutionReport:
        self.listen()
        if self._own_sessions:
            self.sessions.start()
        unlisten = self.sessions.listen(self._on_alive)
        self._worker = RepairWorker(self._on_repaired, self.adaptation.ctx.lost)
        if self.safety is not None:
            self.safety.start()
        try:
            self._wait_for_agents(wait_for_agents_s)
            return self._execute()
        except _Stop as stop:
            return stop.report
        except Exception as exc:  # a bug: nothing sent may run on unsupervised, and the reason is said
            if isinstance(exc, TesseraError):  # said in words by whoever raised it (a full disk: the store)
                log.error("mission %s: stopped: %s", self.mission_id, exc)
                message = f"stopped: {exc}"
            else:
                log.exception("mission %s: the dispatcher failed", self.mission_id)
                message = f"internal error: {type(exc).__name__}: {exc}"
            self._withdraw("the planner failed")
            self._end_unfinished()
            return self._report(ExecutionOutcome.FAILED, message, None)
        finally:
            self._worker.close()
            if self.safety is not None:
                self.safety.close()
            unlisten()
            self.stop_listening()
            if self._own_sessions:
                self.sessions.close()
            with self._answers_lock:
                for answer in self._answers:
                    if not answer.done():
                        answer.set_result("the mission ended before the rest of its work was re-planned")

    def _wait_for_agents(self, wait_s: float) -> None:
        """Until every agent with work is alive; then a moment more for the rest of the team, whom
        a repair may need (but a mission does not wait for an agent it has no work for)."""
        needed = {r.agent_id for r in self.state.unfinished()}
        team = {a.id for a in self.result.problem.agents}
        deadline = time.monotonic() + wait_s
        grace: float | None = None
        while True:
            self._check_fence()
            if needed <= self._alive:
                grace = grace or min(deadline, time.monotonic() + TEAM_GRACE_S)
                # The whole team, and the versions the agents with work speak (asked as they came alive).
                if (team <= self._alive and needed <= self.versions.known()) or time.monotonic() >= grace:
                    return
            dead = {agent: how for agent, how in self.health().items() if agent in needed}
            if dead:
                agent, how = sorted(dead.items())[0]
                self._fail(f"agent {agent} {how}")
            if time.monotonic() > deadline:
                missing = ", ".join(sorted(needed - self._alive))
                self._fail(f"agents {missing} never came alive on the bus within {wait_s:g} s")
            if (item := self.inbox.get()) is not None:
                self._handle(item)

    def _execute(self) -> ExecutionReport:
        self._started = True
        self.clock.start()
        self.adaptation.available = set(self._alive)
        self.on_start()
        # Heard while the run was picked up and waited for its team: a task an agent had in hand
        # when it answered its progress may have ended since (arrived before the start: at the start).
        for early in self._early_events:
            if self._from_task_agent(early.event, early.sender):
                self._on_task_event(early.event, max(early.at, self.clock.t0))
        self._early_events.clear()
        for agent, reason in self.quarantined.items():  # quarantined while the run waited for its team
            self.carry_out(self.adaptation.agent_lost(agent, f"was quarantined: {reason}"))
        # A mission starts from the table as it is: the plan was made for it, so normally nothing
        # differs; if a block moved since it was planned, the plan is repaired now.
        self.carry_out(self.adaptation.table_changed("the table changed since the plan was made"))
        for early in self._early_feedback:
            self.carry_out(self.adaptation.feedback(early.problem, early.text, early.answer))
        self._release()
        last_resend, final_rounds = time.monotonic(), 0
        while True:
            self._check_fence()
            self._observed_at = time.monotonic()  # what the loop itself notices, it notices now
            if time.monotonic() - last_resend > 1.0:
                last_resend = time.monotonic()
                acknowledgements.resend_unacknowledged(self)
            acknowledgements.settle_dones(self)
            for agent, how in self.health().items():
                if agent not in self.adaptation.ctx.lost:
                    self.carry_out(self.adaptation.agent_lost(agent, how))
            self._watch_link()
            self._watch_safety()
            self._after_item()
            if not self.state.unfinished() and self._in_flight is None and not self._requests:
                final_rounds = self._finish(final_rounds)
                continue
            if time.monotonic() - self.clock.t0 > self.deadline_s:
                left = len(self.state.unfinished())
                self._fail(f"the mission passed its deadline of {self.deadline_s:.0f} s with {left} tasks not done")
            if (item := self.inbox.get()) is not None:
                started = time.perf_counter()
                self._handle(item)
                self._after_item()
                self.blocked_s.append(time.perf_counter() - started)
            for hook in self.hooks:
                hook(self)

    def _watch_safety(self) -> None:
        if self.safety is None:
            return
        hands = self.safety.hands_now()
        for command in self.safety.take_changes():
            self.on_safety(command)
            change = self.protective_stops.heard(command, hands.get(command.person, []) if command.person else [])
            if change.replans or change.repair or change.withdraw:
                self.carry_out(change)
        # A hand that came over a held arm's cell, or left it; a stop that lasts while its person is idle.
        change = self.protective_stops.watch(hands)
        if change.repair or change.withdraw or change.asks:
            self.carry_out(change)
        why = self.safety.failure({r.agent_id for r in self.state.unfinished()} & self._arms)
        if why is not None:
            self._fail(why)

    def _finish(self, final_rounds: int) -> int:
        """Every task ended: judge the table (a late pose may still change it), or repair it."""
        deadline = time.monotonic() + 0.3
        while time.monotonic() < deadline:
            if (item := self.inbox.get(0.05)) is not None:
                self._handle(item)
                # The hooks see the late pose too: a fault due once a cell is filled (the demo's
                # `remove`) may strike the last cell, as it would on a real table.
                for hook in self.hooks:
                    hook(self)
        self._after_item()
        if self.state.unfinished() or self._in_flight is not None or self._requests:
            return final_rounds  # a late pose changed the table and a repair added work
        verification = self.table.verify(self.adaptation.target)
        if verification.verified:
            raise _Stop(self._report(ExecutionOutcome.VERIFIED, verification.message, verification))
        change = self.adaptation.table_changed(verification.message) if final_rounds < FINAL_REPAIR_ROUNDS else Change()
        if not change.replans and change.impossible is None and change.repair is None:
            raise _Stop(self._report(ExecutionOutcome.NOT_VERIFIED, verification.message, verification))
        self.carry_out(change)
        return final_rounds + 1

    def _handle(self, item: InboxItem) -> None:
        """Everything that arrives, in one place."""
        self._observed_at = item.at
        match item:
            case PoseReceived():
                self.take_pose(item)
            case ClaimJudged(judged):
                self._judged(judged)
            case AgentAlive(agent, up):
                (self._alive.add if up else self._alive.discard)(agent)
                # A drop is judged in _watch_link, once it is clear whether the agent or the router went away.
                (self.link.agent_up if up else self.link.agent_down)(agent)
                if up:
                    self.versions.ask(agent, self._on_profile)
                else:
                    self.versions.forget(agent)
                if self._started and up and agent not in self.quarantined:
                    self.adaptation.available.add(agent)
                    self.adaptation.ctx.lost.pop(agent, None)
            case ProfileReceived(agent, versions):
                self.versions.learned(agent, versions)
            case EventReceived(event, sender) if self._started:
                if self._from_task_agent(event, sender):
                    self._on_task_event(event, item.at)
            case EventReceived():  # a resumed run's agents, before it starts (_execute applies them)
                self._early_events.append(item)
            case FeedbackReceived(problem, text, answer) if self._started:
                self.carry_out(self.adaptation.feedback(problem, text, answer))
            case FeedbackReceived():
                self._early_feedback.append(item)
            case RepairFinished(result):
                self._repair_finished(*result)
            case CancelRequested(reason):
                self._cancel(reason)
            case LeaseLost(why):
                raise _Stop(self._lost(why))
            case ShutdownRequested():
                raise _Stop(self._report(ExecutionOutcome.SHUTDOWN,
                                         "the planner is stopping; the mission resumes at its next start", None))
        self.on_update(self)

    def take_pose(self, item: PoseReceived) -> None:
        pose = item.pose
        if item.sender == Keys.OBSERVER and agrees(self.table.poses[pose.block_id], pose):
            return  # the sensing's periodic word on a block the table has right: no new version, no repair lost
        if item.sender is not None and item.sender != Keys.OBSERVER and not self._own(pose, item.sender) \
                and not self._own_older(pose, item.sender):
            # A claim: not on the table until the sensing confirms it (claims.py).
            self.claims.judge(Heard(pose, item.sender), lambda judged: self.inbox.put(ClaimJudged(judged)))
            return
        if self.table.update(pose) is None:
            return  # not a pose this world can hold (the gate said why): nothing changed
        self.on_pose(pose)
        if self._started and not self._explained(pose):
            who = "the table's sensing" if pose.moved_by == Keys.OBSERVER else pose.moved_by
            self._table_check = self._table_check or f"block {pose.block_id} moved by {who}"

    def _after_item(self) -> None:
        """What an item set in motion: the table compared with the plan, the tasks now ready sent."""
        if self._table_check is not None:
            reason, self._table_check = self._table_check, None
            self.carry_out(self.adaptation.table_changed(reason))
        self._release()

    def _watch_link(self) -> None:
        """Agents whose token dropped, told apart from a router outage, which the run waits out and
        then catches up on (link_watch.py)."""
        needed = {r.agent_id for r in self.state.unfinished() if r.assigned}
        team = {a.id for a in self.state.team}
        verdict = self.link.poll(missing=needed - self._alive, anyone_left=bool(team & self._alive))
        if verdict.state is Link.GAVE_UP:
            self._fail(verdict.message)
        if verdict.state is Link.RECONNECTED:
            resume.catch_up(self, sorted(needed))
        for agent in verdict.lost:
            if agent in needed and agent not in self.adaptation.ctx.lost:
                self.carry_out(self.adaptation.agent_lost(agent, "disappeared"))

    def _own(self, pose: BlockPose, sender: str) -> bool:
        """A pose from the agent whose own task moves that block (sent to it, or done by it)."""
        return bool(sender) and any(r.block_id == pose.block_id and r.agent_id == sender
                                    and r.status in (*ACTIVE, TaskStatus.DONE) for r in self.records.values())

    def _own_older(self, pose: BlockPose, sender: str) -> bool:
        """A pose on protocol 4's bare key (no sender in it) from an agent that speaks no later
        version, about its own task's block: taken as version 4 took it, so an older agent works on."""
        return sender == "" and int(self.versions.of(pose.moved_by)) < 5 and self._own(pose, pose.moved_by)

    def _judged(self, judged: Judged) -> None:
        """The sensing's word on a claim: its pose is the truth, taken if the table differs; a
        contradicted claim counts against its sender, and a confirmed move of a block the sender was
        never given quarantines it at once."""
        sensed, block = judged.sensed, judged.claim.block_id
        moved = sensed is not None and not agrees(self.table.poses[block], sensed)
        if sensed is not None and moved:
            self.take_pose(PoseReceived(sensed))
        agent = judged.sender
        if not agent or agent == Keys.OBSERVER or agent not in {a.id for a in self.state.team}:
            return
        if judged.verdict is Verdict.CONTRADICTED:
            self.contradicted[agent] = count = self.contradicted.get(agent, 0) + 1
            if count > MAX_CONTRADICTED:
                self.quarantine(agent, f"{count} of its block poses were contradicted by the table's sensing "
                                       f"(the last: block {block})")
        elif judged.verdict is Verdict.CONFIRMED and moved and (agent, block) not in self.given:
            self.quarantine(agent, f"it moved block {block}, which it was never given")

    def quarantine(self, agent: str, reason: str) -> None:
        """The mission goes on without this agent, as without one that left (its work re-planned to
        the others), and says why on its stream; the agent is not given work again in this mission."""
        if agent in self.quarantined:
            return
        self.quarantined[agent] = reason
        log.warning("mission %s: agent %s quarantined: %s", self.mission_id, agent, reason)
        self.on_quarantine(agent, reason)
        if self._started:  # else the run starts without it (_execute)
            self.carry_out(self.adaptation.agent_lost(agent, f"was quarantined: {reason}"))

    def _explained(self, pose: BlockPose) -> bool:
        """A pose its task explains: that task's agent moving that task's block."""
        return any(r.block_id == pose.block_id and r.agent_id == pose.moved_by
                   and r.status in (*ACTIVE, TaskStatus.DONE) for r in self.records.values())

    # --- task events ------------------------------------------------------------------------

    def _from_task_agent(self, event: TaskEvent, sender: str) -> bool:
        """Only a task's own agent reports on it: the agent in the event's key (the router's access
        rules vouch for that one) and its agent_id must both be the task's. Others are logged and
        dropped: forged, or confused, they must not move the mission."""
        record = self.state.by_wire(event.task_id)
        if record is not None and event.mission_id == self.mission_id and sender == event.agent_id == record.agent_id:
            return True
        ref = TaskRef.parse_or_none(event.task_id)
        if record is None and event.mission_id == self.mission_id and ref is not None and ref.task_id in self.records:
            return False  # another attempt's: that attempt was taken back, nothing to say
        self.drops.drop(Keys.events(self.mission_id, sender or "?"),
                        f"an event with agent_id {event.agent_id!r} about a task that is not the sender's",
                        example=f"{event.event} of {event.task_id!r} in mission {event.mission_id!r}")
        return False

    def _on_task_event(self, event: TaskEvent, at: float) -> None:
        record = self.state.by_wire(event.task_id)
        self.event_log.append(event)
        self.on_event(event)
        if event.event == "accepted":
            if record.status == TaskStatus.RELEASED:
                self.state.move(record, TaskStatus.ACCEPTED)
        elif event.event == "started" and record.status in (TaskStatus.RELEASED, TaskStatus.ACCEPTED):
            self.state.move(record, TaskStatus.STARTED)
            record.started_s, record.sim_started_s = self.clock.mission_s(at), event.sim_time_s
            record.plan_start_s = self._plan_start(record, at)
        elif event.event == "done" and record.status in ACTIVE:
            self._done(record, event, at)
        elif event.event == "failed" and record.status in ACTIVE and event.failure.value != "cancelled":
            record.ended_s = self.clock.mission_s(at)
            # The failed attempt took its agent's time: the retry starts after it, not where it began.
            start = record.plan_start_s if record.plan_start_s is not None else self._plan_start(record, at)
            record.plan_end_s = round(start + self._took(record, event, at), 3)
            self.carry_out(self.adaptation.task_failed(record, event.agent_id, event.failure, event.reason))

    def _plan_start(self, record: TaskRecord, at: float) -> float:
        if self.paced:
            return round(self.clock.mission_s(at), 3)
        deps = [self.records[d].plan_end_s or 0.0 for d in self.state.after.get(record.task_id, ())]
        return round(max([self.state.agent_free_s(record.agent_id), *deps]), 3)

    def _took(self, record: TaskRecord, event: TaskEvent, at: float) -> float:
        """How long the task really took, in plan seconds: from the arrivals of its events when paced,
        by the agent's own clock flat out."""
        if self.paced and record.plan_start_s is not None:
            return max(0.0, self.clock.mission_s(at) - record.plan_start_s)
        if record.sim_started_s is not None and event.sim_time_s > record.sim_started_s:
            return event.sim_time_s - record.sim_started_s
        return record.booked_s

    def _done(self, record: TaskRecord, event: TaskEvent, at: float) -> None:
        # Whether its time was seen, not stood in for by its booking (a person's learned model keeps only those).
        record.took_seen = record.plan_start_s is not None if self.paced else (
            record.sim_started_s is not None and event.sim_time_s > record.sim_started_s)
        if record.plan_start_s is None:  # its 'started' was lost
            record.plan_start_s = self._plan_start(record, at) if not self.paced else round(
                self.clock.mission_s(at) - record.booked_s, 3)
        took = self._took(record, event, at)
        record.ended_s = self.clock.mission_s(at)
        record.plan_end_s = round(record.plan_start_s + took, 3)
        record.done_at, record.done_took_s = at, took
        if acknowledgements.landed(self, record):
            self.confirm(record)
        # else: the block's pose may come a moment later (acknowledgements.settle_dones)

    def confirm(self, record: TaskRecord) -> None:
        took, record.done_at = record.done_took_s or record.booked_s, None
        self.state.move(record, TaskStatus.DONE)
        self.on_done(record, took)
        self.carry_out(self.adaptation.task_done(record, took))

    # --- repairs ------------------------------------------------------------------------------

    def _request(self, request: RepairRequest) -> None:
        if request.observed_at is None:
            request = replace(request, observed_at=self._observed_at or time.monotonic())
        self._requests.append(request)
        if self._in_flight is None:
            self._start_repair(0)

    def _start_repair(self, attempt: int) -> None:
        requests, self._requests = tuple(self._requests), []
        job = snapshot(self.adaptation.ctx, self.state, self.table.snapshot(), self.adaptation.available, requests,
                       attempt, lookahead_s=self._lookahead_s(attempt))
        if attempt > MAX_RECOMPUTES:  # the plan kept moving under it: the greedy repair, here, where nothing moves
            started = time.perf_counter()
            self._apply_repair(job, compute(job, dict(self.adaptation.ctx.lost), greedy=True),
                               time.perf_counter() - started)
            return
        self._in_flight = job
        self._worker.submit(job)

    def _lookahead_s(self, attempt: int) -> float:
        """Plan seconds that pass while a repair is solved: its limit times the plan's rate (the speed
        when paced; flat out, the plan seconds the team got through per wall second so far)."""
        limit = self.adaptation.ctx.parameters.time_limit_s / 2 ** attempt
        rate = self.speed if self.paced else max(1.0, self.state.now_s() / max(self.clock.wall_s(), 1e-3))
        return limit * rate

    def _repair_finished(self, job: RepairJob, result, solve_time_s: float) -> None:
        self._in_flight = None
        if still_valid(job, self.state, self.adaptation.available, result):
            self._apply_repair(job, result, solve_time_s)
        else:
            log.info("mission %s: a repair (%s) no longer fits the plan in force; computed again (attempt %d)",
                     self.mission_id, job.reason.value, job.attempt + 1)
            self._requests = list(job.requests) + self._requests
            self._start_repair(job.attempt + 1)
            return
        if self._requests and self._in_flight is None:
            self._start_repair(0)

    def _apply_repair(self, job: RepairJob, result, solve_time_s: float) -> None:
        answers = [r.answer for r in job.requests if r.answer is not None]
        if isinstance(result, Impossible):
            for answer in answers:
                answer.set_result(result.message)
            self.carry_out(Change(impossible=result))
            return
        self._observed_at = job.observed_at
        self.carry_out(self.adaptation.repaired(job, result, solve_time_s))
        for answer in answers:  # the revision as it went out, checked and published
            answer.set_result(self.state.replans[-1])

    # --- acting ---------------------------------------------------------------------------------

    def carry_out(self, change: Change) -> None:
        for person, arm, text in change.asks:
            self._ask_to_step_back(person, arm, text)
        for agent, wire_id in change.withdraw:
            release.withdraw(self, agent, wire_id, "re-planned")
        if change.impossible is not None:
            self._withdraw("the remaining work cannot be finished")
            for record in self.state.with_status(*OPEN):
                if record.cell in change.impossible.cells:
                    self.state.move(record, TaskStatus.FAILED)  # what cannot be done; the rest is withdrawn
            self._end_unfinished()
            raise _Stop(self._report(ExecutionOutcome.IMPOSSIBLE, change.impossible.message, None))
        if change.replans:
            self._check_before_sending()
        self._release()  # the new assignments first, then the news of the repair
        for replan in change.replans:
            self._publish(replan)
        if change.repair is not None:
            self._request(change.repair)
        if change.replans and not self._fixed_deadline:  # a longer plan deserves a later deadline
            self.deadline_s = max(self.deadline_s, self.clock.wall_s() + 60.0 + 3.0 * self.state.makespan_s / self.speed)

    def _ask_to_step_back(self, person: str, arm: str, text: str) -> None:
        """A lasting stop nobody can take over: the person is told on the bus (a `step_back` on their
        tasks key, protocol 6: the simulated person draws back) and on the mission's stream."""
        self.step_backs.append({"at_s": round(self.now(), 3), "agent_id": person, "arm_id": arm, "detail": text})
        self.on_ask(person, text)
        if int(self.versions.of(person)) >= 6:  # an older agent has no such message: the stream alone says it
            release.send(self, person, StepBack(mission_id=self.mission_id, agent_id=person, arm_id=arm, reason=text))

    def _check_before_sending(self) -> None:
        """A revision the independent checker refuses is a bug: logged, counted, and replaced by the
        greedy repair of the same state; if even that fails, the mission fails with the reason."""
        errors = check_revision(self.state)
        if not errors:
            return
        self.revisions_failed_check += 1
        log.error("mission %s: revision refused by the checker: %s", self.mission_id, "; ".join(errors[:5]))
        reason = RepairReason(self.state.replans[-1].reason) if self.state.replans else RepairReason.CELL_CHANGED
        job = snapshot(self.adaptation.ctx, self.state, self.table.snapshot(), self.adaptation.available,
                       (RepairRequest(reason, "the checker refused the revision"),))
        result = compute(job, dict(self.adaptation.ctx.lost), greedy=True)
        if isinstance(result, Impossible):
            self._fail(f"a revision failed the schedule checker ({errors[0]}), and no greedy repair exists: {result.message}")
        self.adaptation.apply_repair(job, result)
        errors = check_revision(self.state)
        if errors:
            self._fail(f"a revision failed the schedule checker, and so did the greedy repair: {errors[0]} "
                       "(a bug; please report it)")
        replan = self.state.replans[-1]  # it goes out as the plan it now is
        replan.makespan_after_s, replan.plan_time_s = round(self.state.makespan_s, 3), self.state.predicted_at
        replan.objective_after = round(self.state.objective(), 4)
        replan.detail += "; the checker refused the repair, the greedy repair stood in"

    def _publish(self, replan: Replan) -> None:
        handled_in_s = time.monotonic() - (self._observed_at or time.monotonic())
        replan.handled_in_s = round(handled_in_s, 4)
        self.state.revision += 1
        update = PlanUpdate(mission_id=self.mission_id, revision=self.state.revision, replan=replan,
                            tasks=self.state.planned_tasks())
        team = [a.id for a in self.state.team if a.id in self._alive]  # what every agent still there reads
        self._check_fence()  # a replica that lost the lease neither stores nor sends another revision
        self.on_plan(update)  # stored first: a restart then numbers on from it, whether it went out or not
        self.bus.publish(Keys.plan(self.mission_id), encode(update, self.versions.lowest(team)))
        self._last_update = update

    def republish(self) -> None:
        """The plan in force again, under the revision it went out with (readers take a repeat as one)."""
        if self._last_update is not None and not self.fenced():
            team = [a.id for a in self.state.team if a.id in self._alive]
            self.bus.publish(Keys.plan(self.mission_id), encode(self._last_update, self.versions.lowest(team)))

    def _release(self) -> None:
        if not self._started:
            return
        gone = release.release_ready(self)
        if gone is not None:
            self._table_check = self._table_check or f"block {gone.block_id} of {gone.task_id} is no longer free"

    def _withdraw(self, reason: str) -> None:
        """Cancel what was sent and not started: an agent must not carry on with a dead mission."""
        for record in self.state.with_status(TaskStatus.RELEASED, TaskStatus.ACCEPTED):
            release.withdraw(self, record.agent_id, record.wire_id, reason)

    def _end_unfinished(self) -> None:
        for record in self.state.with_status(*OPEN):
            self.state.move(record, TaskStatus.CANCELLED)

    def _fail(self, message: str) -> None:
        self._withdraw(message)
        self._end_unfinished()
        raise _Stop(self._report(ExecutionOutcome.FAILED, message, None))

    def _cancel(self, reason: str) -> None:
        self.cancelled = True
        self._withdraw(reason)
        running = [r.task_id for r in self.state.with_status(TaskStatus.STARTED)]
        done = len(self.state.with_status(TaskStatus.DONE))
        total = len([r for r in self.records.values() if r.status != TaskStatus.CANCELLED])
        self._end_unfinished()
        note = f"; {len(running)} task(s) already under way finish on their own" if running else ""
        raise _Stop(self._report(ExecutionOutcome.CANCELLED, f"cancelled after {done} of {total} tasks: {reason}{note}", None))

    def _report(self, outcome: ExecutionOutcome, message: str, verification: Verification | None) -> ExecutionReport:
        ends = [r.ended_s for r in self.records.values() if r.ended_s is not None]
        return ExecutionReport(
            mission_id=self.mission_id, outcome=outcome, message=message, verification=verification,
            tasks=self.state.ordered(), planned_makespan_s=self.result.schedule.makespan_s,
            actual_makespan_s=max(ends, default=0.0), events=len(self.event_log), event_log=list(self.event_log),
            replans=list(self.state.replans), executed_makespan_s=self.state.now_s() if not self.paced else max(
                [r.plan_end_s for r in self.records.values() if r.plan_end_s is not None], default=0.0),
            revisions_failed_check=self.revisions_failed_check, blocked_s=list(self.blocked_s),
            quarantined=dict(self.quarantined), step_backs=list(self.step_backs),
        )

