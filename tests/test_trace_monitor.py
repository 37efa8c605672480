"""The mission's rules checked on the trace (planner_service/trace_monitor): for every rule kind a
trace that keeps it and one that breaks it, the mutations the bench relies on, and one real demo
with no violation."""

from __future__ import annotations

from pathlib import Path

import pytest
from e2e import demo

from planner_service.domain.spec import MissionSpec
from planner_service.trace_monitor import Trace, TraceStep, TraceTask, judge
from planner_service.trace_monitor.mutations import MUTATIONS

L = [(1, 0), (1, 1), (1, 2), (1, 3), (1, 4), (2, 4), (3, 4)]  # an L: stem column 1, foot row 4
TEAM = {"h1": "human", "r1": "manipulator"}


def _spec(*rules: dict) -> MissionSpec:
    return MissionSpec.model_validate({"goal": {"type": "cells", "cells": [list(c) for c in L]}, "rules": list(rules)})


def _trace(spec: MissionSpec | None, works: list[tuple], agents: dict | None = None, cells=L) -> Trace:
    """`works`: (agent, cell, start_s, end_s[, stock]) of each placement; t_s and plan_s the same clock."""
    steps = []
    for agent, cell, start, end, *stock in works:
        common = dict(task_id=f"place_{cell[0]}_{cell[1]}", kind="place", agent_id=agent, cell=cell, stock_id=stock[0] if stock else f"stock_{agent}")
        steps.append(TraceStep(event="started", t_s=start, plan_s=start, **common))
        steps.append(TraceStep(event="done", t_s=end, plan_s=end, **common))
    steps.sort(key=lambda s: (s.t_s, s.event == "started"))
    return Trace(
        spec=spec,
        target_cells=L,
        agents=agents or TEAM,
        steps=steps,
        tasks=[TraceTask(task_id=f"place_{c[0]}_{c[1]}", kind="place", cell=c) for c in cells],
    )


def _serial(order: list[tuple], agent_of=lambda c: "r1") -> list[tuple]:
    """One cell after the other, 1 s each: nobody ever works beside anybody."""
    return [(agent_of(c), c, float(k), k + 0.9) for k, c in enumerate(order)]


def _kinds(trace: Trace) -> list[str]:
    return [v.kind for v in judge(trace).violations]


STEM_FIRST = {"type": "order", "first": {"kind": "left_column"}, "then": {"kind": "bottom_row"}}


def test_order_kept_and_broken():
    spec = _spec(STEM_FIRST)
    assert _kinds(_trace(spec, _serial(L))) == []
    foot_first = [(3, 4), *L[:-1]]
    broken = judge(_trace(spec, _serial(foot_first)))
    assert [v.kind for v in broken.violations] == ["order"]
    assert "[3, 4]" in broken.violations[0].describe() and "started place_3_4" in broken.violations[0].event


def test_sequence_with_a_sweep_kept_and_broken():
    spec = _spec({"type": "sequence", "steps": [{"selector": {"kind": "all"}, "sweep": "top_to_bottom"}]})
    assert _kinds(_trace(spec, _serial(L))) == []
    assert set(_kinds(_trace(spec, _serial(list(reversed(L)))))) == {"sequence"}


def test_only_and_never_kept_and_broken():
    only = _spec({"type": "assign", "agent_kind": "human", "selector": {"kind": "corners"}})
    corners = {(1, 0), (1, 4), (3, 4)}
    by_person = _serial(L, lambda c: "h1" if c in corners else "r1")
    assert _kinds(_trace(only, by_person)) == []
    assert _kinds(_trace(only, _serial(L))) == ["assign"] * 3
    never = _spec({"type": "assign", "agent": "r1", "mode": "never", "selector": {"kind": "top_row"}})
    assert _kinds(_trace(never, _serial(L, lambda c: "h1" if c == (1, 0) else "r1"))) == []
    assert _kinds(_trace(never, _serial(L))) == ["assign"]


@pytest.mark.parametrize(
    "rule,cap",
    [
        ({"type": "max_blocks", "agent_kind": "human", "max_blocks": 2}, 2),
        ({"type": "share", "agent": "h1", "max_share": 0.5}, 3),  # at most half of 7
        ({"type": "most", "agent_kind": "manipulator"}, 3),  # the others below half: 3 of 7
    ],
)
def test_limits_kept_and_broken(rule, cap):
    spec = _spec(rule)
    person = set(L[:cap])
    assert _kinds(_trace(spec, _serial(L, lambda c: "h1" if c in person else "r1"))) == []
    one_more = set(L[: cap + 1])
    broken = judge(_trace(spec, _serial(L, lambda c: "h1" if c in one_more else "r1")))
    assert [v.kind for v in broken.violations] == ["limit"]
    assert broken.violations[0].subject.endswith(f"at most {cap}")


def test_deadline_kept_late_and_never():
    spec = _spec({"type": "deadline", "within_s": 7.0})
    assert _kinds(_trace(spec, _serial(L))) == []  # the last ends at 6.9 s
    late = _serial(L)
    late[-1] = ("r1", L[-1], 6.0, 7.5)
    assert _kinds(_trace(spec, late)) == ["deadline"]
    never = judge(_trace(spec, _serial(L[:-1])))
    assert [v.kind for v in never.violations] == ["deadline"] and never.violations[0].event == "the mission ended"


