"""Deliberately broken traces: the proof that the monitors can fail (bench trace_monitor, tests).

Each mutation takes a trace the judge accepts and returns (the rule it adds to the spec, if any,
and the broken trace). Where the mission has no rule of that kind, the rule added is one the
recorded trace keeps (an order between its first and last placements, the agent that really placed
a cell, the count an agent really placed, the time the mission really took), so that the judge's
verdict on the unbroken trace shows the rule holds, and its verdict on the broken one that the
monitor catches the break. Every mutation returns None when the trace gives it nothing to break
(one agent only, no neighbouring work at once...).
"""

from __future__ import annotations

import math

from planner_service.domain.spec import (
    AssignRule,
    CellsGoal,
    DeadlineRule,
    MaxBlocksRule,
    MissionSpec,
    OrderRule,
    Selector,
)

from .poses import needed_m
from .trace import Trace, TraceStep

__all__ = ["MUTATIONS", "POSE_MUTATIONS", "Mutation", "with_rule"]

Mutation = tuple[Trace, Trace]  # (the trace with the added rule, unbroken; the same, broken)


def with_rule(trace: Trace, rule) -> Trace:
    spec = trace.spec or MissionSpec(goal=CellsGoal(cells=list(trace.target_cells)))
    return trace.model_copy(update={"spec": spec.model_copy(update={"rules": [*spec.rules, rule]})})


def _places(trace: Trace, event: str) -> list[TraceStep]:
    return [s for s in trace.steps if s.kind == "place" and s.event == event]


def _resorted(trace: Trace, steps: list[TraceStep]) -> Trace:
    return trace.model_copy(update={"steps": sorted(steps, key=lambda s: (s.t_s, 0 if s.event != "started" else 1))})


def _relabel(trace: Trace, task_id: str, **update) -> list[TraceStep]:
    return [s.model_copy(update=update) if s.task_id == task_id else s for s in trace.steps]


def broken_order(trace: Trace) -> Mutation | None:
    """'The first placement before the last one', then the two swap their times."""
    done, started = _places(trace, "done"), _places(trace, "started")
    if len(done) < 2:
        return None
    first, last = done[0], started[-1]
    if first.task_id == last.task_id:
        return None
    rule = OrderRule(first=Selector(kind="cells", cells=[first.cell]), then=Selector(kind="cells", cells=[last.cell]))
    kept = with_rule(trace, rule)
    times: dict[str, list[tuple[float, float]]] = {s.task_id: [] for s in trace.steps}
    for s in trace.steps:
        times[s.task_id].append((s.t_s, s.plan_s))
    swap = {first.task_id: last.task_id, last.task_id: first.task_id}
    steps, seen = [], {t: 0 for t in times}
    for s in trace.steps:
        if s.task_id in swap:
            other = times[swap[s.task_id]]
            k = min(seen[s.task_id], len(other) - 1)
            seen[s.task_id] += 1
            s = s.model_copy(update={"t_s": other[k][0], "plan_s": other[k][1]})
        steps.append(s)
    return kept, _resorted(kept, steps)


def broken_zone(trace: Trace) -> Mutation | None:
    """'Only the agent that placed it places this cell', then another agent is said to have."""
    done = _places(trace, "done")
    others = sorted(set(trace.agents) - {done[0].agent_id}) if done else []
    if not others:
        return None
    step = done[0]
    rule = AssignRule(agent=step.agent_id, selector=Selector(kind="cells", cells=[step.cell]))
    kept = with_rule(trace, rule)
    return kept, kept.model_copy(update={"steps": _relabel(kept, step.task_id, agent_id=others[0])})


def exceeded_limit(trace: Trace) -> Mutation | None:
    """'Agent A places at most the n it placed', then one more of the others' is said to be A's."""
    done = _places(trace, "done")
    agents = sorted({s.agent_id for s in done})
    if len(agents) < 2:
        return None
    a = agents[0]
    n = len({s.cell for s in done if s.agent_id == a})
    theirs = next(s for s in done if s.agent_id != a)
    kept = with_rule(trace, MaxBlocksRule(agent=a, max_blocks=n))
    return kept, kept.model_copy(update={"steps": _relabel(kept, theirs.task_id, agent_id=a)})


def missed_deadline(trace: Trace) -> Mutation | None:
    """'Everything within the time it took', then the last placement ends 10 s later."""
    done = _places(trace, "done")
    if not done:
        return None
    last = max(done, key=lambda s: s.plan_s)
    kept = with_rule(trace, DeadlineRule(within_s=max(last.plan_s, 0.001)))
    steps = [s.model_copy(update={"plan_s": s.plan_s + 10.0}) if s is last else s for s in kept.steps]
    return kept, kept.model_copy(update={"steps": steps})


