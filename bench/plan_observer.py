"""An independent observer of a run's Zenoh traffic, and the checks it makes of every `plan_update`.

It is written from docs/protocol.md alone and imports nothing of the planner (no planner_service,
no cp_models, no agents): a check that shared the planner's code would share its mistakes too. The
payloads are plain JSON, read with `json`; the protocol's documented fields are the contract.

`PlanChecker` is the pure part (fed dicts, unit-tested on hand-made updates); `BusObserver` is a
Zenoh client session of its own that feeds it what it hears on
`tessera/missions/*/plan`, `tessera/missions/*/events/*` and `tessera/world/blocks/**`.

Checks of every plan_update, per mission:
- revisions strictly increase by 1 in the order received (a gap is excused only when the observer
  itself was cut off from its router in between: what is published meanwhile is lost on the bus);
- no agent is double-booked: the planned intervals of its tasks that are neither cancelled nor
  failed do not overlap;
- no waiting task starts before the repair takes effect (`replan.plan_time_s`, when present);
- `replan.makespan_after_s` is the last planned end of the tasks neither cancelled nor failed.
And false failures: a `task_failed` repair that withdraws an attempt whose `done` the agent had
reported and whose block the bus had already shown resting on the task's cell.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["TOLERANCE_S", "BusObserver", "PlanChecker", "Problem", "check_update", "on_cell"]

TOLERANCE_S = 0.002
ENDED = ("cancelled", "failed")      # tasks that no longer hold their agent's time
RECONNECT_MARGIN_S = 1.0             # after a reconnection, subscriptions take a moment to be routed again
UPRIGHT_COS = math.cos(math.radians(15.0))


@dataclass(frozen=True)
class Problem:
    mission_id: str
    revision: int | None
    check: str  # revision, double_booking, before_repair, makespan, false_failure
    message: str
    # double_booking: "done" when one of the two is a done task (whose published interval may be the
    # plan's, not what it really took), "live" when both are still to finish: two kinds of mistake.
    among: str = ""

    def to_json(self) -> dict:
        return {"mission_id": self.mission_id, "revision": self.revision, "check": self.check, "message": self.message,
                **({"among": self.among} if self.among else {})}


def _num(x) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) else None


def _held(tasks: list[dict]) -> list[dict]:
    return [t for t in tasks if t.get("status") not in ENDED]


def _double_bookings(mission: str, revision, tasks: list[dict]) -> list[Problem]:
    by_agent: dict[str, list[dict]] = defaultdict(list)
    for t in _held(tasks):
        by_agent[t.get("agent_id")].append(t)
    out = []
    for agent, mine in sorted(by_agent.items(), key=lambda kv: str(kv[0])):
        mine.sort(key=lambda t: (_num(t.get("planned_start_s")) or 0.0, _num(t.get("planned_end_s")) or 0.0))
        for a, b in zip(mine, mine[1:]):
            a_end, b_start = _num(a.get("planned_end_s")), _num(b.get("planned_start_s"))
            if a_end is not None and b_start is not None and b_start < a_end - TOLERANCE_S:
                out.append(Problem(mission, revision, "double_booking",
                                   f"{agent} is double-booked: {a.get('task_id')} ({a.get('status')}) "
                                   f"[{a.get('planned_start_s')}, {a_end}) overlaps {b.get('task_id')} ({b.get('status')}) "
                                   f"[{b_start}, {b.get('planned_end_s')}) by {a_end - b_start:.3f} s",
                                   among="done" if "done" in (a.get("status"), b.get("status")) else "live"))
    return out


def _before_repair(mission: str, revision, replan: dict, tasks: list[dict]) -> tuple[list[Problem], bool]:
    """(problems, checkable): checkable only when the replan says when it takes effect."""
    plan_time = _num(replan.get("plan_time_s"))
    if plan_time is None:
        return [], False
    early = [t for t in tasks if t.get("status") == "waiting"
             and (_num(t.get("planned_start_s")) or 0.0) < plan_time - TOLERANCE_S]
    return [Problem(mission, revision, "before_repair",
                    f"waiting task {t.get('task_id')} of {t.get('agent_id')} is planned to start at "
                    f"{t.get('planned_start_s')} s, before the repair takes effect at plan_time_s {plan_time} s")
            for t in early], True


def _makespan(mission: str, revision, replan: dict, tasks: list[dict]) -> list[Problem]:
    reported = _num(replan.get("makespan_after_s"))
    ends = [e for e in (_num(t.get("planned_end_s")) for t in _held(tasks)) if e is not None]
    last = max(ends, default=0.0)
    if reported is None or abs(reported - last) > TOLERANCE_S:
        return [Problem(mission, revision, "makespan",
                        f"makespan_after_s is {replan.get('makespan_after_s')} but the last planned end of the tasks "
                        f"neither cancelled nor failed is {last:.3f} s")]
    return []


def check_update(update: dict, last_revision: int | None, *, gap_excused: bool = False) -> tuple[list[Problem], bool]:
    """The problems of one plan_update, given the revision last received for its mission (None: the
    first one heard, which must be 1); and whether the waiting-before-repair check could be made."""
    mission = str(update.get("mission_id"))
    revision = update.get("revision")
    replan = update.get("replan") if isinstance(update.get("replan"), dict) else {}
    tasks = [t for t in update.get("tasks") or [] if isinstance(t, dict)]
    problems = []
    expected = 1 if last_revision is None else last_revision + 1
    if not isinstance(revision, int) or isinstance(revision, bool):
        problems.append(Problem(mission, None, "revision", f"revision {revision!r} is not an integer"))
    elif revision != expected and not (gap_excused and revision > expected):
        after = "as the first revision heard" if last_revision is None else f"after revision {last_revision}"
        problems.append(Problem(mission, revision, "revision", f"revision {revision} came {after} (expected {expected})"))
    problems += _double_bookings(mission, revision, tasks)
    late, checkable = _before_repair(mission, revision, replan, tasks)
    problems += late
    problems += _makespan(mission, revision, replan, tasks)
    return problems, checkable


# --- where a block is ------------------------------------------------------------------------------

def _cell_center(layout: dict, cell) -> tuple[float, float]:
    """docs/protocol.md, world_layout: the centre of [col, row]."""
    cols, rows, pitch = layout["cols"], layout["rows"], layout["cell_pitch_m"]
    ox, oy = layout.get("origin_m") or (0.0, 0.0)
    col, row = cell
    return ox + (col - (cols - 1) / 2) * pitch, oy + ((rows - 1) / 2 - row) * pitch


def on_cell(pose: dict, cell, layout: dict | None) -> bool:
    """Does this block_pose put its block on `cell`, by the protocol's completion rule (centre within
    a quarter pitch of the cell's, resting on the table within 1.5 cm, upright within 15 degrees)?
    Without the layout, the pose's own `cell` field is all there is."""
    if cell is None:
        return False
    if layout is None:
        return list(pose.get("cell") or []) == list(cell)
    try:
        x, y, z = (float(v) for v in pose["position_m"])
        w, qx, qy, qz = (float(v) for v in pose.get("quaternion_wxyz") or (1, 0, 0, 0))
        size = next((b.get("size_m", 0.04) for b in layout.get("blocks", []) if b.get("id") == pose.get("block_id")), 0.04)
        cx, cy = _cell_center(layout, cell)
    except (KeyError, TypeError, ValueError):
        return False
    norm = w * w + qx * qx + qy * qy + qz * qz or 1.0
    up = 1.0 - 2.0 * (qx * qx + qy * qy) / norm   # z of the block's own z axis
    return (math.dist((x, y), (cx, cy)) <= layout["cell_pitch_m"] / 4 and abs(z - size / 2) <= 0.015
            and up >= UPRIGHT_COS)


