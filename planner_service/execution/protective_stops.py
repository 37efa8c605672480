"""The planner hears the safety monitor (issue 25, docs/safety.md): what each change of an arm's
commanded mode means for the plan.

- A protective stop is a delay. When it is lifted, the time the arm was held is added to the task it
  had under way, and the plan is shifted (same agents, same order, the times moved), as for a task
  running late; a stop shorter than NOTICED_S changes nothing (the plan's slack absorbs it).
- A cell contested again is the person's. A reach is a hand of the person who stopped the arm
  coming over one of the arm's cells (within half a pitch of its centre) while the arm is held;
  it ends when no hand of theirs is over that cell. The second reach for the same cell of the same
  arm (CONTESTED_AFTER; FlexHRC's takeover, the LTL seed's human interference: someone who keeps
  reaching for a cell means to do it) gives that cell's task to that person, if the person can do
  it and the arm has not started it. A task under way is finished by the arm once the person has
  left.
- A lasting stop is re-planned. An arm creeping towards a person at rest stops once no speed fits,
  and the stop is lifted only once the separation clears its hysteresis: if neither moves it lasts
  for good (docs/safety.md, "A lasting stop"). A stop held LASTING_S plan seconds while its person
  has no task under way gives the arm's first not-started task that person can do to them (the
  contested path: the person then moves, and the stop lifts); if there is none (the arm's last
  task is under way), the person is asked, once per stop, to step back (`Change.asks`: a
  `step_back` message to the person, which the simulated person obeys, and a `step_back` event on
  the mission's stream). A task under way is never taken from an arm: held mid-path with its block
  in its gripper, it cannot put the block back without moving through the same protective field
  that stops it, and nobody else can finish a move whose block it holds; the stop is lifted only
  by the person leaving, so the person is asked to.

The dispatcher feeds it the commands that changed a mode (safety_watch.SafetyWatch.take_changes)
and, on every turn of its loop, where the people's hands are (`watch`); it carries out the
`Change`s returned. Nothing here touches the bus.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from agents.protocol import SafetyCommand
from planner_service.domain.world import Cell, World

from .adaptation import Adaptation, Change
from .tasks import ACTIVE

__all__ = ["CONTESTED_AFTER", "LASTING_S", "NOTICED_S", "ProtectiveStops"]

log = logging.getLogger("tessera.dispatcher")

NOTICED_S = 0.5  # plan s: a stop held shorter than this is no revision
CONTESTED_AFTER = 2  # reaches over one cell of one arm, by one person, before that cell is the person's
# plan s a stop may last while its person is idle before it is re-planned: longer than a reach's
# hold and a stop's ordinary ramp back (about a second or two), short beside a mission's minutes.
LASTING_S = 3.0

Hands = list[tuple[float, float, float]]


class ProtectiveStops:
    def __init__(self, world: World, adaptation: Adaptation, now_s: Callable[[], float]):
        self.world, self.adaptation, self.now_s = world, adaptation, now_s
        self.held_since: dict[str, float] = {}  # arm -> plan s its protective stop began
        self.held_by: dict[str, str] = {}  # arm -> the person its stop is for
        self.contested: dict[tuple[str, Cell, str], int] = {}  # (arm, cell, person) -> reaches over it
        self._reaching: set[tuple[str, Cell, str]] = set()  # reaches under way (counted already)
        self.given: list[tuple[Cell, str]] = []  # (cell, person) re-allocated, in order
        self._lasting: set[str] = set()  # arms whose present stop was re-planned already (once a stop)

    def heard(self, command: SafetyCommand, hands: Hands) -> Change:
        """One change of `command.arm_id`'s mode; `hands`: its person's hands' centres then."""
        arm = command.arm_id
        if command.mode == "stop":
            self.held_since.setdefault(arm, self.now_s())
            if command.person is not None:  # else a stop for want of a pose: nobody reached for anything
                self.held_by[arm] = command.person
            return self.watch({command.person: hands} if command.person else {})
        self.held_by.pop(arm, None)
        self._lasting.discard(arm)
        if arm not in self.held_since:
            return Change()
        held_s = self.now_s() - self.held_since.pop(arm)
        if held_s < NOTICED_S:
            return Change()
        who = f" ({command.person} near)" if command.person else ""
        return self.adaptation.protective_stop(arm, held_s, f"{arm} held {held_s:.1f} s by a protective stop{who}")

    def watch(self, hands: dict[str, Hands]) -> Change:
        """Where each person's hands are now: a reach ends when they leave its cell, and one begins
        when they come over a cell of an arm they hold."""
        over = {person: self._under(h) for person, h in hands.items()}
        self._reaching = {k for k in self._reaching if k[1] in over.get(k[2], {k[1]})}  # unknown hands: still there
        change = Change()
        for arm, person in list(self.held_by.items()):
            for record in self.adaptation.state.unfinished():
                if record.agent_id != arm or record.cell is None or tuple(record.cell) not in over.get(person, set()):
                    continue
                key = (arm, tuple(record.cell), person)
                if key in self._reaching:
                    continue
                self._reaching.add(key)
                self.contested[key] = self.contested.get(key, 0) + 1
                if self.contested[key] >= CONTESTED_AFTER:
                    change = change.merge(self._give(record, person, key))
        for arm, person in list(self.held_by.items()):
            if change.repair is None and arm not in self._lasting and self.now_s() - self.held_since.get(arm, self.now_s()) >= LASTING_S:
                change = change.merge(self._lasting_stop(arm, person))
        return change

    def _lasting_stop(self, arm: str, person: str) -> Change:
        """`arm` has been held LASTING_S by `person`: if they are idle, give them the arm's first
        task they can do and it has not started, else ask them to step back; once a stop."""
        unfinished = self.adaptation.state.unfinished()
        if any(r.agent_id == person and r.status in ACTIVE for r in unfinished):
            return Change()  # the person is working: they will move, and the stop lift, by themselves
        self._lasting.add(arm)
        held_s = self.now_s() - self.held_since[arm]
        detail = f"{arm} held {held_s:.1f} s by a lasting protective stop, {person} idle near it"
        for record in sorted((r for r in unfinished if r.agent_id == arm and r.cell is not None), key=lambda r: r.planned_start_s):
            given = self.adaptation.contested(record, person, detail)
            if given.repair is not None:
                self.given.append((tuple(record.cell), person))
                log.info("%s: re-allocating %s to %s", detail, record.task_id, person)
                return given
        ask = f"{detail}, with no task of {arm}'s left that {person} can take: {person}, please step back from {arm}"
        log.warning("%s", ask)
        return Change(asks=[(person, arm, ask)])

    def _under(self, hands: Hands) -> set[Cell]:
        grid = self.world.grid
        return {c for h in hands if (c := grid.cell_at((h[0], h[1]), grid.cell_pitch_m / 2)) is not None}

    def _give(self, record, person: str, key: tuple[str, Cell, str]) -> Change:
        arm, cell, _ = key
        detail = f"{person} reached for {list(cell)} again ({self.contested[key]} reaches while {arm} was held)"
        given = self.adaptation.contested(record, person, detail)
        if given.repair is not None:
            self.given.append((cell, person))
            log.info("%s: re-allocating %s to %s", detail, record.task_id, person)
        return given
