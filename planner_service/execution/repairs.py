"""Repair, not restart, and off the loop: the remaining work of a running mission, solved on a
snapshot by a worker thread while the dispatcher keeps handling events.

`snapshot` (on the loop) copies what the repair needs into plain data: the tasks it may re-plan
(waiting ones), the tasks it must keep (under way, or sent to an agent still there), the table as it
is, each agent's pace, the plan state's version. `compute` (on the `RepairWorker`'s thread) builds
the remaining problem with grounding's own code (grounding/remaining.py) and solves it with CP-SAT,
warm from the plan in force and with a short limit (the greedy scheduler as its fallback), or
says why it is impossible. Back on the loop, `still_valid` tells whether the result still fits: no
task it treated as waiting has been released, started, finished or failed since, none was added,
and every agent it uses is still there. If not, it is computed again from the new state, at most
MAX_RECOMPUTES times; then the greedy repair is computed on the loop itself, where nothing can
change under it.
"""

from __future__ import annotations

import logging
import math
import queue
import threading
import time
from collections import defaultdict
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field

import cp_models as cp
from agents.protocol import FailureCode, Replan
from planner_service.domain.status import RepairReason, TaskKind, TaskStatus
from planner_service.domain.table import TableState
from planner_service.domain.world import PICK_AND_PLACE, Agent, Cell, World
from planner_service.grounding.remaining import (
    BusyTask,
    PendingTask,
    RemainingWork,
    allowed_by_rules,
    base_id,
    ground_remaining,
)
from planner_service.suggestions.additions import agent_words, blocks_words

from .live_table import cells_phrase
from .plan_state import PlanState
from .tasks import ACTIVE, TaskRecord

__all__ = ["MAX_RECOMPUTES", "REPAIR_TIME_LIMIT_S", "Impossible", "RepairContext", "RepairJob", "RepairRequest",
           "RepairWorker", "Repaired", "compute", "excluded_agents", "is_frozen", "snapshot", "still_valid"]

REPAIR_TIME_LIMIT_S = 1.0
MAX_RECOMPUTES = 3
log = logging.getLogger("tessera.repairs")


@dataclass(frozen=True)
class Impossible:
    """The remaining work cannot be finished by the agents left."""

    message: str
    cells: list[Cell] = field(default_factory=list)


@dataclass(frozen=True)
class Repaired:
    problem: cp.SchedulingProblem
    schedule: cp.Schedule
    offset_s: float                                    # plan seconds of the repaired schedule's time 0
    booked_s: dict[tuple[str, str, str | None], float]  # (task, agent, source) -> booked duration, no pace
    greedy: bool = False


@dataclass
class RepairContext:
    """What a mission's repairs share: the world, the mission's own problem (its rules, objective,
    team and block colours), the solver parameters, and the agents gone for good."""

    world: World
    base: cp.SchedulingProblem
    parameters: cp.SolveParameters
    lost: dict[str, str] = field(default_factory=dict)  # agent -> how it was lost

    def __post_init__(self) -> None:
        self.rebase(self.base)

    def rebase(self, base: cp.SchedulingProblem) -> None:
        """Take the rules, objective, team and colours of `base` (a follow-up re-planned the mission)."""
        self.base = base
        blocks = {b.id: b for b in self.world.blocks}
        colours_of_source = {s.id: {blocks[b].color for b in s.block_ids if b in blocks} for s in base.sources}
        every = {b.color for b in self.world.blocks}
        self.colours: dict[str, frozenset[str] | None] = {}
        for task in base.tasks:
            allowed = set().union(*(colours_of_source.get(o.source_id, every) for o in task.options))
            self.colours[task.id] = None if not allowed or allowed == every else frozenset(allowed)

    def team(self) -> list[Agent]:
        ids = [a.id for a in self.base.agents]
        return [a for a in (self.world.agent(i) for i in ids) if a is not None]

    def colours_for(self, record: TaskRecord) -> frozenset[str] | None:
        return self.colours.get(base_id(record.task_id))


