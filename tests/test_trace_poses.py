"""Issue 25: speed and separation checked again on the recorded bodies (trace_monitor/poses.py), a
second judge beside the safety monitor's own: a moving arm never closer to a hand than what its stop
from its speed at that moment needs (the floor of the protective distance for a stopped arm, more
for a fast one), the hands where they were at that moment. Hand-made traces here; a real run's in
tests/test_safety_e2e.py."""

from __future__ import annotations

import pytest

from planner_service.trace_monitor import Trace, judge
from planner_service.trace_monitor.mutations import POSE_MUTATIONS
from planner_service.trace_monitor.poses import needed_m, surface_distance_m
from planner_service.trace_monitor.trace import PersonApproach, PoseSample

FLOOR_M = 0.078
ISO_13855 = PersonApproach(near_m_s=2.0, far_m_s=1.6, switch_m=0.5)
FULL_M_S, STOP_S = 1.32, 0.2  # the default arm's full speed and stopping time (docs/safety.md)
LINK = ((0.0, 0.0, 0.1), (0.3, 0.0, 0.1), 0.05)


def arm(t_s: float, speed: float, *, stops: bool = True) -> PoseSample:
    more = {"max_speed_m_s": FULL_M_S, "stop_time_s": STOP_S} if stops else {}
    return PoseSample(t_s=t_s, agent_id="r1", kind="manipulator", speed_m_s=speed, capsules=[LINK], **more)


def hand(t_s: float, y: float) -> PoseSample:
    return PoseSample(t_s=t_s, agent_id="h1", kind="human", hands=[((0.15, y, 0.1), 0.04)])


def trace(poses: list[PoseSample], approach: PersonApproach | None = ISO_13855) -> Trace:
    return Trace(target_cells=[], agents={"h1": "human", "r1": "manipulator"}, tasks=[], steps=[], poses=poses,
                 pose_floor_m=FLOOR_M, pose_approach=approach)


def test_surfaces_apart_and_touching():
    assert surface_distance_m(arm(0, 0), hand(0, 0.5)) == pytest.approx(0.5 - 0.05 - 0.04)
    assert surface_distance_m(arm(0, 0), hand(0, 0.02)) == 0.0
    assert surface_distance_m(arm(0, 0), PoseSample(t_s=0, agent_id="h1", kind="human")) is None


def test_a_moving_arm_far_from_the_hand_and_a_still_one_near_it_break_nothing():
    poses = [hand(0.0, 0.5), arm(0.05, 0.3), arm(0.1, 0.0), hand(0.12, 0.12), arm(0.15, 0.0), arm(0.2, 0.0)]
    verdict = judge(trace(poses))
    assert verdict.ok and verdict.kinds == {"ssm": 1}, verdict.violations


def test_a_moving_arm_within_the_floor_is_reported_at_that_pose():
    poses = [hand(0.0, 0.5), arm(0.05, 0.8), hand(0.08, 0.15), arm(0.1, 0.8), arm(0.15, 0.0)]
    (v,) = judge(trace(poses, approach=None)).violations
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


def test_a_stopped_arm_needs_the_floor_and_a_moving_one_its_stop_and_the_approach_meanwhile():
    t = trace([])
    assert needed_m(t, arm(0, 0.0)) == FLOOR_M and needed_m(t, arm(0, 0.005)) == FLOOR_M
    slow_stop_s = 0.2 * STOP_S / FULL_M_S  # from 0.2 m/s at the arm's deceleration
    assert needed_m(t, arm(0, 0.2)) == pytest.approx(2.0 * slow_stop_s + 0.2 * slow_stop_s / 2 + FLOOR_M)
    # At full speed 2.0 m/s would give more than 500 mm: ISO 13855's 1.6 m/s then.
    assert needed_m(t, arm(0, FULL_M_S)) == pytest.approx(1.6 * STOP_S + FULL_M_S * STOP_S / 2 + FLOOR_M)
    assert needed_m(t, arm(0, FULL_M_S, stops=False)) == FLOOR_M, "an arm that says nothing of its stop: the floor"
    assert needed_m(trace([], approach=None), arm(0, FULL_M_S)) == FLOOR_M


def test_a_hand_the_floor_allows_is_too_near_a_fast_arm_but_not_a_slow_one():
    near = 0.2 + 0.05 + 0.04  # the hand's centre: 0.2 m between the surfaces
    fast = [hand(0.0, near), arm(0.05, FULL_M_S)]
    (v,) = judge(trace(fast)).violations
    assert v.kind == "ssm" and "needing 0.530 m" in v.event and "0.200 m away" in v.event and "its speed" in v.rule
    assert judge(trace([hand(0.0, near), arm(0.05, 0.2)])).ok, "0.2 m/s needs 0.142 m"
    assert judge(trace(fast, approach=None)).ok, "the floor alone (a trace recorded before) allows it"


def test_the_hands_are_judged_where_they_were_between_their_poses():
    # The hand sweeps across the link between two poses 0.2 s apart: at the arm's pose it is on it.
    poses = [hand(0.0, 0.5), arm(0.1, 0.3), hand(0.2, -0.5)]
    (v,) = judge(trace(poses)).violations
    assert "h1's hand 0.000 m away" in v.event
    assert judge(trace([hand(0.0, 0.5), arm(0.1, 0.3), hand(0.4, -0.5)])).ok, "poses too far apart: the last one"


def test_the_mutation_beside_a_fast_arm_is_caught_only_by_the_judge_of_its_speed():
    mutate, kind = POSE_MUTATIONS["hand_near_fast_arm"]
    kept, broken = mutate(trace([hand(0.0, 0.9), arm(0.05, 0.0), arm(0.1, FULL_M_S), arm(0.2, 0.4)]))
    assert judge(kept).ok
    assert kind in {v.kind for v in judge(broken).violations}
    assert judge(broken.model_copy(update={"pose_approach": None})).ok, "beyond the floor: the floor alone misses it"
    assert mutate(trace([hand(0.0, 0.5), arm(0.1, FULL_M_S)], approach=None)) is None
