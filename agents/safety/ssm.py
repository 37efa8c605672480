"""Speed and separation monitoring (ISO/TS 15066:2016, 5.5.4), as pure functions: the protective
separation distance, the separation between a person's hands and an arm's links, the mode an arm
may run in, and the judge of whether it ran faster than the separation allowed. No bus, no clock:
the monitor (monitor.py) feeds it poses and times. docs/safety.md explains every term.

The protective separation distance at the moment t0 a stop would be decided:

    S_p = S_h + S_r + S_s + C + Z_d + Z_r
    S_h = v_h (T_r + T_s)      the person's approach while the arm reacts and then stops
    S_r = v_r T_r              the arm's travel while it reacts, at its speed at t0
    S_s = v_r T_s / 2          its travel while it stops (the simulated arm ramps its speed to rest
                               linearly in T_s, so it covers half what it would at constant speed)
    C                          intrusion distance (ISO 13855): how far a body part reaches past the
                               part that is tracked
    Z_d, Z_r                   the position uncertainty of the person (the sensing) and of the arm

v_h, the person's approach speed, is ISO 13855's: S is computed with 2.0 m/s; when that gives more
than 0.5 m, it is computed again with 1.6 m/s, and is not less than 0.5 m.

T_r counts everything between a hand moving and the arm beginning to slow: the time until the next
pose shows it (a pose period), the pose's way to the monitor, the monitor's decision, the
command's way to the arm and the arm's control tick. All but the last are wall-clock; a simulation
that runs `time_factor` times faster than the wall clock lives through that many more of its own
seconds in them, so they are scaled by it: at speed 2 the reaction takes twice as long in the
simulation's time, and the distances grow.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "ArmState",
    "Decision",
    "Modes",
    "Protective",
    "Separation",
    "SsmParameters",
    "decide",
    "judge_reaction_s",
    "protective_distance",
    "reaction_time_s",
    "required_now",
    "scale_allowed",
    "segment_distance_m",
    "separation",
]

Vec3 = Sequence[float]


class SsmParameters(BaseModel):
    """Every number the monitor decides with; docs/safety.md gives the why of each value."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    # ISO 13855: the approach speed of a person's hand and body.
    human_speed_near_m_s: float = Field(2.0, gt=0, description="v_h while S is within human_speed_switch_m")
    human_speed_far_m_s: float = Field(1.6, gt=0, description="v_h beyond it")
    human_speed_switch_m: float = Field(0.5, gt=0, description="ISO 13855's 500 mm")
    # C, Z_d, Z_r.
    intrusion_distance_m: float = Field(
        0.048, ge=0, description=("C: ISO 13855's 8 (d - 14) mm for a detection capability d of 20 mm: a finger past the tracked hand")
    )
    person_uncertainty_m: float = Field(0.02, ge=0, description="Z_d: error of a person's tracked hand")
    arm_uncertainty_m: float = Field(0.01, ge=0, description="Z_r: the arm's tracking error and capsule fit")
    # T_r, in its parts: wall-clock ones, then the arm's own tick.
    pose_period_s: float = Field(0.010, gt=0, description="wall s between two poses of an agent (100 Hz)")
    transport_s: float = Field(
        0.002,
        ge=0,
        description=(
            "wall s for one message through the router, each way (STACK-NOTES: p99 0.55 ms for a round trip; the monitor reports the poses' age)"
        ),
    )
    monitor_budget_s: float = Field(
        0.010, ge=0, description=("wall s the monitor may take, a pose in to the commands out (it reports its p99 and every overrun)")
    )
    arm_tick_s: float = Field(0.010, ge=0, description="the arm's control period, its own s: when it next reads the command")
    # The modes.
    reduced_speed_scale: float = Field(
        0.3,
        gt=0,
        lt=1,
        description=(
            "the most of its full speed an arm runs at reduced speed: 0.24 m/s at the grip point of a 0.8 m/s arm, under ISO 10218's 250 mm/s"
        ),
    )
    min_speed_scale: float = Field(0.05, gt=0, description="a share of full speed below which the arm is stopped")
    scale_step: float = Field(0.05, gt=0, description="reduced shares are commanded in steps of this")
    resume_speed_scale: float = Field(0.05, gt=0, description="a stop is lifted when at least this share fits")
    warning_margin_m: float = Field(
        0.15, ge=0, description=("reduce once a hand is within this of the full-speed distance: the arm slows before it must stop")
    )
    creep_margin_m: float = Field(0.02, ge=0, description="at reduced speed, the share commanded leaves this much of the separation to spare")
    resume_hysteresis_m: float = Field(0.03, ge=0, description="a mode is lifted only this far beyond where it was set")
    resume_dwell_s: float = Field(0.3, ge=0, description="wall s the way must stay clear before a mode is lifted")
    # The judge, and the poses.
    moving_tolerance_m_s: float = Field(0.01, ge=0, description="an arm slower than this is at rest")
    pose_timeout_s: float = Field(0.2, gt=0, description="wall s after which a body's last pose says nothing")


