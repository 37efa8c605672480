"""Capability matching in the VOTS spirit: an agent is suitable for a task only if it meets every
requirement, here the pick-and-place skill, reach to the cell and to a liftable block of the right
colour (among the blocks the mission may take), and, when the agents were asked, its own word."""

from __future__ import annotations

from planner_service.domain.world import PICK_AND_PLACE, Agent, Block, Cell, World

from .estimates import EstimateTable
from .rules import fmt_cell

__all__ = ["Capability"]


class Capability:
    """VOTS-style matching of agents to tasks: skill, reach to the cell, reach to a liftable block."""

    def __init__(self, world: World, estimates: EstimateTable | None = None, blocks: list[Block] | None = None):
        self.world = world
        self.estimates = estimates
        self.blocks = list(world.blocks if blocks is None else blocks)  # where they will be taken from
        self._block_reason: dict[tuple[str, str | None], str | None] = {}
        self._colour_at = {(round(b.position_m[0], 4), round(b.position_m[1], 4)): b.color for b in self.blocks}

    def _blocks(self, agent: Agent, colour: str | None) -> str | None:
        key = (agent.id, colour)
        if key not in self._block_reason:
            blocks = [b for b in self.blocks if colour is None or b.color == colour]
            liftable = [b for b in blocks if b.mass_kg <= agent.payload_kg]
            reason = None
            if blocks and not liftable:
                reason = f"cannot lift the {colour + ' ' if colour else ''}blocks (payload {agent.payload_kg:g} kg)"
            elif not any(agent.reaches(b.position_m) for b in liftable):
                reason = f"cannot reach any {colour + ' ' if colour else ''}block"
            self._block_reason[key] = reason
        return self._block_reason[key]

    def why_not(self, agent: Agent, cell: Cell, colour: str | None) -> str | None:
        """Why this agent cannot place a block at this cell, or None if it can."""
        if PICK_AND_PLACE not in agent.skills:
            return "has no pick-and-place skill"
        if not agent.reaches(self.world.grid.cell_center_m(cell)):
            return f"cannot reach {fmt_cell(cell)}"
        return self._blocks(agent, colour) or self._declined(agent, cell, colour)

    def _declined(self, agent: Agent, cell: Cell, colour: str | None) -> str | None:
        """The agent's own word: it declined this cell for every block it was asked about."""
        if self.estimates is None:
            return None
        answers = [a for xy, a in self.estimates.for_cell(agent.id, self.world.grid.cell_center_m(cell))
                   if colour is None or self._colour_at.get(xy) == colour]
        if answers and not any(a.feasible for a in answers):
            return f"declined {fmt_cell(cell)}: {sorted(a.reason for a in answers)[0] or 'no reason given'}"
        return None