@dataclass(frozen=True)
class RepairRequest:
    reason: RepairReason
    detail: str
    compare_with_shift: bool = False  # Lippi: keep the better of this re-allocation and the shifted plan
    agent: str | None = None          # the agent it is about (a late one): its next task is not kept as planned
    observed_at: float | None = field(default=None, compare=False)  # when the deviation reached the planner
    # Who waits for the repair's words (a person's follow-up in the chat): given the Replan once it
    # is applied, or a sentence saying why there is none.
    answer: Future[Replan | str] | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class RepairJob:
    requests: tuple[RepairRequest, ...]
    version: int                      # the plan state's version it was taken at
    waiting: frozenset[str]           # the tasks it may re-plan
    available: frozenset[str]
    work: RemainingWork
    current: dict[str, tuple[str, str, float]]  # task id -> (agent, block, planned start): the plan in force
    destinations: dict[str, tuple[str, tuple[float, float]]]  # clear -> (stock, slot) chosen for it here
    parameters: cp.SolveParameters
    attempt: int = 0
    committed: frozenset[str] = frozenset()  # each agent's next task, kept as planned (see `snapshot`)
    taken_at: float = field(default_factory=time.monotonic)

    @property
    def reason(self) -> RepairReason:
        return self.requests[0].reason

    @property
    def observed_at(self) -> float:
        """When the first deviation it answers reached the planner (time.monotonic())."""
        return min((r.observed_at for r in self.requests if r.observed_at is not None), default=self.taken_at)

    @property
    def detail(self) -> str:
        return "; ".join(dict.fromkeys(r.detail for r in self.requests if r.detail))


def excluded_agents(record: TaskRecord) -> set[str]:
    """Agents that may not have this task again: failed it twice, said it is beyond them, or lost
    its cell to a person who kept reaching for it (protective_stops.py)."""
    counts: dict[str, int] = defaultdict(int)
    out = set(record.excluded)
    for failure in record.failures:
        counts[failure.agent_id] += 1
        if counts[failure.agent_id] >= 2 or failure.code in (FailureCode.OUT_OF_REACH, FailureCode.UNFIT):
            out.add(failure.agent_id)
    return out


def is_frozen(record: TaskRecord, available: set[str] | frozenset[str]) -> bool:
    """Kept as it is by a repair: under way, or already sent to an agent that is still there (it may
    be starting it this very moment; taking it back would race with the agent)."""
    return record.status == TaskStatus.STARTED or (record.status in ACTIVE and record.agent_id in available)


def _destination(ctx: RepairContext, table: TableState, record: TaskRecord, available, taken) -> tuple[str, tuple] | None:
    """A free stock slot for a clear without one: the nearest that an available agent reaching the
    block reaches too (grounding's rule)."""
    block = next(b for b in ctx.world.blocks if b.id == record.block_id)
    xy = table.spots[record.block_id].xy
    able = [a for a in ctx.team() if a.id in available and PICK_AND_PLACE in a.skills and a.reaches(xy)
            and block.mass_kg <= a.payload_kg]
    slots = [(s, p) for s, p in table.free_slots(ctx.world, taken) if any(a.reaches(p) for a in able)]
    return min(slots, key=lambda s: (math.dist(s[1], xy), s[1])) if slots else None


def _next_tasks(state: PlanState, table: TableState, available: set[str], requests: tuple[RepairRequest, ...],
                lookahead_s: float) -> set[str]:
    """The waiting tasks the team will have started by the time the repair is solved: each
    available agent's next one, and those planned to start within `lookahead_s` plan seconds, while
    they can go out as planned (the agent may have them, their blocks lie where they take them).
    The repair keeps them as they are (a rolling horizon), so what the team does meanwhile does not
    make it stale. Not for a follow-up (it re-plans everything under its own rules), nor a late
    agent's (its work is what is to be moved)."""
    if any(r.reason == RepairReason.FEEDBACK for r in requests):
        return set()
    about = {r.agent for r in requests if r.agent}
    free = set(table.free())
    horizon = state.now_s() + lookahead_s
    kept: set[str] = set()
    for agent in sorted(available - about):
        for n, record in enumerate(r for r in state.with_status(TaskStatus.WAITING) if r.agent_id == agent):
            releasable = agent not in excluded_agents(record) and (
                record.block_id in free if record.kind == TaskKind.PLACE else table.spots[record.block_id].cell is not None)
            if not releasable or (n > 0 and record.planned_start_s > horizon):
                break  # the agent's tasks in order: the next one, then those within the horizon
            kept.add(record.task_id)
    return kept


