"""Issue 25, run-time safety: the speed and separation computation (ISO/TS 15066) as pure
functions, the monitor and an arm's governor on an in-memory bus, and the simulated arm in MuJoCo
slowing, stopping within its stopping distance and resuming where it was."""

from __future__ import annotations

import math
import time

import pytest

from agents.bus import InMemoryBus
from agents.protocol import BodyCapsule, BodySphere, Keys, SafetyCommand, SafetyPose, SafetySummary, decode, encode, read
from agents.safety.governor import SafetyGovernor
from agents.safety.monitor import SafetyMonitor
from agents.safety.ssm import (
    ArmState,
    SsmParameters,
    decide,
    judge_reaction_s,
    protective_distance,
    reaction_time_s,
    required_now,
    scale_allowed,
    segment_distance_m,
    separation,
)

P = SsmParameters()
ARM = ArmState(speed_m_s=0.0, speed_scale=1.0, max_speed_m_s=1.32, stop_time_s=0.2)


# --- the formula ---------------------------------------------------------------------------------


def test_protective_distance_is_the_sum_of_its_terms_with_iso_13855s_near_speed():
    s = protective_distance(P, 0.2, 0.05, 0.05)
    assert s.human_speed_m_s == 2.0  # within 0.5 m
    assert s.s_h == pytest.approx(2.0 * 0.1) and s.s_r == pytest.approx(0.2 * 0.05) and s.s_s == pytest.approx(0.2 * 0.05 / 2)
    assert s.total_m == pytest.approx(0.2 + 0.01 + 0.005 + 0.048 + 0.02 + 0.01)


def test_beyond_half_a_metre_the_person_is_taken_at_1_6_m_s_and_never_under_500_mm():
    far = protective_distance(P, 1.32, 0.1, 0.2)
    assert far.human_speed_m_s == 1.6
    assert far.total_m == pytest.approx(1.6 * 0.3 + 1.32 * 0.1 + 1.32 * 0.1 + 0.078)
    # 2.0 m/s gives just over 500 mm, 1.6 m/s just under: ISO 13855 keeps 500 mm.
    edge = protective_distance(P, 0.0, 0.212, 0.0)
    assert 2.0 * 0.212 + 0.078 > 0.5 > 1.6 * 0.212 + 0.078 and edge.total_m == pytest.approx(0.5)


def test_the_reaction_time_counts_the_wall_clock_at_the_simulations_speed():
    wall = P.pose_period_s + 2 * P.transport_s + P.monitor_budget_s
    assert reaction_time_s(P, 1.0) == pytest.approx(wall + P.arm_tick_s)
    assert reaction_time_s(P, 2.0) == pytest.approx(2 * wall + P.arm_tick_s)
    assert judge_reaction_s(P, 2.0) == pytest.approx(reaction_time_s(P, 2.0) - 2 * P.pose_period_s)
    assert math.isinf(reaction_time_s(P, 0.0))  # flat out: nothing bounds it


def test_separation_is_between_surfaces_and_zero_when_they_touch():
    assert segment_distance_m((0, 1, 0), (-1, 0, 0), (1, 0, 0)) == pytest.approx(1.0)
    assert segment_distance_m((3, 0, 0), (-1, 0, 0), (1, 0, 0)) == pytest.approx(2.0)
    capsules = [("forearm", (0, 0, 0), (1, 0, 0), 0.05), ("hand", (1, 0, 0), (1, 0, -0.2), 0.05)]
    near = separation([("hand", (1.0, 0.5, -0.1), 0.08)], capsules)
    assert near.capsule == "hand" and near.distance_m == pytest.approx(0.5 - 0.05 - 0.08)
    assert separation([("hand", (0.5, 0.01, 0.0), 0.08)], capsules).distance_m == 0.0
    assert separation([], capsules) is None


# --- the modes -----------------------------------------------------------------------------------


def test_an_arm_at_full_speed_is_stopped_within_its_full_speed_distance_and_slowed_before():
    tr = reaction_time_s(P, 2.0)
    full = protective_distance(P, ARM.max_speed_m_s, tr, ARM.stop_time_s).total_m
    assert decide(P, ARM, full - 0.01, tr, "full", 0.0).mode == "stop"
    slowed = decide(P, ARM, full + 0.05, tr, "full", 0.0)
    assert slowed.mode == "reduced" and 0 < slowed.speed_scale <= P.reduced_speed_scale
    assert decide(P, ARM, full + P.warning_margin_m + 0.01, tr, "full", 0.0).mode == "full"
    assert decide(P, ARM, None, tr, "full", 0.0).mode == "full"