# --- the checker --------------------------------------------------------------------------------


@dataclass
class _Mission:
    last_revision: int | None = None
    last_seen: float | None = None
    tasks: dict[str, dict] = field(default_factory=dict)     # task id -> the task in the last revision
    done: dict[str, float] = field(default_factory=dict)     # wire id -> when its done was heard
    failed: set[str] = field(default_factory=set)            # wire ids the agent itself reported failed
    events: int = 0


class PlanChecker:
    """Everything heard, in the order heard; each plan_update is checked against what came before it."""

    def __init__(self, layout: dict | None = None):
        self.layout = layout
        self.missions: dict[str, _Mission] = defaultdict(_Mission)
        self.poses: dict[str, dict] = {}            # block id -> its last pose
        self.outages: list[tuple[float, float]] = []  # the observer's own link down, (from, to)
        self.problems: list[Problem] = []
        self.revisions = 0
        self.revisions_failed = 0
        self.not_checkable = 0
        self.excused_gaps = 0
        self.false_failures: list[Problem] = []
        self.unreadable = 0

    def _cut_off(self, since: float | None, now: float) -> bool:
        return since is not None and any(start <= now and end >= since for start, end in self.outages)

    def event(self, event: dict, at: float | None = None) -> None:
        at = time.monotonic() if at is None else at
        m = self.missions[str(event.get("mission_id"))]
        m.events += 1
        wire = str(event.get("task_id"))
        if event.get("event") == "done":
            m.done.setdefault(wire, at)
        elif event.get("event") == "failed" and event.get("reason") != "cancelled":
            m.failed.add(wire)

    def pose(self, pose: dict, at: float | None = None) -> None:
        if isinstance(pose.get("block_id"), str):
            self.poses[pose["block_id"]] = pose

    def plan(self, update: dict, at: float | None = None) -> list[Problem]:
        at = time.monotonic() if at is None else at
        mission_id = str(update.get("mission_id"))
        m = self.missions[mission_id]
        excused = self._cut_off(m.last_seen, at)
        problems, checkable = check_update(update, m.last_revision, gap_excused=excused)
        revision = update.get("revision")
        if excused and isinstance(revision, int) and m.last_revision is not None and revision > m.last_revision + 1:
            self.excused_gaps += 1
        replan = update.get("replan") if isinstance(update.get("replan"), dict) else {}
        tasks = [t for t in update.get("tasks") or [] if isinstance(t, dict)]
        if replan.get("reason") == "task_failed":
            false = self._false_failures(mission_id, m, revision, tasks)
            self.false_failures += false
            problems_all = problems + false
        else:
            problems_all = problems
        self.revisions += 1
        self.revisions_failed += bool(problems)
        self.not_checkable += not checkable
        self.problems += problems
        if isinstance(revision, int) and not isinstance(revision, bool):
            m.last_revision = revision  # the order received is the order checked: one wrong step counts once
        m.last_seen = at
        m.tasks.update({str(t.get("task_id")): t for t in tasks})
        return problems_all

    def _false_failures(self, mission_id: str, m: _Mission, revision, tasks: list[dict]) -> list[Problem]:
        """Attempts this repair withdrew (the task's attempt went up, or it is failed) whose agent
        said done and whose block the bus already showed on the task's cell."""
        out = []
        for t in tasks:
            if t.get("kind", "place") != "place":
                continue  # a clear puts its block in a stock, on no cell
            task_id, attempt = str(t.get("task_id")), int(t.get("attempt") or 1)
            previous = m.tasks.get(task_id, {})
            before = int(previous.get("attempt") or 1)
            withdrawn = list(range(before, attempt)) + ([attempt] if t.get("status") == "failed" else [])
            # A retry may draw another block: the one the withdrawn attempt carried is the previous revision's.
            blocks = [b for b in dict.fromkeys((previous.get("block_id"), t.get("block_id"))) if isinstance(b, str)]
            for a in withdrawn:
                wire = task_id if a == 1 else f"{task_id}.{a}"
                if wire not in m.done or wire in m.failed:
                    continue
                placed = [(b, self.poses[b]) for b in blocks if b in self.poses
                          and on_cell(self.poses[b], t.get("cell"), self.layout)]
                for block, pose in placed[:1]:
                    out.append(Problem(mission_id, revision if isinstance(revision, int) else None, "false_failure",
                                       f"{wire} was failed by revision {revision} although {previous.get('agent_id') or t.get('agent_id')} "
                                       f"reported it done and block {block} was already seen on "
                                       f"{t.get('cell')} at {[round(v, 3) for v in pose.get('position_m', [])]}"))
        return out

    def summary(self) -> dict:
        return {
            "revisions": self.revisions, "revisions_failed": self.revisions_failed,
            "plan_time_not_checkable": self.not_checkable, "false_failures": len(self.false_failures),
            "excused_gaps": self.excused_gaps, "outages": len(self.outages), "unreadable": self.unreadable,
            "events": sum(m.events for m in self.missions.values()), "poses": len(self.poses),
            "problems": [p.to_json() for p in self.problems + self.false_failures],
        }


