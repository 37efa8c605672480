"""solve(): SchedulingProblem -> Schedule.

The steps, in order:
1. the greedy schedule: the baseline, the first incumbent, and the fallback; with a `warm_start`
   (the plan being repaired), that plan too, the incumbent and the full search's hint when it is
   better;
2. the workload relaxation (bounds.py): a proven lower bound on the makespan (and on the objective);
3. on big problems, and on mid-sized ones that nothing orders, the decomposition (decompose.py):
   assign with a load bound, then sequence;
4. the search on the whole model (search.py), unless the decomposition answered: by default
   reproducible, and then on this thread the prover (prover.py: CP-SAT configured to raise the
   lower bound) for a small share of the budget, the full search (CP-SAT's default
   single-threaded search) for half (on models with conflict cliques, 0.15 of it goes to the
   prover's relaxation once more, told the full search's incumbent), and a neighbourhood search
   (lns.py) from the best of their solutions for the rest, one after the other; on each other
   thread a neighbourhood search from the incumbent. With reproducible=False, CP-SAT's parallel portfolio on the wall clock;
5. the best schedule found, left-shifted and re-checked by the independent checker.

Why a reproducible solve gives the same schedule every time, and still stops at a proof: every
search is single-threaded CP-SAT (or a sequence of such solves) stopped by deterministic time or
by its own result, and shares nothing with the searches on other threads while it runs. Each
thread's trajectory (solutions, bounds, statuses, in order) is therefore a fixed function of the
problem, the parameters, the seed and the thread's place; only when things happen depends on the
clock. The answer is chosen by a rule that reads trajectories, never which finished first:
  a. if the sequence on this thread proves optimality at some step (the prover, the full search,
     or its neighbourhood search reaching a bound proven on this thread), the best schedule of
     that sequence up to the proof. The other threads are interrupted at once: the rule never
     reads their results, so where they stand at that moment cannot matter;
  b. otherwise every search runs to the end of its own budget (a neighbourhood search on another
     thread may end sooner at the LP's bound), and the best objective wins, ties going to this
     thread's searches, then to the other threads in a fixed order.
The sequence on this thread is the same whatever the number of workers, so a schedule it proves
is the same for any `workers`. The wall clock (search.py: the time limit is a hard stop) is the
one exception: a search it stops says so, and the schedule says `stopped_by: time_limit` and
`reproducible: false` unless a proof under (a) decided it (a prover phase cut by the clock proves
nothing). `stopped_by` says what ended the search: a proof, the work budget, or the clock.
"""

from __future__ import annotations

import logging
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

from .assemble import Choice, assemble_schedule, left_shift, objective_value
from .bounds import chain_bound_ms, relaxations
from .checker import check_schedule
from .cp_sat import cp_model
from .decompose import DECOMPOSE_ABOVE_OPTIONS, decompose, worth_decomposing
from .errors import ScheduleInvalidError
from .explain import explain_infeasibility
from .greedy import best_greedy_choices
from .lns import Lns, LnsResult
from .model import OBJECTIVE_SCALE, BuiltModel, build_model
from .phases import PhaseBounds, order_phases, phase_bounds
from .problem import SchedulingProblem
from .prover import CLOSING_PHASES, CLOSING_SHARE, PROVE_SHARE, RELAXED, Proof, prove
from .schedule import Conflict, Schedule, SolutionSource, SolveParameters, SolveStatus, StopReason
from .search import DTIME_PER_S, Budget, Run, Stop, configure
from .symmetry import canonical
from .warm_start import warm_start_choices

__all__ = ["solve"]

log = logging.getLogger(__name__)  # debug: when each step ended, for `python -m bench` and for diagnosis

