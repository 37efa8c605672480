"""What really happened in a mission, as plain data the judge reads: who started, finished or
failed which task at which cell, with which block from which stock, and when.

Two clocks, because they answer different questions:
- `t_s`, the mission clock at the event's *arrival* at the planner: the real order of things, so
  "were two agents at work at once" is read on it;
- `plan_s`, plan seconds (the schedule's clock): paced, the same clock; flat out (`--speed max`),
  the agents' own clocks, which is what a deadline means there (PlanClock's docstring).

Paced runs with the safety monitor also keep the bodies (`poses`: each arm's link capsules and
speed, each person's hands, sampled at POSE_RATE_HZ), judged by poses.py.

A trace is self-contained (the spec, the target, the team, the stocks), so that a recorded one
is judged again offline, and a mutated copy proves the monitors can fail (bench trace_monitor).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from planner_service.domain.spec import MissionSpec

__all__ = ["TRACE_VERSION", "PersonApproach", "PoseSample", "Trace", "TraceStep", "TraceTask", "trace_from_run"]

TRACE_VERSION: Literal["1"] = "1"
Cell = tuple[int, int]
EventName = Literal["started", "done", "failed"]


class _Data(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class TraceTask(_Data):
    """A piece of planned work: placing a block at a target cell, or clearing one off a cell."""

    task_id: str
    kind: Literal["place", "clear"]
    cell: Cell


class TraceStep(_Data):
    event: EventName
    task_id: str
    kind: Literal["place", "clear"]
    agent_id: str
    cell: Cell
    block_id: str = ""
    stock_id: str | None = Field(None, description="the stock area its block came from (place)")
    t_s: float = Field(description="mission clock at the event's arrival: the real order")
    plan_s: float = Field(description="plan seconds: what a deadline is measured on")


Vec3 = tuple[float, float, float]


class PoseSample(_Data):
    """One agent's body at one moment (its `safety_pose`, docs/protocol.md), in the table frame."""

    t_s: float = Field(description="mission clock of the pose's sampling")
    agent_id: str
    kind: Literal["human", "manipulator"]
    speed_m_s: float = Field(0.0, description="an arm: its fastest point, as it measured it")
    max_speed_m_s: float | None = Field(None, description="an arm: the most any of its points moves at full speed")
    stop_time_s: float | None = Field(None, description="an arm: its time to rest from full speed (a linear ramp)")
    capsules: list[tuple[Vec3, Vec3, float]] = Field([], description="an arm: (a, b, radius) of each link")
    hands: list[tuple[Vec3, float]] = Field([], description="a person: (centre, radius) of each hand")


class PersonApproach(_Data):
    """How fast a person is taken to approach (ISO 13855, as the safety monitor runs): `near_m_s`
    while the distance stays within `switch_m`, else `far_m_s`, and then never less than `switch_m`."""

    near_m_s: float = Field(gt=0)
    far_m_s: float = Field(gt=0)
    switch_m: float = Field(ge=0)


class Trace(_Data):
    schema_version: Literal["1"] = TRACE_VERSION
    mission_id: str = ""
    spec: MissionSpec | None = Field(None, description="None for a saved plan: then only the safety rules")
    target_cells: list[Cell]
    letters: list[list[Cell]] = Field([], description="the target's cells letter by letter")
    agents: dict[str, Literal["human", "manipulator"]]
    tasks: list[TraceTask]
    steps: list[TraceStep]
    ended: bool = Field(True, description="the mission is over: what was never done is now late")
    poses: list[PoseSample] = Field([], description="the bodies, paced runs with the safety monitor only")
    pose_floor_m: float | None = Field(None, description=(
        "the separation no moving arm may come under whatever its speed: the monitor's intrusion distance "
        "and uncertainties (what even a stopped arm needs)"))
    pose_approach: PersonApproach | None = Field(None, description=(
        "the person's approach speed the monitor assumes: with it, a moving arm needs more than the floor, "
        "what its stop from its speed at that moment takes (poses.needed_m); without it, the floor alone"))

    def save(self, path: Path) -> Path:
        path.write_text(self.model_dump_json(indent=1))
        return path

    @classmethod
    def load(cls, path: Path) -> Trace:
        return cls.model_validate(json.loads(path.read_text()))


def _order(step: TraceStep) -> tuple[float, int]:
    # At one instant an end goes before a start: the dispatcher releases a task only once the one
    # it waits for is reported done, so a tie is an end followed by a start, never an overlap.
    return step.t_s, 0 if step.event != "started" else 1


def _kind(record) -> Literal["place", "clear"]:
    return "place" if record.kind.value == "place" else "clear"


def _step(record, event: EventName, agent_id: str, t_s: float, plan_s: float) -> TraceStep:
    kind = _kind(record)
    return TraceStep(
        event=event,
        task_id=record.task_id,
        kind=kind,
        agent_id=agent_id,
        cell=tuple(record.cell),
        block_id=record.block_id,
        stock_id=record.stock_id if kind == "place" else None,
        t_s=t_s,
        plan_s=plan_s,
    )