# --- the Zenoh side ------------------------------------------------------------------------------


def _config(endpoint: str):
    import zenoh

    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    return conf


class BusObserver:
    """A client session of its own on a run's router, feeding a PlanChecker. `hooks` are called with
    each task event (as a dict) on Zenoh's thread: the soak uses them to time its kills."""

    def __init__(self, endpoint: str, *, open_timeout_s: float = 60.0, alive: Callable[[], bool] = lambda: True):
        import zenoh

        self.checker = PlanChecker()
        self.hooks: list[Callable[[dict], None]] = []
        self.lock = threading.Lock()
        self.early = False   # heard an agent's token come up live: it was there before any plan existed
        self.heard: list[tuple[float, str, dict]] = []   # everything, for the post-mortem of a run that went wrong
        deadline = time.monotonic() + open_timeout_s
        while True:  # a client cannot open without a live router: retry until it answers
            try:
                self.session = zenoh.open(_config(endpoint))
                break
            except Exception:  # zenoh raises its own ZError
                if time.monotonic() > deadline or not alive():
                    raise TimeoutError(f"no Zenoh router answered on {endpoint} within {open_timeout_s:g} s") from None
                time.sleep(0.1)
        self._handles = [
            self.session.declare_subscriber("tessera/missions/*/plan", self._on_plan),
            self.session.declare_subscriber("tessera/missions/*/events/*", self._on_event),
            self.session.declare_subscriber("tessera/world/blocks/**", self._on_pose),
            self.session.liveliness().declare_subscriber("tessera/agents/*/alive/**", self._on_alive),
        ]
        self._stop = threading.Event()
        self._watch = threading.Thread(target=self._watch_link, daemon=True, name="observer-link")
        self._watch.start()

    def _read(self, sample) -> dict | None:
        try:
            data = json.loads(sample.payload.to_bytes())
        except (ValueError, UnicodeDecodeError):
            data = None
        if not isinstance(data, dict):
            with self.lock:
                self.checker.unreadable += 1
            return None
        with self.lock:
            self.heard.append((time.monotonic(), str(sample.key_expr), data))
        return data

    def _on_plan(self, sample) -> None:
        if (data := self._read(sample)) is not None and data.get("type") == "plan_update":
            with self.lock:
                self.checker.plan(data, time.monotonic())

    def _on_event(self, sample) -> None:
        if (data := self._read(sample)) is not None and data.get("type") == "task_event":
            with self.lock:
                self.checker.event(data, time.monotonic())
            for hook in list(self.hooks):
                hook(data)

    def _on_pose(self, sample) -> None:
        if (data := self._read(sample)) is not None and data.get("type") == "block_pose":
            with self.lock:
                self.checker.pose(data, time.monotonic())

    def _on_alive(self, sample) -> None:
        import zenoh

        if sample.kind == zenoh.SampleKind.PUT:
            self.early = True

    def fetch_layout(self, timeout_s: float = 3.0) -> dict | None:
        """The table's layout from the planner's queryable, for the on-cell rule."""
        for reply in self.query("tessera/world/layout", timeout_s):
            if reply.get("type") == "world_layout":
                with self.lock:
                    self.checker.layout = reply
                return reply
        return None

    def query(self, key: str, timeout_s: float = 3.0) -> list[dict]:
        out = []
        for reply in self.session.get(key, timeout=timeout_s):
            if reply.ok is None:
                continue
            try:
                out.append(json.loads(reply.ok.payload.to_bytes()))
            except ValueError:
                continue
        return [r for r in out if isinstance(r, dict)]

    def publish(self, key: str, payload: dict, *, heard_within_s: float = 0.0) -> bool:
        """Put `payload` on `key`. With `heard_within_s`, first wait (that long at most) until a
        subscriber matches the key: a put nobody matches is lost, as while the clients of a restarted
        router reconnect one by one. True if a subscriber matched it."""
        publisher = self.session.declare_publisher(key)
        try:
            deadline = time.monotonic() + heard_within_s
            while not (matched := publisher.matching_status.matching) and time.monotonic() < deadline:
                time.sleep(0.02)
            publisher.put(json.dumps(payload))
            return matched
        finally:
            publisher.undeclare()

    def connected(self) -> bool:
        try:
            return any(True for _ in self.session.info.routers_zid())
        except Exception:  # a closed session has no routers
            return False

    def _watch_link(self) -> None:
        """The observer's own outages, so that a revision published while it was cut off is not
        taken for one the planner skipped."""
        down_since = None
        while not self._stop.wait(0.05):
            up = self.connected()
            if not up and down_since is None:
                down_since = time.monotonic()
            elif up and down_since is not None:
                with self.lock:
                    self.checker.outages.append((down_since, time.monotonic() + RECONNECT_MARGIN_S))
                down_since = None
        if down_since is not None:
            with self.lock:
                self.checker.outages.append((down_since, time.monotonic()))

    def summary(self) -> dict:
        with self.lock:
            return {**self.checker.summary(), "observer_early": self.early}

    def dump(self, path) -> None:
        """What was heard, one JSON line each: seconds since the first, key, payload."""
        with self.lock:
            heard = list(self.heard)
        t0 = heard[0][0] if heard else 0.0
        with open(path, "w") as f:
            for at, key, data in heard:
                f.write(json.dumps({"t": round(at - t0, 4), "key": key, "data": data}) + "\n")

    def close(self) -> None:
        self._stop.set()
        self._watch.join(timeout=2)
        for handle in reversed(self._handles):
            try:
                handle.undeclare()
            except Exception:  # undeclaring on a session whose router is gone may fail; closing must not
                pass
        self.session.close()

    def __enter__(self) -> BusObserver:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
