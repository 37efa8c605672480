"""`tessera observer`: the table's sensing for the simulation (protocol 5; docs/protocol.md, "The
table's sensing").

A real cell has a camera over the table; the simulation has this process in its place. It joins the
bus as the `observer` user, keeps the true pose of every block and

- publishes it on `tessera/world/blocks/{block}/observer`: every block every SENSING_PERIOD_S, but
  a block an agent holds (a task sent for it and not yet reported done or failed) or one that moved
  within the last SETTLE_S (the report that moved it may still be on its way to the planner); and,
  at once, the true pose of a block after a pose it does not believe;
- answers `tessera/world/sensing` with the whole table (`sensed_table`), which the planner asks
  to confirm a claim, and to reset its table (`POST /v1/world/reset`).

What is true in the simulation: the table the planner served when the observer started (the
workers' scenes start from the same layout), then a block moved by the agent whose task it is (the
planner's tasks keys say which; only the planner may write those), or moved by the simulation
itself: a pose on the observer's own key that this process did not publish (the fault injector of
the demo and the tests stands for a person's hand there). A pose from anyone else is a claim the
sensing does not believe: it says where the block truly is instead, so that the workers, which
mirror every pose, put it back in their scenes too.
"""

from __future__ import annotations

import argparse
import logging
import sys
import threading
import time
from dataclasses import dataclass

from .bus import Bus, ZenohBus
from .credentials import Credentials, read_password
from .errors import AgentsError, CredentialsError
from .inbound import DropLog, receive
from .protocol import (
    BlockPose,
    ClearAssignment,
    Keys,
    SensedTable,
    TaskAssignment,
    TaskCancel,
    TaskEvent,
    WorldLayout,
    encode,
)
from .stopping import stop_on_signals
from .world_source import fetch_world_layout

__all__ = ["SENSING_PERIOD_S", "SETTLE_S", "SimulatedSensing", "main"]

log = logging.getLogger("tessera.observer")

SENSING_PERIOD_S = 2.0  # the whole table, published this often (0.5 Hz): a heal for a lost message, not a feed
SETTLE_S = 1.0  # a block that moved this recently is not re-published: its mover's report may be in flight
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


@dataclass
class _Held:
    agent: str
    mission: str
    task: str