def _from_records(records: list) -> list[TraceStep]:
    """Each task's last attempt, from its record's times."""
    steps = []
    for r in records:
        if r.started_s is None or not r.agent_id:
            continue
        steps.append(_step(r, "started", r.agent_id, r.started_s, r.plan_start_s if r.plan_start_s is not None else r.started_s))
        if r.ended_s is not None and r.status.value in ("done", "failed"):
            steps.append(_step(r, r.status.value, r.agent_id, r.ended_s, r.plan_end_s if r.plan_end_s is not None else r.ended_s))
    return sorted(steps, key=_order)


def _where_blocks_came_from(steps: list[TraceStep], stock_of: dict[str, str | None],
                            cleared_to: dict[str, str | None]) -> list[TraceStep]:
    """The stock area each placement took its block from, followed along the run: a block starts in
    the world's stock; a clear puts it in the stock area it was cleared to; a block that was placed
    once and is placed again was moved by something the trace does not see (a hand, a fault), so
    where it lay is unknown and no stock rule is judged on it (never a false alarm)."""
    stock = dict(stock_of)
    placed: set[str] = set()
    out = []
    for step in steps:
        if step.kind == "clear":
            if step.event == "done" and step.block_id:
                stock[step.block_id] = cleared_to.get(step.task_id)
            out.append(step)
            continue
        if not step.stock_id:
            step = step.model_copy(update={"stock_id": None if step.block_id in placed else stock.get(step.block_id)})
        if step.event == "done":
            placed.add(step.block_id)
        out.append(step)
    return out


def _end_abandoned(steps: list[TraceStep], lost_at_s: list[float]) -> list[TraceStep]:
    """End the attempts an agent never finished because the planner took them back: a lost agent
    sends no end for the task it held, and without one it would look busy for the rest of the run
    (beside every cell and in its stock area). Such an attempt ends, as failed, at the first
    `agent_lost` repair after the agent's last word, or when the task is started again, if sooner."""
    last_word: dict[str, float] = {}
    for step in steps:
        last_word[step.agent_id] = step.t_s
    lost_at = {agent: next((t for t in sorted(lost_at_s) if t >= heard), None) for agent, heard in last_word.items()}
    open_attempts: dict[tuple[str, str], TraceStep] = {}
    out: list[TraceStep] = []

    def end(key: tuple[str, str], t_s: float, plan_s: float) -> None:
        out.append(open_attempts.pop(key).model_copy(update={"event": "failed", "t_s": t_s, "plan_s": plan_s}))

    def end_lost(until_s: float) -> None:
        for key, begun in sorted(open_attempts.items(), key=lambda kv: lost_at[kv[1].agent_id] or 0.0):
            t = lost_at[begun.agent_id]
            if t is not None and t <= until_s:
                end(key, t, begun.plan_s)

    for step in steps:
        end_lost(step.t_s)
        if step.event == "started":
            for key in [k for k in open_attempts if k[0] == step.task_id and k[1] != step.agent_id]:
                end(key, step.t_s, step.plan_s)
            open_attempts[(step.task_id, step.agent_id)] = step
        else:
            open_attempts.pop((step.task_id, step.agent_id), None)
        out.append(step)
    end_lost(float("inf"))
    return out


def _from_events(events: list, records: dict) -> list[TraceStep]:
    """Every attempt, in the order the planner took its events (the event log), failed and
    withdrawn ones included. The records time only each task's last attempt: an earlier one's
    events take the time of the step before them (their order is exact, their time a lower bound)."""
    from agents.task_ref import TaskRef

    steps: list[TraceStep] = []
    t_s = plan_s = 0.0
    for e in events:
        ref = TaskRef.parse_or_none(e.task_id)
        record = records.get(ref.task_id) if ref is not None else None
        if ref is None or record is None or record.cell is None or e.event == "accepted":
            continue
        last = ref.attempt == record.ref.attempt and e.agent_id == record.agent_id
        if last and e.event == "started" and record.started_s is not None:
            t_s, plan_s = record.started_s, record.plan_start_s if record.plan_start_s is not None else record.started_s
        elif last and e.event != "started" and record.ended_s is not None:
            t_s, plan_s = record.ended_s, record.plan_end_s if record.plan_end_s is not None else record.ended_s
        steps.append(_step(record, e.event, e.agent_id, t_s, plan_s))
    return steps


def trace_from_run(report, plan, spec: MissionSpec | None = None, letters=()) -> Trace:
    """The trace of a finished run: `report` an ExecutionReport, `plan` what the dispatcher ran (its
    world, problem and target). Read from the run's event log (every attempt, in the order the
    planner took them), or, when it has none, from the task records (each task's last attempt)."""
    tasks = [TraceTask(task_id=r.task_id, kind=_kind(r), cell=tuple(r.cell)) for r in report.tasks if r.cell is not None]
    records = {r.task_id: r for r in report.tasks}
    steps = _from_events(report.event_log, records) if report.event_log else _from_records(report.tasks)
    steps = _end_abandoned(steps, [r.at_s for r in report.replans if r.reason == "agent_lost"])
    cleared_to = {r.task_id: r.stock_id for r in report.tasks if _kind(r) == "clear"}
    steps = _where_blocks_came_from(steps, {b.id: b.stock for b in plan.world.blocks}, cleared_to)
    return Trace(
        mission_id=report.mission_id,
        spec=spec,
        target_cells=[tuple(c) for c in plan.target_cells],
        letters=[sorted(letter) for letter in letters],
        agents={a.id: a.kind for a in plan.world.agents},
        tasks=tasks,
        steps=steps,
    )