def test_a_slow_arm_creeps_at_the_share_that_fits_and_stops_only_when_none_does():
    tr = reaction_time_s(P, 2.0)
    slow = ArmState(speed_m_s=0.0, speed_scale=0.2, max_speed_m_s=1.32, stop_time_s=0.2)
    d = 0.3
    creeping = decide(P, slow, d, tr, "reduced", 0.0)
    share = creeping.speed_scale
    assert creeping.mode == "reduced" and P.min_speed_scale <= share < P.reduced_speed_scale
    assert protective_distance(P, share * 1.32, tr, share * 0.2).total_m + P.creep_margin_m <= d
    assert scale_allowed(P, slow, d, tr, P.creep_margin_m) < share + P.scale_step
    assert decide(P, slow, creeping.stop_m - 0.001, tr, "reduced", 0.0).mode == "stop"


def test_a_stop_is_lifted_one_step_at_a_time_past_the_hysteresis_and_after_the_dwell():
    tr = reaction_time_s(P, 2.0)
    stopped = ArmState(speed_m_s=0.0, speed_scale=0.0, max_speed_m_s=1.32, stop_time_s=0.2, stopping=True)
    clear = decide(P, stopped, 2.0, tr, "stop", 0.0)
    assert clear.mode == "stop" and clear.may_rise  # clear, but not for long enough yet
    up = decide(P, stopped, 2.0, tr, "stop", P.resume_dwell_s)
    assert up.mode == "reduced" and up.speed_scale == P.reduced_speed_scale  # not straight to full
    reduced = ArmState(speed_m_s=0.2, speed_scale=0.3, max_speed_m_s=1.32, stop_time_s=0.2)
    assert decide(P, reduced, 2.0, tr, "reduced", P.resume_dwell_s).mode == "full"
    just_past = decide(P, reduced, up.full_m + 0.01, tr, "reduced", 10.0)  # within the hysteresis
    assert just_past.mode == "reduced" and not just_past.may_rise


def test_the_judge_asks_less_of_a_stopping_arm_and_nothing_but_the_margins_of_a_still_one():
    moving = ArmState(speed_m_s=0.8, speed_scale=1.0, max_speed_m_s=1.32, stop_time_s=0.2)
    t = judge_reaction_s(P, 2.0)
    assert required_now(P, moving, t).total_m > required_now(P, moving, 0.0).total_m
    still = ArmState(speed_m_s=0.0, speed_scale=0.0, max_speed_m_s=1.32, stop_time_s=0.2, stopping=True)
    assert required_now(P, still, 0.0).total_m == pytest.approx(0.048 + 0.02 + 0.01)


def test_every_parameter_is_named_documented_and_refused_when_unknown():
    for name, field in SsmParameters.model_fields.items():
        assert field.description, name
    with pytest.raises(ValueError):
        SsmParameters(human_speed=1.0)


# --- the monitor and the governor on a bus -------------------------------------------------------


def _arm_pose(seq: int, *, x: float = 0.0, speed: float = 0.0, scale: float = 1.0, obeying: str = "full") -> bytes:
    return encode(
        SafetyPose(
            agent_id="r1",
            kind="manipulator",
            seq=seq,
            wall_time_s=time.time(),
            time_factor=2.0,
            capsules=[BodyCapsule(name="forearm", a_m=(x, 0.4, 0.2), b_m=(x, 0.2, 0.1), radius_m=0.04)],
            speed_m_s=speed,
            max_speed_m_s=1.32,
            stop_time_s=0.2,
            speed_scale=scale,
            obeying=obeying,
        )
    )


def _hand_pose(seq: int, y: float) -> bytes:
    return encode(
        SafetyPose(
            agent_id="h1",
            kind="human",
            seq=seq,
            wall_time_s=time.time(),
            time_factor=2.0,
            hands=[BodySphere(name="hand", center_m=(0.0, y, 0.1), radius_m=0.08)],
        )
    )


def _commands(bus: InMemoryBus) -> list[SafetyCommand]:
    heard: list[SafetyCommand] = []
    bus.subscribe(Keys.safety_command("r1"), lambda k, p: heard.append(decode(p)))
    return heard


