"""Speed and separation checked on the recorded bodies: a second judge of the safety monitor.

The safety monitor (agents/safety/) judges itself as it runs. This reads the trace's poses instead
and checks, with reelay, the weakest thing every speed must satisfy: an arm that moves is never
closer to a person's hand than the floor of the protective distance (the intrusion distance and the
uncertainties, `Trace.pose_floor_m`: what even a stopped arm needs). A faster arm needs more, and
the monitor asks for it; this one cannot be fooled by a mistake in the monitor's formula or its
bookkeeping, since its geometry is its own (it imports nothing of agents/safety) and the rule has
no parameter but the floor.

Steps: one per arm pose, paired with each person's latest pose no older than PAIR_S (the monitor
pairs them the same way, by arrival). Per (arm, person) the formula is
`historically (not ({mv_A} and {sep_A_P < floor}))`, `mv_A` the arm moving (faster than
MOVING_M_S) and `sep_A_P` the least distance between the surfaces of its capsules and their hands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .trace import PoseSample, Trace

__all__ = ["MOVING_M_S", "PAIR_S", "PoseMonitor", "pose_monitors", "pose_steps", "surface_distance_m"]

MOVING_M_S = 0.01  # an arm slower than this is at rest (the monitor's moving_tolerance_m_s default)
PAIR_S = 0.25  # mission s: a person's pose older than this, at an arm's, is not paired with it

Vec3 = tuple[float, float, float]


def _point_segment_m(p: Vec3, a: Vec3, b: Vec3) -> float:
    ab = [b[i] - a[i] for i in range(3)]
    ap = [p[i] - a[i] for i in range(3)]
    length2 = sum(x * x for x in ab)
    u = 0.0 if length2 == 0 else max(0.0, min(1.0, sum(ap[i] * ab[i] for i in range(3)) / length2))
    return math.dist(p, [a[i] + u * ab[i] for i in range(3)])


def surface_distance_m(arm: PoseSample, person: PoseSample) -> float | None:
    """The least distance between an arm's capsules and a person's hands, surface to surface
    (0 when they touch or overlap); None when either has no body."""
    gaps = [max(0.0, _point_segment_m(c, a, b) - ra - rh) for (a, b, ra) in arm.capsules for (c, rh) in person.hands]
    return min(gaps) if gaps else None


@dataclass(frozen=True)
class PoseMonitor:
    arm: str
    person: str
    formula: str


def _name(agent: str, agents: list[str]) -> str:
    return f"B{agents.index(agent)}"


def pose_monitors(trace: Trace) -> list[PoseMonitor]:
    """One formula per (arm, person) the trace has poses of; none without a floor."""
    if trace.pose_floor_m is None:
        return []
    agents = sorted({p.agent_id for p in trace.poses})
    arms = [a for a in agents if any(p.agent_id == a and p.kind == "manipulator" for p in trace.poses)]
    people = [a for a in agents if any(p.agent_id == a and p.kind == "human" for p in trace.poses)]
    out = []
    for arm in arms:
        for person in people:
            mv, sep = f"mv_{_name(arm, agents)}", f"sep_{_name(arm, agents)}_{_name(person, agents)}"
            out.append(PoseMonitor(arm, person, f"historically (not ({{{mv}}} and {{{sep} < {trace.pose_floor_m:.6f}}}))"))
    return out


def pose_steps(trace: Trace) -> list[tuple[dict, float, str]]:
    """(valuation, mission s, what happened in words) per arm pose, in the order of the trace's clock."""
    agents = sorted({p.agent_id for p in trace.poses})
    arms = [a for a in agents if any(p.agent_id == a and p.kind == "manipulator" for p in trace.poses)]
    people = [a for a in agents if any(p.agent_id == a and p.kind == "human" for p in trace.poses)]
    far = 1e6  # no pairing: as good as far away (a stale person is the monitor's to stop for, not judged here)
    quiet: dict = {f"mv_{_name(a, agents)}": False for a in arms}
    quiet |= {f"sep_{_name(a, agents)}_{_name(p, agents)}": far for a in arms for p in people}
    latest: dict[str, PoseSample] = {}
    out = []
    for sample in sorted(trace.poses, key=lambda p: p.t_s):
        if sample.kind == "human":
            latest[sample.agent_id] = sample
            continue
        v = dict(quiet)
        v["time"] = len(out)
        v[f"mv_{_name(sample.agent_id, agents)}"] = sample.speed_m_s > MOVING_M_S
        words = [f"{sample.agent_id} at {sample.speed_m_s:.3f} m/s"]
        for person, pose in latest.items():
            if sample.t_s - pose.t_s > PAIR_S:
                continue
            d = surface_distance_m(sample, pose)
            if d is not None:
                v[f"sep_{_name(sample.agent_id, agents)}_{_name(person, agents)}"] = d
                words.append(f"{person}'s hand {d:.3f} m away")
        out.append((v, sample.t_s, f"{', '.join(words)} (t {sample.t_s:.3f} s)"))
    return out
