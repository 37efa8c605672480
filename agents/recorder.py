"""The recorder: a bus subscriber that writes a rerun recording of a mission, and the final snapshot.

It sits on the bus like any other peer, outside every simulation loop, so what it records is what
the planner and a remote observer see: the table, the blocks and the agents' hands over time, each
agent's planned and actual timeline, and the event log (repairs of the plan included). Time is the
mission clock in plan seconds.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import rerun as rr
from pydantic import ValidationError

from sim.scene import TableSim

from .bus import Bus
from .protocol import AgentState, BlockPose, ClearAssignment, Keys, PlanUpdate, TaskAssignment, TaskEvent, WorldLayout, decode
from .world_source import sim_world

__all__ = ["MissionRecorder", "render_snapshot"]

COLORS = {"red": (220, 50, 47), "blue": (38, 139, 210), "green": (133, 153, 0), "yellow": (230, 190, 0),
          "black": (30, 30, 30), "white": (240, 240, 240), "orange": (203, 75, 22), "purple": (108, 113, 196)}
TIMELINE = "mission_time"


class MissionRecorder:
    def __init__(self, bus: Bus, layout: WorldLayout, path: str | Path, *, mission_id: str, speed: float = 1.0):
        self.bus = bus
        self.layout = layout
        self.path = Path(path)
        self.mission_id = mission_id
        self.speed = speed if speed > 0 else 1.0
        self.rec = rr.RecordingStream("tessera", recording_id=mission_id)
        self.rec.save(str(self.path))
        self._lock = threading.Lock()
        self._handles: list = []
        self._t0 = time.monotonic()
        self._sizes = {b.id: b.size_m for b in layout.blocks}
        self._colors = {b.id: COLORS.get(b.color, (150, 150, 150)) for b in layout.blocks}
        self.entities: set[str] = set()
        self.started = False

    def _log(self, entity: str, archetype, *, at: float | None = None, static: bool = False) -> None:
        with self._lock:
            if not static:
                self.rec.set_time(TIMELINE, duration=self.now() if at is None else at)
            self.rec.log(entity, archetype, static=static)
            self.entities.add(entity)

    def now(self) -> float:
        return (time.monotonic() - self._t0) * self.speed

    def start(self, plan_rows: list[tuple[str, str, float, float]]) -> None:
        """plan_rows: (agent_id, task_id, planned start s, planned end s)."""
        self._t0 = time.monotonic()
        self.started = True
        lay = self.layout
        w, d = lay.cols * lay.cell_pitch_m, lay.rows * lay.cell_pitch_m
        self._log("world/table", rr.Boxes3D(centers=[[lay.origin_m[0], lay.origin_m[1], -0.01]],
                                            half_sizes=[[w / 2 + 0.25, d / 2 + 0.3, 0.01]], colors=[[205, 190, 160]]),
                  static=True)
        grid = sim_world(lay)
        cells = [[*grid.cell_center_m((c, r)), 0.001] for r in range(lay.rows) for c in range(lay.cols)]
        half = lay.cell_pitch_m * 0.45
        self._log("world/grid", rr.Boxes3D(centers=cells, half_sizes=[[half, half, 0.0005]] * len(cells),
                                           colors=[[235, 235, 235]] * len(cells)), static=True)
        for s in lay.stocks:
            self._log(f"world/stocks/{s.id}", rr.Boxes3D(centers=[[s.center_m[0], s.center_m[1], 0.001]],
                                                         half_sizes=[[s.size_m[0] / 2, s.size_m[1] / 2, 0.0005]],
                                                         colors=[[180, 180, 150]]), static=True)
        for a in lay.agents:
            color = [[60, 160, 90]] if a.kind == "human" else [[90, 90, 200]]
            self._log(f"world/agents/{a.id}/base", rr.Points3D([[a.base_m[0], a.base_m[1], 0.0]], radii=0.03, colors=color),
                      static=True)
        for b in lay.blocks:
            self._block(b.id, (b.position_m[0], b.position_m[1], b.size_m / 2), at=0.0)
        for agent, _task, start, end in sorted(plan_rows, key=lambda r: r[2]):
            self._log(f"timeline/{agent}/planned", rr.Scalars(1.0), at=start)
            self._log(f"timeline/{agent}/planned", rr.Scalars(0.0), at=end)
        for a in lay.agents:
            self._log(f"timeline/{a.id}/actual", rr.Scalars(0.0), at=0.0)
        self._handles += [
            self.bus.subscribe(Keys.BLOCKS_ALL, self._on_block),
            self.bus.subscribe(Keys.mission_events(self.mission_id), self._on_event),
            self.bus.subscribe(Keys.STATE_ALL, self._on_state),
            self.bus.subscribe(Keys.TASKS_ALL, self._on_task),
            self.bus.subscribe(Keys.plan(self.mission_id), self._on_plan),
        ]

    def _block(self, block_id: str, position, at: float | None = None) -> None:
        h = self._sizes.get(block_id, 0.04) / 2
        self._log(f"world/blocks/{block_id}", rr.Boxes3D(centers=[list(position)], half_sizes=[[h, h, h]],
                                                         colors=[list(self._colors.get(block_id, (150, 150, 150)))]),
                  at=at)

    def _decode(self, payload: bytes):
        try:
            return decode(payload)
        except ValidationError:
            return None

    def _on_block(self, key: str, payload: bytes) -> None:
        pose = self._decode(payload)
        if isinstance(pose, BlockPose):
            self._block(pose.block_id, pose.position_m)

    def _on_state(self, key: str, payload: bytes) -> None:
        state = self._decode(payload)
        if isinstance(state, AgentState):
            self._log(f"world/agents/{state.agent_id}/hand", rr.Points3D([list(state.hand_position_m)], radii=0.015))

    def _on_task(self, key: str, payload: bytes) -> None:
        task = self._decode(payload)
        if isinstance(task, TaskAssignment) and task.mission_id == self.mission_id:
            self._log("events", rr.TextLog(f"dispatch {task.task_id} to {task.agent_id}: block {task.block_id} "
                                           f"to [{task.cell[0]}, {task.cell[1]}]", level=rr.TextLogLevel.DEBUG))
        elif isinstance(task, ClearAssignment) and task.mission_id == self.mission_id:
            self._log("events", rr.TextLog(f"dispatch {task.task_id} to {task.agent_id}: block {task.block_id} "
                                           f"back to {task.stock_id}", level=rr.TextLogLevel.DEBUG))

    def _on_plan(self, key: str, payload: bytes) -> None:
        update = self._decode(payload)
        if isinstance(update, PlanUpdate):
            r = update.replan
            self._log("events", rr.TextLog(f"repair {update.revision}: {r.reason}, {r.decision}; makespan "
                                           f"{r.makespan_before_s:.1f} -> {r.makespan_after_s:.1f} s; {r.detail}",
                                           level=rr.TextLogLevel.WARN))

    def _on_event(self, key: str, payload: bytes) -> None:
        event = self._decode(payload)
        if not isinstance(event, TaskEvent):
            return
        level = rr.TextLogLevel.ERROR if event.event == "failed" else rr.TextLogLevel.INFO
        text = f"{event.agent_id} {event.event} {event.task_id}" + (f": {event.reason}" if event.reason else "")
        self._log("events", rr.TextLog(text, level=level))
        if event.event == "started":
            self._log(f"timeline/{event.agent_id}/actual", rr.Scalars(1.0))
        elif event.event in ("done", "failed"):
            self._log(f"timeline/{event.agent_id}/actual", rr.Scalars(0.0))

    def note(self, text: str, error: bool = False) -> None:
        self._log("events", rr.TextLog(text, level=rr.TextLogLevel.ERROR if error else rr.TextLogLevel.INFO))

    def close(self) -> None:
        for h in reversed(self._handles):
            h.close()
        self._handles.clear()
        with self._lock:
            self.rec.flush()
            self.rec.disconnect()


def render_snapshot(layout: WorldLayout, poses: dict[str, BlockPose], path: str | Path, size_px: int = 640) -> Path:
    """A top view of the table with every block where it was last reported, row 0 at the top."""
    sim = TableSim(sim_world(layout), None)
    for block_id, pose in poses.items():
        sim.set_block_pose(block_id, pose.position_m, pose.quaternion_wxyz)
    path = Path(path)
    sim.snapshot(path, width=size_px, height=size_px)
    return path