def snapshot(ctx: RepairContext, state: PlanState, table: TableState, available: set[str],
             requests: tuple[RepairRequest, ...], attempt: int = 0, *, commit_next: bool = True,
             lookahead_s: float = 0.0) -> RepairJob:
    """Everything a repair needs, copied on the loop: it must not read the live state off it."""
    now = state.now_s()
    paces = state.paces()
    pending, busy, destinations = [], [], {}
    committed = _next_tasks(state, table, available, requests, lookahead_s) if commit_next else set()
    # Each attempt after a stale one gets a shorter limit: the plan moves on while it is solved.
    parameters = ctx.parameters.model_copy(update={"time_limit_s": max(0.2, ctx.parameters.time_limit_s / 2 ** attempt)})
    taken = [r.destination_m for r in state.unfinished() if r.kind == TaskKind.CLEAR and r.destination_m]
    for record in state.unfinished():
        if is_frozen(record, available) or record.task_id in committed:
            remaining = (max(0.05, record.planned_end_s - max(now, record.planned_start_s))
                         if record.status == TaskStatus.STARTED else record.booked_s * paces.get(record.agent_id, 1.0))
            clear_to = (record.stock_id, record.destination_m) if record.destination_m else None
            busy.append(BusyTask(record.task_id, record.agent_id, remaining, record.cell, record.block_id, clear_to))
            continue
        destination = (record.stock_id, record.destination_m) if record.destination_m else None
        if record.kind == TaskKind.CLEAR and destination is None:
            destination = _destination(ctx, table, record, available, taken)
            if destination is not None:
                destinations[record.task_id] = destination
                taken.append(destination[1])
        after = record.after if record.after in state.records and state.records[record.after].status not in (
            TaskStatus.DONE, TaskStatus.CANCELLED, TaskStatus.FAILED) else None
        pending.append(PendingTask(
            record.task_id, record.kind.value, record.cell, record.block_id if record.kind == TaskKind.CLEAR else "",
            ctx.colours_for(record) if record.kind == TaskKind.PLACE else None, frozenset(excluded_agents(record)),
            destination, after))
    done = tuple((r.task_id, r.agent_id) for r in state.with_status(TaskStatus.DONE))
    work = RemainingWork(ctx.world, ctx.base, frozenset(available), table, tuple(pending), tuple(busy), paces, done, now)
    current = {r.task_id: (r.agent_id, r.block_id, r.planned_start_s) for r in state.unfinished()}
    return RepairJob(requests, state.version, frozenset(p.task_id for p in pending), frozenset(available), work,
                     current, destinations, parameters, attempt, frozenset(committed))


def still_valid(job: RepairJob, state: PlanState, available: set[str], result: Repaired | Impossible) -> bool:
    """Does the repair still fit the plan in force? Not when a task was added since, or one it
    treated as waiting has failed or is waiting again, or has gone to an agent (or with a block)
    other than the repair gives it, or an agent it uses is gone. A waiting task that went out
    since, exactly as the repair has it, is no conflict: the team kept working along the repair."""
    if any(r.task_id not in job.current for r in state.unfinished()):
        return False
    if isinstance(result, Impossible):
        return job.available == frozenset(available) and all(state.records[t].stamp <= job.version for t in job.waiting)
    if not {a.agent_id for a in result.schedule.assignments} <= set(available):
        return False
    given = {a.task_id: a for a in result.schedule.assignments}
    went: list[str] = []  # tasks that went out since, along the repair: they keep their blocks
    for task_id in job.waiting:
        record = state.records[task_id]
        if record.stamp <= job.version or record.status == TaskStatus.CANCELLED:
            continue
        if record.status in (TaskStatus.WAITING, TaskStatus.FAILED) or task_id not in given:
            return False
        if given[task_id].agent_id != record.agent_id or (record.kind == TaskKind.PLACE and not _same_block(
                result, given[task_id], record.block_id)):
            return False
        went.append(task_id)
    for task_id in job.committed:  # kept as planned: still as planned?
        record = state.records[task_id]
        if record.stamp > job.version and (record.status in (TaskStatus.WAITING, TaskStatus.FAILED)
                                           or (record.agent_id, record.block_id) != job.current[task_id][:2]):
            return False
    return _blocks_go_round(result, state, went)