HINT_ABOVE_OPTIONS = 20_000
# Above, a single-threaded full search spends its budget in presolve (the 1000 x 20 stock-zone
# model, 12,000 options, found nothing in 2 s); its thread then searches neighbourhoods instead.
FULL_SEARCH_MAX_OPTIONS = 20_000
# The full search's share of its thread: it proves the easy instances (Brandimarte mk01-05,
# mk07-09) and on the others leaves the rest of the thread to a neighbourhood search.
FULL_SEARCH_SHARE = 0.5
# Greedy, relaxation and model building are Python work: charged to the budget as deterministic
# time in proportion to the problem, so that a solve takes about its time limit in all.
SETUP_DTIME_PER_OPTION = 1e-5
PROVER_SEED_OFFSET = 500  # apart from the neighbourhood searches' (1000 x i)
POLISH_MIN_DTIME = 0.05  # less left after a decomposition is not worth building the whole model
# Of the searches' work, the share the phases get (together) when order rules cut the tasks into
# phases; above this many options the phases are not solved apart (they are big problems then).
PHASE_SHARE = 0.2
PHASES_MAX_OPTIONS = 2000


@dataclass
class _Candidate:
    choices: dict[str, Choice]
    objective: float
    source: SolutionSource  # "cp_sat" | "greedy"


@dataclass
class _Search:
    """What the searches found: the best candidate, the full search's verdict, the bounds."""

    best: _Candidate | None
    status: cp_model.CpSolverStatus = cp_model.UNKNOWN  # the full search's status (UNKNOWN if it did not run)
    proven: bool = False                # the best candidate is optimal
    proof_decides: bool = False  # ... by a proof the rule takes at once, whose answer never depends on timing
    objective_bound: float = 0.0        # in reported units
    makespan_bound_ms: int = 0
    first_solution_s: float | None = None
    notes: list[str] = field(default_factory=list)


def _candidate(problem: SchedulingProblem, choices: dict[str, Choice] | None, source: SolutionSource) -> _Candidate | None:
    """A complete set of choices the checker accepts, or None; interchangeable agents named as the
    model's symmetry rule wants (symmetry.py), so that the searches can start from it."""
    if choices is None or len(choices) != len(problem.tasks):
        return None
    choices = canonical(problem, choices)
    drawn = Counter(c.option.source_id for c in choices.values() if c.option.source_id is not None)
    if any(drawn[s.id] > len(s.block_ids) for s in problem.sources):
        return None  # more tasks than blocks from one source (a repaired plan's hint may ask that)
    schedule = assemble_schedule(problem, choices, status=SolveStatus.FEASIBLE, bound=0.0, solve_time_s=0.0,
                                 parameters=SolveParameters(), solution_source=source)
    if check_schedule(problem, schedule):
        return None
    return _Candidate(choices, objective_value(problem, choices)[0], source)


def _better(a: _Candidate | None, b: _Candidate | None) -> _Candidate | None:
    """b if it is strictly better than a; ties keep a (the earlier, higher-priority one)."""
    if b is not None and (a is None or b.objective < a.objective - 1e-9):
        return b
    return a


def _pure_makespan(problem: SchedulingProblem) -> bool:
    w = problem.objective
    return w.time_weight > 0 and w.effort_weight == 0 and (w.balance_weight == 0 or len(problem.agents) < 2)