class SimulatedSensing:
    """The true table of a simulation, kept from the bus; `start` serves and listens, `run` publishes."""

    def __init__(self, bus: Bus, layout: WorldLayout, *, period_s: float = SENSING_PERIOD_S):
        self.bus = bus
        self.period_s = period_s
        self.drops = DropLog(log)
        self.blocks = {b.id: b for b in layout.blocks}
        self.poses: dict[str, BlockPose] = {
            b.id: BlockPose(
                block_id=b.id,
                position_m=(b.position_m[0], b.position_m[1], b.size_m / 2),
                quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
                moved_by=Keys.OBSERVER,
            )
            for b in layout.blocks
        }
        for pose in layout.table:  # where the blocks are now, as the workers' scenes start too
            if pose.block_id in self.poses:
                self.poses[pose.block_id] = pose
        self.given: dict[str, str] = {}  # block -> the agent whose task moves it, latest first
        self.held: dict[str, _Held] = {}  # block -> the task holding it, until done or failed
        self.moved_at: dict[str, float] = {}  # block -> monotonic time of its last move
        self.published: set[bytes] = set()  # our own payloads, not to be taken back as the simulation's
        self.disbelieved = 0  # poses this sensing did not believe
        self._lock = threading.Lock()
        self._handles: list = []

    def start(self) -> None:
        self._handles += [
            self.bus.subscribe(Keys.TASKS_ALL, self._on_task),
            self.bus.subscribe(Keys.EVENTS_ALL, self._on_event),
            self.bus.subscribe(Keys.BLOCKS_ALL, self._on_pose),
            self.bus.serve(Keys.SENSING, lambda _: encode(self.table())),
        ]

    def close(self) -> None:
        for handle in self._handles:
            handle.close()
        self._handles.clear()

    def table(self) -> SensedTable:
        with self._lock:
            return SensedTable(poses=[self.poses[b] for b in sorted(self.poses)])

    def run(self, stop: threading.Event) -> None:
        """Publish the table every period until `stop` is set."""
        while not stop.wait(self.period_s):
            self.publish_table()

    def publish_table(self) -> int:
        now = time.monotonic()
        with self._lock:
            poses = [p for b, p in sorted(self.poses.items()) if b not in self.held and now - self.moved_at.get(b, -SETTLE_S) >= SETTLE_S]
        for pose in poses:
            self._publish(pose)
        return len(poses)

    def _publish(self, pose: BlockPose) -> None:
        payload = encode(pose)
        with self._lock:
            self.published.add(payload)
            if len(self.published) > 4 * len(self.poses) + 64:  # only the recent ones can come back
                self.published = {payload}
        self.bus.publish(Keys.block(pose.block_id, Keys.OBSERVER), payload)

    # --- what the bus says ------------------------------------------------------------------

    def _on_task(self, key: str, payload: bytes) -> None:
        message = receive(key, payload, (TaskAssignment, ClearAssignment, TaskCancel), self.drops)
        if message is None:
            return
        with self._lock:
            if isinstance(message, TaskCancel):
                held = next((b for b, h in self.held.items() if (h.mission, h.task) == (message.mission_id, message.task_id)), None)
                if held is not None:
                    del self.held[held]
            elif message.block_id in self.poses:
                self.given[message.block_id] = message.agent_id
                self.held[message.block_id] = _Held(message.agent_id, message.mission_id, message.task_id)

    def _on_event(self, key: str, payload: bytes) -> None:
        event = receive(key, payload, TaskEvent, self.drops)
        if event is None or event.event not in ("done", "failed"):
            return
        with self._lock:
            for block, held in list(self.held.items()):
                if (held.mission, held.task, held.agent) == (event.mission_id, event.task_id, event.agent_id):
                    del self.held[block]

    def _on_pose(self, key: str, payload: bytes) -> None:
        parsed = Keys.pose_key_of(key)
        pose = receive(key, payload, BlockPose, self.drops)
        if parsed is None or pose is None or pose.block_id != parsed[0] or pose.block_id not in self.poses:
            return
        sender = parsed[1]
        with self._lock:
            if sender == Keys.OBSERVER:
                if payload in self.published:
                    return  # our own, come back
                believed = True  # the simulation moved it (the fault injector: a person's hand)
            else:
                # Its own task's block, on its own key; on protocol 4's bare key, the name it gives.
                mover = sender or pose.moved_by
                believed = self.given.get(pose.block_id) == mover == pose.moved_by
            if believed:
                self.poses[pose.block_id] = pose
                self.moved_at[pose.block_id] = time.monotonic()
                return
            self.disbelieved += 1
            truth = self.poses[pose.block_id]
        self.drops.drop(
            key, "a pose the table's sensing does not see (it says where the block is)", f"block {pose.block_id} at {list(pose.position_m)}"
        )
        self._publish(truth)  # the workers mirror every pose: the truth puts the block back in their scenes


def main(
    *,
    connect: str = DEFAULT_ENDPOINT,
    period_s: float = SENSING_PERIOD_S,
    zenoh_user: str | None = None,
    password_file: str | None = None,
    stop: threading.Event | None = None,
) -> int:
    """Run the simulation's sensing until stopped. With `zenoh_user` (normally `observer`), the
    session presents it with the password from `password_file` or $TESSERA_ZENOH_PASSWORD."""
    stop = stop_on_signals(stop)
    try:
        if password_file and not zenoh_user:
            raise CredentialsError("--zenoh-password-file needs --zenoh-user (whose password it is)")
        credentials = Credentials(zenoh_user, read_password(password_file)) if zenoh_user else None
        with ZenohBus(connect=connect, stop=stop, credentials=credentials) as bus:
            sensing = SimulatedSensing(bus, fetch_world_layout(bus, stop=stop), period_s=period_s)
            sensing.start()
            from .worker import ORPHAN_TIMEOUT_S, _watch_planner  # here: the worker's imports are heavy (MuJoCo)

            _watch_planner(bus, stop, ORPHAN_TIMEOUT_S)  # gone with the planner, as its workers are
            log.info("the table's sensing: %d blocks, the whole table every %g s on %s", len(sensing.poses), period_s, Keys.block("*", Keys.OBSERVER))
            try:
                sensing.run(stop)
            finally:
                sensing.close()
    except (AgentsError, ValueError) as exc:
        print(f"observer: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    parser = argparse.ArgumentParser(prog="python -m agents.observer")
    parser.add_argument("--zenoh-connect", default=DEFAULT_ENDPOINT)
    parser.add_argument("--period", type=float, default=SENSING_PERIOD_S, help="seconds between whole-table publications")
    parser.add_argument("--zenoh-user")
    parser.add_argument("--zenoh-password-file")
    a = parser.parse_args()
    sys.exit(main(connect=a.zenoh_connect, period_s=a.period, zenoh_user=a.zenoh_user, password_file=a.zenoh_password_file))
