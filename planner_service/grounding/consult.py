"""Grounding with the agents' own estimates: ask about the options, ground again with the answers.

Which options there are depends on the answers (an agent that declines the cells of a placement
moves the glyph elsewhere, whose options nobody has been asked about yet), so this repeats until
grounding raises no new question, a few rounds at most; options still unasked after the last round
keep the built-in model, and the notes say so. Questions are never asked twice in one grounding,
so an agent that does not answer costs one time-out, not one per round.
"""

from __future__ import annotations

from planner_service.domain.spec import MissionSpec
from planner_service.domain.table import TableState
from planner_service.domain.world import World

from .estimates import EstimateTable, Estimator
from .ground import Grounded, ground

__all__ = ["MAX_ROUNDS", "ground_with_estimates"]

MAX_ROUNDS = 4


def ground_with_estimates(spec: MissionSpec, world: World, estimator: Estimator,
                          table: TableState | None = None) -> Grounded:
    answers = EstimateTable()
    asked: set[tuple] = set()
    grounded = ground(spec, world, estimates=answers, table=table)
    for _ in range(MAX_ROUNDS):
        new = list({q.key: q for q in grounded.estimate_queries if q.key not in asked}.values())
        if not new:
            break
        asked.update(q.key for q in new)
        answers = answers.merged(estimator(new))
        grounded = ground(spec, world, estimates=answers, table=table)
    return grounded