def test_neighbouring_cells_at_once():
    far = [("h1", (1, 0), 0.0, 2.0), ("r1", (3, 4), 0.5, 1.5)]
    assert _kinds(_trace(None, far)) == []
    near = [("h1", (1, 3), 0.0, 2.0), ("r1", (2, 4), 0.5, 1.5)]  # diagonal neighbours
    assert _kinds(_trace(None, near)) == ["separation"]
    one_after_the_other = [("h1", (1, 3), 0.0, 1.0), ("r1", (2, 4), 1.0, 2.0)]
    assert _kinds(_trace(None, one_after_the_other)) == []
    wider = _spec({"type": "separation", "min_cells": 3})
    assert _kinds(_trace(wider, [("h1", (1, 1), 0.0, 2.0), ("r1", (3, 4), 0.5, 1.5)])) == ["separation"]


def test_one_agent_at_a_time_in_a_stock_area():
    apart = [("h1", (1, 0), 0.0, 2.0, "s_left"), ("r1", (3, 4), 0.5, 1.5, "s_right")]
    assert _kinds(_trace(None, apart)) == []
    shared = [("h1", (1, 0), 0.0, 2.0, "s_left"), ("r1", (3, 4), 0.5, 1.5, "s_left")]
    assert _kinds(_trace(None, shared)) == ["stock_zone"]


def test_a_trace_reads_back_and_every_mutation_is_caught(tmp_path):
    # Two agents at work at once, never on neighbouring cells nor in one stock area.
    works = [("h1", (1, 0), 0.0, 1.0, "a"), ("r1", (3, 4), 0.2, 1.2, "b"), ("h1", (1, 1), 1.0, 2.0, "a"), ("r1", (2, 4), 1.2, 2.2, "b")]
    trace = Trace.load(_trace(_spec(), works, cells=[w[1] for w in works]).save(tmp_path / "trace.json"))
    assert judge(trace).ok
    for name, (mutate, kind) in MUTATIONS.items():
        kept, broken = mutate(trace)
        assert judge(kept).ok, name
        assert kind in {v.kind for v in judge(broken).violations}, name


def test_a_real_demo_breaks_no_rule(tmp_path):
    code, out, err = demo(tmp_path, "Build the letter L, starting with the vertical stroke")
    assert code == 0 and out["verified"], (out.get("message"), err[-2000:])
    rules = out["rules"]
    assert rules["ok"] and rules["violations"] == [], rules["violations"]
    assert rules["kinds"].get("order", 0) > 0 and rules["kinds"].get("separation", 0) > 0
    assert Trace.load(Path(out["trace"])).steps


def test_a_lost_agents_unfinished_task_ends_at_its_loss():
    """A killed arm never reports the end of the task it held: without an end it looked busy for the
    rest of the run, and the person's work beside it after the repair was a false violation."""
    from planner_service.trace_monitor.trace import _end_abandoned

    def step(event, task, agent, cell, t):
        return TraceStep(event=event, task_id=task, kind="place", agent_id=agent, cell=cell, stock_id=f"stock_{agent}", t_s=t, plan_s=t)

    steps = [
        step("started", "place_1_0", "r1", (1, 0), 0.0),  # r1 dies holding it
        step("started", "place_1_1", "h1", (1, 1), 2.0),  # beside it, after the repair at 1.0
        step("done", "place_1_1", "h1", (1, 1), 3.0),
        step("started", "place_1_0", "h1", (1, 0), 3.1),
        step("done", "place_1_0", "h1", (1, 0), 4.0),
    ]
    base = _trace(None, [])

    def kinds(lost_at):
        trace = base.model_copy(update={"steps": _end_abandoned(steps, lost_at)})
        return _kinds(trace)

    assert kinds([1.0]) == []
    assert kinds([2.5]) == ["separation"]  # the person reached in while the arm still held the cell
    assert "failed" in [s.event for s in _end_abandoned(steps, [1.0]) if s.agent_id == "r1"]


def test_a_cleared_block_is_taken_from_where_it_was_cleared_to():
    """A stray block cleared into the person's stock area and then placed by the person is work in
    that area, not in the stock the world first gave the block (a false alarm beside the arm)."""
    from planner_service.trace_monitor.trace import _where_blocks_came_from

    def step(event, task, kind, agent, block, t):
        return TraceStep(event=event, task_id=task, kind=kind, agent_id=agent, cell=(6, 1), block_id=block, t_s=t, plan_s=t)

    steps = [step("started", "clear_b07", "clear", "r1", "b07", 0.0), step("done", "clear_b07", "clear", "r1", "b07", 1.0),
             step("started", "place_3_6", "place", "h1", "b07", 2.0), step("done", "place_3_6", "place", "h1", "b07", 3.0),
             step("started", "place_3_6-2", "place", "h1", "b07", 4.0)]  # knocked off and placed again
    out = _where_blocks_came_from(steps, {"b07": "stock_r1"}, {"clear_b07": "stock_h1"})
    assert [s.stock_id for s in out if s.kind == "place"] == ["stock_h1", "stock_h1", None]
