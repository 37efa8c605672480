"""The arm controller: Cartesian paths, damped-least-squares IK and a friction grasp.

One pick-and-place is the planner's five therbligs, each starting and ending at rest:

    transport_empty   home -> above the block (straight line, trapezoid 0.8 m/s, 2 m/s^2),
                      then down 0.08 m (0.25 m/s)
    grasp             close the fingers on the block (setpoints ramped, 0.3 s, then 0.2 s hold);
                      up 0.08 m; check the block came along
    transport_loaded  straight line to above the cell (0.6 m/s, the planner's loaded-speed factor
                      0.75); down to 2 mm above the table
    release           open the fingers (0.2 s ramp, 0.1 s hold); up 0.08 m
    return            straight line home

(The vertical moves are booked where the planner books them: the lift with the grasp, the retreat
with the release.)

Each segment is sampled every 10 ms, solved by IK warm-started from the previous sample, and
tracked by the joints' position servos (MuJoCo `position` actuators, critically damped). The servo
setpoint carries a velocity feed-forward, ctrl = q_ref + (kv / kp) * qdot_ref, so that the servo's
damping term acts on the velocity error rather than on the velocity itself: a single position
actuator then behaves as a PD controller kp (q_ref - q) + kv (qdot_ref - qdot).

Speed and separation monitoring (docs/safety.md): the arm runs its paths at a share of their speed,
`speed_scale`, which follows the target its `governor` returns each control tick (the safety
monitor's command, or 0 when it has fallen silent) at a bounded rate: from full speed to rest in
`stop_time_s`, linearly, and back up as fast. A path is followed by its own parameter, so a slowed
or stopped arm stays on it and resumes where it was; with the scale at 1 the arm moves exactly as
it would without a governor.

The grasp is pure friction by default: the pads (friction 1.5, condim 4) are driven 5 mm past
contact, a squeeze of about 3 N per finger. `grasp_assist=True` additionally welds the block to
the hand while (and only while) both pads touch it; see docs/sim.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import mujoco
import numpy as np

from .errors import AgentKindError, SimWorldError, UnknownObjectError
from .kinematics import ArmIK, down_quat, min_jerk, trapezoid, trapezoid_duration_s, wrap_angle, yaw_of_quat
from .results import Failure, PlaceResult, place_result
from .scene import TableSim
from .target import Target
from .world import AgentSpec

__all__ = ["ARM_TIMING", "ArmController", "PlaceResult"]

# Motion limits, matching the planner's arm kinematics (planner_service.domain.world.ArmKinematics).
ARM_TIMING = {
    "max_speed_m_s": 0.8,
    "accel_m_s2": 2.0,
    "loaded_speed_factor": 0.75,
    "approach_height_m": 0.08,
    "vertical_speed_m_s": 0.25,
    "grasp_s": 0.5,
    "release_s": 0.3,
}
HOME_Z_M = 0.30            # the grip point's height at home
CONTROL_DT_S = 0.01        # IK samples and on_step callbacks
OPEN_HALF_GAP_M = 0.027    # pad inner face to the grip axis, fingers open
FINGER_MAX_M = 0.025       # finger travel
SQUEEZE_M = 0.005          # finger setpoint past contact (times kp 600 N/m: 3 N per finger)
TIP_BELOW_GRIP_M = 0.015   # finger tips below the grip site
TIP_CLEARANCE_M = 0.005    # never drive the tips closer than this to the table
PLACE_DROP_M = 0.002       # release with the block's bottom this far above the table
GRIP_ABOVE_CENTRE_M = 0.002  # the pads close this far above the block's centre
POSITION_TOLERANCE_M = 0.015
UPRIGHT_TOLERANCE_DEG = 15.0
SETTLE_MAX_S = 0.4
DROP_LIFT_M = 0.015         # an injected failed grasp lets go this high above where the block lay
STOP_TIME_S = 0.2           # from full speed to rest (the speed scale's ramp), sim seconds


def _timing(agent_id: str, timing: Mapping[str, float] | None) -> dict[str, float]:
    """ARM_TIMING with an arm's own limits over it (a slower arm, say); unknown keys are refused."""
    timing = dict(timing or {})
    unknown = sorted(set(timing) - set(ARM_TIMING))
    if unknown:
        raise SimWorldError(f"unknown arm timing for {agent_id}: {', '.join(unknown)}; known: {', '.join(ARM_TIMING)}")
    merged = {**ARM_TIMING, **{k: float(v) for k, v in timing.items()}}
    if min(merged["max_speed_m_s"], merged["accel_m_s2"], merged["vertical_speed_m_s"], merged["loaded_speed_factor"]) <= 0:
        raise SimWorldError(f"the arm timing of {agent_id} needs positive speeds and acceleration")
    return merged



