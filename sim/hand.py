"""A person, abstracted as a kinematic hand.

The simulated person is a mocap body, `<agent>/hand`: a hand that moves along smooth paths and
takes exactly the time it is given for each therblig (the worker samples those durations from the
person's duration model). It has no arm, no joints and no collision geometry; it cannot push
anything. While it "holds" a block, a weld equality `<agent>/carry_<block>` ties the block to it;
the block itself stays a physical body, so it is set down on the table and settles under gravity
and contact like any other block. This is an abstraction of a person, not a model of one: what it
reproduces is where a person's hand goes and how long each step takes, which is what the planner
and the monitor need.

Paths are straight lines through via points 0.12 m above the table, each corner rounded (3 cm),
timed by a minimum-jerk law over the phase's duration along the path's length:

    transport_empty   home -> over the block -> straight down onto it
    grasp             hold still; the weld engages at the end (the hand has closed)
    transport_loaded  straight up, across at the via height, straight down onto the cell (turning
                      the block to the grid's axes on the way): the carried block clears its
                      neighbours in the stock (2 cm gaps) and on the grid
    release           the weld lets go at the start; the hand holds still while the block settles
    return            straight up from the cell, then home

`reach_into` is no task: the person reaches over a cell that is someone else's (the `intrude`
fault, for the safety monitor), up to the via height first if the hand is lower, across at
INTRUSION_HEIGHT_M, a moment's hold, and back the same way to exactly where the hand was; a task
interrupted by it goes on from there. Its peak speed, INTRUSION_PEAK_SPEED_M_S, is a brisk reach
under the 1.6 m/s ISO 13855 assumes of a person.

`step_back` is no task either: the planner asked the person to step back from an arm (a lasting
protective stop, docs/safety.md): the hand draws back off the table, to STEP_BACK_M behind the
person's shoulder (away from the table's centre) at the resting height, as briskly as a reach, and
rests there. The next task starts from there; its return ends at home as any task's does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import mujoco
import numpy as np

from .errors import AgentKindError, TaskError, UnknownObjectError
from .kinematics import min_jerk, wrap_angle
from .results import PHASES, Failure, PlaceResult, place_result
from .scene import HAND_HOME_Z_M, TableSim
from .target import Target

__all__ = ["INTRUSION_PEAK_SPEED_M_S", "MAX_PHASE_S", "STEP_BACK_M", "HandController", "PlaceResult"]

VIA_HEIGHT_M = 0.12          # paths pass this high above the table top
HAND_ABOVE_BLOCK_M = 0.005   # the palm rests this far above a held block's top face
PLACE_DROP_M = 0.002         # the block's bottom is this far above the table when let go
POSITION_TOLERANCE_M = 0.015
UPRIGHT_TOLERANCE_DEG = 15.0
MAX_PHASE_S = 600.0          # longer phase durations are refused (a task must never hang)
CALLBACK_DT_S = 0.01
DROP_LIFT_M = 0.015          # an injected fumble lets go this high above where the block lay
INTRUSION_HEIGHT_M = 0.10    # an intruding palm passes this high over the cell (a held block clears the others)
INTRUSION_PEAK_SPEED_M_S = 1.2
INTRUSION_HOLD_S = 1.0
STEP_BACK_M = 0.6            # a stepping-back hand rests this far behind the shoulder: the person a step back from the table


class _RoundedPolyline:
    """A path through `points`, straight between them, each interior corner rounded by a quadratic
    Bezier that starts and ends `radius` from the corner; `at(s)` is the point at arc-length
    fraction s in [0, 1]. Straight vertical ends keep a carried block clear of its neighbours."""

    def __init__(self, points, radius: float = 0.03, samples_per_piece: int = 40):
        pts = [np.asarray(p, dtype=float) for p in points]
        pts = [p for i, p in enumerate(pts) if i == 0 or np.linalg.norm(p - pts[i - 1]) > 1e-9]
        if len(pts) == 1:
            pts.append(pts[0])
        dense = [pts[0]]
        for i in range(1, len(pts) - 1):
            a, corner, b = pts[i - 1], pts[i], pts[i + 1]
            r = min(radius, np.linalg.norm(corner - a) / 2, np.linalg.norm(b - corner) / 2)
            enter = corner + (a - corner) / np.linalg.norm(a - corner) * r
            leave = corner + (b - corner) / np.linalg.norm(b - corner) * r
            dense.append(enter)
            for t in np.linspace(0, 1, samples_per_piece)[1:]:
                dense.append((1 - t) ** 2 * enter + 2 * t * (1 - t) * corner + t**2 * leave)
        dense.append(pts[-1])
        self.points = np.array(dense)
        steps = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.cumulative = np.concatenate(([0.0], np.cumsum(steps)))

    def at(self, s: float) -> np.ndarray:
        total = self.cumulative[-1]
        if total <= 1e-12:
            return self.points[-1].copy()
        d = min(max(s, 0.0), 1.0) * total
        return np.array([np.interp(d, self.cumulative, self.points[:, k]) for k in range(3)])


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


class HandController:
    """A person as a kinematic (mocap) hand: the documented abstraction of a human."""

    def __init__(self, sim: TableSim, agent_id: str):
        agent = sim.world.agent(agent_id)
        if agent.kind != "human":
            raise AgentKindError(f"{agent_id} is a {agent.kind}, not a person")
        model = sim.model
        try:
            body = model.body(f"{agent_id}/hand")
        except KeyError:
            raise UnknownObjectError(f"the scene has no person {agent_id!r} (built for {sim.agent_id!r})") from None
        self.sim, self.agent = sim, agent
        self._mocap = int(model.body_mocapid[body.id])
        self._body = body.id
        ox, oy = sim.world.origin_m
        self._base_yaw = math.atan2(oy - agent.base_m[1], ox - agent.base_m[0]) - math.pi / 2
        self._home = np.array([agent.home_m[0], agent.home_m[1], HAND_HOME_Z_M])
        self._steps = 0
        if sim.time_s == 0.0:
            self._set(self._home, self._base_yaw)
            mujoco.mj_forward(model, sim.data)

    @property
    def ee_position_m(self) -> tuple[float, float, float]:
        """The hand's (palm's) position, world frame."""
        p = self.sim.data.mocap_pos[self._mocap]
        return (float(p[0]), float(p[1]), float(p[2]))

    def _set(self, pos, yaw: float) -> None:
        self.sim.data.mocap_pos[self._mocap] = pos
        self.sim.data.mocap_quat[self._mocap] = _yaw_quat(yaw)

    def _run(self, n_steps: int, path: Callable[[float], tuple[np.ndarray, float]], on_step) -> None:
        """Step n_steps physics steps, moving the hand along path(u), u in [0, 1] (min-jerk timed)."""
        m, d = self.sim.model, self.sim.data
        every = max(1, round(CALLBACK_DT_S / m.opt.timestep))
        for k in range(n_steps):
            pos, yaw = path(min_jerk((k + 1) / n_steps))
            self._set(pos, yaw)
            mujoco.mj_step(m, d)
            self._steps += 1
            if on_step is not None and self._steps % every == 0:
                on_step(float(d.time))

    def reach_into(self, xy, on_step: Callable[[float], None] | None = None, *,
                   hold_s: float = INTRUSION_HOLD_S, until: Callable[[], bool] | None = None) -> tuple[float, float]:
        """Reach over `xy` (as far towards it as this person reaches), hold (for `hold_s`, or until
        `until()` says to leave, asked every 10 ms), and come back to where the hand was; returns the
        point reached over."""
        start = np.array(self.ee_position_m)
        base = np.array(self.agent.base_m, dtype=float)
        offset = np.asarray(xy, dtype=float) - base
        far = float(np.linalg.norm(offset))
        reached = base + offset * min(1.0, self.agent.reach_m / far) if far > 1e-9 else base
        high = max(float(start[2]), INTRUSION_HEIGHT_M)
        over = np.array([reached[0], reached[1], INTRUSION_HEIGHT_M])
        path = _RoundedPolyline([start, [start[0], start[1], high], over])
        # Minimum jerk's peak speed is 1.875 times the mean: keep it at INTRUSION_PEAK_SPEED_M_S.
        move_s = max(0.2, 1.875 * float(path.cumulative[-1]) / INTRUSION_PEAK_SPEED_M_S)
        q = self.sim.data.mocap_quat[self._mocap]
        yaw = 2.0 * math.atan2(float(q[3]), float(q[0]))
        steps = max(1, round(move_s / self.sim.model.opt.timestep))
        self._run(steps, lambda u: (path.at(u), yaw), on_step)
        held = max(1, round(hold_s / self.sim.model.opt.timestep))
        chunk = max(1, round(CALLBACK_DT_S / self.sim.model.opt.timestep)) if until is not None else held
        for _ in range(0, held, chunk):
            self._run(chunk, lambda u: (over, yaw), on_step)
            if until is not None and until():
                break
        self._run(steps, lambda u: (path.at(1.0 - u), yaw), on_step)
        return float(reached[0]), float(reached[1])

    def stepped_back_m(self) -> np.ndarray:
        """Where a stepping-back hand rests: STEP_BACK_M behind the shoulder, away from the table."""
        base = np.array([*self.agent.base_m, HAND_HOME_Z_M], dtype=float)
        away = base[:2] - np.asarray(self.sim.world.origin_m, dtype=float)
        norm = float(np.linalg.norm(away))
        away = away / norm if norm > 1e-9 else np.array([0.0, -1.0])
        return base + np.array([away[0], away[1], 0.0]) * STEP_BACK_M

    def step_back(self, on_step: Callable[[float], None] | None = None) -> tuple[float, float, float]:
        """Draw the hand back off the table and rest there (asked by the planner); returns where."""
        start = np.array(self.ee_position_m)
        back = self.stepped_back_m()
        high = max(float(start[2]), HAND_HOME_Z_M)
        path = _RoundedPolyline([start, [start[0], start[1], high], back])
        move_s = max(0.2, 1.875 * float(path.cumulative[-1]) / INTRUSION_PEAK_SPEED_M_S)
        q = self.sim.data.mocap_quat[self._mocap]
        yaw = 2.0 * math.atan2(float(q[3]), float(q[0]))
        self._run(max(1, round(move_s / self.sim.model.opt.timestep)), lambda u: (path.at(u), yaw), on_step)
        return float(back[0]), float(back[1]), float(back[2])

    def _weld(self, block_id: str, on: bool) -> None:
        self.sim.weld(f"{self.agent.id}/carry_{block_id}", self._body, block_id, on)

    def _result(self, ok, reason, block_id, phases, cell=None, failure: Failure | None = None) -> PlaceResult:
        return place_result(self.sim, ok, reason, block_id, phases, cell, failure)

    @staticmethod
    def _durations(durations_s: Mapping[str, float]) -> dict[str, float]:
        missing = [p for p in PHASES if p not in durations_s]
        if missing:
            raise TaskError(f"durations_s lacks {', '.join(missing)} (needs {', '.join(PHASES)})")
        out = {}
        for phase in PHASES:
            value = float(durations_s[phase])
            if not (0.0 <= value <= MAX_PHASE_S):
                raise TaskError(f"durations_s[{phase!r}] = {value!r}: must be between 0 and {MAX_PHASE_S:g} s")
            out[phase] = value
        return out

    def pick_and_place(self, block_id: str, cell: tuple[int, int], durations_s: Mapping[str, float],
                       on_step: Callable[[float], None] | None = None, *, drop: bool = False) -> PlaceResult:
        """Put the block on a grid cell, each phase taking the time given. `drop=True` injects a
        fumble: the block slips from the hand just after it leaves the table (a fault for tests)."""
        cell = (int(cell[0]), int(cell[1]))
        return self._transfer(block_id, Target.of_cell(self.sim.world, cell), durations_s, on_step, drop)

    def pick_and_put(self, block_id: str, xy: tuple[float, float], durations_s: Mapping[str, float],
                     on_step: Callable[[float], None] | None = None, *, drop: bool = False) -> PlaceResult:
        """Put the block down at a point of the table (a stock slot, say), square to the grid."""
        return self._transfer(block_id, Target.of_point(xy), durations_s, on_step, drop)

    def _refusal(self, block_id: str, target: Target) -> tuple[Failure, str] | None:
        sim, world, agent = self.sim, self.sim.world, self.agent
        if block_id not in sim.block_ids:
            return Failure.NOT_FOUND, f"there is no block {block_id!r}"
        if target.cell is not None and not world.contains(target.cell):
            return Failure.BLOCKED, f"{target.name} is outside the {world.cols}x{world.rows} grid"
        if not sim.block_resting(block_id, UPRIGHT_TOLERANCE_DEG):
            return Failure.NOT_FOUND, f"block {block_id} is not lying flat on the table"
        (bx, by, _), _ = sim.block_pose(block_id)
        for what, xy in ((f"block {block_id}", (bx, by)), (target.name, target.xy)):
            distance = math.dist(agent.base_m, xy)
            if distance > agent.reach_m + 1e-9:
                return Failure.OUT_OF_REACH, (f"{what} is out of reach for {agent.id} ({distance:.3f} m from the "
                                              f"shoulder, reach {agent.reach_m:.3f} m)")
        if (other := target.occupied_by(sim, block_id)) is not None:
            return Failure.BLOCKED, f"{target.name} is already occupied by block {other}"
        return None

    def _transfer(self, block_id: str, target: Target, durations_s: Mapping[str, float], on_step,
                  drop: bool) -> PlaceResult:
        durations = self._durations(durations_s)
        sim, world = self.sim, self.sim.world
        if (refusal := self._refusal(block_id, target)) is not None:
            return self._result(False, refusal[1], block_id, {}, failure=refusal[0])
        spec = sim.block_spec(block_id)
        (bx, by, bz), _ = sim.block_pose(block_id)
        cx, cy = target.xy

        dt = sim.model.opt.timestep
        boundaries = np.cumsum([durations[p] for p in PHASES])
        step_marks = [round(b / dt) for b in boundaries]
        steps = dict(zip(PHASES, np.diff([0, *step_marks]).tolist()))
        phases: dict[str, float] = {}
        t0 = sim.time_s

        def mark(phase: str) -> None:
            nonlocal t0
            phases[phase] = sim.time_s - t0
            t0 = sim.time_s

        start = np.array(self.ee_position_m)
        yaw0 = float(self._base_yaw)
        palm_dz = spec.size_m / 2 + HAND_ABOVE_BLOCK_M
        on_block = np.array([bx, by, bz + palm_dz])
        via = max(VIA_HEIGHT_M, spec.size_m + palm_dz + 0.04)
        path = _RoundedPolyline([start, [bx, by, via], on_block])
        self._run(steps["transport_empty"], lambda u: (path.at(u), yaw0), on_step)
        mark("transport_empty")

        self._run(steps["grasp"], lambda u: (on_block, yaw0), on_step)
        self._weld(block_id, True)
        mark("grasp")
        if drop:
            return self._fumble(block_id, on_block, yaw0, steps, phases, mark, on_step)

        # Turn the block to the grid's axes: the hand turns by the block's yaw off the nearest 90 degrees.
        mat = sim.data.xmat[sim.block_body_id(block_id)].reshape(3, 3)
        vertical = int(np.argmax(np.abs(mat[2, :])))
        axis = mat[:, (vertical + 1) % 3]
        face_yaw = math.atan2(axis[1], axis[0])
        turn = -wrap_angle(face_yaw - round(face_yaw / (math.pi / 2)) * math.pi / 2)
        # Carry the block's centre, not the palm, to the target: keep the grasp's offset (rotated by the turn).
        off = np.array([bx, by]) - on_block[:2]
        c, s = math.cos(turn), math.sin(turn)
        off = np.array([c * off[0] - s * off[1], s * off[0] + c * off[1]])
        on_cell = np.array([cx - off[0], cy - off[1], spec.size_m / 2 + PLACE_DROP_M + palm_dz])
        path = _RoundedPolyline([on_block, [on_block[0], on_block[1], via], [on_cell[0], on_cell[1], via], on_cell])
        self._run(steps["transport_loaded"], lambda u: (path.at(u), yaw0 + turn * u), on_step)
        mark("transport_loaded")

        self._weld(block_id, False)
        yaw1 = yaw0 + turn
        self._run(steps["release"], lambda u: (on_cell, yaw1), on_step)
        mark("release")

        path = _RoundedPolyline([on_cell, [on_cell[0], on_cell[1], via], self._home])
        self._run(steps["return"], lambda u: (path.at(u), yaw1 + (yaw0 - yaw1) * u), on_step)
        mark("return")

        (x, y, _), _ = sim.block_pose(block_id)
        resting = sim.block_resting(block_id, UPRIGHT_TOLERANCE_DEG)
        ended = world.cell_of((x, y), POSITION_TOLERANCE_M) if resting else None
        ok, why = target.judge(sim, block_id, resting, POSITION_TOLERANCE_M)
        return self._result(ok, why, block_id, phases, ended)

    def _fumble(self, block_id: str, on_block, yaw: float, steps, phases, mark, on_step) -> PlaceResult:
        """The injected fault: lift the block a little, let go, and go home; it falls back."""
        lifted = on_block + (0, 0, DROP_LIFT_M)
        self._run(max(1, steps["transport_loaded"] // 4), lambda u: (on_block + (lifted - on_block) * u, yaw), on_step)
        self._weld(block_id, False)
        self._run(max(1, steps["release"]), lambda u: (lifted, yaw), on_step)
        mark("grasp")
        path = _RoundedPolyline([lifted, [lifted[0], lifted[1], VIA_HEIGHT_M], self._home])
        self._run(steps["return"], lambda u: (path.at(u), yaw), on_step)
        mark("return")
        resting = self.sim.block_resting(block_id, UPRIGHT_TOLERANCE_DEG)
        (x, y, _), _ = self.sim.block_pose(block_id)
        cell = self.sim.world.cell_of((x, y)) if resting else None
        return self._result(False, f"block {block_id} slipped out of {self.agent.id}'s hand (injected fault)",
                            block_id, phases, cell, Failure.GRASP_FAILED)