def _concurrent(trace: Trace, kinds: set[str] | None) -> tuple[TraceStep, TraceStep] | None:
    """Two attempts by different agents (of both kinds, when `kinds`) under way at the same time."""
    busy: dict[tuple[str, str], TraceStep] = {}
    for s in trace.steps:
        key = (s.task_id, s.agent_id)
        if s.event != "started":
            busy.pop(key, None)
            continue
        for other in busy.values():
            pair = {trace.agents.get(other.agent_id), trace.agents.get(s.agent_id)}
            if other.agent_id != s.agent_id and (kinds is None or pair == kinds):
                return other, s
        busy[key] = s
    return None


def neighbour_overlap(trace: Trace) -> Mutation | None:
    """A person and an arm at work at once, the second said to be on the first's cell."""
    pair = _concurrent(trace, {"human", "manipulator"})
    if pair is None:
        return None
    a, b = pair
    return trace, trace.model_copy(update={"steps": _relabel(trace, b.task_id, cell=a.cell)})


def shared_stock(trace: Trace) -> Mutation | None:
    """Two agents at work at once, the second said to take its block from the first's stock."""
    pair = _concurrent(trace, None)
    if pair is None or pair[0].stock_id is None:
        return None
    a, b = pair
    return trace, trace.model_copy(update={"steps": _relabel(trace, b.task_id, stock_id=a.stock_id)})


# mutation name -> (what breaks it, the rule kind the judge must report)
MUTATIONS = {
    "order": (broken_order, "order"),
    "zone": (broken_zone, "assign"),
    "limit": (exceeded_limit, "limit"),
    "deadline": (missed_deadline, "deadline"),
    "neighbour_overlap": (neighbour_overlap, "separation"),
    "shared_stock": (shared_stock, "stock_zone"),
}


def intruding_hand(trace: Trace) -> Mutation | None:
    """An arm moving, and a person's hand said to be on its first link at that moment."""
    arm = next((p for p in trace.poses if p.kind == "manipulator" and p.speed_m_s > 0.05 and p.capsules), None)
    person = next((p for p in trace.poses if p.kind == "human" and p.hands), None)
    if arm is None or person is None or trace.pose_floor_m is None:
        return None
    (a, b, _), (_, radius) = arm.capsules[0], person.hands[0]
    # At the arm pose's own moment: the judge takes the hands there as they are, not interpolated.
    on_it = person.model_copy(update={"t_s": arm.t_s, "hands": [(tuple((a[i] + b[i]) / 2 for i in range(3)), radius)]})
    return trace, trace.model_copy(update={"poses": sorted([*trace.poses, on_it], key=lambda p: p.t_s)})


def hand_near_fast_arm(trace: Trace) -> Mutation | None:
    """The fastest arm pose, and a person's hand said to be beside its first link at that moment:
    beyond the floor (what a stopped arm needs) but within what the arm needs at its speed. Only a
    judge of the arm's speed reports it; the floor alone would not."""
    arms = [p for p in trace.poses if p.kind == "manipulator" and p.capsules and p.max_speed_m_s and p.stop_time_s]
    person = next((p for p in trace.poses if p.kind == "human" and p.hands), None)
    if not arms or person is None or trace.pose_floor_m is None or trace.pose_approach is None:
        return None
    arm = max(arms, key=lambda p: p.speed_m_s)
    gap = (trace.pose_floor_m + needed_m(trace, arm)) / 2
    if gap - trace.pose_floor_m < 0.01:  # too slow to tell the two apart
        return None
    (a, b, link), (_, radius) = arm.capsules[0], person.hands[0]
    axis = [b[i] - a[i] for i in range(3)]
    side = (-axis[1], axis[0], 0.0) if math.hypot(axis[0], axis[1]) > 1e-9 else (1.0, 0.0, 0.0)  # across the link
    norm = math.hypot(*side)
    centre = tuple((a[i] + b[i]) / 2 + side[i] / norm * (link + radius + gap) for i in range(3))
    beside = person.model_copy(update={"t_s": arm.t_s, "hands": [(centre, radius)]})
    return trace, trace.model_copy(update={"poses": sorted([*trace.poses, beside], key=lambda p: p.t_s)})


# On the bodies (paced runs with the safety monitor only): name -> (what breaks it, the kind reported)
POSE_MUTATIONS = {"intruding_hand": (intruding_hand, "ssm"), "hand_near_fast_arm": (hand_near_fast_arm, "ssm")}
