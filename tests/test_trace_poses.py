"""Issue 25: speed and separation checked again on the recorded bodies (trace_monitor/poses.py), a
second judge beside the safety monitor's own: a moving arm never within the floor of the protective
distance of a hand. Hand-made traces here; a real run's in tests/test_safety_e2e.py."""

from __future__ import annotations

import pytest

from planner_service.trace_monitor import Trace, judge
from planner_service.trace_monitor.mutations import POSE_MUTATIONS
from planner_service.trace_monitor.poses import surface_distance_m
from planner_service.trace_monitor.trace import PoseSample

FLOOR_M = 0.078
LINK = ((0.0, 0.0, 0.1), (0.3, 0.0, 0.1), 0.05)


def arm(t_s: float, speed: float) -> PoseSample:
    return PoseSample(t_s=t_s, agent_id="r1", kind="manipulator", speed_m_s=speed, capsules=[LINK])


def hand(t_s: float, y: float) -> PoseSample:
    return PoseSample(t_s=t_s, agent_id="h1", kind="human", hands=[((0.15, y, 0.1), 0.04)])


def trace(poses: list[PoseSample]) -> Trace:
    return Trace(target_cells=[], agents={"h1": "human", "r1": "manipulator"}, tasks=[], steps=[], poses=poses, pose_floor_m=FLOOR_M)


def test_surfaces_apart_and_touching():
    assert surface_distance_m(arm(0, 0), hand(0, 0.5)) == pytest.approx(0.5 - 0.05 - 0.04)
    assert surface_distance_m(arm(0, 0), hand(0, 0.02)) == 0.0
    assert surface_distance_m(arm(0, 0), PoseSample(t_s=0, agent_id="h1", kind="human")) is None


def test_a_moving_arm_far_from_the_hand_and_a_still_one_near_it_break_nothing():
    poses = [hand(0.0, 0.5), arm(0.05, 0.8), arm(0.1, 0.8), hand(0.12, 0.12), arm(0.15, 0.0), arm(0.2, 0.0)]
    verdict = judge(trace(poses))
    assert verdict.ok and verdict.kinds == {"ssm": 1}, verdict.violations


def test_a_moving_arm_within_the_floor_is_reported_at_that_pose():
    poses = [hand(0.0, 0.5), arm(0.05, 0.8), hand(0.08, 0.15), arm(0.1, 0.8), arm(0.15, 0.0)]
    (v,) = judge(trace(poses)).violations
    assert v.kind == "ssm" and v.subject == "r1 and h1" and v.step == 1 and v.t_s == pytest.approx(0.1)
    assert "0.060 m away" in v.event and "0.078 m" in v.rule


def test_a_stale_hand_is_not_paired_and_no_floor_means_no_formula():
    assert judge(trace([hand(0.0, 0.12), arm(1.0, 0.8)])).ok
    assert "ssm" not in judge(trace([hand(0.0, 0.12), arm(0.01, 0.8)]).model_copy(update={"pose_floor_m": None})).kinds


def test_the_mutation_puts_a_hand_on_a_moving_link_and_is_caught():
    mutate, kind = POSE_MUTATIONS["intruding_hand"]
    kept, broken = mutate(trace([hand(0.0, 0.5), arm(0.05, 0.0), arm(0.1, 0.8), arm(0.2, 0.8)]))
    assert judge(kept).ok
    assert kind in {v.kind for v in judge(broken).violations}