def _blocks_go_round(result: Repaired, state: PlanState, went: list[str]) -> bool:
    """The blocks those tasks took are no longer the repair's to hand out: each source must still
    hold a block for every other task that draws from it."""
    held = {state.records[t].block_id for t in went}
    needs: dict[str, int] = defaultdict(int)
    for a in result.schedule.assignments:
        if a.task_id not in went and a.source_id is not None and state.records[a.task_id].kind == TaskKind.PLACE:
            needs[a.source_id] += 1
    return all(len([b for b in s.block_ids if b not in held]) >= needs[s.id] for s in result.problem.sources)


def _same_block(result: Repaired, assignment: cp.Assignment, block_id: str) -> bool:
    """Could the repair's source for this task hand it the block it went out with?"""
    source = next((s for s in result.problem.sources if s.id == assignment.source_id), None)
    return source is not None and block_id in source.block_ids


def _hint(job: RepairJob, problem: cp.SchedulingProblem) -> cp.Schedule:
    """The plan in force, in the repair's clock: each task on its agent and source where that is
    still an option, the others appended to the end of their quickest agent's timeline."""
    source_of = {b: s.id for s in problem.sources for b in s.block_ids}
    agent_end: dict[str, float] = defaultdict(float)
    chosen: list[tuple[cp.Task, cp.Option, float]] = []
    missing: list[cp.Task] = []
    for task in problem.tasks:
        agent, block, start_s = job.current.get(task.id, ("", "", 0.0))
        want = [(agent, source_of.get(block)), (agent, None)]
        option = next((o for w in want for o in task.options if (o.agent_id, o.source_id) == w), None)
        if option is None:
            missing.append(task)
            continue
        start = max(0.0, start_s - job.work.now_s, agent_end[option.agent_id])
        chosen.append((task, option, start))
        agent_end[option.agent_id] = max(agent_end[option.agent_id], start + option.duration_ms / 1000)
    for task in missing:
        option = min(task.options, key=lambda o: (agent_end[o.agent_id] + o.duration_ms / 1000, o.agent_id))
        chosen.append((task, option, agent_end[option.agent_id]))
        agent_end[option.agent_id] += option.duration_ms / 1000
    return cp.Schedule(status=cp.SolveStatus.FEASIBLE, assignments=[
        cp.Assignment(task_id=t.id, agent_id=o.agent_id, source_id=o.source_id, start_s=s,
                      end_s=s + o.duration_ms / 1000) for t, o, s in chosen])


def compute(job: RepairJob, ctx_lost: dict[str, str], *, greedy: bool = False) -> Repaired | Impossible:
    """The repair of `job`: pure, for the worker thread (or the loop, for the greedy fallback)."""
    remaining = ground_remaining(job.work)
    problem = remaining.problem
    if remaining.unplaceable:
        return explain_impossible(job, remaining.unplaceable, ctx_lost)
    places = sum(1 for t in job.work.pending if t.kind == "place")
    if not problem.tasks:
        return Repaired(problem, cp.Schedule(status=cp.SolveStatus.OPTIMAL), job.work.now_s, remaining.booked_s)
    if greedy:
        schedule = cp.greedy_schedule(problem, job.parameters)
    else:
        schedule = cp.solve(problem, job.parameters, warm_start=_hint(job, problem))
    if not schedule.has_solution:
        cells = sorted({t.cell for t in job.work.pending if t.cell})
        supply = sum(len(s.block_ids) for s in problem.sources)
        if places > supply:
            return Impossible(f"only {supply} usable block{'s are' if supply != 1 else ' is'} left for {places} cells"
                              f"{_would_finish([blocks_words(places - supply)])}", cells)
        return Impossible(f"the remaining work has no schedule: {schedule.message}", cells)
    return Repaired(problem, schedule, job.work.now_s, remaining.booked_s, greedy=greedy)


