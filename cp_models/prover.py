"""A search that proves: single-threaded CP-SAT configured for lower bounds, in phases.

The full search (CP-SAT's default single-threaded search) finds good schedules but proves slowly:
on the letter H it improves its objective one tick at a time and needs 0.26 deterministic seconds
(about 2 s here) to prove what CP-SAT's portfolio proves in 0.05 s. Two configurations prove far
sooner, each where the other is weak (measured on the 33 small missions of the corpus and the
Brandimarte instances, single-threaded, bench/results and the README):
- core: `optimize_with_core`, which raises the objective's lower bound by unsatisfiable cores. It
  proves 26 of the small missions within 0.04 deterministic s (H in 0.006), and Brandimarte mk01-05,
  mk07 and mk08 within 0.07 (mk05's 172, which the full search never proved);
- max_lp: `linearization_level: 2`, the full LP relaxation of the no-overlaps. It proves the ones
  core does not (the L built vertical stroke first, the O with two people, the 7) within 0.25.
So the prover runs a short core phase, then max_lp, then core again, each for a fixed share of
the search's work budget and each with the bound proven so far added as a constraint, and stops
as soon as a phase proves optimality, or the bound reaches the best solution so far (the
incumbent it was given or a phase's), which is then optimal. Over the small missions and four
seeds this order proved 106 of 108 runs, 93 within 0.04 deterministic s; core for 0.1 then
max_lp proved 107, but only 85 that fast.

Each phase is also told the incumbent's objective as an upper bound (objective < incumbent): a
phase that finds that infeasible has proved the incumbent optimal, and until then every solution
it meets is an improvement. Measured on 12 of the corpus missions that were slow to prove: with
their optimum as that bound, max_lp proves them within 0.04 deterministic s on average; without
it, from scratch, it failed on 5 of 24 runs within 0.5 (issue 21, before the model's neighbour loads).

Each phase is stopped by deterministic time only and nothing reaches it from other threads, so its result (proof or not,
solution, bound) is a fixed function of the model, the incumbent, the budget and the seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .assemble import Choice
from .cp_sat import cp_model
from .model import BuiltModel
from .search import Budget, Run, configure, run_cp_sat

__all__ = ["CLIQUE_PHASES", "CLOSING_PHASES", "CLOSING_SHARE", "COUNTED_PHASES", "PHASES", "PROVE_SHARE", "RELAXED", "TWO_AGENT_CLIQUE_PHASES",
           "Proof", "prove", "relaxation", "sequence"]

# (name, share of the search's work budget, parameters): core first, it is the cheaper on most.
Phase = tuple[str, float, dict[str, bool | int]]  # a name, its share of the work, CP-SAT parameters

PHASES: tuple[Phase, ...] = (
    ("core", 0.03, {"optimize_with_core": True}),
    ("max_lp", 0.25, {"linearization_level": 2}),
    ("core", 0.07, {"optimize_with_core": True}),
)
# On models with conflict cliques (model.py: a person and an arm kept apart) core measured weak
# (it failed to prove the letters H, A, L, T, E, C within 0.3 deterministic s, where max_lp takes
# 0.005) and the cliques' LP strong: max_lp first, then CP-SAT's default search. Over 23 of the
# slowest corpus missions and three seeds this proved 20, 21 and 21 within the prover's share,
# against 16, 17 and 18 in the order above; the 10 plain letters took 0.11 deterministic s in all
# instead of 0.40. Without cliques (Brandimarte, several agents of a kind) the order above stays:
# on 14 missions with three or more agents it proved 11, this one 9.
#
# Then, on those models, a phase on the *relaxation* (`relaxed`): the model with every no-overlap
# left out (agents, zones, cliques), so only the assignment is left, with the loads that must fit
# in the makespan (agents', zones', neighbours'), the block supply and the objective. Its optimum is
# a lower bound on the whole model's, and on the missions that were slow to prove it is the optimum
# itself: what is hard there is not the order of the tasks but splitting them between the agents
# and the stock zones so that the loads balance, a partition of millisecond durations (the red H
# with 12 blocks: the relaxation's optimum 42.1385 is the optimum; its LP says 40.40). Without the
# intervals CP-SAT proves that split sooner, and with its bound the default phase, the full search
# and the neighbourhood searches stop as soon as they reach it.
# Measured then (71 distinct corpus problems of up to 30 blocks, unproven or slower than 1 s): 36
# proven and 12 gaps over 1% with it last, 32 and 17 without. On every mission it applied to, three
# agents or more, it cost more proofs than it gave (3 lost, 1 gained), so there the phases stay.
#
# The relaxation's solution is also sequenced (sequence(): the whole model with its assignment
# fixed), and on these missions that schedule has the relaxation's objective: what the relaxation
# proves optimal is then the optimum, found and proven in one phase (issue 21: over 7 of the
# slowest, the relaxation proved its optimum within 0.05-0.3 deterministic s in 6, and all 7
# assignments were sequenced at that objective in under a thousandth). So the relaxation comes
# second, with most of the prover's share, twice: once told the incumbent (objective below it),
# once not, with CP-SAT's default probing (the relaxation has no intervals to probe slowly).
# Neither is better alone: over 20 of the slowest two-agent problems (bench's hard set, one
# worker), proven within 0.3 deterministic s in all: 4 with the table before (default phase, then
# the relaxation, unsequenced), 9 with this one; proven at all: 10 and 12; no gap grew over 1%.
# The relaxation told the incumbent alone proved 11, each one's work summing up the same.
# With three agents or more the relaxation, sequenced, now comes last, after half of the default
# phase's share: over 14 of the slowest such problems (one worker) it proved one more (the T's stem
# by the arms, the rest by the person) and lost none, in the same work for the others.
RELAXED = "relaxed"
CLIQUE_PHASES: tuple[Phase, ...] = (
    ("max_lp", 0.05, {"linearization_level": 2}),
    ("default", 0.15, {}),
    (RELAXED, 0.15, {"linearization_level": 2, "cp_model_probing_level": 2}),
)
# A phase's settings are CP-SAT parameters, except `cut`: False leaves the incumbent's bound out.
TWO_AGENT_CLIQUE_PHASES: tuple[Phase, ...] = (
    ("max_lp", 0.05, {"linearization_level": 2}),
    (RELAXED, 0.15, {"linearization_level": 2, "cp_model_probing_level": 2}),
    (RELAXED, 0.15, {"linearization_level": 2, "cp_model_probing_level": 2, "cut": False}),
)
# Without conflict cliques but with the count loads (model.py: effort or balance in the objective;
# three agents or more, two arms and a person, where no separation pair is a conflict), the
# relaxation is strong too, once the counts are in: "an H with both arms and the person" (17
# blocks, balance weight 1) has its relaxation's optimum, 43.9175, proven in 0.25 deterministic s
# with the zones' counts, and that is the optimum. There the table is max_lp, the relaxation
# (sequenced), then CP-SAT's default search; over 7 of the slow set's three-agent problems (one
# worker) it proved 5 (that H too, 9.3% from its bound with the phases above) where the phases
# above proved 4, and left one gap over 1% where they left 2. Only there (effort or balance in the
# objective): the 50 x 4 stock-zone problem (the makespan alone) ended unproven with it after 9 s,
# where the phases above prove it in 3.
# The relaxation there runs with CP-SAT's default linearization, and with most of the share: its LP
# of the full linearization costs more than it bounds on these pure assignments. "The letter U,
# everyone on the team" (15 blocks, 2 arms and a person) has its relaxation proven in 0.11
# deterministic s so, not within 0.5 with linearization_level 2 (it ended 7.3% from its bound); over
# the slow set's 17 such problems (one worker) none lost, the 3-agent H (h13-control-7) in 0.26
# deterministic s instead of 0.32, 3.07 deterministic s in all instead of 3.74 (bench/results/README.md).
COUNTED_PHASES: tuple[Phase, ...] = (
    ("max_lp", 0.05, {"linearization_level": 2}),
    (RELAXED, 0.25, {}),
    ("default", 0.05, {}),
)
PROVE_SHARE = sum(share for _, share, _ in PHASES)  # every table's shares sum to it
# On models with conflict cliques, when the prover has not proven it, the relaxation once more
# after the full search, told the better incumbent that search found (solver.py). With the
# relaxation moved forward above, 3 problems the relaxation last used to prove were lost (the red
# I, the T with a red top bar, the U with 20 blocks); this closing phase proves the U and one more
# again, and loses 2 the longer full search proved: 82 of the 131 slow problems proven either way
# (bench/results/proof_set.json is with it); without it, that U ended unproven on one worker.
CLOSING_SHARE = 0.15
CLOSING_PHASES: tuple[Phase, ...] = ((RELAXED, CLOSING_SHARE, {"linearization_level": 2, "cp_model_probing_level": 2}),)
# Of a relaxed phase's work, the share that sequences its assignment (sequence()).
SEQUENCE_SHARE = 0.1


@dataclass(frozen=True)
class Proof:
    """What the prover found: its best solution (or the incumbent), a lower bound, and whether
    they meet."""

    proven: bool
    choices: dict[str, Choice] | None  # the best solution: a phase's, or the incumbent
    objective: int | None              # the model's integer objective of `choices`
    bound: int                         # a proven lower bound on the model's objective
    dtime: float                       # deterministic seconds spent
    phases: tuple[str, ...]            # the phases run, for diagnosis

    def note(self) -> str:
        verdict = "proved optimality" if self.proven else f"bound {self.bound}"
        return f"prover ({', '.join(self.phases)}): {verdict} in {self.dtime:.3f} deterministic s"


def prove(built: BuiltModel, budget: Budget, work: float, incumbent: dict[str, Choice] | None = None, *,
          seed_offset: int = 0, phases: tuple[Phase, ...] | None = None, bound: int = 0) -> Proof:
    """Run the phases (by default the model's table) within `work` deterministic seconds in all,
    from a proven lower `bound` if one is known; never interrupted."""
    choices = incumbent
    objective = built.objective_of(incumbent) if incumbent else None
    used, ran = 0.0, []
    table = _phases(built) if phases is None else phases
    total = sum(share for _, share, _ in table)
    for name, share, settings in table:
        ran.append(name)
        relaxed = name == RELAXED
        model = relaxation(built.model) if relaxed else built.model.clone()
        if bound:
            model.add(built.objective >= bound)
        settings = dict(settings)
        cut = objective is not None and bool(settings.pop("cut", True))
        if cut and objective is not None:
            model.add(built.objective <= objective - 1)
        solver = cp_model.CpSolver()
        phase_work = work * share / total
        configure(solver, budget, dtime=phase_work * (1 - SEQUENCE_SHARE) if relaxed else phase_work, seed_offset=seed_offset,
                  size=sum(len(o) for o in built.task_options.values()))
        for key, value in settings.items():
            setattr(solver.parameters, key, value)
        run = run_cp_sat(built, model, solver, budget)
        used += run.dtime
        found, wall_stop = (run.choices, run.objective), run.stopped_by_wall
        if relaxed:
            # A solution of the relaxation is no schedule, but its assignment is usually one's at
            # the same objective (sequence()); its bound holds for the model, the sequencing's not.
            found = None, None
            if run.choices is not None and not wall_stop:
                sequenced = sequence(built, budget, run.choices, phase_work * SEQUENCE_SHARE, seed_offset)
                used += sequenced.dtime
                found, wall_stop = (sequenced.choices, sequenced.objective), sequenced.stopped_by_wall
        if found[1] is not None and (objective is None or found[1] < objective):
            choices, objective = found
        if run.status in (cp_model.OPTIMAL, cp_model.FEASIBLE, cp_model.UNKNOWN):
            bound = max(bound, math.ceil(run.bound - 1e-6))
        if wall_stop:
            break  # the clock cut this phase: what it found is no proof the rule may take
        # (With `cut`, the incumbent is there: this phase could only have improved it.)
        if cut and objective is not None and run.status == cp_model.INFEASIBLE:
            return Proof(True, choices, objective, objective, used, tuple(ran))
        if relaxed:
            if objective is not None and objective <= bound:
                return Proof(True, choices, objective, objective, used, tuple(ran))
            continue
        if run.status == cp_model.OPTIMAL or (objective is not None and objective <= bound):
            return Proof(True, choices, objective, bound if objective is None else max(bound, objective), used, tuple(ran))
        if run.status in (cp_model.INFEASIBLE, cp_model.MODEL_INVALID):
            break  # the full search says what is wrong with the problem
    return Proof(False, choices, objective, bound, used, tuple(ran))


def _phases(built: BuiltModel) -> tuple[Phase, ...]:
    if not built.conflict_cliques:
        weighted = bool(built.weights[1] or built.weights[2])  # effort or balance: where it was measured
        return COUNTED_PHASES if built.count_loads and weighted and len(built.problem.agents) > 2 else PHASES
    return TWO_AGENT_CLIQUE_PHASES if len(built.problem.agents) == 2 else CLIQUE_PHASES


def sequence(built: BuiltModel, budget: Budget, assignment: dict[str, Choice], dtime: float, seed_offset: int) -> Run:
    """The whole model with every task's option fixed to the one `assignment` chose (a solution
    of the relaxation, whose start times mean nothing): what is left to find is the order of the
    tasks, which CP-SAT's default search finds at once on these models."""
    model = built.model.clone()
    for task_id, choice in assignment.items():
        for k, option in enumerate(built.task_options[task_id]):
            model.add(built.presence[task_id, k] == int(option is choice.option))
    solver = cp_model.CpSolver()
    configure(solver, budget, dtime=dtime, seed_offset=seed_offset, size=sum(len(o) for o in built.task_options.values()))
    return run_cp_sat(built, model, solver, budget)


def relaxation(model: cp_model.CpModel) -> cp_model.CpModel:
    """A copy of the model without its no-overlaps: every schedule of the model is a solution of
    it, so its optimum (and any bound CP-SAT proves on it) bounds the model's objective."""
    relaxed = model.clone()
    for constraint in relaxed.proto.constraints:
        if constraint.has_no_overlap():
            constraint.clear_no_overlap()
    return relaxed