class ArmController:
    """Drives the arm of a TableSim whose agent is a manipulator. `timing` overrides ARM_TIMING
    for this arm (the motion limits of a slower arm, say)."""

    def __init__(self, sim: TableSim, agent_id: str, *, grasp_assist: bool = False,
                 timing: Mapping[str, float] | None = None, governor: Callable[[], float] | None = None,
                 stop_time_s: float = STOP_TIME_S):
        agent = sim.world.agent(agent_id)
        if agent.kind != "manipulator":
            raise AgentKindError(f"{agent_id} is a {agent.kind}, not an arm")
        model = sim.model
        prefix = f"{agent_id}/"
        try:
            model.body(prefix + "hand")
        except KeyError:
            raise UnknownObjectError(f"the scene has no arm {agent_id!r} (built for {sim.agent_id!r})") from None
        self.sim, self.agent, self.grasp_assist = sim, agent, grasp_assist
        self.timing = _timing(agent_id, timing)
        if stop_time_s <= 0:
            raise SimWorldError(f"the stopping time of {agent_id} must be positive")
        # The speed governor: the share of its speed the arm may run at, read every control tick.
        self.governor, self.stop_time_s = governor, stop_time_s
        self.speed_scale = 1.0  # the share it runs at now, ramping towards the governor's
        self.tracking = False   # on a path (between two rests)
        self.kin = ArmIK(model, prefix)
        names = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_pitch", "wrist_roll")
        self._act = np.array([model.actuator(prefix + n).id for n in names])
        self._fingers = np.array([model.actuator(prefix + n).id for n in ("left_finger", "right_finger")])
        self._finger_qadr = np.array([model.jnt_qposadr[model.joint(prefix + n).id]
                                      for n in ("left_finger", "right_finger")])
        self._ff = -model.actuator_biasprm[self._act, 2] / model.actuator_gainprm[self._act, 0]  # kv / kp
        self._pads = {model.geom(prefix + "left_pad").id, model.geom(prefix + "right_pad").id}
        self._hand = model.body(prefix + "hand").id
        self._site = self.kin.site_id
        self._base = np.array([*agent.base_m])
        self._q_ref = sim.data.qpos[self.kin.qpos_adr].copy()
        self._finger_ref = 0.0
        self._home_pos = np.array([agent.home_m[0], agent.home_m[1], HOME_Z_M])
        self._home_yaw = self._natural_yaw(self._home_pos)
        ik = self.kin.solve(self._home_pos, down_quat(self._home_yaw), self._q_ref, max_iterations=200)
        if not ik.ok:
            raise SimWorldError(f"the home pose of {agent_id} at {agent.home_m} is out of the arm's reach")
        self._q_home = ik.q
        if sim.time_s == 0.0:  # a fresh scene: start exactly at home
            self._teleport(self._q_home)
        elif np.linalg.norm(self._ee() - self._home_pos) > 0.002:
            self.home()

    # -- state -------------------------------------------------------------------------------------
    @property
    def ee_position_m(self) -> tuple[float, float, float]:
        """The grip point (between the finger pads), world frame."""
        p = self.sim.data.site_xpos[self._site]
        return (float(p[0]), float(p[1]), float(p[2]))

    def _ee(self) -> np.ndarray:
        return self.sim.data.site_xpos[self._site].copy()

    @property
    def holding(self) -> str | None:
        """The block both pads touch, if any."""
        for block_id in self.sim.block_ids:
            if self._pads_touching(block_id) == 2:
                return block_id
        return None

    def _teleport(self, q) -> None:
        d = self.sim.data
        d.qpos[self.kin.qpos_adr] = q
        d.qvel[self.kin.dof_adr] = 0.0
        d.qpos[self._finger_qadr] = 0.0
        d.ctrl[self._act] = q
        d.ctrl[self._fingers] = 0.0
        self._q_ref = np.array(q, dtype=float)
        self._finger_ref = 0.0
        mujoco.mj_forward(self.sim.model, d)

    def _natural_yaw(self, pos) -> float:
        """The jaw axis's yaw with the wrist roll at zero: along the arm's radial direction."""
        dx, dy = pos[0] - self._base[0], pos[1] - self._base[1]
        if math.hypot(dx, dy) < 1e-6:
            return math.atan2(self.sim.world.origin_m[1] - self._base[1], self.sim.world.origin_m[0] - self._base[0])
        return math.atan2(dy, dx)

    def _aligned_yaw(self, pos, face_yaw: float) -> float:
        """The yaw congruent to face_yaw modulo 90 degrees that is nearest the natural yaw at pos."""
        natural = self._natural_yaw(pos)
        k = round((natural - face_yaw) / (math.pi / 2))
        return face_yaw + k * math.pi / 2

    def _pads_touching(self, block_id: str) -> int:
        d = self.sim.data
        body = self.sim.block_body_id(block_id)
        geom_body = self.sim.model.geom_bodyid
        touching = set()
        for i in range(d.ncon):
            c = d.contact[i]
            for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if a in self._pads and geom_body[b] == body:
                    touching.add(a)
        return len(touching)

    # -- motion ------------------------------------------------------------------------------------
    def _line(self, p0, p1, yaw0: float, yaw1: float, vmax: float, amax: float):
        """Samples (position, yaw) every CONTROL_DT_S along a straight rest-to-rest move.

        The yaw is interpolated as an offset from the natural yaw (the arm's radial direction), so
        the wrist roll moves linearly from its start to its end value and never winds up, however
        far the pan joint turns."""
        p0, p1 = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
        distance = float(np.linalg.norm(p1 - p0))
        off0 = wrap_angle(yaw0 - self._natural_yaw(p0))
        off1 = off0 + wrap_angle(yaw1 - self._natural_yaw(p1) - off0)
        # Turns are bounded too (2 rad/s, 8 rad/s^2) so a pure turn still takes time.
        duration = max(trapezoid_duration_s(distance, vmax, amax), trapezoid_duration_s(abs(off1 - off0), 2.0, 8.0))
        n = max(1, math.ceil(duration / CONTROL_DT_S - 1e-9))
        us = []
        for k in range(n + 1):
            t = min(k * CONTROL_DT_S, duration)
            if distance > 1e-9:
                us.append(trapezoid(t, distance, vmax, amax) / distance)
            else:
                us.append(min_jerk(t / duration) if duration > 0 else 1.0)
        points = [p0 + (p1 - p0) * u for u in us]
        natural = np.unwrap([self._natural_yaw(p) for p in points])
        return [(p, nat + off0 + (off1 - off0) * u) for p, nat, u in zip(points, natural, us)]

    def _solve_path(self, samples, q_seed):
        qs = [np.array(q_seed, dtype=float)]
        for pos, yaw in samples[1:]:
            ik = self.kin.solve(pos, down_quat(yaw), qs[-1], max_iterations=30)
            if not ik.ok:
                return None
            qs.append(ik.q)
        return np.array(qs)

    def _track(self, qs, finger_to: float | None = None, on_step=None) -> None:
        """Follow joint samples qs (every CONTROL_DT_S at full speed) and ramp the fingers to
        finger_to. The path's parameter advances by the speed scale each tick: at 1, one sample a
        tick; at 0, none (the arm holds where it is on the path)."""
        m, d = self.sim.model, self.sim.data
        substeps = max(1, round(CONTROL_DT_S / m.opt.timestep))
        n = len(qs) - 1
        f0 = self._finger_ref
        f1 = f0 if finger_to is None else finger_to
        if self.governor is not None:  # every path starts at rest, where any lower share holds at once
            self.speed_scale = min(self.speed_scale, max(0.0, float(self.governor())))
        self.tracking = True
        s = 0.0
        while s < n - 1e-9:
            s1 = min(float(n), s + self._follow_governor())
            qa, qb = self._along(qs, s), self._along(qs, s1)
            qd = (qb - qa) / CONTROL_DT_S
            for sub in range(substeps):
                alpha = (sub + 1) / substeps
                d.ctrl[self._act] = qa + alpha * (qb - qa) + self._ff * qd
                d.ctrl[self._fingers] = f0 + (f1 - f0) * min_jerk((s + alpha * (s1 - s)) / n)
                mujoco.mj_step(m, d)
            s = s1
            if on_step is not None:
                on_step(float(d.time))
        self.tracking = False
        d.ctrl[self._act] = qs[-1]
        d.ctrl[self._fingers] = f1
        self._q_ref = np.array(qs[-1], dtype=float)
        self._finger_ref = f1

    def scale_now(self) -> float:
        """The share of its speed the arm runs at now; at rest, the one it would start its next path at."""
        if self.tracking or self.governor is None:
            return self.speed_scale
        return min(self.speed_scale, max(0.0, float(self.governor())))

    @staticmethod
    def _along(qs, s: float):
        """The joint samples interpolated at path parameter s (in samples)."""
        k = min(int(s), len(qs) - 2)
        return qs[k] + (s - k) * (qs[k + 1] - qs[k])

    def _follow_governor(self) -> float:
        """This tick's speed scale: towards the governor's target by at most CONTROL_DT_S / stop_time_s."""
        if self.governor is None and self.speed_scale == 1.0:
            return 1.0
        target = 1.0 if self.governor is None else min(1.0, max(0.0, float(self.governor())))
        rate = CONTROL_DT_S / self.stop_time_s
        self.speed_scale += max(-rate, min(rate, target - self.speed_scale))
        return self.speed_scale

    def _hold(self, duration_s: float, on_step=None, until: Callable[[], bool] | None = None) -> None:
        """Hold the current setpoints for duration_s (or until `until()` holds, checked every 10 ms)."""
        ticks = max(0, round(duration_s / CONTROL_DT_S))
        if ticks:
            qs = np.repeat(self._q_ref[None, :], 2, axis=0)
            for _ in range(ticks):
                if until is not None and until():
                    return
                self._track(qs, None, on_step)

    def _settled(self, target) -> bool:
        d = self.sim.data
        return (np.linalg.norm(d.site_xpos[self._site] - target) < 0.001
                and float(np.max(np.abs(d.qvel[self.kin.dof_adr]))) < 0.05)

    def _move(self, p1, yaw1: float, vmax: float, on_step=None, settle: bool = False, finger_to=None) -> bool:
        """Straight line from the current reference pose to (p1, yaw1). False if IK fails on the way."""
        p0, q0 = self.kin.forward(self._q_ref)
        yaw0 = yaw_of_quat(q0)
        samples = self._line(p0, p1, yaw0, yaw1, vmax, self.timing["accel_m_s2"])
        qs = self._solve_path(samples, self._q_ref)
        if qs is None:
            return False
        self._track(qs, finger_to, on_step)
        if settle:
            target = np.asarray(p1, dtype=float)
            self._hold(SETTLE_MAX_S, on_step, until=lambda: self._settled(target))
        return True

    def home(self, on_step=None) -> None:
        """Open the gripper, lift clear and go home (a no-op when already there)."""
        if self._finger_ref != 0.0:
            self._track(np.repeat(self._q_ref[None, :], 21, axis=0), 0.0, on_step)
        pos, _ = self.kin.forward(self._q_ref)
        clear = self.timing["approach_height_m"] + 0.03
        if pos[2] < clear:
            self._move((pos[0], pos[1], clear), yaw_of_quat(self.kin.forward(self._q_ref)[1]),
                       self.timing["vertical_speed_m_s"], on_step)
        if not self._move(self._home_pos, self._home_yaw, self.timing["max_speed_m_s"], on_step, settle=True):
            # The line home is blocked by a singularity: go there in joint space instead.
            n = max(2, math.ceil(1.5 / CONTROL_DT_S))
            qs = np.array([self._q_ref + (self._q_home - self._q_ref) * min_jerk(k / (n - 1)) for k in range(n)])
            self._track(qs, None, on_step)

    # -- the task ----------------------------------------------------------------------------------
    def _result(self, ok, reason, block_id, phases, cell=None, failure: Failure | None = None) -> PlaceResult:
        return place_result(self.sim, ok, reason, block_id, phases, cell, failure)

    def _reach_problem(self, what: str, xy) -> str | None:
        agent: AgentSpec = self.agent
        distance = math.dist(agent.base_m, xy)
        if distance > agent.reach_m + 1e-9:
            return (f"{what} is out of reach for {agent.id} "
                    f"({distance:.3f} m from its base, reach {agent.reach_m:.3f} m)")
        return None

    def pick_and_place(self, block_id: str, cell: tuple[int, int],
                       on_step: Callable[[float], None] | None = None, *, drop: bool = False) -> PlaceResult:
        """Put the block on a grid cell. `drop=True` injects a failed grasp: the block slips out
        just after it leaves the table and falls back (a fault for testing the planner)."""
        cell = (int(cell[0]), int(cell[1]))
        target = Target.of_cell(self.sim.world, cell)
        return self._transfer(block_id, target, on_step, drop)

    def pick_and_put(self, block_id: str, xy: tuple[float, float],
                     on_step: Callable[[float], None] | None = None, *, drop: bool = False) -> PlaceResult:
        """Put the block down at a point of the table (a stock slot, say), square to the grid."""
        return self._transfer(block_id, Target.of_point(xy), on_step, drop)

    def _refusal(self, block_id: str, target: Target) -> tuple[Failure, str] | None:
        """Why the task cannot even start, or None."""
        sim, world = self.sim, self.sim.world
        if block_id not in sim.block_ids:
            return Failure.NOT_FOUND, f"there is no block {block_id!r}"
        if target.cell is not None and not world.contains(target.cell):
            return Failure.BLOCKED, f"{target.name} is outside the {world.cols}x{world.rows} grid"
        spec = sim.block_spec(block_id)
        if 2 * OPEN_HALF_GAP_M - spec.size_m < 0.004:
            return Failure.UNFIT, f"block {block_id} ({spec.size_m * 100:.1f} cm) is too wide for the gripper"
        if not sim.block_resting(block_id, UPRIGHT_TOLERANCE_DEG):
            return Failure.NOT_FOUND, f"block {block_id} is not lying flat on the table"
        (bx, by, _), _ = sim.block_pose(block_id)
        for problem in (self._reach_problem(f"block {block_id}", (bx, by)), self._reach_problem(target.name, target.xy)):
            if problem:
                return Failure.OUT_OF_REACH, problem
        if (other := target.occupied_by(sim, block_id)) is not None:
            return Failure.BLOCKED, f"{target.name} is already occupied by block {other}"
        return None

    def _transfer(self, block_id: str, target: Target, on_step, drop: bool) -> PlaceResult:
        sim, name = self.sim, self.agent.id
        phases: dict[str, float] = {}
        if (refusal := self._refusal(block_id, target)) is not None:
            return self._result(False, refusal[1], block_id, phases, failure=refusal[0])
        spec = sim.block_spec(block_id)
        (bx, by, bz), _ = sim.block_pose(block_id)
        cx, cy = target.xy
        approach = self.timing["approach_height_m"]
        grasp = np.array([bx, by, max(bz + GRIP_ABOVE_CENTRE_M, TIP_BELOW_GRIP_M + TIP_CLEARANCE_M)])
        above_block = grasp + (0, 0, approach)
        grasp_yaw = self._aligned_yaw(grasp, self._block_face_yaw(block_id))
        place = np.array([cx, cy, spec.size_m / 2 + PLACE_DROP_M + (grasp[2] - bz)])
        place_yaw = self._aligned_yaw(place, 0.0)
        above_cell = place + (0, 0, approach)
        # 1. Every key pose must have an IK solution before anything moves.
        for what, above, at, yaw in ((f"block {block_id}", above_block, grasp, grasp_yaw),
                                     (target.name, above_cell, place, place_yaw)):
            q = self._q_home
            for pos in (above, at):
                ik = self.kin.solve(pos, down_quat(yaw), q, max_iterations=200)
                if not ik.ok:
                    return self._result(False, f"{what} is out of reach for {name} (no IK solution, "
                                               f"{ik.pos_error_m * 100:.1f} cm off)", block_id, phases,
                                        failure=Failure.OUT_OF_REACH)
                q = ik.q
        # 2. Execute.
        t0 = sim.time_s
        reason, failure = "", None

        def mark(phase: str) -> None:
            nonlocal t0
            phases[phase] = phases.get(phase, 0.0) + sim.time_s - t0
            t0 = sim.time_s

        vmax, vz = self.timing["max_speed_m_s"], self.timing["vertical_speed_m_s"]
        ok_path = self._move(above_block, grasp_yaw, vmax, on_step) and self._move(grasp, grasp_yaw, vz, on_step,
                                                                                    settle=True)
        mark("transport_empty")
        if not ok_path:
            self.home(on_step)
            mark("return")
            return self._result(False, f"block {block_id} is out of reach for {name} (IK failed on the way)",
                                block_id, phases, failure=Failure.OUT_OF_REACH)
        # Grasp: close past contact, then hold.
        contact = OPEN_HALF_GAP_M - spec.size_m / 2
        squeeze = min(contact + SQUEEZE_M, FINGER_MAX_M)
        ramp = max(2, round(0.3 / CONTROL_DT_S))
        self._track(np.repeat(self._q_ref[None, :], ramp + 1, axis=0), squeeze, on_step)
        self._hold(self.timing["grasp_s"] - 0.3, on_step)
        if drop:
            return self._drop(block_id, grasp, grasp_yaw, phases, mark, on_step)
        welded = False
        if self.grasp_assist and self._pads_touching(block_id) == 2:
            welded = self._set_weld(block_id, True)
        # Lift and check the block came along (the planner books the lift with the grasp).
        self._move(above_block, grasp_yaw, vz, on_step)
        mark("grasp")
        (lx, ly, lz), _ = sim.block_pose(block_id)
        grip = self._ee()
        lifted = lz - bz > approach * 0.6 and math.hypot(lx - grip[0], ly - grip[1]) < 0.015
        if not lifted:
            reason, failure = f"block {block_id} slipped out of the gripper while lifting", Failure.GRASP_FAILED
        else:
            # Put the block (not the grip point) on the target: compensate how it sits in the jaws.
            offset_tool = self._tool_offset(np.array([lx, ly, lz]))
            rel_yaw = wrap_angle(self._block_face_yaw(block_id) - grasp_yaw)
            place_yaw = self._aligned_yaw(np.array([cx, cy, 0.0]), -rel_yaw)
            rot = np.array([[math.cos(place_yaw), -math.sin(place_yaw)], [math.sin(place_yaw), math.cos(place_yaw)]])
            # Tool frame (x jaw, y = z x x, z down): the block's xy offset maps as (ox, -oy) by yaw.
            dxy = rot @ np.array([offset_tool[0], -offset_tool[1]])
            place = np.array([cx - dxy[0], cy - dxy[1], spec.size_m / 2 + PLACE_DROP_M + (grip[2] - lz)])
            above_cell = place + (0, 0, approach)
            if not (self._move(above_cell, place_yaw, vmax * self.timing["loaded_speed_factor"], on_step)
                    and self._move(place, place_yaw, vz, on_step, settle=True)):
                reason, failure = f"{target.name} is out of reach for {name} (IK failed on the way)", Failure.OUT_OF_REACH
            elif self._pads_touching(block_id) == 0 and not welded:
                reason = f"block {block_id} fell out of the gripper while moving to {target.name}"
                failure = Failure.GRASP_FAILED
        mark("transport_loaded")
        # Release.
        if welded:
            self._set_weld(block_id, False)
        self._open(self.timing["release_s"], on_step)
        # Straight up (the planner books the retreat with the release), then home.
        pos, quat = self.kin.forward(self._q_ref)
        self._move(pos + (0, 0, approach), yaw_of_quat(quat), vz, on_step)
        mark("release")
        self.home(on_step)
        mark("return")
        return self._judge(block_id, target, phases, reason, failure)

    def _open(self, duration_s: float, on_step) -> None:
        """Open the fingers (0.2 s ramp) and hold them open for the rest of `duration_s`."""
        ramp = max(2, round(0.2 / CONTROL_DT_S))
        self._track(np.repeat(self._q_ref[None, :], ramp + 1, axis=0), 0.0, on_step)
        self._hold(duration_s - 0.2, on_step)

    def _drop(self, block_id: str, grasp, grasp_yaw: float, phases, mark, on_step) -> PlaceResult:
        """The injected failed grasp: lift the block a little, let it slip, and go home."""
        self._move(grasp + (0, 0, DROP_LIFT_M), grasp_yaw, self.timing["vertical_speed_m_s"], on_step)
        self._open(self.timing["release_s"], on_step)
        self._hold(0.2, on_step)  # let it land
        mark("grasp")
        self.home(on_step)
        mark("return")
        resting = self.sim.block_resting(block_id, UPRIGHT_TOLERANCE_DEG)
        (x, y, _), _ = self.sim.block_pose(block_id)
        cell = self.sim.world.cell_of((x, y)) if resting else None
        return self._result(False, f"block {block_id} slipped out of the gripper (injected fault)", block_id,
                            phases, cell, Failure.GRASP_FAILED)

    def _judge(self, block_id: str, target: Target, phases, reason: str, failure: Failure | None) -> PlaceResult:
        sim = self.sim
        (x, y, _), _ = sim.block_pose(block_id)
        resting = sim.block_resting(block_id, UPRIGHT_TOLERANCE_DEG)
        ended = sim.world.cell_of((x, y), POSITION_TOLERANCE_M) if resting else None
        if reason:
            return self._result(False, reason, block_id, phases, ended, failure)
        ok, why = target.judge(sim, block_id, resting, POSITION_TOLERANCE_M)
        return self._result(ok, why, block_id, phases, ended)

    def _block_face_yaw(self, block_id: str) -> float:
        """Yaw of one of the block's horizontal face axes (the cube lies flat)."""
        mat = self.sim.data.xmat[self.sim.block_body_id(block_id)].reshape(3, 3)
        vertical = int(np.argmax(np.abs(mat[2, :])))
        axis = mat[:, (vertical + 1) % 3]
        return math.atan2(axis[1], axis[0])

    def _tool_offset(self, point) -> np.ndarray:
        """point - grip, in the grip site's frame."""
        d = self.sim.data
        return d.site_xmat[self._site].reshape(3, 3).T @ (point - d.site_xpos[self._site])

    def _set_weld(self, block_id: str, on: bool) -> bool:
        """The grasp assist: weld the block to the hand at their current relative pose."""
        self.sim.weld(f"{self.agent.id}/grasp_{block_id}", self._hand, block_id, on)
        return on
