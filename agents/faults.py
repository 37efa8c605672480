"""Faults to inject into a run, for the demo, the tests and the benchmark: `KIND:ARGS@WHEN`.

    kill:AGENT                 SIGKILL that agent's worker
    slow:AGENT:FACTOR          from then on the agent takes FACTOR times its planned durations
    drop:AGENT                 its next grasp fails and the block falls
    remove:COL,ROW             a person takes the block on that cell back to a stock (or does so as
                               soon as the cell is filled: the fault waits, and says so)
    takeover:AGENT:COL,ROW     the person AGENT puts a stock block on a target cell the plan gave
                               to someone else
    add:COL,ROW                a stray block appears on a cell outside the target
    intrude:PERSON:COL,ROW     the simulated person PERSON reaches into that cell (an arm's, say: the
                               safety monitor slows or stops the arm, docs/safety.md), holds a
                               moment and takes the hand back; it moves no block
    intrude:PERSON:COL,ROW:HOLDs  the same, but the hand is left over the cell, up to HOLD seconds, while
                               the person is idle (made once they are): until the planner gives them
                               work or asks them to step back (a lasting protective stop, docs/safety.md)

WHEN is `Ns` (mission-clock seconds) or `Ndone` (right after the Nth task is done). slow, drop and
intrude reach the simulated worker on its sim-only key `tessera/sim/faults/{agent}`; a person's moves are
published as the `block_pose` the table's sensing (or that person's tablet) would report; kill is
the caller's (it owns the processes). The injector reads the run through a `RunView` (the
planner's side implements it: planner_service/execution/run_view.py) and writes only to the bus,
like the simulated workers beside it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from .bus import Bus
from .protocol import BlockPose, Keys, SimFault, WorldLayout, encode
from .world_source import sim_world

__all__ = ["FaultInjector", "FaultRecord", "FaultSpec", "RunView", "parse_fault"]

Cell = tuple[int, int]
Point = tuple[float, float]


class RunView(Protocol):
    """What the injector reads of a running mission."""

    def now_s(self) -> float: ...                         # the mission clock
    def done_count(self) -> int: ...                      # tasks done so far
    def target_cells(self) -> list[Cell]: ...
    def occupied(self) -> dict[Cell, list[str]]: ...      # cell -> blocks resting on it
    def free_blocks(self) -> list[str]: ...               # resting off the grid
    def block_xy(self, block_id: str) -> Point: ...
    def free_slots(self) -> list[Point]: ...              # stock slots no block and no clear under way takes
    def moving_blocks(self) -> set[str]: ...              # blocks of tasks under way
    def sent_blocks(self) -> set[str]: ...                # blocks of tasks sent to an agent
    def reserved_blocks(self) -> set[str]: ...            # blocks some unfinished task counts on
    def place_task(self, cell: Cell) -> tuple[bool, str] | None: ...  # (not started yet, its agent), if any

KINDS = ("kill", "slow", "drop", "remove", "takeover", "add", "intrude")
_CELL = r"(\d+),(\d+)"
_PATTERNS = {
    "kill": re.compile(r"kill:([A-Za-z][\w-]*)"),
    "slow": re.compile(r"slow:([A-Za-z][\w-]*):(\d+(?:\.\d+)?)"),
    "drop": re.compile(r"drop:([A-Za-z][\w-]*)"),
    "remove": re.compile(rf"remove:{_CELL}"),
    "takeover": re.compile(rf"takeover:([A-Za-z][\w-]*):{_CELL}"),
    "add": re.compile(rf"add:{_CELL}"),
    "intrude": re.compile(rf"intrude:([A-Za-z][\w-]*):{_CELL}(?::(\d+(?:\.\d+)?)s)?"),
}
_WHEN = re.compile(r"(\d+(?:\.\d+)?)(s|done)")


@dataclass(frozen=True)
class FaultSpec:
    text: str
    kind: str
    agent: str | None = None
    cell: Cell | None = None
    factor: float = 1.0
    at_s: float | None = None       # mission-clock seconds
    after_done: int | None = None   # right after this many tasks are done
    hold_s: float | None = None     # intrude: the hand left over the cell this long at most (None: a moment's hold)


def parse_fault(text: str) -> FaultSpec:
    """A FaultSpec, or ValueError saying what a good one looks like."""
    what, _, when = text.strip().partition("@")
    kind = what.split(":", 1)[0]
    usage = "expected KIND:ARGS@WHEN, e.g. kill:r1@3done, slow:h1:3@1done, drop:r1@0s, remove:2,3@10s, " \
            "takeover:h1:4,0@2done, add:6,1@5s, intrude:h1:3,2@4s"
    if kind not in KINDS:
        raise ValueError(f"unknown fault kind {kind!r} in {text!r} (kinds: {', '.join(KINDS)}); {usage}")
    match, timing = _PATTERNS[kind].fullmatch(what), _WHEN.fullmatch(when)
    if match is None or timing is None:
        raise ValueError(f"cannot read the fault {text!r}: {usage}")
    groups = match.groups()
    agent = groups[0] if kind in ("kill", "slow", "drop", "takeover", "intrude") else None
    hold_s = float(groups[3]) if kind == "intrude" and groups[3] is not None else None
    if kind == "intrude":
        groups = groups[:3]
    cell = (int(groups[-2]), int(groups[-1])) if kind in ("remove", "add", "takeover", "intrude") else None
    factor = float(groups[1]) if kind == "slow" else 1.0
    if hold_s is not None and not 0 < hold_s <= 600:
        raise ValueError(f"the hold in {text!r} must be more than 0 s and at most 600 s")
    if kind == "slow" and factor <= 0:
        raise ValueError(f"the slow factor in {text!r} must be positive")
    value, unit = float(timing.group(1)), timing.group(2)
    return FaultSpec(text=text.strip(), kind=kind, agent=agent, cell=cell, factor=factor,
                     at_s=value if unit == "s" else None, after_done=int(value) if unit == "done" else None,
                     hold_s=hold_s)


@dataclass
class FaultRecord:
    spec: str
    at_s: float | None = None       # when it was applied (mission clock)
    due_s: float | None = None      # when its time came; later than at_s only for a fault that waited
    applied: bool = False
    note: str = ""
    waited_for: str = ""            # what it waited for, in words, when it could not be applied at once

    def to_json(self) -> dict:
        return {"spec": self.spec, "at_s": None if self.at_s is None else round(self.at_s, 3),
                "due_s": None if self.due_s is None else round(self.due_s, 3), "applied": self.applied,
                "note": self.note, "waited_for": self.waited_for}

    def describe(self) -> str:
        when = f" at {self.at_s:.1f} s" if self.at_s is not None else ""
        waited = ""
        if self.waited_for and self.due_s is not None:
            waited = f"; due at {self.due_s:.1f} s, it waited until {self.waited_for}"
        return f"fault {self.spec}: {'applied' if self.applied else 'not applied'}{when} ({self.note}{waited})"


class FaultInjector:
    """A dispatcher hook: applies each fault once, when its time comes (or, for one that needs
    something first, as soon as it can, saying what it waited for)."""

    def __init__(self, bus: Bus, specs: list[FaultSpec], *, kill: Callable[[str], bool], layout: WorldLayout):
        self.bus, self.kill = bus, kill
        self.world = sim_world(layout)
        self.agents = {a.id: a for a in layout.agents}
        self.sizes = {b.id: b.size_m for b in layout.blocks}
        self.pending = list(specs)
        self.records = {spec.text: FaultRecord(spec.text) for spec in specs}

    def __call__(self, run: RunView) -> None:
        done, now = run.done_count(), run.now_s()
        for spec in list(self.pending):
            due = (spec.at_s is not None and now >= spec.at_s) or (spec.after_done is not None and done >= spec.after_done)
            if not due:
                continue
            record = self.records[spec.text]
            record.due_s = now if record.due_s is None else record.due_s
            outcome = self._apply(spec, run)
            if outcome is None:  # not yet possible (remove: the cell is still empty): try again later
                record.waited_for = record.waited_for or self._waiting(spec)
                continue
            record.at_s, (record.applied, record.note) = now, outcome
            if record.waited_for:
                record.waited_for = f"{record.waited_for.removeprefix('for ')} ({now - record.due_s:.1f} s later)"
            self.pending.remove(spec)

    @staticmethod
    def _waiting(spec: FaultSpec) -> str:
        return f"[{spec.cell[0]}, {spec.cell[1]}] was filled" if spec.kind == "remove" else "it became possible"

    def finish(self) -> list[FaultRecord]:
        """The faults as they went; those never due or never possible say so."""
        for spec in self.pending:
            record = self.records[spec.text]
            if record.due_s is not None and spec.kind == "remove":
                record.note = record.note or f"its time came at {record.due_s:.1f} s, but [{spec.cell[0]}, {spec.cell[1]}] " \
                                             "never held a block it could take before the run ended"
                record.waited_for = ""
            record.note = record.note or "its time never came before the run ended"
        return list(self.records.values())

    # --- each kind --------------------------------------------------------------------------

    def _apply(self, spec: FaultSpec, run: RunView) -> tuple[bool, str] | None:
        if spec.kind == "kill":
            return (True, f"killed {spec.agent}") if self.kill(spec.agent) else (False, f"no worker {spec.agent} to kill")
        if spec.kind in ("slow", "drop"):
            self.bus.publish(Keys.faults(spec.agent), encode(SimFault(agent_id=spec.agent, kind=spec.kind,
                                                                      factor=spec.factor)))
            return True, f"sent {spec.kind} to {spec.agent}"
        if not self.world.contains(spec.cell):
            return False, f"cell [{spec.cell[0]}, {spec.cell[1]}] is outside the grid"
        if spec.kind == "intrude":
            return self._intrude(spec)
        if spec.kind == "remove":
            return self._remove(spec, run)
        if spec.kind == "takeover":
            return self._takeover(spec, run)
        return self._add(spec, run)

    def _put(self, block_id: str, xy, moved_by: str, cell: Cell | None) -> None:
        # What happened on the table, as its sensing sees it: on the observer's key, naming who moved it.
        self.bus.publish(Keys.block(block_id, Keys.OBSERVER), encode(BlockPose(
            block_id=block_id, position_m=(xy[0], xy[1], self.sizes[block_id] / 2), quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
            moved_by=moved_by, cell=cell, sim_time_s=0.0)))

    def _spare_block(self, run: RunView, near) -> str | None:
        """A block lying free that no task counts on, nearest `near`; else one only a waiting task wants."""
        free = run.free_blocks()
        reserved, sent = run.reserved_blocks(), run.sent_blocks()
        spare = [b for b in free if b not in reserved] or [b for b in free if b not in sent]
        return min(spare, key=lambda b: (math.dist(run.block_xy(b), near), b)) if spare else None

    def _remove(self, spec: FaultSpec, run: RunView) -> tuple[bool, str] | None:
        blocks = run.occupied().get(spec.cell)
        if not blocks:
            return None
        moving = run.moving_blocks()
        slots = run.free_slots()
        block = next((b for b in blocks if b not in moving), None)
        if block is None or not slots:
            return None
        xy = min(slots, key=lambda s: math.dist(s, run.block_xy(block)))
        self._put(block, xy, Keys.OBSERVER, None)
        return True, f"took block {block} off [{spec.cell[0]}, {spec.cell[1]}] back to the stock"

    def _takeover(self, spec: FaultSpec, run: RunView) -> tuple[bool, str]:
        cell = spec.cell
        if cell not in run.target_cells():
            return False, f"[{cell[0]}, {cell[1]}] is not a target cell"
        task = run.place_task(cell)
        if task is None or not task[0]:
            return False, f"too late: [{cell[0]}, {cell[1]}] was already being placed or done"
        person = self.agents.get(spec.agent)
        block = self._spare_block(run, person.base_m if person else self.world.cell_center_m(cell))
        if block is None:
            return False, "no free block to take over with"
        self._put(block, self.world.cell_center_m(cell), spec.agent, cell)
        return True, f"{spec.agent} put block {block} on [{cell[0]}, {cell[1]}] (planned for {task[1]})"

    def _intrude(self, spec: FaultSpec) -> tuple[bool, str]:
        person = self.agents.get(spec.agent)
        if person is None or person.kind != "human":
            return False, f"{spec.agent} is not a person of this world: only a person's hand intrudes"
        cell = spec.cell
        self.bus.publish(Keys.faults(spec.agent), encode(SimFault(agent_id=spec.agent, kind="intrude", cell=cell,
                                                                  hold_s=spec.hold_s)))
        xy = self.world.cell_center_m(cell)
        short = math.dist(person.base_m, xy) - person.reach_m
        reach = f" (as far as {spec.agent} reaches: {short:.2f} m short of its centre)" if short > 0 else ""
        held = "" if spec.hold_s is None else f", the hand left there up to {spec.hold_s:g} s once idle"
        return True, f"{spec.agent} reached into [{cell[0]}, {cell[1]}]{reach}{held}"

    def _add(self, spec: FaultSpec, run: RunView) -> tuple[bool, str]:
        cell = spec.cell
        if cell in run.target_cells():
            return False, f"[{cell[0]}, {cell[1]}] is a target cell; add puts a block on a cell outside the target"
        if run.occupied().get(cell):
            return False, f"[{cell[0]}, {cell[1]}] already holds a block"
        block = self._spare_block(run, self.world.cell_center_m(cell))
        if block is None:
            return False, "no free block to add"
        self._put(block, self.world.cell_center_m(cell), Keys.OBSERVER, cell)
        return True, f"block {block} appeared on [{cell[0]}, {cell[1]}]"
