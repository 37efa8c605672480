"""How CP-SAT is run: explicit parameters, a work budget, and searches that can be reproduced.

CP-SAT's parallel portfolio is not reproducible (its threads race and share solutions as they
come), and its deterministic mode (interleaved search) measured far weaker here: on 2 workers it
synchronises in chunks of one deterministic second, each several wall seconds on this machine, and
its LNS workers never ran within 5 s on Brandimarte mk10. So a reproducible solve runs only
single-threaded CP-SAT, each stopped by deterministic time, and `workers` such searches side by
side that share nothing; what they return is a fixed function of their results (see solver.py).

The work budget: DTIME_PER_S deterministic seconds per second of time limit and per search. On
this machine one deterministic second of these models costs about ten seconds of CPU (measured:
a 10 s solve at 0.2 used 41 s of CPU on mk06 and mk10; at 0.1, 18-20 s and 11 s of wall time), so
a reproducible 2-worker solve does its work in about its time limit when the machine is idle.

The time limit is also a wall-clock stop, in both modes: every CP-SAT solve of a solve() gets the
time left before the solve's deadline (`Budget.deadline`: its start plus the time limit, or the
explicit `wall_limit_s`), none starts after it, and the Python loops between them (the
neighbourhood search's rounds, the prover's phases) check it. What runs after the stop is the
assembly and the independent check of the best schedule: the solve ends within WALL_MARGIN_S of
its deadline (bench/results: `python -m bench startup`). A search the clock stopped before its
work budget ran out says so (`Budget.stopped_by_wall`), and in the reproducible mode the
schedule then says `stopped_by: time_limit` and `reproducible: false`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .assemble import Choice
from .cp_sat import cp_model
from .model import BuiltModel
from .schedule import SolveParameters

__all__ = ["DTIME_PER_S", "IGNORED_SUBSOLVERS", "WALL_MARGIN_S", "Budget", "Run", "Stop", "configure", "run_cp_sat",
           "solve_within", "wall_limit_s"]

DTIME_PER_S = 0.1
# How far past its deadline a solve may end: the assembly and the independent check of the best
# schedule after the stop, and CP-SAT's own reaction to its time limit (measured: 10 s limits ended
# within 10.05 s at loads up to 4-5, bench/results: `python -m bench startup`). The setup before the
# first CP-SAT solve (greedy schedule, LP bound) is not cut: on 1000 x 20 it alone can take a second.
WALL_MARGIN_S = 0.5

# Measured on Brandimarte mk01-mk10 with 2 workers (bench/, and the lab notes in the README): of
# CP-SAT's LNS workers only scheduling_intervals_lns pays on these models; the others take turns on
# the one interleaved thread and crowd it out. Probing costs seconds of presolve on big models.
IGNORED_SUBSOLVERS = (
    "rins/rens", "feasibility_pump", "ls",
    "graph_arc_lns", "graph_cst_lns", "graph_dec_lns", "graph_var_lns",
    "rnd_cst_lns", "rnd_var_lns",
    "scheduling_precedences_lns", "scheduling_time_window_lns", "scheduling_resource_windows_lns",
)
BIG_MODEL_OPTIONS = 2000  # above this, symmetry detection eats the budget too (STACK-NOTES)


def wall_limit_s(parameters: SolveParameters) -> float:
    """Seconds of wall clock a solve may take: the time limit, unless `wall_limit_s` says otherwise."""
    return parameters.time_limit_s if parameters.wall_limit_s is None else parameters.wall_limit_s


@dataclass
class Budget:
    """The clock and the work budget of one solve."""

    parameters: SolveParameters
    started: float = field(default_factory=time.perf_counter)
    stopped_by_wall: bool = False  # set when the wall clock stopped a search before its work budget (or its proof)
    charged_s: float = 0.0         # work done so far by the steps that report it (see charge)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @property
    def reproducible(self) -> bool:
        return self.parameters.reproducible

    @property
    def work(self) -> float:
        """Deterministic seconds each search may spend."""
        return self.parameters.time_limit_s * DTIME_PER_S

    @property
    def deadline(self) -> float:
        return self.started + wall_limit_s(self.parameters)

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def wall_left(self) -> float:
        return self.deadline - time.perf_counter()

    def note_wall_stop(self) -> None:
        with self._lock:
            self.stopped_by_wall = True

    def charge(self, seconds: float) -> None:
        """Count work done, in seconds of an idle machine, from deterministic figures only."""
        with self._lock:
            self.charged_s += seconds


def configure(solver: cp_model.CpSolver, budget: Budget, *, dtime: float | None, seed_offset: int = 0,
              workers: int = 1, size: int = 0, wall_s: float | None = None) -> None:
    """Every parameter a solve depends on, set explicitly."""
    p = solver.parameters
    p.num_workers = workers
    p.random_seed = budget.parameters.seed + seed_offset
    p.max_time_in_seconds = max(0.01, budget.wall_left() if wall_s is None else min(wall_s, budget.wall_left()))
    if dtime is not None:
        p.max_deterministic_time = max(0.001, dtime)
    p.cp_model_probing_level = 0
    if workers > 1:
        p.ignore_subsolvers.extend(IGNORED_SUBSOLVERS)
    if size > BIG_MODEL_OPTIONS:
        p.symmetry_level = 0


@dataclass
class Run:
    """What one CP-SAT solve of a built model returned."""

    status: cp_model.CpSolverStatus
    choices: dict[str, Choice] | None
    objective: int | None  # the model's integer objective
    bound: float
    dtime: float
    stopped_by_wall: bool


class _FirstSolution(cp_model.CpSolverSolutionCallback):
    """Notes when the first solution arrives (it only reads: the search is unchanged)."""

    def __init__(self, on_first: Callable[[], None] | None) -> None:
        super().__init__()
        self._on_first = on_first

    def on_solution_callback(self) -> None:
        if self._on_first is not None:
            self._on_first()
            self._on_first = None


def solve_within(solver: cp_model.CpSolver, model: cp_model.CpModel, budget: Budget, *,
                 callback: cp_model.CpSolverSolutionCallback | None = None,
                 interrupted: threading.Event | None = None) -> tuple[cp_model.CpSolverStatus | None, bool]:
    """Every CP-SAT solve of a solve(): (its status, whether the wall clock stopped it). None starts
    once the deadline has passed (loading a big model into CP-SAT alone takes a while): its status
    is then None. A stop by the clock before the deterministic limit is noted in the budget.
    `interrupted` is set by whoever calls solver.stop_search(): that stop is on purpose."""
    if budget.wall_left() <= 0:
        budget.note_wall_stop()
        return None, True
    dtime_limit = solver.parameters.max_deterministic_time
    status = solver.solve(model, callback) if callback is not None else solver.solve(model)
    first_asked = status == cp_model.FEASIBLE and solver.parameters.stop_after_first_solution
    wall_stop = (status in (cp_model.FEASIBLE, cp_model.UNKNOWN) and not first_asked
                 and solver.deterministic_time < dtime_limit * 0.999
                 and not (interrupted is not None and interrupted.is_set()))
    if wall_stop:
        budget.note_wall_stop()
    return status, wall_stop


def run_cp_sat(built: BuiltModel, model: cp_model.CpModel, solver: cp_model.CpSolver, budget: Budget,
               on_first_solution: Callable[[], None] | None = None, interrupted: threading.Event | None = None) -> Run:
    """Solve `model` (the built model or a copy of it with more constraints) and read the result."""
    callback = _FirstSolution(on_first_solution) if on_first_solution is not None else None
    status, wall_stop = solve_within(solver, model, budget, callback=callback, interrupted=interrupted)
    if status is None:
        return Run(status=cp_model.UNKNOWN, choices=None, objective=None, bound=0.0, dtime=0.0, stopped_by_wall=True)
    has = status in (cp_model.OPTIMAL, cp_model.FEASIBLE)
    return Run(
        status=status,
        choices=built.choices(solver) if has else None,
        objective=round(solver.objective_value) if has else None,
        bound=solver.best_objective_bound,
        dtime=solver.deterministic_time,
        stopped_by_wall=wall_stop,
    )


class Stop:
    """A stop on purpose, shared by the searches whose results the solve's rule no longer needs
    (solver.py): interrupt() ends every CP-SAT solve running under it, and no new one starts."""

    def __init__(self) -> None:
        self.event = threading.Event()
        self._lock = threading.Lock()
        self._running: list[cp_model.CpSolver] = []

    def is_set(self) -> bool:
        return self.event.is_set()

    def interrupt(self) -> None:
        with self._lock:
            self.event.set()
            for solver in self._running:
                solver.stop_search()

    def run(self, built: BuiltModel, model: cp_model.CpModel, solver: cp_model.CpSolver, budget: Budget,
            on_first_solution: Callable[[], None] | None = None) -> Run | None:
        """run_cp_sat under this stop; None if it was already interrupted."""
        with self._lock:
            if self.event.is_set():
                return None
            self._running.append(solver)
        try:
            return run_cp_sat(built, model, solver, budget, on_first_solution=on_first_solution, interrupted=self.event)
        finally:
            with self._lock:
                self._running = [s for s in self._running if s is not solver]