def _target(built: BuiltModel, problem: SchedulingProblem, makespan_bound_ms: int) -> int | None:
    """The model objective no schedule can beat, when the objective is the makespan alone."""
    if not _pure_makespan(problem):
        return None
    return built.weights[0] * -(-makespan_bound_ms // built.tick_ms)


class _Searches:
    """The search on the whole model, reproducible or not, from an incumbent."""

    def __init__(self, problem: SchedulingProblem, built: BuiltModel, budget: Budget, found: _Search, work: float):
        self.problem, self.built, self.budget, self.found, self.work = problem, built, budget, found, work
        self.options = sum(len(t.options) for t in problem.tasks)

    def _on_first(self) -> None:
        if self.found.first_solution_s is None:
            self.found.first_solution_s = self.budget.elapsed()

    def full(self, work: float | None, workers: int = 1, stop: Stop | None = None, bound: int = 0) -> Run | None:
        """CP-SAT's default search on the whole model; None if `stop` came before it started. With
        a proven lower `bound` on the objective (the prover's), told to the model: the search then
        ends, proven, as soon as it reaches it."""
        solver = cp_model.CpSolver()
        configure(solver, self.budget, dtime=work, workers=workers, size=self.options)
        model = self.built.model
        if bound > 0:
            model = model.clone()
            model.add(self.built.objective >= bound)
        run = (stop or Stop()).run(self.built, model, solver, self.budget, on_first_solution=self._on_first)
        if run is not None:
            log.debug("full search done at %.3f s: status %s, objective %s, %.3f deterministic s",
                      self.budget.elapsed(), run.status, run.objective, run.dtime)
        return run

    def _take_bound(self, bound: float) -> None:
        """A proven lower bound on the model's objective."""
        found = self.found
        found.objective_bound = max(found.objective_bound, bound / OBJECTIVE_SCALE)
        time_weight = self.built.weights[0]
        if _pure_makespan(self.problem) and time_weight > 0:
            # The objective is time weight * makespan in ticks: its bound bounds the makespan.
            ticks = -(-int(bound) // time_weight)
            found.makespan_bound_ms = max(found.makespan_bound_ms, ticks * self.built.tick_ms)

    def _take_full(self, run: Run | None) -> None:
        if run is None:  # its stop came before it started: nothing found, nothing to take
            return
        found = self.found
        found.status = run.status
        if run.status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            self._take_bound(run.bound)
        else:
            found.objective_bound = max(found.objective_bound, run.bound / OBJECTIVE_SCALE)
        found.best = _better(found.best, _candidate(self.problem, run.choices, "cp_sat"))
        if run.status == cp_model.OPTIMAL and found.best is not None:
            found.proven = found.proof_decides = True

    def _take_proof(self, proof: Proof) -> None:
        self.found.notes.append(proof.note())
        self.found.best = _better(self.found.best, _candidate(self.problem, proof.choices, "cp_sat"))
        self._take_bound(proof.bound)
        if proof.proven and self.found.best is not None:
            self.found.proven = self.found.proof_decides = True

    def fast(self) -> None:
        """CP-SAT's own parallel portfolio, on the wall clock."""
        self._take_full(self.full(None, workers=self.budget.parameters.workers))

    def _lns(self, i: int, target: int | None, stop: Stop) -> Lns:
        return Lns(self.built, self.budget, seed_offset=1000 * (i + 1), target=target, stop=stop)

    def reproducible(self, target: int | None) -> None:
        """The searches of the module docstring's rule, from the incumbent."""
        incumbent = self.found.best
        if incumbent is None:
            self._take_full(self.full(self.work))
            return
        if self.options > FULL_SEARCH_MAX_OPTIONS:
            self._neighbourhoods_only(incumbent, target)
        else:
            self._side_by_side(incumbent, target)

    def _neighbourhoods_only(self, incumbent: _Candidate, target: int | None) -> None:
        chains = [self._lns(i, target, Stop()) for i in range(self.budget.parameters.workers)]
        with ThreadPoolExecutor(max_workers=len(chains)) as pool:
            futures = [pool.submit(chain.run, incumbent.choices, self.work) for chain in chains]
            self._take_lns([(chain, f.result()) for chain, f in zip(chains, futures)])

    def _side_by_side(self, incumbent: _Candidate, target: int | None) -> None:
        """On this thread the prover, the full search and a neighbourhood search, one after the
        other; on each other thread a neighbourhood search from the incumbent."""
        stop = Stop()
        chains = [self._lns(i, target, stop) for i in range(self.budget.parameters.workers - 1)]
        with ThreadPoolExecutor(max_workers=max(1, len(chains))) as pool:
            futures = [pool.submit(chain.run, incumbent.choices, self.work) for chain in chains]
            own = self._this_thread(incumbent, target)
            if self.found.proven:
                stop.interrupt()  # a proof on this thread decides: the others' results no longer matter
            results = [(chain, f.result()) for chain, f in zip(chains, futures)]
        if not self.found.proven:
            self._take_lns(own + results)

    def _this_thread(self, incumbent: _Candidate, target: int | None) -> list[tuple[Lns, LnsResult]]:
        """The prover, then the full search, then a neighbourhood search from the better of their
        solutions and the incumbent, each stopping the sequence when it proves optimality. Returns
        the neighbourhood search's result for the rule, or nothing if a proof came first."""
        proof = prove(self.built, self.budget, self.work * PROVE_SHARE, incumbent.choices, seed_offset=PROVER_SEED_OFFSET)
        self._take_proof(proof)
        if self.found.proven:
            return []
        # The relaxation's bound (prover.py) is often the optimum itself: told to the full search,
        # it ends the search as soon as a schedule reaches it. Elsewhere the search is as it was.
        bound = proof.bound if RELAXED in proof.phases else 0
        closing = self.built.conflict_cliques > 0
        self._take_full(self.full(self.work * (FULL_SEARCH_SHARE - (CLOSING_SHARE if closing else 0)), bound=bound))
        if self.found.proven:
            return []
        if closing and self.found.best is not None:
            proof = prove(self.built, self.budget, self.work * CLOSING_SHARE, self.found.best.choices,
                          seed_offset=PROVER_SEED_OFFSET, phases=CLOSING_PHASES, bound=proof.bound)
            self._take_proof(proof)
            if self.found.proven:
                return []
        last = self._lns(self.budget.parameters.workers - 1, _max_target(target, proof.bound), Stop())
        best = self.found.best or incumbent  # never None past the incumbent: the fallback only tells the checker so
        result = last.run(best.choices, self.work * (1 - PROVE_SHARE - FULL_SEARCH_SHARE))
        if last.target is not None and result.objective <= last.target:
            # A proof on this thread: the rule takes it before the other threads' results.
            self._take_lns([(last, result)])
            return []
        return [(last, result)]

    def _take_lns(self, results: list[tuple[Lns, LnsResult]]) -> None:
        for chain, result in results:
            if result.improvements:
                self.found.best = _better(self.found.best, _candidate(self.problem, result.choices, "cp_sat"))
            if chain.target is not None and result.objective <= chain.target:
                self.found.proven = True
        self.found.notes.append("neighbourhood search: " + ", ".join(
            f"{r.rounds} rounds, {r.improvements} improvements" for _, r in results))


def _max_target(target: int | None, bound: int) -> int | None:
    """The better of the LP's target and a proven bound on the model's objective."""
    if bound <= 0:
        return target
    return bound if target is None else max(target, bound)


def _search(problem: SchedulingProblem, budget: Budget, hint: bool | None,
            warm_start: Schedule | None = None) -> tuple[_Search, BuiltModel | None]:
    options = sum(len(t.options) for t in problem.tasks)
    found = _Search(best=_candidate(problem, best_greedy_choices(problem), "greedy"))
    warm_choices = warm_start_choices(problem, warm_start) if warm_start is not None else None
    found.best = _better(found.best, _candidate(problem, warm_choices, "cp_sat"))
    if found.best is not None:
        found.first_solution_s = budget.elapsed()
    log.debug("greedy done at %.3f s", budget.elapsed())
    makespan_lp, weighted_lp = relaxations(problem, weighted=not _pure_makespan(problem))
    log.debug("relaxation done at %.3f s", budget.elapsed())
    found.makespan_bound_ms = max(makespan_lp.bound_ms if makespan_lp else 0, chain_bound_ms(problem))
    if weighted_lp is not None:
        found.objective_bound = weighted_lp.bound
    elif _pure_makespan(problem):
        found.objective_bound = problem.objective.time_weight * found.makespan_bound_ms / 1000
    work = budget.work - SETUP_DTIME_PER_OPTION * options
    # An infeasible LP means an infeasible problem: its phases would only be explained twice.
    phases = _phase_bounds(problem, budget, found, work) if makespan_lp is not None else None
    if phases is not None:
        work *= 1 - PHASE_SHARE
    if worth_decomposing(problem) and makespan_lp is not None:
        # The decomposition may use the whole budget. What it leaves polishes a mid-sized problem's
        # schedule with the whole model (at 100 x 6 stock zones it stops 3.1% above the LP bound);
        # a big problem's stays as it is (on the 1000 x 20 stock zones the whole model's
        # neighbourhood search managed 12 rounds in 10 s, and no gain).
        seconds, charged = work / DTIME_PER_S, budget.charged_s
        candidate = _candidate(problem, decompose(problem, weighted_lp or makespan_lp, budget, seconds), "cp_sat")
        log.debug("decomposition done at %.3f s: %s", budget.elapsed(), candidate and candidate.objective)
        if candidate is None:
            # No assignment within the block supply and the rules: the whole model gets half the
            # budget again, a fixed share so that the answer never depends on the clock.
            work = max(0.01, work / 2)
        else:
            if found.first_solution_s is None:
                found.first_solution_s = budget.elapsed()
            found.best = _better(found.best, candidate)
            work -= (budget.charged_s - charged) * DTIME_PER_S
            if options > DECOMPOSE_ABOVE_OPTIONS or work < POLISH_MIN_DTIME:
                return found, None
    if budget.wall_left() <= 0:
        budget.note_wall_stop()  # the setup took the whole time: building the model would only overrun it
        return found, None
    if hint is None:
        hint = options > HINT_ABOVE_OPTIONS
    # A repair's plan is always the hint (CP-SAT repairs what of it no longer holds).
    chosen = canonical(problem, warm_choices) if warm_choices is not None else (found.best.choices if hint and found.best else None)
    built = build_model(problem, hint=chosen, phases=phases)
    log.debug("model built at %.3f s", budget.elapsed())
    searches = _Searches(problem, built, budget, found, max(0.01, work))
    if budget.reproducible:
        searches.reproducible(_target(built, problem, found.makespan_bound_ms))
    else:
        searches.fast()
    log.debug("search done at %.3f s: %s", budget.elapsed(), found.notes)
    return found, built


def _phase_bounds(problem: SchedulingProblem, budget: Budget, found: _Search, work: float) -> PhaseBounds | None:
    """When order rules cut the tasks into phases (phases.py), each phase solved alone on this
    thread: a bound on the objective, and the phases' schedules together as a candidate."""
    phases = order_phases(problem) if sum(len(t.options) for t in problem.tasks) <= PHASES_MAX_OPTIONS else None
    if not phases:
        return None
    p = budget.parameters
    limit = work / DTIME_PER_S * PHASE_SHARE / len(phases)
    sub = SolveParameters(time_limit_s=limit, workers=1, seed=p.seed, reproducible=p.reproducible,
                          wall_limit_s=max(0.01, budget.wall_left()))
    result = phase_bounds(problem, phases, solve, sub, OBJECTIVE_SCALE)
    if not result.reproducible:
        budget.note_wall_stop()  # the clock cut a phase's solve: what came of it is no fixed function
    found.objective_bound = max(found.objective_bound, result.total / OBJECTIVE_SCALE)
    found.best = _better(found.best, _candidate(problem, result.choices, "cp_sat"))
    log.debug("phases done at %.3f s: bounds %s", budget.elapsed(), result.bounds)
    return result


def solve(problem: SchedulingProblem, parameters: SolveParameters | None = None, *, hint: bool | None = None,
          warm_start: Schedule | None = None) -> Schedule:
    """Best schedule found within the budget. Raises ScheduleInvalidError only on a bug.

    As a hint to the full search the greedy schedule measurably hurts once the redundant
    constraints are in (FJSP mk10, and random missions of 100-200 tasks get 5-35% worse objectives
    with it), so by default (hint=None) it is given only to models so big that CP-SAT may find no
    solution of its own in the time limit (more than HINT_ABOVE_OPTIONS options). The neighbourhood
    searches always start from the incumbent.

    `warm_start`, a schedule of the same tasks (the plan being repaired), is an incumbent too when
    it covers every task with one of its options."""
    parameters = parameters or SolveParameters()
    if not problem.tasks:  # nothing to do (the table already shows the target): proven at once
        return Schedule(status=SolveStatus.OPTIMAL, parameters=parameters, reproducible=parameters.reproducible,
                        stopped_by=StopReason.PROOF, message="there is no task to schedule")
    budget = Budget(parameters)
    found, built = _search(problem, budget, hint, warm_start)
    if found.status == cp_model.INFEASIBLE:
        schedule = _infeasible(problem, parameters, budget)
    elif found.status == cp_model.MODEL_INVALID and built is not None:
        schedule = Schedule(status=SolveStatus.MODEL_INVALID, solve_time_s=budget.elapsed(), parameters=parameters,
                            message=built.model.validate() or "the solver rejected the model")
    elif found.best is None:
        schedule = Schedule(status=SolveStatus.TIMEOUT, solve_time_s=budget.elapsed(), bound=found.objective_bound,
                            makespan_bound_s=found.makespan_bound_ms / 1000, parameters=parameters,
                            reproducible=budget.reproducible and not budget.stopped_by_wall,
                            stopped_by=_stopped_by(found, budget),
                            message=f"no schedule found within {parameters.time_limit_s:g} s")
    else:
        schedule = _assemble(problem, found, budget)
    if schedule.has_solution:
        violations = check_schedule(problem, schedule)
        if violations:
            raise ScheduleInvalidError(violations)
    return schedule


def _assemble(problem: SchedulingProblem, found: _Search, budget: Budget) -> Schedule:
    best = found.best
    if best is None:
        raise ValueError("no schedule to assemble")  # solve() reports a timeout before this
    if best.objective <= found.objective_bound + 1e-9:
        found.proven = True  # it meets a lower bound
    greedy_fallback = best.source == "greedy" and found.status not in (cp_model.OPTIMAL, cp_model.FEASIBLE)
    message = ""
    if greedy_fallback and not found.proven:
        message = "CP-SAT found no better schedule in the time limit; this is the greedy schedule"
    schedule = assemble_schedule(
        problem,
        left_shift(problem, best.choices),
        status=SolveStatus.OPTIMAL if found.proven else SolveStatus.FEASIBLE,
        bound=best.objective if found.proven else found.objective_bound,
        solve_time_s=budget.elapsed(),
        parameters=budget.parameters,
        solution_source=best.source,
        message=message,
        makespan_bound_ms=found.makespan_bound_ms,
        first_solution_s=found.first_solution_s,
        reproducible=budget.reproducible and (found.proof_decides or not budget.stopped_by_wall),
    )
    return schedule.model_copy(update={"stopped_by": _stopped_by(found, budget)})


def _stopped_by(found: _Search, budget: Budget) -> StopReason:
    """What ended the search: a proof the rule takes (or a proven answer no clock cut short), else
    the wall clock if it stopped any search, else the work budget. --fast knows no work budget."""
    if found.proof_decides or (found.proven and not budget.stopped_by_wall):
        return StopReason.PROOF
    if budget.stopped_by_wall or not budget.reproducible:
        return StopReason.TIME_LIMIT
    return StopReason.WORK_LIMIT


def _infeasible(problem: SchedulingProblem, parameters: SolveParameters, budget: Budget) -> Schedule:
    # The explanation shares the solve's budget and deadline: an infeasible mission takes no longer.
    conflicts = explain_infeasibility(problem, parameters, budget=budget)
    return Schedule(
        status=SolveStatus.INFEASIBLE,
        solve_time_s=budget.elapsed(),
        parameters=parameters,
        conflicts=conflicts or [],
        message=_infeasible_message(conflicts),
        reproducible=parameters.reproducible and not budget.stopped_by_wall,
        # Infeasibility is proven; if the clock cut the explanation short, its conflicts may be missing
        # and the schedule is not reproducible.
        stopped_by=StopReason.PROOF,
    )


def _infeasible_message(conflicts: list[Conflict] | None) -> str:
    if conflicts is None:
        return "the problem has no schedule, but the conflicting rules could not be isolated in time"
    if not conflicts:
        return "the tasks cannot be scheduled even without any of the mission's rules"
    if len(conflicts) == 1:
        return f"'{conflicts[0].description}' cannot be met"
    quoted = [f"'{c.description}'" for c in conflicts]
    return f"{', '.join(quoted[:-1])} conflicts with {quoted[-1]}"
