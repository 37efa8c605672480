"""The plan in force while a mission runs: every task with its status, what each waits for, the
times the plan predicts, its objective, and its revisions, in plan seconds (clock.py).

Done tasks keep the times they really took; the rest are predicted forward from them along the
plan's order, each waiting task lasting its booked duration times its agent's *pace* (its observed
time over its own booking, the median of its last PACE_WINDOW tasks, never below 1: a person
booked at their 90% time is usually faster, and the plan keeps its margin). That prediction is the
"shifted plan" of Lippi's rule (adaptation.py). `version` counts every change, so that a repair
computed on a snapshot can tell whether it still fits (repairs.py).
"""

from __future__ import annotations

import statistics
from collections import defaultdict

import cp_models as cp
from agents.protocol import PlannedTask, Replan, TaskRef
from planner_service.domain.status import RepairDecision, RepairReason, TaskKind, TaskStatus

from .clock import PlanClock
from .tasks import ACTIVE, FINISHED, TaskRecord, transition

__all__ = ["LATE_TOLERANCE", "PACE_WINDOW", "PlanState", "plan_objective"]

# A done task counts as late when it took this much longer than booked (a person's booked time is
# already their 90% quantile, and the arm's kinematic estimate is within 12% of the simulation).
LATE_TOLERANCE = 0.15
PACE_WINDOW = 3

Times = dict[str, tuple[float, float]]


def plan_objective(spans: dict[str, tuple[float, float]], records: dict[str, TaskRecord], objective: cp.Objective,
                   team: list[str]) -> float:
    """The problem's objective for a whole plan (done tasks at their real times): time weight x
    makespan + effort weight x effort points + balance weight x (busiest agent's working time - the
    least busy one's), the formula cp_models' checker uses."""
    makespan = max((end for _, end in spans.values()), default=0.0)
    effort = sum(records[t].effort_millipoints for t in spans) / 1000
    loads = dict.fromkeys(team, 0.0)
    for task_id, (start, end) in spans.items():
        loads[records[task_id].agent_id] = loads.get(records[task_id].agent_id, 0.0) + (end - start)
    spread = (max(loads.values()) - min(loads.values())) if len(loads) > 1 else 0.0
    return objective.time_weight * makespan + objective.effort_weight * effort + objective.balance_weight * spread