def explain_impossible(job: RepairJob, unplaceable: dict[str, str], lost: dict[str, str]) -> Impossible:
    """Which cells nobody left can do, grouped by why, in words."""
    work = job.work
    grid = work.world.grid
    pending = {t.task_id: t for t in work.pending}
    team = [a for a in work.world.agents if a.id in {x.id for x in work.base.agents}]
    kind = {a.id: a.kind for a in work.world.agents}
    reasons: dict[str, list[Cell]] = defaultdict(list)
    # What would let it finish, per reason: the kinds of agent it would take to reach the cells (and
    # who was there), or the blocks (additions.py words them as a refusal's suggestions do).
    needs: dict[str, tuple[set[str], str]] = {}
    blocks: dict[str, set[str]] = defaultdict(set)  # reason -> the colours its cells allow
    for task_id in unplaceable:
        task = pending.get(task_id)
        if task is None:
            continue
        if task.kind == "clear":
            reasons[f"nobody left can take block {task.block_id} back to a free stock slot"].append(task.cell)
            continue
        point = grid.cell_center_m(task.cell)
        capable = {a.id for a in team if PICK_AND_PLACE in a.skills and a.reaches(point)}
        gone = sorted(capable - work.available)
        allowed = allowed_by_rules(work.base, task_id)
        if capable and capable <= set(lost) | (capable - work.available):
            why = " and ".join(f"{a}, which {lost.get(a, 'is not connected')}" for a in gone)
            reasons[f"reachable only by {why}"].append(task.cell)
            kinds = {kind[a] for a in (allowed if allowed is not None else gone) if a in kind}
            needs[f"reachable only by {why}"] = (kinds, f" (or {' or '.join(gone)} back)")
        elif allowed is not None and not (allowed & capable & work.available):
            why = "the mission's rules leave nobody left allowed to place them"
            reasons[why].append(task.cell)
            needs[why] = ({kind[a] for a in allowed if a in kind}, "")
        elif task.excluded and capable & work.available <= task.excluded:
            why = f"{' and '.join(sorted(task.excluded))} failed there twice and nobody else can place them"
            reasons[why].append(task.cell)
            needs[why] = (set(), "")
        else:
            why = "no block is left that anyone able to place them can reach"
            reasons[why].append(task.cell)
            blocks[why] |= set(task.colours or ())
    parts, finish = [], []
    for why, cells in reasons.items():
        word = "cells" if len(cells) > 1 else "cell"
        joined = cells_phrase(cells).replace(", [", " and [", 1) if len(cells) == 2 else cells_phrase(cells)
        parts.append(f"{word} {joined} {'are' if len(cells) > 1 else 'is'} {why}" if why.startswith("reachable")
                     else f"{word} {joined}: {why}")
        if why in needs:
            kinds, who = needs[why]
            finish.append(agent_words(kinds, cells) + who)
        elif why in blocks:
            colours = blocks[why]
            finish.append(blocks_words(len(cells), next(iter(colours)) if len(colours) == 1 else None,
                                       " within reach of an agent able to place them"))
    return Impossible("cannot finish: " + ("; ".join(parts) or "nobody left can do the remaining work")
                      + _would_finish(finish), sorted({c for cs in reasons.values() for c in cs}))


def _would_finish(needs: list[str]) -> str:
    """'; it would finish with an arm that reaches cell [1, 0] (or r1 back)': what the world lacks."""
    return f"; it would finish with {' and '.join(needs)}" if needs else ""


class RepairWorker:
    """One thread that computes repairs, one at a time, and hands each result to `deliver`."""

    def __init__(self, deliver: Callable[[RepairJob, Repaired | Impossible, float], None], lost: dict[str, str]):
        self.deliver, self.lost = deliver, lost
        self._jobs: queue.Queue[RepairJob | None] = queue.Queue()
        self._thread = threading.Thread(target=self._run, daemon=True, name="repairs")
        self._thread.start()

    def submit(self, job: RepairJob) -> None:
        self._jobs.put(job)

    def _run(self) -> None:
        while (job := self._jobs.get()) is not None:
            started = time.perf_counter()
            try:
                result = compute(job, dict(self.lost))
            except Exception as exc:  # a repair that crashes is an impossible one, said with the bug
                log.exception("repair of %s crashed", job.reason.value)
                result = Impossible(f"internal error while repairing: {type(exc).__name__}: {exc}")
            self.deliver(job, result, time.perf_counter() - started)

    def close(self) -> None:
        self._jobs.put(None)
        self._thread.join(timeout=5)
