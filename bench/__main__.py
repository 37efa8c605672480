"""`python -m bench [latency|scaling|big|fjsp|sim|demo|estimates|security|adapt|soak|startup|people|trace_monitor|
missions_in_a_row|safety|failover|all] [--save]`:
run the benchmarks and write their figures: to bench/results/ (tracked, what the README quotes) only
with --save, else to eval-results/bench/; the last line says where.
`python -m bench generate --tasks 1000 --agents 20 -o problem.json`: write a stock-zone problem.
`python -m bench local_llm [--save]`: the shipped local model through `tessera eval` (bench/local_llm.py; it needs
`make setup-llm`, so `all` leaves it out).

Every solve states its parameters (time limit, workers, seed, reproducibility, wall cap); the
results files record them and the machine, so a figure can be reproduced with the command
printed beside it. The solver's benchmarks lift the wall-clock stop (--wall-limit, default
600 s): on a shared machine a reproducible solve may then take longer than its limit, but it
gives the same figures however loaded the machine is; wall and CPU time are reported beside them.
`startup` measures the time limit itself as users get it (no --wall-limit).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

from rich.console import Console

import cp_models as cp
from bench.results_dir import add_save_flag, results_dir

ROOT = Path(__file__).resolve().parent.parent
KINDS = ("latency", "scaling", "big", "fjsp", "sim", "demo", "estimates", "security", "adapt", "soak", "startup", "people", "trace_monitor",
         "missions_in_a_row", "safety", "failover")

console = Console()


def _machine() -> dict:
    return {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()}


def _generate(argv: list[str]) -> None:
    from bench.stock_zones import stock_zone_problem

    parser = argparse.ArgumentParser(prog="python -m bench generate", description="write a stock-zone SchedulingProblem")
    parser.add_argument("--tasks", type=int, default=1000)
    parser.add_argument("--agents", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--nearest", type=int, default=6, help="agents per task (default 6)")
    parser.add_argument("--capacity", type=float, default=1.1, help="blocks per stock, times the fair share (default 1.1)")
    parser.add_argument("--neighbour", choices=["next", "nearest"], default="next",
                        help="whose stock an agent may also use (default: the next one around the table)")
    parser.add_argument("--jitter", type=float, default=0.0, metavar="M", help="move agents off the circle by up to M metres")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    data = stock_zone_problem(args.tasks, args.agents, args.seed, nearest=args.nearest, capacity=args.capacity,
                              neighbour=args.neighbour, jitter_m=args.jitter)
    args.output.write_text(json.dumps(data))
    console.print(f"wrote {args.output}: {len(data['tasks'])} tasks, {len(data['agents'])} agents "
                  f"(solve it with: tessera solve {args.output})")


def _run(which: set[str], args: argparse.Namespace, results: dict, folder: Path) -> None:
    parameters = cp.SolveParameters(time_limit_s=args.time_limit, workers=args.workers, seed=args.seed,
                                    wall_limit_s=args.wall_limit)
    if "latency" in which:
        from bench.latency import bench_big_plan, bench_latency
        from bench.latency_corpus import bench_corpus

        results["latency"] = bench_latency(parameters)
        results["big_plan"] = bench_big_plan(parameters, runs=args.repeat)
        # The corpus row measures the defaults users get: no lifted wall cap.
        results["latency_corpus"] = bench_corpus(parameters.model_copy(update={"wall_limit_s": None}),
                                                 sample_every=args.corpus_sample_every)
    if "scaling" in which:
        from bench.scaling import bench_scaling

        results["scaling"] = bench_scaling(parameters, repeat=args.repeat)
    if "big" in which:
        from bench.scaling import bench_big

        results["big"] = bench_big(workers=args.workers, seed=args.seed, repeat=args.repeat)
    if "fjsp" in which:
        from bench.fjsp import bench_fjsp

        results["fjsp"] = bench_fjsp(parameters, repeat=args.repeat, with_plain=not args.no_plain)
    if "sim" in which:
        from bench.sim_demo import bench_sim

        results["sim"] = bench_sim()
    if "demo" in which:
        from bench.sim_demo import bench_demo

        results["demo"] = bench_demo(folder)
    if "estimates" in which:
        from bench.estimates import bench_estimates

        results["estimates"] = bench_estimates(args.time_limit, args.workers, args.seed)
    if "security" in which:
        from bench.zenoh_security import bench_security

        results["security"] = bench_security()
    if "adapt" in which:
        from bench.adapt import bench_adapt

        results["adapt"] = bench_adapt(folder, scenarios=args.scenarios or 30, latency_runs=args.latency_runs,
                                       seed=args.seed)
    if "startup" in which:
        from bench.startup import bench_startup

        results["startup"] = bench_startup(runs=args.startup_runs, limit_runs=args.limit_runs, limit_s=args.time_limit)
    if "people" in which:
        from bench.people import bench_people

        results["people"] = bench_people(seeds=args.seeds, time_limit_s=min(args.time_limit, 2.0))
    if "trace_monitor" in which:
        from bench.trace_monitor import bench_trace_monitor

        results["trace_monitor"] = bench_trace_monitor(folder)
    if "missions_in_a_row" in which:
        from bench.missions_in_a_row import bench_missions_in_a_row

        results["missions_in_a_row"] = bench_missions_in_a_row(folder)
    if "safety" in which:
        from bench.safety import bench_safety

        results["safety"] = bench_safety(folder, runs=args.scenarios or 50, baseline_runs=args.baseline_runs,
                                         seed=args.seed, lock=args.lock)
    if "failover" in which:
        from bench.failover import bench_failover

        results["failover"] = bench_failover(folder, runs=args.failover_runs, seed=args.seed, netns=args.failover_netns,
                                             netns_runs=args.failover_netns_runs)
    if "soak" in which:
        from bench.soak import DEFAULT_SCENARIOS, bench_soak

        results["soak"] = bench_soak(folder, scenarios=args.scenarios or DEFAULT_SCENARIOS, seed=args.seed)


def main(argv: list[str] | None = None) -> None:
    import sys

    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["generate"]:
        return _generate(argv[1:])
    if argv[:1] == ["local_llm"]:
        from bench.local_llm import main as local_llm

        return local_llm(argv[1:])
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("which", nargs="*", default=["all"], choices=["all", *KINDS])
    parser.add_argument("--time-limit", type=float, default=10.0, help="seconds per solve (default 10)")
    parser.add_argument("--workers", type=int, default=2, help="CP-SAT workers (default 2)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--wall-limit", type=float, default=600.0,
                        help="wall-clock stop of the reproducible solves (default 600 s: see above)")
    parser.add_argument("--repeat", type=int, default=2, help="runs of each reproducible solve (default 2)")
    parser.add_argument("--no-plain", action="store_true", help="skip the plain FJSP reference model")
    parser.add_argument("--scenarios", type=int, default=None,
                        help="adapt: random fault scenarios (default 30); soak: scenarios in all (default 110: "
                             "100 demo runs, 5 service restarts, 5 router outages); safety: runs with an intrusion "
                             "(default 50)")
    parser.add_argument("--baseline-runs", type=int, default=5,
                        help="safety: runs without an intrusion, and as many without the monitor (default 5)")
    parser.add_argument("--lock", metavar="FILE", help="safety: take this file lock (flock) around each demo run")
    parser.add_argument("--corpus-sample-every", type=int, default=12, metavar="K",
                        help="latency: every K-th planned corpus mission in a fresh process (default 12)")
    parser.add_argument("--latency-runs", type=int, default=10, help="adapt: in-process runs per world (default 10)")
    parser.add_argument("--seeds", type=int, default=5, help="people: seeds, each a sequence of missions (default 5)")
    parser.add_argument("--failover-runs", type=int, default=20,
                        help="failover: missions whose dispatching replica is killed (default 20)")
    parser.add_argument("--failover-netns", action="store_true",
                        help="failover: also the scenarios across network namespaces (root and `ip`: a replica "
                             "killed, a router link cut, a router restarted)")
    parser.add_argument("--failover-netns-runs", type=int, default=1, metavar="N",
                        help="failover --failover-netns: runs of each scenario (default 1)")
    add_save_flag(parser)
    parser.add_argument("--startup-runs", type=int, default=11, help="startup: fresh processes per figure (default 11)")
    parser.add_argument("--limit-runs", type=int, default=3,
                        help="startup: fresh processes per time-limit row (default 3)")
    args = parser.parse_args(argv)
    which = set(KINDS) if "all" in args.which else set(args.which)
    folder = results_dir(args.save)
    summary_path = folder / "summary.json"
    results = json.loads(summary_path.read_text()) if summary_path.exists() else {}
    results["machine"] = _machine()  # every section below was measured on it (run them all to refresh all)
    _run(which, args, results, folder)
    for key in ("big_plan", "latency_corpus", *KINDS):
        if key in results:
            (folder / f"{key}.json").write_text(json.dumps(results[key], indent=2) + "\n")
    summary_path.write_text(json.dumps(results, indent=2) + "\n")
    from bench.report import write_markdown

    markdown = write_markdown(results)
    (folder / "README.md").write_text(markdown)
    console.print(markdown)
    # print, not rich: a path is never wrapped
    print(f"figures written to {folder}/" + ("" if args.save else " (--save writes them to bench/results/)"))


if __name__ == "__main__":
    main()
