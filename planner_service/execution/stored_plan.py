"""A plan read back from JSON (`tessera plan --json`, or the service's store): what the
dispatcher needs to execute it, with the world it was made for."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pydantic import ValidationError

import cp_models as cp
from planner_service.domain.files import read_json
from planner_service.domain.world import World
from planner_service.errors import WorldError

__all__ = ["StoredPlan", "load_plan"]


@dataclass(frozen=True)
class StoredPlan:
    world: World
    problem: cp.SchedulingProblem
    schedule: cp.Schedule
    target_cells: list[tuple[int, int]]
    clears: list[dict] = field(default_factory=list)  # the blocks cleared first, each with its stock slot

    @classmethod
    def from_json(cls, data: dict) -> StoredPlan:
        return cls(
            world=World.model_validate(data["world"]),
            problem=cp.SchedulingProblem.model_validate(data["problem"]),
            schedule=cp.Schedule.model_validate(data["schedule"]),
            target_cells=[tuple(c) for c in data["target_cells"]],
            clears=list(data.get("clears") or []),
        )


def load_plan(path: str | Path) -> StoredPlan:
    """A plan saved by `tessera plan --json`; a WorldError names what is wrong with the file."""
    path = Path(path)
    data = read_json(path, "plan file")
    if not isinstance(data, dict) or not {"world", "problem", "schedule", "target_cells"} <= data.keys():
        raise WorldError(f"plan file {path} is not a plan from `tessera plan --json` "
                         "(it needs world, problem, schedule and target_cells)")
    try:
        plan = StoredPlan.from_json(data)
    except (ValidationError, TypeError, ValueError) as exc:
        raise WorldError(f"plan file {path} is invalid: {str(exc).splitlines()[0]}") from None
    if not plan.schedule.has_solution:
        raise WorldError(f"plan file {path} holds no schedule to execute ({plan.schedule.status.value})")
    return plan