class PlanState:
    """Records by task id, the dependency graph of the plan in force, and its predicted times."""

    def __init__(self, problem: cp.SchedulingProblem, records: list[TaskRecord], makespan_s: float, clock: PlanClock):
        self.sources: dict[str, cp.Source] = {}  # every source a plan of this mission had: tasks keep theirs
        self.problem = problem
        self.team = list(problem.agents)  # the mission's team, lost agents included (repairs narrow `problem`'s)
        self.records: dict[str, TaskRecord] = {r.task_id: r for r in records}
        self.makespan_s = makespan_s
        self.clock = clock
        self.version = 0
        self.revision = 0          # the last plan revision published (persisted with it: resumes count on)
        self.replans: list[Replan] = []
        self.after: dict[str, set[str]] = {}
        self.predicted_at = 0.0    # the plan time of the last prediction: no waiting task starts before it
        self.refresh()
        self.baseline = self.objective()  # Lippi: the objective of the last optimised plan

    @classmethod
    def from_schedule(cls, problem: cp.SchedulingProblem, schedule: cp.Schedule, clock: PlanClock,
                      clears: dict[str, dict] | None = None) -> PlanState:
        """The first plan; `clears` has the stock slot grounding chose for each clear task."""
        clears = clears or {}
        options = {(t.id, o.agent_id, o.source_id): o for t in problem.tasks for o in t.options}
        records = []
        for a in schedule.assignments:
            option = options.get((a.task_id, a.agent_id, a.source_id))
            ref = TaskRef.parse_or_none(a.task_id) or TaskRef("place", tuple(a.cell) if a.cell else None)
            clear = clears.get(a.task_id, {})
            records.append(TaskRecord(
                ref, a.agent_id, a.block_id or clear.get("block_id", ""), tuple(a.cell) if a.cell else None,
                a.start_s, a.end_s, (option.duration_ms / 1000) if option else a.end_s - a.start_s,
                option.effort_millipoints if option else 0, source_id=a.source_id,
                destination_m=tuple(clear["destination_m"]) if clear else None, stock_id=clear.get("stock_id")))
        before = {p.after: p.before for p in problem.precedences}
        for record in records:
            record.after = before.get(record.task_id)
        return cls(problem, records, schedule.makespan_s, clock)

    @property
    def problem(self) -> cp.SchedulingProblem:
        """The problem of the plan in force: the first plan's, then the last re-allocation's."""
        return self._problem

    @problem.setter
    def problem(self, problem: cp.SchedulingProblem) -> None:
        self._problem = problem
        self.sources.update({s.id: s for s in problem.sources})

    # --- changes --------------------------------------------------------------------------------

    def bump(self) -> int:
        self.version += 1
        return self.version

    def move(self, record: TaskRecord, to: TaskStatus, *, resend: bool = False) -> None:
        """Every status change goes through here (tasks.py's state machine), and is counted. A task
        done is planned, from then on, as it really went: the plan shows what happened."""
        transition(record, to, self.bump(), resend=resend)
        if to == TaskStatus.DONE and record.plan_start_s is not None and record.plan_end_s is not None:
            record.planned_start_s, record.planned_end_s = record.plan_start_s, record.plan_end_s

    def add(self, record: TaskRecord) -> None:
        record.stamp = self.bump()
        self.records[record.task_id] = record

    def save(self) -> tuple:
        """What a repair changes, to put back if the repair is not kept (Lippi's comparison)."""
        fields = ("ref", "agent_id", "block_id", "source_id", "booked_s", "effort_millipoints", "planned_start_s",
                  "planned_end_s", "destination_m", "stock_id", "status", "stamp")
        return (self.problem, self.makespan_s, {t: {f: getattr(r, f) for f in fields} for t, r in self.records.items()})

    def restore(self, saved: tuple) -> None:
        """Put back what `save` kept; the version moves on (a change and its undoing are two changes)."""
        self.problem, self.makespan_s, values = saved
        for task_id, fields in values.items():
            for name, value in fields.items():
                setattr(self.records[task_id], name, value)
        self.bump()
        self.refresh()

    # --- lookups ----------------------------------------------------------------------------

    def by_wire(self, wire_id: str) -> TaskRecord | None:
        ref = TaskRef.parse_or_none(wire_id)
        record = self.records.get(ref.task_id) if ref is not None else None
        return record if record is not None and record.ref == ref else None

    def ordered(self) -> list[TaskRecord]:
        return sorted(self.records.values(), key=lambda r: (r.planned_start_s, r.task_id))

    def with_status(self, *statuses: TaskStatus) -> list[TaskRecord]:
        return [r for r in self.ordered() if r.status in statuses]

    def unfinished(self) -> list[TaskRecord]:
        return [r for r in self.ordered() if r.status not in FINISHED]

    def reserved_blocks(self, *, besides: TaskRecord | None = None) -> set[str]:
        """Blocks that a task not yet done draws: no other task may take them."""
        return {r.block_id for r in self.unfinished() if r is not besides and r.block_id}

    def next_ref(self, ref: TaskRef) -> TaskRef:
        """A new round of `ref` that no record has yet (a cell to fill again, a block to clear again)."""
        while ref.task_id in self.records:
            ref = ref.next_round()
        return ref

    def now_s(self) -> float:
        """Plan seconds now: the mission clock when paced; flat out, the latest real end or start."""
        if self.clock.paced:
            return self.clock.mission_s()
        times = [r.plan_end_s for r in self.records.values() if r.plan_end_s is not None]
        times += [r.plan_start_s for r in self.records.values() if r.status == TaskStatus.STARTED and r.plan_start_s is not None]
        return max(times, default=0.0)

    def agent_free_s(self, agent_id: str) -> float:
        ends = [r.plan_end_s for r in self.records.values() if r.agent_id == agent_id and r.plan_end_s is not None]
        return max(ends, default=0.0)

    def pace(self, agent_id: str) -> float:
        """Observed over booked time, the median of the agent's last PACE_WINDOW tasks, at least 1."""
        done = sorted((r for r in self.records.values() if r.agent_id == agent_id and r.status == TaskStatus.DONE
                       and r.plan_start_s is not None and r.plan_end_s is not None and r.booked_s > 0),
                      key=lambda r: r.plan_end_s)
        ratios = [(r.plan_end_s - r.plan_start_s) / r.booked_s for r in done[-PACE_WINDOW:]]
        return max(1.0, statistics.median(ratios)) if ratios else 1.0

    def paces(self) -> dict[str, float]:
        return {a.id: self.pace(a.id) for a in self.team}

    # --- what waits for what ----------------------------------------------------------------

    def refresh(self) -> None:
        """Recompute the dependencies of everything not finished, from the plan's order: each task
        waits for the agent's previous task, its precedences and order rules, the clear its block or
        its cell waits for, and the tasks it conflicts with (same exclusive stock zone, a separation
        partner of the other kind) that the plan put earlier. Tasks already sent come first, in the
        order they went; planned times are only advisory, this order is what is kept."""
        live = {r.task_id: r for r in self.unfinished()}
        kind = {a.id: a.kind for a in self.team}
        sources = self.sources
        after: dict[str, set[str]] = defaultdict(set)

        def key(task_id: str) -> tuple[int, float, float, str]:
            r = live[task_id]
            return (0 if r.status in ACTIVE else 1, r.sent_at or 0.0, r.planned_start_s, task_id)

        for p in self.problem.precedences:
            if p.before in live and p.after in live:
                after[p.after].add(p.before)
        for record in live.values():
            waits = getattr(sources.get(record.source_id or ""), "available_after", None)
            for first in (record.after, waits):
                if first in live and first != record.task_id:
                    after[record.task_id].add(first)
        pairs: list[tuple[str, str]] = []
        for c in self.problem.constraints:
            if isinstance(c, cp.Order):
                first, then = c.strict_sets()
                for t in then & live.keys():
                    after[t] |= first & live.keys()
            elif isinstance(c, cp.Separation):
                pairs += [(x, y) for x, y in c.pairs if x in live and y in live
                          and kind.get(live[x].agent_id) != kind.get(live[y].agent_id)]
        by_agent: dict[str, list[str]] = defaultdict(list)
        by_zone: dict[str, list[str]] = defaultdict(list)
        for task_id in sorted(live, key=key):
            record = live[task_id]
            if record.assigned:
                by_agent[record.agent_id].append(task_id)
            zone = getattr(sources.get(record.source_id or ""), "zone", None)
            if zone:  # the plan's rule holds for whole tasks: the next one in the zone waits for the one there
                by_zone[zone].append(task_id)
        for seq in list(by_agent.values()) + list(by_zone.values()):
            pairs += list(zip(seq, seq[1:]))
        for x, y in pairs:
            first, second = (x, y) if key(x) <= key(y) else (y, x)
            after[second].add(first)
        self.after = dict(after)

    def ready(self) -> list[TaskRecord]:
        """Waiting tasks with an agent whose every dependency is done (or no longer part of the plan)."""
        return [r for r in self.with_status(TaskStatus.WAITING)
                if r.assigned and all(self.records[d].status in (TaskStatus.DONE, TaskStatus.CANCELLED)
                                      for d in self.after.get(r.task_id, ()))]

    # --- predicted times --------------------------------------------------------------------

    def predict(self, paces: dict[str, float] | None = None) -> tuple[Times, float]:
        """Start and end of every unfinished assigned task if the plan keeps its allocation and
        order, each lasting its booking times its agent's pace; and the makespan that gives (done
        tasks at their real times)."""
        paces = paces if paces is not None else self.paces()
        now = self.predicted_at = round(self.now_s(), 3)
        ends = {r.task_id: r.plan_end_s for r in self.records.values()
                if r.status == TaskStatus.DONE and r.plan_end_s is not None}
        times: Times = {}
        for record in self._topological():
            duration = record.booked_s * paces.get(record.agent_id, 1.0)
            if record.status == TaskStatus.STARTED and record.plan_start_s is not None:
                start = record.plan_start_s
                end = max(start + duration + record.held_s, now)  # it is not over yet; a protective stop held it
            else:
                deps = [times[d][1] if d in times else ends.get(d, 0.0) for d in self.after.get(record.task_id, ())]
                start = max([now, self.agent_free_s(record.agent_id), *deps])
                end = start + duration
            times[record.task_id] = (round(start, 3), round(end, 3))
        makespan = max([*ends.values(), *(end for _, end in times.values()), 0.0])
        return times, round(makespan, 3)

    def _topological(self) -> list[TaskRecord]:
        """Unfinished assigned tasks, each after everything it waits for (ties in planned-start order)."""
        pending = [r for r in self.unfinished() if r.assigned]
        waiting = {r.task_id: {d for d in self.after.get(r.task_id, ()) if self.records[d].status not in FINISHED}
                   for r in pending}
        out: list[TaskRecord] = []
        while pending:
            ready = [r for r in pending if not waiting[r.task_id]] or pending[:1]  # a cycle cannot stall it
            for record in ready:
                out.append(record)
                pending.remove(record)
                for deps in waiting.values():
                    deps.discard(record.task_id)
        return out

    def apply(self, times: Times, makespan_s: float) -> None:
        for task_id, (start, end) in times.items():
            record = self.records[task_id]
            record.planned_start_s, record.planned_end_s = start, end
        self.makespan_s = makespan_s
        self.refresh()

    def spans(self, times: Times | None = None) -> dict[str, tuple[float, float]]:
        """Every task of the plan with its time: done ones as they went, the others as `times` predicts."""
        out = {r.task_id: (r.plan_start_s if r.plan_start_s is not None else r.planned_start_s,
                           r.plan_end_s if r.plan_end_s is not None else r.planned_end_s)
               for r in self.records.values() if r.status == TaskStatus.DONE}
        if times is None:
            times = {r.task_id: (r.planned_start_s, r.planned_end_s) for r in self.unfinished() if r.assigned}
        return {**out, **times}

    def objective(self, times: Times | None = None) -> float:
        return plan_objective(self.spans(times), self.records, self.problem.objective, [a.id for a in self.team])

    def planned_tasks(self) -> list[PlannedTask]:
        """The plan as published: every task with an agent (a task a repair has not placed yet has none)."""
        return [r.planned() for r in self.ordered() if r.assigned]

    def log(self, at_s: float, reason: RepairReason, decision: RepairDecision, before_s: float, *,
            objective_before: float, solve_time_s: float = 0.0, changed: int = 0, detail: str = "") -> Replan:
        replan = Replan(at_s=round(at_s, 3), reason=reason.value, decision=decision.value,
                        makespan_before_s=round(before_s, 3), makespan_after_s=round(self.makespan_s, 3),
                        solve_time_s=round(solve_time_s, 4), tasks_changed=changed, detail=detail,
                        plan_time_s=self.predicted_at, objective_before=round(objective_before, 4),
                        objective_after=round(self.objective(), 4))
        self.replans.append(replan)
        return replan

    def clears(self) -> list[TaskRecord]:
        return [r for r in self.records.values() if r.kind == TaskKind.CLEAR]

