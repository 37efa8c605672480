"""A task's identity and its one wire codec (`TaskRef`), part of the Zenoh protocol (protocol.py
re-exports it). A module of its own because planning reads task ids too, and `tessera plan` should
not pay for building every payload model of the protocol (tests/test_startup.py)."""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Literal

__all__ = ["TaskRef"]


@dataclass(frozen=True)
class TaskRef:
    """A task's identity, and its one wire codec: `place_{col}_{row}` puts a block on a cell,
    `clear_{block}` takes a block off a cell it should not be on; `-{round}` is the round-th task
    of that kind for the same cell or block in a mission (a cell emptied after it was placed is
    placed again), and `.{attempt}` the attempt-th time the task goes out to an agent (a retry, or
    another agent after a repair), so that an agent never takes a new attempt for one it finished.
    Nothing else reads meaning out of a task id."""

    kind: Literal["place", "clear"]
    cell: tuple[int, int] | None = None  # place: the target cell
    block: str | None = None             # clear: the block
    round: int = 1
    attempt: int = 1

    _WIRE = re.compile(r"^(?:place_(?P<col>[0-9]+)_(?P<row>[0-9]+)|clear_(?P<block>[A-Za-z0-9][A-Za-z0-9_]*))"
                       r"(?:-(?P<round>[1-9][0-9]*))?(?:\.(?P<attempt>[1-9][0-9]*))?$")

    @classmethod
    def place(cls, cell: tuple[int, int], round: int = 1) -> TaskRef:
        return cls("place", (int(cell[0]), int(cell[1])), None, round)

    @classmethod
    def clear(cls, block: str, round: int = 1) -> TaskRef:
        return cls("clear", None, block, round)

    @classmethod
    def parse(cls, wire: str) -> TaskRef:
        """The TaskRef a wire id stands for; ValueError for a string that is not one."""
        m = cls._WIRE.match(wire)
        if m is None:
            raise ValueError(f"{wire!r} is not a task id (place_COL_ROW or clear_BLOCK, then -ROUND, .ATTEMPT)")
        round_, attempt = int(m["round"] or 1), int(m["attempt"] or 1)
        if m["block"] is not None:
            return cls("clear", None, m["block"], round_, attempt)
        return cls("place", (int(m["col"]), int(m["row"])), None, round_, attempt)

    @classmethod
    def parse_or_none(cls, wire: str) -> TaskRef | None:
        try:
            return cls.parse(wire)
        except ValueError:
            return None

    @property
    def task_id(self) -> str:
        """The id of the task in the plan, whatever the attempt."""
        base = f"place_{self.cell[0]}_{self.cell[1]}" if self.kind == "place" else f"clear_{self.block}"
        return base if self.round == 1 else f"{base}-{self.round}"

    @property
    def wire(self) -> str:
        """What goes out to the agent, and comes back in its events."""
        return self.task_id if self.attempt == 1 else f"{self.task_id}.{self.attempt}"

    def next_attempt(self) -> TaskRef:
        return replace(self, attempt=self.attempt + 1)

    def next_round(self) -> TaskRef:
        return replace(self, round=self.round + 1, attempt=1)