@dataclass(frozen=True)
class Protective:
    """S_p and its parts, metres; v_h the approach speed it was computed with."""

    s_h: float
    s_r: float
    s_s: float
    c: float
    z_d: float
    z_r: float
    human_speed_m_s: float

    @property
    def total_m(self) -> float:
        return self.s_h + self.s_r + self.s_s + self.c + self.z_d + self.z_r


def protective_distance(p: SsmParameters, arm_speed_m_s: float, reaction_s: float, stop_s: float) -> Protective:
    """S_p for an arm moving at `arm_speed_m_s` that needs `reaction_s` to begin slowing and then
    `stop_s` to come to rest (linearly), with ISO 13855's choice of v_h."""
    v_r, t_r, t_s = max(0.0, arm_speed_m_s), max(0.0, reaction_s), max(0.0, stop_s)

    def with_speed(v_h: float) -> Protective:
        return Protective(
            s_h=v_h * (t_r + t_s),
            s_r=v_r * t_r,
            s_s=v_r * t_s / 2,
            c=p.intrusion_distance_m,
            z_d=p.person_uncertainty_m,
            z_r=p.arm_uncertainty_m,
            human_speed_m_s=v_h,
        )

    near = with_speed(p.human_speed_near_m_s)
    if near.total_m <= p.human_speed_switch_m:
        return near
    far = with_speed(p.human_speed_far_m_s)
    if far.total_m >= p.human_speed_switch_m:
        return far
    # 1.6 m/s would give less than 500 mm: ISO 13855 keeps 500 mm (the person's share takes the rest).
    return Protective(
        s_h=far.s_h + p.human_speed_switch_m - far.total_m,
        s_r=far.s_r,
        s_s=far.s_s,
        c=far.c,
        z_d=far.z_d,
        z_r=far.z_r,
        human_speed_m_s=p.human_speed_far_m_s,
    )


def reaction_time_s(p: SsmParameters, time_factor: float) -> float:
    """T_r in the agents' own seconds: the wall-clock parts times `time_factor`, plus the arm's tick.
    Infinite for an agent that runs flat out (time factor 0): nothing bounds it then."""
    if time_factor <= 0:
        return math.inf
    return (p.pose_period_s + 2 * p.transport_s + p.monitor_budget_s) * time_factor + p.arm_tick_s


def judge_reaction_s(p: SsmParameters, time_factor: float) -> float:
    """T_r as the judge counts it at a pose: that pose is already seen, so no pose period is left
    to wait; everything else is."""
    return reaction_time_s(p, time_factor) - p.pose_period_s * time_factor


# --- geometry ------------------------------------------------------------------------------------


def segment_distance_m(point: Vec3, a: Vec3, b: Vec3) -> float:
    """The distance from `point` to the segment a-b."""
    ab = [b[i] - a[i] for i in range(3)]
    ap = [point[i] - a[i] for i in range(3)]
    length2 = sum(x * x for x in ab)
    u = 0.0 if length2 <= 1e-18 else min(1.0, max(0.0, sum(ab[i] * ap[i] for i in range(3)) / length2))
    return math.dist(point, [a[i] + u * ab[i] for i in range(3)])


@dataclass(frozen=True)
class Separation:
    """The least gap between the surfaces of a hand's ball and an arm's capsules (0 when they touch)."""

    distance_m: float
    hand: str
    capsule: str


def separation(hands: Iterable[tuple[str, Vec3, float]], capsules: Iterable[tuple[str, Vec3, Vec3, float]]) -> Separation | None:
    """Over every (hand: name, centre, radius) and (capsule: name, a, b, radius); None if either is empty."""
    capsules = list(capsules)
    best: Separation | None = None
    for hand, centre, hand_radius in hands:
        for name, a, b, radius in capsules:
            gap = max(0.0, segment_distance_m(centre, a, b) - radius - hand_radius)
            if best is None or gap < best.distance_m:
                best = Separation(gap, hand, name)
    return best


# --- the modes -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class ArmState:
    """What an arm says of itself in its pose: its measured speed, its governor's scale now, its
    speed at full scale, its stopping time from full speed, and whether it is already stopping."""

    speed_m_s: float
    speed_scale: float
    max_speed_m_s: float
    stop_time_s: float
    stopping: bool = False

    @property
    def bound_speed_m_s(self) -> float:
        """The most it can be moving at now: its scale's share of full speed, or what was measured."""
        return max(self.speed_m_s, self.speed_scale * self.max_speed_m_s)

    @property
    def deceleration_m_s2(self) -> float:
        return self.max_speed_m_s / self.stop_time_s if self.stop_time_s > 0 else math.inf


class Modes:
    """The order of the modes: a lower one is more restrictive."""

    ORDER = ("stop", "reduced", "full")

    @staticmethod
    def rank(mode: str) -> int:
        return Modes.ORDER.index(mode)


def _stop_time_s(arm: ArmState, speed_m_s: float) -> float:
    """Time to rest from `speed_m_s` at the arm's deceleration (its full speed over its stopping time)."""
    a = arm.deceleration_m_s2
    return speed_m_s / a if speed_m_s > 0 and math.isfinite(a) else 0.0


