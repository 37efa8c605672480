"""`python -m bench.suggestions`: the suggestions every refused mission of the corpora gets.

Every case of the public corpus and of bench/corpus/*.jsonl that expects `feasible: false` is
planned as `tessera plan` would (offline adapter, the case's world flags, the solver parameters
given here). A refusal that says the mission cannot be done in this world (error kind infeasible
or invalid, after the mission was read) must get at least one suggestion, and every suggestion with
a mission must plan as offered: its text is planned again from scratch, and its reading must be
the spec the suggestion was made for. The others (not understood, a question back, a number out of
range, which is refused before a spec exists) get none, and are counted apart.

Writes suggestions.json (to bench/results/ with --save, else to eval-results/bench/): per case the
refusal, its suggestions and the time spent finding them; the counts; suggestions per case and
the search time (p50, p95, max). Exit code 1 when a refusal in scope has no suggestion or a
suggestion does not plan as offered.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import platform
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

import cp_models as cp
from bench.results_dir import add_save_flag, results_dir
from planner_service.cli.options import world_from_args
from planner_service.errors import MissionError
from planner_service.evaluation.harness import DEFAULT_CORPUS, Case, load_corpus, quantile
from planner_service.pipeline import plan_async, suggestions_for
from planner_service.suggestions import SUGGESTED_KINDS, reads_back

ROOT = Path(__file__).resolve().parent.parent
CORPORA = [DEFAULT_CORPUS, *sorted((ROOT / "bench" / "corpus").glob("*.jsonl"))]

__all__ = ["CORPORA", "refused_cases", "sweep_case"]


def refused_cases(corpora: list[Path] = CORPORA) -> list[tuple[str, Case]]:
    """(corpus file name, case) of every case expecting no plan (`feasible: false`)."""
    return [(path.name, case) for path in corpora for case in load_corpus(path) if case.expect.get("feasible") is False]


async def sweep_case(case: Case, parameters: cp.SolveParameters) -> dict:
    """One refused case: its refusal, its suggestions, whether each plans as offered, and the time
    the search took."""
    world = world_from_args(case.args)
    row: dict = {"id": case.id, "mission": case.mission, "args": case.args}
    try:
        await plan_async(case.mission, world, parameters=parameters, suggest=False)
    except MissionError as exc:
        row |= {"kind": exc.kind, "message": exc.message, "in_scope": exc.kind in SUGGESTED_KINDS and exc.spec is not None}
        started = time.perf_counter()
        found = await suggestions_for(exc, world, parameters=parameters)
        row["search_s"] = round(time.perf_counter() - started, 4)
        row["suggestions"] = []
        for s in found:
            entry: dict = s.to_json()
            if s.mission is not None:
                try:
                    result = await plan_async(s.mission, world, parameters=parameters, suggest=False)
                    entry["plans"] = s.spec is not None and reads_back(s.spec, result.interpretation.spec)
                    entry["blocks"] = len(result.target_cells)
                except MissionError as again:
                    entry["plans"] = False
                    entry["refused"] = again.message
            row["suggestions"].append(entry)
        return row
    row |= {"kind": "planned", "in_scope": False, "suggestions": []}
    return row


def _summary(rows: list[dict]) -> dict:
    scope = [r for r in rows if r["in_scope"]]
    counts = [len(r["suggestions"]) for r in scope]
    missions = [s for r in scope for s in r["suggestions"] if "mission" in s]
    times = [r["search_s"] for r in scope]
    return {
        "cases": len(rows),
        "out_of_scope": dict(Counter(r["kind"] for r in rows if not r["in_scope"])),
        "in_scope": len(scope),
        "in_scope_by_kind": dict(Counter(r["kind"] for r in scope)),
        "without_suggestion": [r["id"] for r in scope if not r["suggestions"]],
        "suggestions": sum(counts),
        "suggestions_per_case": {
            "mean": round(statistics.mean(counts), 2) if counts else 0,
            "min": min(counts, default=0),
            "max": max(counts, default=0),
            "histogram": dict(sorted(Counter(counts).items())),
        },
        "with_a_mission": sum(1 for r in scope if any("mission" in s for s in r["suggestions"])),
        "missions_offered": len(missions),
        "missions_not_planning": [(r["id"], s["mission"]) for r in scope for s in r["suggestions"] if "mission" in s and not s.get("plans")],
        "search_s": {"p50": round(quantile(times, 0.5), 3), "p95": round(quantile(times, 0.95), 3), "max": round(max(times), 3)} if times else None,
    }


async def _sweep(cases: list[tuple[str, Case]], parameters: cp.SolveParameters) -> list[dict]:
    rows = []
    for corpus, case in cases:
        row = await sweep_case(case, parameters)
        rows.append({"corpus": corpus, **row})
        mark = "-" if not row["in_scope"] else ("ok" if row["suggestions"] else "NONE")
        took = f" in {row['search_s']:.2f} s" if row["in_scope"] else ""
        print(f"{mark:4} {row['id']}: {len(row['suggestions'])} suggestion(s){took}", file=sys.stderr)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.suggestions", description=__doc__.splitlines()[0])
    parser.add_argument("--time-limit", type=float, default=2.0, help="the missions' CP-SAT time limit (default 2 s)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--case", action="append", default=[], help="only this case id (repeatable)")
    add_save_flag(parser)
    args = parser.parse_args(argv)
    parameters = cp.SolveParameters(time_limit_s=args.time_limit, workers=args.workers, seed=args.seed)
    cases = [(c, case) for c, case in refused_cases() if not args.case or case.id in args.case]
    started = time.perf_counter()
    rows = asyncio.run(_sweep(cases, parameters))
    summary = _summary(rows)
    out = {
        "command": "python -m bench.suggestions" + (f" --time-limit {args.time_limit:g}" if args.time_limit != 2.0 else ""),
        "solver": parameters.model_dump(mode="json"),
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "load_average_1m": round(os.getloadavg()[0], 2)},
        "duration_s": round(time.perf_counter() - started, 1),
        "summary": summary,
        "cases": rows,
    }
    folder = results_dir(args.save)
    (folder / "suggestions.json").write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(summary, indent=1))
    print(f"figures written to {folder}/" + ("" if args.save else " (--save writes them to bench/results/)"))
    return 1 if summary["without_suggestion"] or summary["missions_not_planning"] else 0


if __name__ == "__main__":
    sys.exit(main())
