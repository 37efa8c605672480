"""The typed result of scheduling: status, quality figures and one assignment per task."""

from __future__ import annotations

from enum import Enum
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Assignment", "Conflict", "Schedule", "SolveParameters", "SolveStatus"]


class SolveStatus(str, Enum):
    """OPTIMAL: proven best. FEASIBLE: valid, maybe not best (see gap). INFEASIBLE: proven
    impossible (see conflicts). TIMEOUT: nothing valid found in the time limit. MODEL_INVALID: the
    solver rejected the model, which is a bug in the problem data or in the model."""

    OPTIMAL = "OPTIMAL"
    FEASIBLE = "FEASIBLE"
    INFEASIBLE = "INFEASIBLE"
    TIMEOUT = "TIMEOUT"
    MODEL_INVALID = "MODEL_INVALID"


class _Result(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_by_name=True, validate_by_alias=True, serialize_by_alias=True)


class SolveParameters(_Result):
    """Always explicit.

    reproducible (the default): the same problem, parameters and seed give the same schedule on
    the same machine. Every search is single-threaded CP-SAT stopped by deterministic work
    (CP-SAT's deterministic time), `workers` independent searches run side by side and share
    nothing, and `time_limit_s` sets the work budget, calibrated to take about that long on an
    idle 2-core machine; a solve stops sooner only when it proves optimality (solver.py). A wall-clock safety net (`wall_limit_s`, by default twice the limit plus
    2 s) stops a search on an overloaded machine; the schedule then says `reproducible: false`.

    reproducible=False: CP-SAT's parallel portfolio on the wall clock, `time_limit_s` a hard
    limit; its threads race, so two runs may differ.
    """

    time_limit_s: float = Field(10.0, gt=0)
    workers: int = Field(2, ge=1)
    seed: int = 0
    reproducible: bool = True
    wall_limit_s: float | None = Field(
        None, gt=0, description="the wall-clock cap; None: the time limit, or when reproducible twice it plus 2 s")


class Assignment(_Result):
    task_id: str
    agent_id: str
    source_id: str | None = None
    block_id: str | None = None
    cell: tuple[int, int] | None = None
    start_s: float
    end_s: float


class Conflict(_Result):
    """One named constraint of a smallest conflicting set."""

    id: str
    description: str


class Schedule(_Result):
    status: SolveStatus
    makespan_s: float = 0.0
    objective: float = 0.0
    bound: float = Field(0.0, description="a proven lower bound on the objective")
    gap: float = Field(0.0, description="(objective - bound) / objective")
    makespan_bound_s: float = Field(
        0.0, description="a proven lower bound on the makespan: the workload relaxation (an LP), the longest "
                         "precedence chain, or the solver's own bound when the objective is the makespan alone")
    makespan_gap: float = Field(0.0, description="(makespan_s - makespan_bound_s) / makespan_s")
    solve_time_s: float = 0.0
    first_solution_s: float | None = Field(None, description="time from the start of the solve to the first valid schedule")
    reproducible: bool = Field(False, description="stopped by deterministic criteria only: a rerun gives this schedule")
    # Points, where the problem's options carry milli-points. The JSON name stays "effort" (the
    # documented `tessera plan --json` contract); Python code says which unit it holds.
    effort_points: float = Field(0.0, alias="effort", description="total effort of the chosen options, points")
    solution_source: Literal["cp_sat", "greedy", "none"] = "none"
    parameters: SolveParameters = SolveParameters()
    assignments: list[Assignment] = []
    conflicts: list[Conflict] = Field([], description="for INFEASIBLE: a smallest conflicting set")
    message: str = ""

    @property
    def has_solution(self) -> bool:
        return self.status in (SolveStatus.OPTIMAL, SolveStatus.FEASIBLE)
