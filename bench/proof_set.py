"""The slow-to-prove set of issue 21: where the prover's changes are measured, by deterministic work.

`python -m bench.proof_set [IDS] [--save]`: every corpus mission named in IDS (default
bench/proof_set_ids.txt: the Done-when missions, at most 30 blocks and 4 agents, that were unproven
or took over 0.8 s of solving, one per distinct SchedulingProblem) is grounded as bench latency's
corpus row grounds it and solved with the default parameters, the wall clock lifted, with one
worker: the sequence a 2-worker solve runs on its first thread (the prover, the full search, the
closing neighbourhood search, seeded as on that thread), which is the one whose proofs decide
(cp_models/solver.py). Reported per problem: status, gap, and the CP-SAT deterministic seconds the
sequence spent (all its solves), which do not depend on the machine's load; CPU and wall seconds
beside them. A proof in under 0.3 deterministic s is one a quiet machine gives in about a second.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import threading
import time
from pathlib import Path
from typing import Any

import cp_models.solver as solver_module
from bench.latency_corpus import _ground, planned_cases
from bench.results_dir import add_save_flag, results_dir
from cp_models.checker import check_schedule
from cp_models.cp_sat import cp_model
from cp_models.schedule import SolveParameters

__all__ = ["IDS", "bench_proof_set"]

IDS = Path(__file__).resolve().parent / "proof_set_ids.txt"
FAST_DTIME = 0.3


class _Work(threading.local):
    dtime = 0.0


def _counting() -> _Work:
    """CP-SAT's deterministic time, summed over every solve of this thread."""
    work, solve = _Work(), cp_model.CpSolver.solve

    def counted(self: cp_model.CpSolver, *args: Any, **kwargs: Any) -> cp_model.CpSolverStatus:
        status = solve(self, *args, **kwargs)
        work.dtime += self.deterministic_time
        return status

    cp_model.CpSolver.solve = counted  # type: ignore[method-assign]
    # With one worker the closing neighbourhood search is thread 0's; seed it as thread 1 of 2.
    lns = solver_module._Searches._lns
    solver_module._Searches._lns = lambda self, i, target, stop: lns(self, max(i, 1), target, stop)  # type: ignore[method-assign]
    return work


def bench_proof_set(ids: list[str]) -> dict[str, Any]:
    work = _counting()
    cases = {c["id"]: c for c in planned_cases()}
    parameters = SolveParameters(time_limit_s=10, workers=1, seed=0, wall_limit_s=600)
    rows: list[dict[str, Any]] = []
    for mission_id in ids:
        problem = _ground(cases[mission_id])
        assert not isinstance(problem, str), (mission_id, problem)
        work.dtime, t0, c0 = 0.0, time.perf_counter(), time.process_time()
        schedule = solver_module.solve(problem, parameters)
        rows.append(
            {
                "id": mission_id,
                "problem": hashlib.sha256(problem.model_dump_json().encode()).hexdigest()[:16],
                "tasks": len(problem.tasks),
                "agents": len(problem.agents),
                "status": schedule.status.value,
                "gap": schedule.gap,
                "objective": schedule.objective,
                "dtime": round(work.dtime, 4),
                "cpu_s": round(time.process_time() - c0, 2),
                "wall_s": round(time.perf_counter() - t0, 2),
                "valid": not check_schedule(problem, schedule),
            }
        )
    return {
        "command": "python -m bench.proof_set",
        "parameters": parameters.model_dump(),
        "problems": len(rows),
        "proven": sum(r["status"] == "OPTIMAL" for r in rows),
        "proven_within_0_3_dtime": sum(r["status"] == "OPTIMAL" and r["dtime"] <= FAST_DTIME for r in rows),
        "gap_over_1pct": sum(r["gap"] > 0.01 for r in rows),
        "worst_gap": max((r["gap"] for r in rows), default=None),
        "dtime_sum": round(sum(r["dtime"] for r in rows), 2),
        "all_valid": all(r["valid"] for r in rows),
        "rows": rows,
    }


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.proof_set", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("ids", nargs="?", type=Path, default=IDS, help="mission ids, one a line")
    add_save_flag(parser)
    args = parser.parse_args()
    result = bench_proof_set(args.ids.read_text().split())
    path = results_dir(args.save) / "proof_set.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=2))
    print(f"figures written to {path}")


if __name__ == "__main__":
    main()