def test_the_monitor_stops_an_arm_a_hand_comes_near_lifts_the_stop_when_it_leaves_and_measures():
    hub = InMemoryBus.Hub()
    agents, listener = InMemoryBus(hub), InMemoryBus(hub)
    heard = _commands(listener)
    monitor = SafetyMonitor(InMemoryBus(hub), P)
    monitor.start()
    seq = 0

    def step(hand_y: float, **arm) -> SafetyCommand:
        nonlocal seq
        seq += 1
        agents.publish(Keys.pose("r1"), _arm_pose(seq, **arm))
        agents.publish(Keys.pose("h1"), _hand_pose(seq, hand_y))
        hub.drain()
        monitor.evaluate()
        hub.drain()
        return heard[-1]

    for _ in range(3):
        far = step(-2.0, scale=0.0, obeying="stop")
    time.sleep(P.resume_dwell_s + 0.05)
    assert step(-2.0, scale=0.0, obeying="stop").mode == "reduced"  # the first step up, after the dwell
    near = step(-0.22, speed=0.3, scale=0.3, obeying="reduced")  # 0.3 m from the forearm's end
    assert near.mode == "stop" and near.separation_m == pytest.approx(0.3) and near.separation_m < near.protective_distance_m
    summary = read(SafetySummary, listener.query(Keys.SAFETY_SUMMARY)[0])
    assert summary.stops == 1 and summary.violations_s == 0.0 and summary.arms == ["r1"] and summary.people == ["h1"]
    # Moving on regardless, near the hand: that is a violation, and the judge says so.
    for _ in range(3):
        step(0.12, speed=0.8, scale=1.0, obeying="full")
        time.sleep(0.02)
    summary = monitor.summary()
    assert summary.violations_s > 0 and summary.min_separation_m < 0.2
    assert summary.monitor_p99_ms is not None and far.seq < heard[-1].seq
    monitor.close()


def test_an_arm_stops_by_itself_200_ms_after_the_last_command_and_obeys_the_strictest_monitor():
    hub = InMemoryBus.Hub()
    now = [0.0]
    governor = SafetyGovernor(InMemoryBus(hub), "r1", clock=lambda: now[0])
    governor.start()
    monitors = InMemoryBus(hub)
    assert governor.state()[1] == "silent" and governor.target() == 0.0  # nothing heard yet: stopped

    def command(mode: str, scale: float, seq: int, monitor: str = "m1") -> None:
        monitors.publish(
            Keys.safety_command("r1"),
            encode(SafetyCommand(arm_id="r1", mode=mode, speed_scale=scale, seq=seq, monitor=monitor, wall_time_s=time.time())),
        )
        hub.drain()

    command("full", 1.0, 1)
    assert governor.state() == (1.0, "full", 1)
    command("stop", 0.0, 0)  # older than what this monitor already said: ignored
    assert governor.target() == 1.0
    command("reduced", 0.2, 5, monitor="m2")
    assert governor.state() == (0.2, "reduced", 5)  # two monitors: the stricter one
    now[0] = 0.19
    assert governor.target() == 0.2
    now[0] = 0.21
    assert governor.state() == (0.0, "silent", None)
    assert SafetyGovernor(InMemoryBus(hub), "r1", enabled=False).state() == (1.0, "unmonitored", None)
    governor.close()


# --- the simulated arm ---------------------------------------------------------------------------


def test_the_simulated_arm_slows_stops_within_its_stopping_distance_and_resumes_where_it_was():
    from agents.world_source import sim_world
    from planner_service.domain.world import default_world
    from planner_service.execution.world_layout import world_layout
    from sim.arm import STOP_TIME_S, ArmController
    from sim.bodies import ArmBody
    from sim.scene import TableSim

    sim = TableSim(sim_world(world_layout(default_world())), "r1")
    target = [1.0]
    arm = ArmController(sim, "r1", governor=lambda: target[0])
    body = ArmBody(sim, "r1")
    track: list[tuple[float, tuple[float, float, float], float]] = []

    def on_step(t: float) -> None:
        track.append((t, body.tool_m(), arm.speed_scale))
        if 0.6 <= t < 0.61:
            target[0] = 0.0  # a protective stop, mid-transport
        elif 1.6 <= t < 1.61:
            target[0] = 1.0  # lifted

    result = arm.pick_and_place(sim.block_ids[0], (2, 1), on_step=on_step)
    assert result.ok, result.reason  # it finished the task it was on, from where it was
    speeds = [(t, math.dist(a, b) / (t - s)) for (s, a, _), (t, b, _) in zip(track, track[1:]) if t > s]
    at_stop = next(i for i, (t, _, _) in enumerate(track) if t >= 0.6)
    v0 = max(v for t, v in speeds if 0.55 <= t <= 0.61)
    travelled = sum(math.dist(track[i][1], track[i + 1][1]) for i in range(at_stop, len(track) - 1) if track[i][0] < 1.6)
    # Its grip point moves at 0.8 m/s at most; ramped to rest in STOP_TIME_S it covers half of that.
    assert v0 > 0.1 and travelled <= max(v0, arm.timing["max_speed_m_s"]) * STOP_TIME_S / 2 + 0.01, (v0, travelled)
    still = [v for t, v in speeds if 0.6 + STOP_TIME_S + 0.05 <= t < 1.6]
    assert still and max(still) < 0.01  # at rest while stopped
    assert any(scale == 1.0 for t, _, scale in track if t > 1.6 + STOP_TIME_S)
