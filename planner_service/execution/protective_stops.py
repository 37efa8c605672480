"""The planner hears the safety monitor (issue 25, docs/safety.md): what each change of an arm's
commanded mode means for the plan.

- A protective stop is a delay. When it is lifted, the time the arm was held is added to the task it
  had under way, and the plan is shifted (same agents, same order, the times moved), as for a task
  running late; a stop shorter than NOTICED_S changes nothing (the plan's slack absorbs it).
- A cell contested again is the person's. The cell the person reached for is the one under their
  hand when the stop began; the second reach (a stop at least SAME_REACH_S after the last one
  counted: an arm that creeps on and stops again under the same hand is one reach) over the same
  cell of the same arm (FlexHRC's takeover,
  the LTL seed's human interference: someone who keeps reaching for a cell means to do it) gives
  that cell's task to that person, if the person can do it and the arm has not started it. A task
  under way is finished by the arm once the person has left.

The dispatcher feeds it the commands that changed a mode (safety_watch.SafetyWatch.take_changes)
and carries out the `Change` it returns; nothing here touches the bus.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from agents.protocol import SafetyCommand
from planner_service.domain.world import Cell, World

from .adaptation import Adaptation, Change

__all__ = ["CONTESTED_AFTER", "NOTICED_S", "SAME_REACH_S", "ProtectiveStops"]

log = logging.getLogger("tessera.dispatcher")

NOTICED_S = 0.5  # plan s: a stop held shorter than this is no revision
CONTESTED_AFTER = 2  # reaches over one cell of one arm, by one person, before that cell is the person's
# plan s: a stop over the same cell this soon after the last one counted is the same reach (an arm
# that creeps on and stops again while the hand is still there)
SAME_REACH_S = 3.0


class ProtectiveStops:
    def __init__(self, world: World, adaptation: Adaptation, now_s: Callable[[], float]):
        self.world, self.adaptation, self.now_s = world, adaptation, now_s
        self.held_since: dict[str, float] = {}  # arm -> plan s its protective stop began
        self.contested: dict[tuple[str, Cell, str], int] = {}  # (arm, cell, person) -> reaches over it
        self._counted_at: dict[tuple[str, Cell, str], float] = {}  # ... -> plan s of the last stop counted
        self.given: list[tuple[Cell, str]] = []  # (cell, person) re-allocated, in order

    def heard(self, command: SafetyCommand, hands: list[tuple[float, float, float]]) -> Change:
        """One change of `command.arm_id`'s mode; `hands`: its person's hands' centres then."""
        arm = command.arm_id
        if command.mode == "stop":
            self.held_since.setdefault(arm, self.now_s())
            return self._contest(arm, command.person, hands)
        if arm not in self.held_since:
            return Change()
        held_s = self.now_s() - self.held_since.pop(arm)
        if held_s < NOTICED_S:
            return Change()
        who = f" ({command.person} near)" if command.person else ""
        return self.adaptation.protective_stop(arm, held_s, f"{arm} held {held_s:.1f} s by a protective stop{who}")

    def _contest(self, arm: str, person: str | None, hands: list[tuple[float, float, float]]) -> Change:
        if person is None:
            return Change()  # a stop for want of a pose: nobody reached for anything
        # A hand within half a pitch of a cell's centre is over that cell.
        under = {c for h in hands if (c := self.world.grid.cell_at((h[0], h[1]), self.world.grid.cell_pitch_m / 2)) is not None}
        change = Change()
        for record in self.adaptation.state.unfinished():
            if record.agent_id != arm or record.cell is None or tuple(record.cell) not in under:
                continue
            key = (arm, tuple(record.cell), person)
            now = self.now_s()
            if now - self._counted_at.get(key, -1e18) < SAME_REACH_S:
                continue
            self._counted_at[key] = now
            self.contested[key] = self.contested.get(key, 0) + 1
            if self.contested[key] < CONTESTED_AFTER:
                continue
            detail = f"{person} reached for {list(record.cell)} again ({self.contested[key]} reaches stopped {arm} over it)"
            given = self.adaptation.contested(record, person, detail)
            if given.repair is not None:
                self.given.append((tuple(record.cell), person))
                log.info("%s: re-allocating %s to %s", detail, record.task_id, person)
            change = change.merge(given)
        return change
