"""The typed result of scheduling: status, quality figures and one assignment per task."""

from __future__ import annotations

from enum import Enum
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["Assignment", "Conflict", "Schedule", "SolutionSource", "SolveParameters", "SolveStatus", "StopReason"]

SolutionSource = Literal["cp_sat", "greedy", "none"]  # who found the schedule


class SolveStatus(str, Enum):
    """OPTIMAL: proven best. FEASIBLE: valid, maybe not best (see gap). INFEASIBLE: proven
    impossible (see conflicts). TIMEOUT: nothing valid found in the time limit. MODEL_INVALID: the
    solver rejected the model, which is a bug in the problem data or in the model."""

    OPTIMAL = "OPTIMAL"
    FEASIBLE = "FEASIBLE"
    INFEASIBLE = "INFEASIBLE"
    TIMEOUT = "TIMEOUT"
    MODEL_INVALID = "MODEL_INVALID"


class StopReason(str, Enum):
    """What ended the search. proof: the answer is proven (optimal, or infeasible), and no clock cut
    a search short before that. work_limit: the reproducible mode's deterministic work budget ran
    out; a rerun gives the same schedule. time_limit: the wall clock (`time_limit_s`, or
    `wall_limit_s`) stopped a search; in the reproducible mode the schedule then says
    `reproducible: false`."""

    PROOF = "proof"
    WORK_LIMIT = "work_limit"
    TIME_LIMIT = "time_limit"


class _Result(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_by_name=True, validate_by_alias=True, serialize_by_alias=True)


class SolveParameters(_Result):
    """Always explicit.

    `time_limit_s` bounds the solve's wall time in both modes: it ends within the limit plus a
    small margin (search.py: WALL_MARGIN_S), on a loaded machine too. `wall_limit_s` moves
    that wall-clock stop elsewhere (the benchmarks lift it, to get deterministic figures).

    reproducible (the default): the same problem, parameters and seed give the same schedule on
    the same machine. Every search is single-threaded CP-SAT stopped by deterministic work
    (CP-SAT's deterministic time), `workers` independent searches run side by side and share
    nothing, and `time_limit_s` also sets the work budget, calibrated to fit in the limit on an
    idle 2-core machine; a solve stops sooner only when it proves optimality (solver.py). When
    the machine is too loaded for the work to fit, the wall clock stops the search and the
    schedule says `stopped_by: time_limit` and `reproducible: false`.

    reproducible=False: CP-SAT's parallel portfolio on the wall clock; its threads race, so two
    runs may differ.
    """

    time_limit_s: float = Field(10.0, gt=0)
    workers: int = Field(2, ge=1)
    seed: int = 0
    reproducible: bool = True
    wall_limit_s: float | None = Field(
        None, gt=0, description="the wall-clock stop; None: the time limit")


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
    stopped_by: StopReason | None = Field(
        None, description="what ended the search: proof, work_limit (deterministic) or time_limit (the wall "
                          "clock); None in plans saved before this field")
    # Points, where the problem's options carry milli-points. The JSON name stays "effort" (the
    # documented `tessera plan --json` contract); Python code says which unit it holds.
    effort_points: float = Field(0.0, alias="effort", description="total effort of the chosen options, points")
    solution_source: SolutionSource = "none"
    parameters: SolveParameters = SolveParameters()
    assignments: list[Assignment] = []
    conflicts: list[Conflict] = Field([], description="for INFEASIBLE: a smallest conflicting set")
    message: str = ""

    @property
    def has_solution(self) -> bool:
        return self.status in (SolveStatus.OPTIMAL, SolveStatus.FEASIBLE)
