"""The agent client base class: everything an agent does on the bus except the work itself.

A real robot bridge or a person's tablet subclasses `AgentClient` and implements `execute()`:

    class MyArm(AgentClient):
        def execute(self, task: TaskAssignment) -> Outcome:
            ok = my_robot.pick_and_place(task.block_position_m, task.cell_position_m)
            return Outcome(ok=ok, reason="" if ok else "grasp failed",
                           block_position_m=(*task.cell_position_m, 0.02))

    with ZenohBus(connect="tcp/127.0.0.1:7447") as bus:
        MyArm(bus, profile).run(stop_event)

The base class declares the liveliness token, serves the profile (and estimates), receives task
assignments in order, reports accepted / started / done / failed events, and publishes the block's
pose after each placement (protocol 5: on `tessera/world/blocks/{block}/{agent}`). It speaks protocol
version 6 (and 5, 4, 3 or 2 to a planner that speaks only those: set `planner_versions` from the world
layout). In version 6 it fences: an assignment or a cancel whose lease epoch is below the highest it
has seen for that mission (a replica that lost the lease to another) is ignored. In version 4 its liveliness token and its tasks
key carry its bus session: when another session already holds the agent's id, the planner refuses
this one (`session_refused`), and `run` returns with `refused` saying why. docs/protocol.md describes
the same protocol for other languages.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from dataclasses import dataclass

from pydantic import ValidationError

from .bus import Bus
from .inbound import DropLog, receive
from .protocol import (
    SUPPORTED_VERSIONS,
    AgentProfile,
    AgentProgress,
    AgentState,
    BlockPose,
    ClearAssignment,
    EstimateReply,
    EstimateRequest,
    FailureCode,
    Keys,
    SessionRefused,
    SimFault,
    StepBack,
    TaskAssignment,
    TaskCancel,
    TaskEvent,
    TaskProgress,
    common_version,
    decode,
    encode,
)

__all__ = ["AgentClient", "Assignment", "Outcome"]

# What an agent is asked to do: put a block on a cell, or clear one back to a stock.
Assignment = TaskAssignment | ClearAssignment

log = logging.getLogger("tessera.agent")


@dataclass(frozen=True)
class Outcome:
    ok: bool
    reason: str = ""
    code: FailureCode | None = None  # what kind of failure, when it is one (None: other)
    block_position_m: tuple[float, float, float] | None = None
    block_quaternion_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    cell: tuple[int, int] | None = None
    duration_s: float = 0.0
    sim_time_s: float = 0.0


class AgentClient:
    def __init__(self, bus: Bus, profile: AgentProfile):
        self.bus = bus
        # This class speaks every version it lists, whatever the subclass built its profile with.
        self.profile = profile.model_copy(update={"protocol_versions": list(SUPPORTED_VERSIONS)})
        self.agent_id = profile.agent_id
        self.planner_versions: list[str] = list(SUPPORTED_VERSIONS)  # what the planner speaks (its world layout)
        self._queue: queue.Queue[Assignment] = queue.Queue()
        self._cancelled: set[tuple[str, str]] = set()
        # Every task this agent finished, so that a repeated assignment (a planner that restarted
        # and did not hear the 'done') is answered again without doing the work twice.
        self._finished: dict[tuple[str, str], TaskProgress] = {}
        self._queued: list[tuple[str, str]] = []
        # The highest dispatch epoch heard per mission (protocol 6): a replica that lost its lease
        # may still be sending, and its word, under a lower epoch, no longer counts.
        self._epochs: dict[str, int] = {}
        # Assignments arrive on the bus's threads while the work runs on ours: one lock keeps
        # "queued", "in hand" and "finished" consistent, so a repeat is never taken twice.
        self._state = threading.Lock()
        self._handles: list = []
        self.current_task: str | None = None
        self.current_block: str | None = None  # the block of the task in hand
        self._current_key: tuple[str, str] | None = None
        self.drops = DropLog(log)  # what arrived that this agent could not use
        self.refused: SessionRefused | None = None  # the planner gives this id's work to another session
        self._refused = threading.Event()

    # --- what subclasses provide ----------------------------------------------------------------

    def execute(self, task: Assignment) -> Outcome:
        """Do the task: a TaskAssignment puts `block_id` on `cell`; a ClearAssignment puts it down at
        `destination_m`. Report where the block ended in the Outcome."""
        raise NotImplementedError

    def estimate(self, request: EstimateRequest) -> EstimateReply:
        """Reach only: feasible when the block and the cell are within the profile's reach, with
        duration_s 0, which tells the planner to keep its own model. Override it to answer with
        your own duration (FlexHRC's simulation in the loop): the simulated arm simulates the
        task, the simulated person answers the mean of its timing model."""
        import math

        far = [name for name, xy in (("block", request.block_position_m), ("cell", request.cell_position_m))
               if math.dist(self.profile.base_m, xy) > self.profile.reach_m]
        if far:
            return EstimateReply(agent_id=self.agent_id, feasible=False, duration_s=0.0,
                                 reason=f"the {' and the '.join(far)} {'are' if len(far) > 1 else 'is'} out of reach")
        return EstimateReply(agent_id=self.agent_id, feasible=True, duration_s=0.0,
                             reason="reach checked; no duration estimate")

    def on_block_pose(self, pose: BlockPose) -> None:
        """A block was moved (by another agent, a person, or this agent: its own poses come back
        too); simulated workers mirror what differs from their own scene."""

    def on_fault(self, fault: SimFault) -> None:
        """A simulated fault injected by a test (slow, drop); a real agent ignores these."""

    def on_step_back(self, ask: StepBack) -> None:
        """The planner asks this person to step back from `ask.arm_id` (a lasting protective stop).
        A person's tablet shows it; the simulated person draws its hand back (agents/simulated.py)."""
        log.warning("agent %s: asked to step back from %s: %s", self.agent_id, ask.arm_id, ask.reason)

    def sim_time_s(self) -> float:
        return 0.0

    def has_work(self) -> bool:
        """Whether an assignment waits in this agent's queue."""
        return not self._queue.empty()

    def on_idle(self) -> None:
        """Called about every 0.1 s while no task is in hand (a simulated person makes an injected
        intrusion then)."""

    # --- the protocol ---------------------------------------------------------------------------

    def start(self) -> None:
        self._handles.append(self.bus.serve(Keys.profile(self.agent_id), lambda _: encode(self.profile, self.speaks)))
        self._handles.append(self.bus.serve(Keys.estimate(self.agent_id), self._on_estimate))
        self._handles.append(self.bus.serve(Keys.progress(self.agent_id), lambda _: encode(self.progress(), self.speaks)))
        self._handles.append(self.bus.subscribe(Keys.tasks(self.agent_id, self.session), self._on_task))
        self._handles.append(self.bus.subscribe(Keys.BLOCKS_ALL, self._on_block))
        self._handles.append(self.bus.subscribe(Keys.faults(self.agent_id), self._on_fault))
        # The token last: once the planner sees us alive, everything it may ask is being served.
        self._handles.append(self.bus.declare_token(Keys.alive(self.agent_id, self.session)))

    @property
    def session(self) -> str:
        """The session chunk of this agent's keys: its bus session to a planner of protocol 4,
        none (the bare keys) to an older one."""
        return self.bus.session_id if int(self.speaks) >= 4 else ""

    def _on_estimate(self, payload: bytes) -> bytes:
        try:
            request = decode(payload)
            assert isinstance(request, EstimateRequest)
        except (ValidationError, AssertionError):
            return encode(EstimateReply(agent_id=self.agent_id, feasible=False, duration_s=0, reason="bad request"),
                          self.speaks)
        try:
            return encode(self.estimate(request), self.speaks)
        except Exception as exc:  # a failing estimate is no estimate: the planner keeps its own model
            return encode(EstimateReply(agent_id=self.agent_id, feasible=True, duration_s=0,
                                        reason=f"no estimate ({type(exc).__name__}: {exc})"), self.speaks)

    def _on_task(self, key: str, payload: bytes) -> None:
        message = receive(key, payload, (TaskAssignment, ClearAssignment, TaskCancel, SessionRefused, StepBack), self.drops)
        if isinstance(message, StepBack):
            if message.agent_id == self.agent_id:
                self.on_step_back(message)
        elif isinstance(message, SessionRefused):
            if message.agent_id == self.agent_id and message.session == self.session:
                log.warning("agent %s: refused by the planner: %s", self.agent_id, message.reason)
                self.refused = message
                self._refused.set()
        elif isinstance(message, (TaskAssignment, ClearAssignment, TaskCancel)) and self._stale(key, message):
            return
        elif isinstance(message, TaskCancel):
            if message.agent_id == self.agent_id:
                self._cancelled.add((message.mission_id, message.task_id))
        elif isinstance(message, (TaskAssignment, ClearAssignment)) and message.agent_id == self.agent_id:
            key = (message.mission_id, message.task_id)
            with self._state:
                finished = self._finished.get(key)
                fresh = finished is None and key not in self._queued and key != self._current_key
                if fresh:
                    self._queued.append(key)
            if finished is not None:
                self._report_again(message, finished)
            elif fresh:
                self.event(message, "accepted")
                self._queue.put(message)

    def _stale(self, key: str, message: Assignment | TaskCancel) -> bool:
        """An assignment or a cancel under a lower epoch than the highest heard for its mission: from
        a replica that lost the mission's lease to another, ignored (and said). One without an epoch
        (protocol 5 or older, or a service alone) is taken as before."""
        if message.epoch is None:
            return False
        with self._state:
            highest = self._epochs.get(message.mission_id, 0)
            if message.epoch >= highest:
                self._epochs[message.mission_id] = message.epoch
                return False
        self.drops.drop(key, f"a {message.type} of a lower epoch than the mission's dispatcher now (a replica that lost its lease)",
                        example=f"{message.task_id!r} in mission {message.mission_id!r}, epoch {message.epoch} < {highest}")
        return True

    def epoch(self, mission_id: str) -> int | None:
        """The highest dispatch epoch heard for this mission (None: none)."""
        with self._state:
            return self._epochs.get(mission_id)

    def _report_again(self, task: Assignment, done: TaskProgress) -> None:
        if done.block_pose is not None:
            self.bus.publish(self.pose_key(done.block_id), encode(done.block_pose, self.speaks))
        self.event(task, "done" if done.ok else "failed", done.reason, done.code)

    def progress(self) -> AgentProgress:
        with self._state:
            return AgentProgress(
                agent_id=self.agent_id, finished=list(self._finished.values()),
                current="/".join(self._current_key) if self._current_key else None,
                queued=["/".join(k) for k in self._queued],
            )

    def _on_block(self, key: str, payload: bytes) -> None:
        # Any pose that differs from this scene is mirrored, whoever reports it (a person's tablet, the
        # table's sensing): the table is what was observed, not what the plan said.
        pose = receive(key, payload, BlockPose, self.drops)
        if pose is not None:
            self.on_block_pose(pose)

    def _on_fault(self, key: str, payload: bytes) -> None:
        fault = receive(key, payload, SimFault, self.drops)
        if fault is not None and fault.agent_id == self.agent_id:
            self.on_fault(fault)

    @property
    def speaks(self) -> str:
        """The version this agent speaks to the planner: the highest both know."""
        return common_version(self.planner_versions)

    def event(self, task: Assignment, kind: str, reason: str = "", code: FailureCode | None = None) -> None:
        self.bus.publish(
            Keys.events(task.mission_id, self.agent_id),
            encode(TaskEvent(mission_id=task.mission_id, task_id=task.task_id, agent_id=self.agent_id, event=kind,
                             sim_time_s=self.sim_time_s(), wall_time_s=time.time(), reason=reason,
                             code=code if kind == "failed" else None), self.speaks),
        )

    def publish_state(self, hand_position_m: tuple[float, float, float]) -> None:
        self.bus.publish(
            Keys.state(self.agent_id),
            encode(AgentState(agent_id=self.agent_id, sim_time_s=self.sim_time_s(), hand_position_m=hand_position_m,
                              task_id=self.current_task), self.speaks),
        )

    def publish_block(self, block_id: str, outcome: Outcome) -> BlockPose | None:
        if outcome.block_position_m is None:
            return None
        pose = BlockPose(block_id=block_id, position_m=outcome.block_position_m,
                         quaternion_wxyz=outcome.block_quaternion_wxyz, moved_by=self.agent_id,
                         cell=outcome.cell, sim_time_s=outcome.sim_time_s)
        self.bus.publish(self.pose_key(block_id), encode(pose, self.speaks))
        return pose

    def pose_key(self, block_id: str) -> str:
        """Where this agent reports a block's pose: under its own id to a planner of protocol 5 (the
        router lets it write only that segment), on the bare key to an older one."""
        return Keys.block(block_id, self.agent_id if int(self.speaks) >= 5 else "")

    def run(self, stop: threading.Event) -> None:
        """Work through assignments in the order they arrive until `stop` is set."""
        self.start()
        try:
            while not stop.is_set() and not self._refused.is_set():
                try:
                    task = self._queue.get(timeout=0.1)
                except queue.Empty:
                    self.on_idle()
                    continue
                key = (task.mission_id, task.task_id)
                with self._state:
                    if key in self._queued:
                        self._queued.remove(key)
                    if key in self._cancelled:
                        self._finished[key] = TaskProgress(mission_id=key[0], task_id=key[1], block_id=task.block_id,
                                                           ok=False, reason="cancelled", code=FailureCode.CANCELLED)
                    else:
                        self.current_task, self._current_key = task.task_id, key
                        self.current_block = task.block_id
                if key in self._cancelled:
                    self.event(task, "failed", "cancelled", FailureCode.CANCELLED)
                    continue
                self.event(task, "started")
                try:
                    outcome = self.execute(task)
                except Exception as exc:  # a crash in one task is reported, not fatal to the worker
                    outcome = Outcome(ok=False, reason=f"{type(exc).__name__}: {exc}", code=FailureCode.ERROR)
                pose = self.publish_block(task.block_id, outcome)
                with self._state:
                    runs = self._finished[key].runs + 1 if key in self._finished else 1
                    code = None if outcome.ok else (outcome.code or FailureCode.OTHER)
                    self._finished[key] = TaskProgress(mission_id=key[0], task_id=key[1], block_id=task.block_id,
                                                       ok=outcome.ok, reason=outcome.reason, code=code,
                                                       block_pose=pose, runs=runs)
                    self.current_task, self._current_key = None, None
                    self.current_block = None
                self.event(task, "done" if outcome.ok else "failed", outcome.reason, code)
        finally:
            self.close()

    def close(self) -> None:
        for handle in reversed(self._handles):
            handle.close()
        self._handles.clear()
