"""Speed and separation checked on the recorded bodies: a second judge of the safety monitor.

The safety monitor (agents/safety/) judges itself as it runs. This reads the trace's poses instead
and checks, with reelay, what every arm must satisfy at the speed it was measured at: a moving arm
is never closer to a person's hand than what its stop from that speed needs (`needed_m`): the
floor of the protective distance (the intrusion distance and the uncertainties, `Trace.pose_floor_m`:
what even a stopped arm needs), plus the arm's own travel while it ramps to rest and the person's
approach meanwhile (ISO/TS 15066's S_s and the stopping part of S_h, the approach speed chosen as
ISO 13855 does, `Trace.pose_approach`). So a stopped arm needs the floor and a fast one much more,
as the demo's `protective_distance_m` has it. What it leaves out is the reaction (S_r and the rest
of S_h): how much of it was left at a pose depends on when the monitor commanded the stop, which
only the monitor knows; this is the distance the arm needs even if its stop began at that very pose,
so the monitor's own judge asks at least this much everywhere. It cannot be fooled by a mistake in
the monitor's formula or its bookkeeping: its geometry and its formula are its own (it imports
nothing of agents/safety), from the parameters the trace carries. A trace without `pose_approach`
(recorded before it) is judged against the floor alone.

Steps: one per arm pose, the person's hands where they were at that moment: between their poses
just before and just after it (no further apart than PAIR_S), linearly; the latest one no older
than PAIR_S when there is none after. Per (arm, person) the formula is
`historically (not ({mv_A} and {room_A_P < 0}))`, `mv_A` the arm moving (faster than MOVING_M_S)
and `room_A_P` the least distance between the surfaces of its capsules and their hands less what
the arm needs at its speed.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from .trace import PoseSample, Trace

__all__ = ["MOVING_M_S", "PAIR_S", "PoseMonitor", "needed_m", "pose_monitors", "pose_steps", "surface_distance_m"]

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


def needed_m(trace: Trace, arm: PoseSample) -> float:
    """The separation `arm` needs at the speed it was measured at, if its stop began then: the floor,
    its travel while it ramps to rest (half its speed over its stopping time from that speed, at the
    deceleration its full speed and stopping time give), and the person's approach over that time."""
    floor = trace.pose_floor_m or 0.0
    v, approach = arm.speed_m_s, trace.pose_approach
    if approach is None or v <= MOVING_M_S or not arm.max_speed_m_s or arm.stop_time_s is None:
        return floor
    stop_s = v * arm.stop_time_s / arm.max_speed_m_s

    def with_approach(v_h: float) -> float:
        return v_h * stop_s + v * stop_s / 2 + floor

    near = with_approach(approach.near_m_s)
    if near <= approach.switch_m:
        return near
    return max(with_approach(approach.far_m_s), approach.switch_m)  # ISO 13855: 1.6 m/s, never under 500 mm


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
            mv, room = f"mv_{_name(arm, agents)}", f"room_{_name(arm, agents)}_{_name(person, agents)}"
            out.append(PoseMonitor(arm, person, f"historically (not ({{{mv}}} and {{{room} < 0}}))"))
    return out


def _hands_at(samples: list[PoseSample], times: list[float], t_s: float) -> PoseSample | None:
    """A person's hands at `t_s`: between their poses either side of it, linearly, when those are
    no further apart than PAIR_S and have the same hands; else their latest pose no older than PAIR_S."""
    k = bisect.bisect_right(times, t_s)
    before = samples[k - 1] if k > 0 else None
    if before is None or t_s - before.t_s > PAIR_S:
        return None
    after = samples[k] if k < len(samples) else None
    if after is None or after.t_s - before.t_s > PAIR_S or len(after.hands) != len(before.hands) or after.t_s <= before.t_s:
        return before
    u = (t_s - before.t_s) / (after.t_s - before.t_s)
    hands = [(tuple(c0[i] + u * (c1[i] - c0[i]) for i in range(3)), max(r0, r1))
             for (c0, r0), (c1, r1) in zip(before.hands, after.hands, strict=True)]
    return before.model_copy(update={"t_s": t_s, "hands": hands})


def pose_steps(trace: Trace) -> list[tuple[dict, float, str]]:
    """(valuation, mission s, what happened in words) per arm pose, in the order of the trace's clock."""
    agents = sorted({p.agent_id for p in trace.poses})
    arms = [a for a in agents if any(p.agent_id == a and p.kind == "manipulator" for p in trace.poses)]
    people = [a for a in agents if any(p.agent_id == a and p.kind == "human" for p in trace.poses)]
    far = 1e6  # no pairing: as good as far away (a stale person is the monitor's to stop for, not judged here)
    quiet: dict = {f"mv_{_name(a, agents)}": False for a in arms}
    quiet |= {f"room_{_name(a, agents)}_{_name(p, agents)}": far for a in arms for p in people}
    ordered = sorted(trace.poses, key=lambda p: p.t_s)
    bodies = {person: [p for p in ordered if p.agent_id == person and p.kind == "human"] for person in people}
    times = {person: [p.t_s for p in samples] for person, samples in bodies.items()}
    out = []
    for sample in ordered:
        if sample.kind == "human":
            continue
        v = dict(quiet)
        v["time"] = len(out)
        v[f"mv_{_name(sample.agent_id, agents)}"] = sample.speed_m_s > MOVING_M_S
        need = needed_m(trace, sample)
        words = [f"{sample.agent_id} at {sample.speed_m_s:.3f} m/s, needing {need:.3f} m"]
        for person in people:
            pose = _hands_at(bodies[person], times[person], sample.t_s)
            d = None if pose is None else surface_distance_m(sample, pose)
            if d is not None:
                v[f"room_{_name(sample.agent_id, agents)}_{_name(person, agents)}"] = d - need
                words.append(f"{person}'s hand {d:.3f} m away")
        out.append((v, sample.t_s, f"{', '.join(words)} (t {sample.t_s:.3f} s)"))
    return out