def scale_allowed(p: SsmParameters, arm: ArmState, separation_m: float, reaction_s: float, margin_m: float) -> float:
    """The largest share s of full speed whose protective distance, plus `margin_m`, fits in the
    separation: S_p(s v_full, T_r, s T_s) + margin <= separation; 0 when not even a stopped arm's does.
    S_p grows with s (ISO 13855's switch of v_h included), so a bisection finds it."""

    def needs(share: float) -> float:
        return protective_distance(p, share * arm.max_speed_m_s, reaction_s, share * arm.stop_time_s).total_m + margin_m

    if needs(0.0) > separation_m:
        return 0.0
    if needs(1.0) <= separation_m:
        return 1.0
    low, high = 0.0, 1.0
    for _ in range(30):
        mid = (low + high) / 2
        low, high = (mid, high) if needs(mid) <= separation_m else (low, mid)
    return low


@dataclass(frozen=True)
class Decision:
    """What to command one arm now, and the distances it was decided with."""

    mode: str
    speed_scale: float
    stop_m: float  # S_p for what the arm may be doing now: at or below it, a protective stop
    full_m: float  # S_p at full speed plus the warning margin: beyond it, full speed
    may_rise: bool  # the way is clear enough for the next mode up (once it stays so for the dwell)


def decide(p: SsmParameters, arm: ArmState, separation_m: float | None, reaction_s: float, current: str, clear_for_s: float) -> Decision:
    """The mode and speed share to command.

    - A protective stop at or below `stop_m`: S_p for the most the arm can be moving at now (its
      bound speed, stopping from there at its deceleration); no reaction left once it is stopping.
    - Full speed beyond `full_m`: S_p at full speed plus the warning margin, so that a person walking
      in finds the arm already slowed rather than at full speed at the protective distance.
    - In between, reduced speed: the largest share whose S_p, plus the creep margin, fits in the
      separation (scale_allowed), at most the reduced share, in steps of `scale_step_m`; a share under
      `min_speed_scale` is a stop (the arm would barely move).

    Going down is at once. Going up is one mode at a time, only beyond the hysteresis (a stop is
    lifted when a share of `resume_speed_scale` fits with the hysteresis added to the margin; reduced
    speed when the separation passes `full_m` plus the hysteresis), and once the way has stayed clear
    for `resume_dwell_s` (`clear_for_s`, kept by the caller from `may_rise`). No hand at all
    (separation None) is a clear way."""
    bound = arm.bound_speed_m_s
    stop_m = protective_distance(p, bound, 0.0 if arm.stopping else reaction_s, _stop_time_s(arm, bound)).total_m
    full_m = protective_distance(p, arm.max_speed_m_s, reaction_s, arm.stop_time_s).total_m + p.warning_margin_m

    def reduced_share(margin_m: float) -> float:
        if separation_m is None:
            return p.reduced_speed_scale
        share = min(p.reduced_speed_scale, scale_allowed(p, arm, separation_m, reaction_s, margin_m))
        return math.floor(share / p.scale_step + 1e-9) * p.scale_step

    if separation_m is None or separation_m > full_m:
        wanted, share = "full", 1.0
    elif separation_m <= stop_m:
        wanted, share = "stop", 0.0
    else:
        share = reduced_share(p.creep_margin_m)
        wanted = "reduced" if share >= p.min_speed_scale else "stop"
        share = share if wanted == "reduced" else 0.0
    if current == "stop":
        may_rise = separation_m is None or (separation_m > stop_m and reduced_share(p.creep_margin_m + p.resume_hysteresis_m) >= p.resume_speed_scale)
    elif current == "reduced":
        may_rise = separation_m is None or separation_m > full_m + p.resume_hysteresis_m
    else:
        may_rise = False
    if Modes.rank(wanted) > Modes.rank(current):
        if not (may_rise and clear_for_s >= p.resume_dwell_s):
            wanted = current
        elif current == "stop":
            wanted = "reduced"  # one step at a time
        if wanted == "reduced":
            share = max(p.min_speed_scale, reduced_share(p.creep_margin_m))
        elif wanted == "stop":
            share = 0.0
    return Decision(mode=wanted, speed_scale=round(share, 4), stop_m=stop_m, full_m=full_m, may_rise=may_rise)


# --- the judge -----------------------------------------------------------------------------------


def required_now(p: SsmParameters, arm: ArmState, reaction_left_s: float) -> Protective:
    """The separation the arm needs at this moment, for the speed it was measured at: the person's
    approach over what is left of the reaction and over its stop from that speed, and its own travel.
    `reaction_left_s` is 0 once the arm is stopping; a stopped arm needs only C + Z_d + Z_r and the
    person's share of any reaction left."""
    v = arm.speed_m_s if arm.speed_m_s > p.moving_tolerance_m_s else 0.0
    return protective_distance(p, v, reaction_left_s, _stop_time_s(arm, v))
