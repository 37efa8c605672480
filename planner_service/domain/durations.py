"""How long one pick-and-place takes each agent, and what it costs a person, from the therbligs:
transport empty (home -> block), grasp, transport loaded (block -> cell), release, and the return
home (another transport empty) that makes every task start and end at the same pose.

Robots: a kinematic estimate, trapezoidal velocity profiles for the horizontal moves plus the
vertical approach and retreat at each end. People: each therblig is normally distributed and the
plan books the chance-constrained duration mean + sigma * Phi^-1(p_min) of the whole task
(Lippi et al.), so a person finishes within it with probability p_min. A person with a learned model
(duration_model.py, set on the agent from a store) that has seen them books mean * exp of the p_min
quantile of its posterior predictive instead; mean and sigma stay the world model's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

from .world import Agent, ArmKinematics, Point

__all__ = ["TaskEstimate", "estimate_task", "trapezoid_time_s"]


@dataclass(frozen=True)
class TaskEstimate:
    duration_s: float
    mean_s: float
    sigma_s: float
    effort: float
    therbligs: tuple[tuple[str, float, float], ...]  # (name, mean seconds, sigma seconds)


def trapezoid_time_s(distance_m: float, max_speed_m_s: float, accel_m_s2: float) -> float:
    """Rest-to-rest move time with bounded speed and acceleration."""
    if distance_m <= 0:
        return 0.0
    ramp = max_speed_m_s**2 / accel_m_s2  # distance spent accelerating plus decelerating
    if distance_m >= ramp:
        return distance_m / max_speed_m_s + max_speed_m_s / accel_m_s2
    return 2 * math.sqrt(distance_m / accel_m_s2)


def _arm(k: ArmKinematics, home: Point, block: Point, cell: Point) -> TaskEstimate:
    vertical = 2 * trapezoid_time_s(k.approach_height_m, k.vertical_speed_m_s, k.accel_m_s2)
    loaded = k.max_speed_m_s * k.loaded_speed_factor
    steps = (
        ("transport_empty", trapezoid_time_s(math.dist(home, block), k.max_speed_m_s, k.accel_m_s2) + vertical / 2),
        ("grasp", k.grasp_s + vertical / 2),
        ("transport_loaded", trapezoid_time_s(math.dist(block, cell), loaded, k.accel_m_s2) + vertical / 2),
        ("release", k.release_s + vertical / 2),
        ("return", trapezoid_time_s(math.dist(cell, home), k.max_speed_m_s, k.accel_m_s2)),
    )
    total = sum(t for _, t in steps)
    return TaskEstimate(total, total, 0.0, 0.0, tuple((name, t, 0.0) for name, t in steps))


def _human(agent: Agent, block: Point, cell: Point) -> TaskEstimate:
    timing, effort_model = agent.timing, agent.effort
    assert timing is not None and effort_model is not None

    def transport(d: float) -> tuple[float, float]:
        mean = timing.transport_base.mean_s + d / timing.hand_speed_m_s
        sigma = math.hypot(timing.transport_base.sigma_s, timing.transport_sigma_fraction * d / timing.hand_speed_m_s)
        return mean, sigma

    home = agent.home_m
    parts = (
        ("transport_empty", *transport(math.dist(home, block))),
        ("grasp", timing.grasp.mean_s, timing.grasp.sigma_s),
        ("transport_loaded", *transport(math.dist(block, cell))),
        ("release", timing.release.mean_s, timing.release.sigma_s),
        ("return", *transport(math.dist(cell, home))),
    )
    mean = sum(m for _, m, _ in parts)
    sigma = math.sqrt(sum(s * s for _, _, s in parts))
    learned = agent.duration_model
    if learned is not None and learned.learned:
        booked = learned.booked_s(mean, timing.p_min)
    else:
        booked = max(mean + sigma * NormalDist().inv_cdf(timing.p_min), mean)
    travel = math.dist(home, block) + math.dist(block, cell)
    overreach = sum(max(0.0, math.dist(agent.base_m, p) - effort_model.comfortable_reach_m) for p in (block, cell))
    effort = effort_model.per_task + effort_model.per_m * travel + effort_model.overreach_per_m * overreach
    return TaskEstimate(booked, mean, sigma, effort, parts)


def estimate_task(agent: Agent, block: Point, cell: Point) -> TaskEstimate:
    if agent.kind == "manipulator":
        assert agent.kinematics is not None
        return _arm(agent.kinematics, agent.home_m, block, cell)
    return _human(agent, block, cell)
