"""Online adaptation: what to do when execution departs from the plan.

Each deviation is handled here, without the bus: the dispatcher reports what it saw (a task done
late, a failure, an agent gone, the table changed, a person's feedback, a repair computed) and
carries out the `Change` it gets back: withdraw what was sent, publish the revised plan, ask for a
re-allocation (computed off the loop, repairs.py), or stop because the rest cannot be done.

- late (Lippi's rule, as the paper states it): the *shifted* plan keeps the allocation and the
  order and moves the times, each agent's remaining tasks lasting their booking times its pace.
  While its objective stays within (1 + threshold) of the objective of the last *optimised* plan
  (the first plan, or the last re-allocation; never the last shift), the shift is the revision.
  Beyond it, the remaining work is re-allocated with the same paces, and the better of the two by
  the problem's own objective (time, effort and balance weights) is kept.
- task failed: retried once on the same agent (a shift); a second failure there, or one that says
  the task is beyond that agent (out of reach), re-allocates it without that agent.
- agent lost: its tasks are withdrawn and re-allocated; a task it held is redone unless its block
  arrived.
- table changed (FlexHRC's takeover, the LTL paper's dis1/dis2), read the way grounding reads a
  table (grounding/table_plan.py): a target cell someone else filled needs no task; an emptied
  one gets a new place task; a block on a cell where it does not belong gets a clear task back to
  a stock; a waiting task whose block is gone takes another of its source, or is re-allocated.
- feedback: the remaining work is re-allocated under the mission's new rules and objective.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field

import cp_models as cp
from agents.protocol import FailureCode, Replan, TaskRef
from planner_service.domain.status import RepairDecision, RepairReason, TaskKind, TaskStatus
from planner_service.domain.world import Cell
from planner_service.grounding.table_plan import plan_table

from .live_table import LiveTable, cells_phrase
from .plan_state import LATE_TOLERANCE, PlanState
from .repairs import Impossible, RepairContext, Repaired, RepairJob, RepairRequest, excluded_agents, is_frozen
from .share_change import Shares, describe_change
from .tasks import ACTIVE, FINISHED, OPEN, Failure, TaskRecord

__all__ = ["Adaptation", "Change"]


@dataclass
class Change:
    """What the dispatcher must do after a deviation: withdraw these sent assignments, publish these
    revisions (already applied to the plan state), compute this re-allocation, or stop."""

    replans: list[Replan] = field(default_factory=list)
    withdraw: list[tuple[str, str]] = field(default_factory=list)  # (agent, wire id) of sent tasks to cancel
    impossible: Impossible | None = None
    repair: RepairRequest | None = None
    # (person, arm, what they are asked): a person asked to step back from an arm, on the bus and the mission's stream
    asks: list[tuple[str, str, str]] = field(default_factory=list)

    @classmethod
    def of(cls, replan: Replan, withdraw: list[tuple[str, str]] | None = None) -> Change:
        return cls([replan], withdraw or [])

    def merge(self, other: Change) -> Change:
        return Change(self.replans + other.replans, self.withdraw + other.withdraw, self.impossible or other.impossible,
                      self.repair or other.repair, self.asks + other.asks)


class Adaptation:
    def __init__(self, ctx: RepairContext, state: PlanState, table: LiveTable, target_cells: list[Cell], *,
                 threshold: float, clock: Callable[[], float]):
        self.ctx, self.state, self.table = ctx, state, table
        self.target = [tuple(c) for c in target_cells]
        self.threshold = threshold
        self.clock = clock            # the mission clock, for the replan log
        self.available: set[str] = set()

    # --- the deviations ---------------------------------------------------------------------

    def task_done(self, record: TaskRecord, took_s: float) -> Change:
        """A task finished in `took_s` plan seconds: is its agent late enough to act on?"""
        booked = record.booked_s
        if booked <= 0 or took_s <= booked * (1 + LATE_TOLERANCE):
            return Change()
        state = self.state
        objective_before = state.objective()
        times, shifted = state.predict()
        objective_shifted = state.objective(times)
        if objective_shifted <= objective_before + 1e-6:
            return Change()  # the plan's slack absorbs it
        before = state.makespan_s
        state.apply(times, shifted)
        detail = f"{record.agent_id} took {took_s:.1f} s for {record.task_id} (booked {booked:.1f} s, {took_s / booked:.2f}x)"
        if objective_shifted <= (1 + self.threshold) * state.baseline + 1e-6:
            changed = sum(1 for r in state.unfinished() if r.agent_id == record.agent_id)
            return Change.of(state.log(self.clock(), RepairReason.LATE, RepairDecision.SHIFT, before,
                                       objective_before=objective_before, changed=changed, detail=detail))
        beyond = (f"; the shifted plan's objective {objective_shifted:.1f} is beyond (1 + {self.threshold:g}) x "
                  f"{state.baseline:.1f}, the last optimised plan's")
        return Change(repair=RepairRequest(RepairReason.LATE, detail + beyond, compare_with_shift=True,
                                           agent=record.agent_id))

    def task_failed(self, record: TaskRecord, agent: str, code: FailureCode, reason: str) -> Change:
        record.failures.append(Failure(agent, code, reason))
        record.reason = reason
        self.state.move(record, TaskStatus.WAITING)
        detail = f"{record.task_id} ({record.label}) failed on {agent}: {reason}"
        # The table first (the block may have landed somewhere, or someone filled the cell meanwhile),
        # so that one revision says it all and shows the plan as it then is.
        seen = self.table_changed(detail, reason=RepairReason.TASK_FAILED)
        if record.status == TaskStatus.CANCELLED:
            return seen  # its cell is filled: nothing to redo
        if agent in excluded_agents(record):
            return seen.merge(Change(repair=RepairRequest(RepairReason.TASK_FAILED, detail)))
        if seen.replans or seen.repair:
            return seen  # that revision already has the retry in it
        return self._shift(RepairReason.TASK_FAILED, detail + "; retried once on the same agent", 1)

    def agent_lost(self, agent: str, how: str) -> Change:
        if agent in self.ctx.lost:
            return Change()
        self.ctx.lost[agent] = how
        self.available.discard(agent)
        pending = [r for r in self.state.unfinished() if r.agent_id == agent]
        if not pending:
            return Change()
        withdraw = [(agent, r.wire_id) for r in pending if r.status in (TaskStatus.RELEASED, TaskStatus.ACCEPTED)]
        for record in pending:
            if record.status == TaskStatus.STARTED and record.kind == TaskKind.PLACE \
                    and self.table.cell_of(record.block_id) == record.cell:
                record.plan_end_s = self.state.now_s()  # only the 'done' was lost
                self.state.move(record, TaskStatus.DONE)
            elif record.status in ACTIVE:
                self.state.move(record, TaskStatus.WAITING)
        return Change(withdraw=withdraw, repair=RepairRequest(
            RepairReason.AGENT_LOST, f"{agent} {how} with {len(pending)} task(s) not done"))

    def protective_stop(self, arm: str, held_s: float, detail: str) -> Change:
        """The safety monitor held `arm` for `held_s` plan seconds: a delay of the task it had under
        way (protective_stops.py). The plan is shifted, as for a late task; an arm held with nothing
        under way is late for its next task by itself (nothing starts before now)."""
        under_way = [r for r in self.state.unfinished() if r.agent_id == arm and r.status == TaskStatus.STARTED]
        for record in under_way:
            record.held_s += held_s
        changed = sum(1 for r in self.state.unfinished() if r.agent_id == arm)
        return self._shift(RepairReason.PROTECTIVE_STOP, detail, changed) if changed else Change()

    def contested(self, record: TaskRecord, person: str, detail: str) -> Change:
        """`person` keeps reaching for `record`'s cell: the task is re-allocated to them, if they can do
        it (the mission's problem gives them a way to) and it is not under way; else nothing."""
        if record.status not in OPEN or record.agent_id == person or person in excluded_agents(record):
            return Change()
        if not any(o.agent_id == person for t in self.ctx.base.tasks if tuple(getattr(t, "cell", None) or ()) == tuple(record.cell or ())
                   for o in t.options):
            return Change()
        record.excluded |= {a.id for a in self.ctx.team() if a.id != person}
        withdraw = [(record.agent_id, record.wire_id)] if record.status in ACTIVE and record.agent_id else []
        if record.status in ACTIVE:
            self.state.move(record, TaskStatus.WAITING)
        return Change(withdraw=withdraw, repair=RepairRequest(RepairReason.PROTECTIVE_STOP, f"{detail}: given to {person}"))

    def feedback(self, problem: cp.SchedulingProblem, text: str, answer: Future[Replan | str] | None = None) -> Change:
        """A follow-up while the mission runs: its rules and objective apply to what is left;
        `answer` is told what the repair changed."""
        self.ctx.rebase(problem)
        return Change(repair=RepairRequest(RepairReason.FEEDBACK, text, answer=answer))

    def table_changed(self, detail: str = "", *, reason: RepairReason | None = None) -> Change:
        """Compare the table with the plan and act on the difference (see the module's rules);
        `reason`: what led to the comparison, if not the table itself."""
        cancelled, added, swapped, solve = self._reconcile()
        if not (cancelled or added or swapped or solve):
            return Change()
        words = []
        if cancelled:
            words.append(f"{cells_phrase([r.cell for r in cancelled])} filled by someone else: "
                         f"{', '.join(r.task_id for r in cancelled)} cancelled")
        if added:
            words.append("new tasks " + ", ".join(f"{r.task_id} ({r.label})" for r in added))
        if swapped:
            words.append("other blocks for " + ", ".join(r.task_id for r in swapped))
        reason = reason or (RepairReason.CELL_CHANGED if (cancelled or added) else RepairReason.BLOCK_MOVED)
        text = "; ".join(([detail] if detail else []) + words)
        withdraw = [(r.agent_id, r.wire_id) for r in cancelled if r.status in (TaskStatus.RELEASED, TaskStatus.ACCEPTED)]
        for record in cancelled:
            self.state.move(record, TaskStatus.CANCELLED)
        self.state.refresh()
        if solve:
            return Change(withdraw=withdraw, repair=RepairRequest(reason, text))
        change = self._shift(reason, text, len(cancelled) + len(swapped))
        change.withdraw = withdraw + change.withdraw
        return change

    # --- the table against the plan ---------------------------------------------------------

    def _colours(self) -> dict[Cell, str | None]:
        out: dict[Cell, str | None] = {}
        for cell in self.target:
            colours = self.ctx.colours.get(TaskRef.place(cell).task_id)
            out[cell] = next(iter(colours)) if colours and len(colours) == 1 else None
        return out

    def _reconcile(self) -> tuple[list[TaskRecord], list[TaskRecord], list[TaskRecord], bool]:
        """(tasks to cancel, tasks added, tasks given another block, whether a re-allocation is needed)."""
        state = self.state
        unfinished = state.unfinished()
        moving = {r.block_id for r in unfinished if r.status in ACTIVE and r.block_id}  # in agents' hands
        clearing = {r.block_id: r for r in unfinished if r.kind == TaskKind.CLEAR}
        table = self.table.snapshot()
        team = [a for a in self.ctx.team() if a.id in self.available]
        taken = [r.destination_m for r in clearing.values() if r.destination_m]
        plan = plan_table(self.ctx.world, table, self.target, self._colours(), team, busy=moving | set(clearing),
                          taken_slots=taken)
        cancelled, added = [], []
        for cell in self.target:
            places = [r for r in unfinished if r.kind == TaskKind.PLACE and r.cell == cell]
            if cell in plan.kept:  # filled: by someone else, unless it is a sent task's own block arriving
                cancelled += [r for r in places if r.status in OPEN
                              and not (r.status in ACTIVE and r.block_id == plan.kept[cell])]
            elif cell in plan.cells and not places and not any(cell in table.on_cells() and b in moving
                                                               for b in table.on_cells().get(cell, ())):
                added.append(self._new(TaskRef.place(cell), cell, "", clearing.get(plan.before.get(cell, ""))))
        for clear in plan.clears:
            record = self._new(TaskRef.clear(clear.block_id), clear.cell, clear.block_id, None)
            record.destination_m, record.stock_id = clear.destination_m, clear.stock_id
            added.append(record)
        cleared_by = {r.block_id: r.task_id for r in added if r.kind == TaskKind.CLEAR}
        for record in added:
            if record.kind == TaskKind.PLACE:
                wrong = [b for b in table.on_cells().get(record.cell, ()) if b in cleared_by]
                record.after = cleared_by[wrong[0]] if wrong else record.after
            state.add(record)
        waiting = [r for r in state.unfinished() if r.kind == TaskKind.PLACE and r.status == TaskStatus.WAITING
                   and r.assigned and r not in cancelled]
        swapped, stuck = self._swap_blocks(waiting, set(table.free()) - moving, set(clearing))
        return cancelled, added, swapped, stuck or bool(added)

    def _swap_blocks(self, waiting: list[TaskRecord], free: set[str], clearing: set[str]) -> tuple[list[TaskRecord], bool]:
        """Place tasks not yet sent whose block is gone (or promised twice) take a free block of the
        same source (interchangeable by definition); (the tasks that swapped, whether some could not)."""
        sources = {s.id: s for s in self.state.problem.sources}
        taken: set[str] = set()
        swapped, stuck = [], False
        for record in waiting:
            usable = record.block_id in free or record.block_id in clearing  # a cleared block comes free
            if usable and record.block_id not in taken:
                taken.add(record.block_id)
                continue
            source = sources.get(record.source_id or "")
            reserved = self.state.reserved_blocks(besides=record)
            candidates = [b for b in (source.block_ids if source else []) if b in free and b not in taken
                          and b not in reserved]
            if not candidates:
                stuck = True
                continue
            origin = self.table.xy(record.block_id)
            record.block_id = min(candidates, key=lambda b: (math.dist(self.table.xy(b), origin), b))
            taken.add(record.block_id)
            swapped.append(record)
        return swapped, stuck

    def _new(self, ref: TaskRef, cell: Cell, block_id: str, after: TaskRecord | None) -> TaskRecord:
        now = self.state.now_s()
        return TaskRecord(self.state.next_ref(ref), "", block_id, cell, now, now, 0.0,
                          after=after.task_id if after is not None else None)

    # --- revisions --------------------------------------------------------------------------

    def _shift(self, reason: RepairReason, detail: str, changed: int) -> Change:
        """Keep the allocation and the order; move the times."""
        state = self.state
        before, objective_before = state.makespan_s, state.objective()
        state.refresh()
        times, after = state.predict()
        state.apply(times, after)
        return Change.of(state.log(self.clock(), reason, RepairDecision.SHIFT, before, objective_before=objective_before,
                                   changed=changed, detail=detail))

    def repaired(self, job: RepairJob, repaired: Repaired, solve_time_s: float) -> Change:
        """Apply a re-allocation that still fits the plan in force; for a late agent, only if it
        beats the shifted plan (Lippi)."""
        state = self.state
        before, objective_before = state.makespan_s, state.objective()
        shares_before = Shares.of(state.unfinished())
        detail = job.detail
        # Only a plan that is merely late may keep its shift: a lost agent, a task nobody has or a
        # task its agent may not have again needs the re-allocation whatever it costs.
        if all(r.compare_with_shift for r in job.requests) and self._shift_can_stand():
            state.refresh()
            times, shifted = state.predict()
            state.apply(times, shifted)
            objective_shifted = state.objective()
            saved = state.save()
            withdraw, changed = self.apply_repair(job, repaired)
            objective_reallocated = state.objective()
            if objective_reallocated >= objective_shifted - 1e-6:
                state.restore(saved)
                return Change.of(state.log(
                    self.clock(), job.reason, RepairDecision.SHIFT, before, objective_before=objective_before,
                    solve_time_s=solve_time_s, detail=f"{detail}; re-allocating gives {objective_reallocated:.1f}, "
                    f"no better than the shift's {objective_shifted:.1f}: kept the shift"))
            detail += f"; re-allocated: {objective_reallocated:.1f} against the shift's {objective_shifted:.1f}"
        else:
            withdraw, changed = self.apply_repair(job, repaired)
        state.baseline = state.objective()
        how = " (greedy)" if repaired.greedy else ""
        # What changed, beside why: who lost and who gained tasks, and the makespan.
        what = describe_change(shares_before, Shares.of(state.unfinished()), before, state.makespan_s)
        return Change.of(state.log(self.clock(), job.reason, RepairDecision.REALLOCATE, before,
                                   objective_before=objective_before, solve_time_s=solve_time_s, changed=changed,
                                   detail=f"{detail}{how}: {what}"), withdraw)

    def _shift_can_stand(self) -> bool:
        return all(r.assigned and r.agent_id in self.available and r.agent_id not in excluded_agents(r)
                   for r in self.state.unfinished())

    def apply_repair(self, job: RepairJob, repaired: Repaired) -> tuple[list[tuple[str, str]], int]:
        """Give every task the repair could change its new agent, block and times; withdraw those
        that had gone to an agent now lost. Blocks of a source are interchangeable: they are handed
        out nearest first, in start order, as the schedule's assembly does."""
        state = self.state
        kept = [state.records[a.task_id] for a in repaired.schedule.assignments
                if state.records[a.task_id].status in FINISHED or is_frozen(state.records[a.task_id], self.available)]
        held = {r.block_id for r in kept}  # blocks of tasks under way, or sent along the repair since
        pools = {s.id: [b for b in s.block_ids if b not in held] for s in repaired.problem.sources}
        options = {(t.id, o.agent_id, o.source_id): o for t in repaired.problem.tasks for o in t.options}
        withdraw, changed = [], 0
        for a in sorted(repaired.schedule.assignments, key=lambda a: (a.start_s, a.task_id)):
            record = state.records[a.task_id]
            if record in kept:
                continue  # under way, sent along the repair since, or no longer needed
            block = record.block_id
            if record.task_id in job.committed:  # kept as planned: its agent, block and source
                a = a.model_copy(update={"source_id": record.source_id})
            elif record.kind == TaskKind.PLACE:
                block = pools[a.source_id].pop(0) if pools.get(a.source_id) else a.block_id or ""
            if (record.agent_id, record.block_id) != (a.agent_id, block):
                changed += 1
                if record.agent_id != a.agent_id:
                    record.plan_end_s = None  # a failed attempt's end was its old agent's time, not the new one's
                if record.status in (TaskStatus.RELEASED, TaskStatus.ACCEPTED):
                    withdraw.append((record.agent_id, record.wire_id))
                    state.move(record, TaskStatus.WAITING)
            if record.task_id not in job.committed:
                option = options[(a.task_id, a.agent_id, a.source_id)]
                record.booked_s = repaired.booked_s.get((a.task_id, a.agent_id, a.source_id), option.duration_ms / 1000)
                record.effort_millipoints = option.effort_millipoints
            record.agent_id, record.block_id, record.source_id = a.agent_id, block, a.source_id
            record.planned_start_s = repaired.offset_s + a.start_s
            record.planned_end_s = repaired.offset_s + a.end_s
            if a.task_id in job.destinations:
                record.stock_id, record.destination_m = job.destinations[a.task_id]
        state.problem = repaired.problem
        state.bump()
        state.refresh()
        times, after = state.predict()
        state.apply(times, after)
        return withdraw, changed
