"""bench/results/README.md from the results: one markdown section per benchmark."""

from __future__ import annotations

__all__ = ["write_markdown"]


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f}%"


def _span(values) -> str:
    """'1.2' for one run or equal runs, '1.2 / 1.4' for several."""
    if not isinstance(values, list):
        return "-" if values is None else f"{values:g}"
    shown = ["-" if v is None else f"{v:g}" for v in values]
    return shown[0] if len(set(shown)) == 1 else " / ".join(shown)


def _params(p: dict) -> str:
    mode = "reproducible" if p.get("reproducible", True) else "--fast"
    wall = f", wall cap {p['wall_limit_s']:g} s" if p.get("wall_limit_s") else ""
    return f"{p['time_limit_s']:g} s limit, {p['workers']} workers, seed {p['seed']}, {mode}{wall}"


def _latency(r: dict) -> list[str]:
    return [
        "## Planning latency (`python -m bench latency`)", "",
        f"`tessera plan \"{r['mission']}\"` in-process, {r['runs']} runs, {_params(r['parameters'])}.", "",
        "| median | p90 | min | max | median solve | statuses | distinct schedules |", "|---|---|---|---|---|---|---|",
        f"| {r['median_s'] * 1000:.0f} ms | {r['p90_s'] * 1000:.0f} ms | {r['min_s'] * 1000:.0f} ms | "
        f"{r['max_s'] * 1000:.0f} ms | {r['median_solve_s'] * 1000:.0f} ms | {', '.join(r['statuses'])} | "
        f"{r.get('distinct_schedules', '-')} |", "",
    ]


def _big_plan(r: dict) -> list[str]:
    lines = [
        "## A big grounded plan (`python -m bench latency`)", "",
        f"`tessera plan \"{r['mission']}\"` on a {r['world']['cols']}x{r['world']['rows']} grid with {r['world']['blocks']} "
        f"blocks, {r['world']['humans']} people and {r['world']['robots']} arms, {_params(r['parameters'])}; "
        "objective = makespan + 0.5 x effort (the default weights).", "",
        "| run | tasks x agents (options) | interpret + ground s | solve s | total s | CPU s | status | objective | bound | gap | "
        "makespan s | makespan bound s | makespan gap | reproducible | valid |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for i, row in enumerate(r["rows"], start=1):
        lines.append(
            f"| {i} | {row['tasks']} x {row['agents']} ({row['options']}) | {row['interpret_and_ground_s']} | {row['solve_s']:.1f} | "
            f"{row['total_s']} | {row.get('cpu_s', '-')} | {row['status']} | {row['objective']:.1f} | {row['bound']:.1f} | {_pct(row['gap'])} | "
            f"{row['makespan_s']:.1f} | {row['makespan_bound_s']:.1f} | {_pct(row['makespan_gap'])} | {row['reproducible']} | {row['valid']} |")
    prints = {row["fingerprint"] for row in r["rows"]}
    lines += ["", f"Same schedule in every run: {len(prints) == 1}.", ""]
    return lines


def _latency_corpus(r: dict) -> list[str]:
    def row(name: str, summary: dict, unit: str) -> str:
        return (f"| {name} | {summary['with_plan']} | {summary['p50_s']} | {summary['p95_s']} | {summary['max_s']} | "
                f"{summary['over_1_5_s']} / {summary['over_3_s']} | {_pct(summary['proven_share'])} "
                f"({summary['proven_optimal']}) | {summary['gap_over_1pct']} | {_pct(summary['worst_gap'])} |")

    fresh = r["fresh"]
    load = r["load_average"]
    unproven = r["in_process"]["done_when"]["unproven"]
    lines = [
        "## Planning latency over the corpora (`python -m bench latency`)", "",
        f"Every planned mission of the public corpus and of bench/corpus ({r['planned_cases']} cases whose "
        f"expectation is a plan; {len(r['not_planned'])} of them got no plan: {', '.join(x['id'] for x in r['not_planned']) or '-'}), "
        f"with their world flags and {_params(r['parameters'])} (the defaults). In-process: every mission, "
        f"interpretation and grounding then `cp_models.solve`; its {r['distinct_problems']} distinct "
        "problems are solved once each (a default solve is reproducible) and counted for every mission "
        f"that grounds to them. Fresh process: {fresh['sample']}, `tessera plan MISSION ARGS --json`, wall "
        "time from launch to exit, imports included. Done-when: missions of at most "
        f"{r['done_when']['max_tasks']} tasks and {r['done_when']['max_agents']} agents. Load average "
        f"(1, 5, 15 min) before {load['before']}, after the in-process part {load['after_in_process']}, "
        f"after {load['after']}.", "",
        "| population | plans | p50 s | p95 s | max s | over 1.5 s / 3 s | proven optimal | gap > 1% | worst gap |",
        "|---|---|---|---|---|---|---|---|---|",
        row("in-process solve, all", r["in_process"]["all"], "solve"),
        row("in-process solve, Done-when", r["in_process"]["done_when"], "solve"),
        row("fresh-process wall, sample", fresh["all"], "wall"),
        row("fresh-process wall, sample, Done-when", fresh["done_when"], "wall"),
        row("fresh-process solve, sample, Done-when", fresh["done_when_solve"], "solve"),
        "",
        f"Every schedule valid (independent checker): {r['in_process']['all_valid']}. Unproven missions "
        f"(in-process, Done-when, {len(unproven)}): {', '.join(unproven[:40]) or '-'}"
        f"{' ...' if len(unproven) > 40 else ''}.", "",
    ]
    return lines


def _scaling(r: dict) -> list[str]:
    lines = [
        "## Scaling (`python -m bench scaling`)", "",
        f"Stock-zone problems (bench/stock_zones.py: agents around a table, one stock zone each, the 6 nearest "
        f"agents per task with their own and the next agent's stock, 1.1 x the fair share of blocks per stock), "
        f"{_params(r['parameters'])}, each row {r['repeat']} times in a fresh process (figures of several runs "
        "are separated by /). LP gap = (makespan - LP bound) / makespan, the LP bound being the workload relaxation "
        "(cp_models/bounds.py); the schedule's own `makespan_bound_s` is the best of that and the solver's proof. "
        "Peak memory is the solving process's peak RSS.", "",
    ]
    headers = ["tasks x agents", "options", "status", "makespan s", "LP bound s", "LP gap", "proven bound s",
               "greedy makespan s", "greedy LP gap", "first solution s", "solve s", "CPU s", "model build s", "peak MB",
               "same schedule", "valid"]
    cells = [[f"{row['tasks']} x {row['agents']}", row["options"], row["status"], f"{row['makespan_s']:.1f}",
              f"{row['lp_bound_s']:.1f}", _pct(row["gap_to_lp_bound"]), f"{row['makespan_bound_s']:.1f}",
              f"{row['greedy_makespan_s']:.1f}", _pct(row["greedy_gap_to_lp_bound"]), _span(row["first_solution_s"]),
              _span(row["solve_time_s"]), _span(row.get("cpu_s")), _span(row["build_model_s"]), _span(row["peak_rss_mb"]),
              row["runs_identical"], row["valid"]] for row in r["rows"]]
    return lines + _table(headers, cells)


def _table(headers: list[str], cells: list[list]) -> list[str]:
    return ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers),
            *("| " + " | ".join(str(c) for c in row) + " |" for row in cells), ""]


def _big(r: dict) -> list[str]:
    lines = [
        "## 1000 tasks x 20 agents through `tessera solve` (`python -m bench big`)", "",
        f"{r['problem']}, generated to a JSON file and solved by `tessera solve FILE --json`, {r['workers']} workers. "
        "Wall is from launch to exit (imports, loading and writing included); CPU is the process's.", "",
    ]
    headers = ["layout", "limit", "mode", "status", "makespan s", "LP bound s", "LP gap", "first solution s", "solve s",
               "wall s", "CPU s", "peak MB", "reproducible", "same schedule", "valid"]
    cells = [[row.get("layout", "-"), f"{row['time_limit_s']:g} s", row["mode"], row["status"], f"{row['makespan_s']:.1f}",
              f"{row['lp_bound_s']:.1f}", _pct(row["gap_to_lp_bound"]), row["first_solution_s"], _span(row["solve_time_s"]),
              _span(row["wall_s"]), _span(row["cpu_s"]), _span(row["peak_rss_mb"]), row["reproducible"],
              row["runs_identical"], row["valid"]] for row in r["rows"]]
    return lines + _table(headers, cells)


def _fjsp(r: dict) -> list[str]:
    lines = [
        "## Brandimarte FJSP (`python -m bench fjsp`)", "",
        f"Tessera: {_params(r['parameters'])}, {r['repeat']} runs per instance. --fast: {_params(r['fast_parameters'])}. "
        "'plain' is the formulation of OR-Tools' own sample (bench/plain_fjsp.py), with the --fast parameters.", "",
        "| instance | size | best known | greedy | Tessera | bound | gap | wall s | CPU s | same schedule | --fast (CPU s) | "
        "--fast, as long (limit s, CPU s) | plain (CPU s) | valid |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in r["rows"]:
        lines.append(
            f"| {row['instance']} | {row['jobs']}x{row['machines']} ({row['operations']} ops) | {row['best_known']} | "
            f"{row['greedy_makespan']:g} | {row['makespan']:g} | {row['bound']:g} | {_pct(row['gap_to_best_known'])} | "
            f"{_span(row['wall_s'])} | {_span(row['cpu_s'])} | {row['runs_identical']} | "
            f"{row['fast_makespan']:g} ({row['fast_cpu_s']}) | {row['matched_makespan']:g} ({row['matched_limit_s']:g}, {row['matched_cpu_s']}) | "
            f"{row.get('plain_makespan') or '-'} ({row.get('plain_cpu_s', '-')}) | {row['valid']} |")
    lines += ["", f"Mean gap to best known: **{_pct(r['mean_gap_to_best_known'])}** reproducible, "
              f"{_pct(r['fast_mean_gap_to_best_known'])} with --fast at the same limit, "
              f"{_pct(r['matched_mean_gap_to_best_known'])} with --fast given as long as the reproducible run took"
              + (f", {_pct(r['plain_mean_gap_to_best_known'])} for the plain model; never worse than plain: "
                 f"{r['never_worse_than_plain']}" if "plain_mean_gap_to_best_known" in r else "")
              + f". Every instance gave the same schedule in every run: {r['all_runs_identical']}.", ""]
    return lines


def _sim(r: dict) -> list[str]:
    lines = ["## Simulation speed (`python -m bench sim`)", "",
             "Five pick-and-places per agent in its own MuJoCo scene (8x8 lab), stepped as fast as it goes.", "",
             "| agent | tasks ok | sim s per task | sim s | wall s | real-time factor |", "|---|---|---|---|---|---|"]
    for row in r["rows"]:
        lines.append(f"| {row['agent']} | {row['succeeded']}/{row['tasks']} | {row['sim_s_per_task']} | {row['sim_s']} | "
                     f"{row['wall_s']} | {row['real_time_factor']}x |")
    return lines + [""]


def _demo(r: dict) -> list[str]:
    lines = ["## Demo wall time (`python -m bench demo`)", "",
             f"`tessera demo \"{r['mission']}\"`: router, two worker processes, dispatch, verification, "
             "recording and snapshot, from start to exit.", "",
             "| speed | wall s | verified | planned makespan (plan s) | actual makespan | events |", "|---|---|---|---|---|---|"]
    for row in r["rows"]:
        unit = "wall s" if row.get("time_unit") == "wall_s" else "plan s"
        lines.append(f"| {row['speed']} | {row['wall_s']} | {row['verified']} | {row['planned_makespan_s']} | "
                     f"{row['actual_makespan_s']} {unit} | {row['events']} |")
    return lines + [""]


def _estimates(data: dict) -> list[str]:
    from bench.estimates import markdown

    return markdown(data)


def _security(data: dict) -> list[str]:
    from bench.zenoh_security import markdown

    return markdown(data)


def _adapt(data: dict) -> list[str]:
    from bench.adapt import markdown

    return markdown(data)


def _people(data: dict) -> list[str]:
    from bench.people import markdown

    return markdown(data)


def _trace_monitor(data: dict) -> list[str]:
    from bench.trace_monitor import markdown

    return markdown(data)


def _safety(data: dict) -> list[str]:
    from bench.safety import markdown

    return markdown(data)


def _soak(data: dict) -> list[str]:
    from bench.soak import markdown

    return markdown(data)


def _missions_in_a_row(data: dict) -> list[str]:
    from bench.missions_in_a_row import markdown

    return markdown(data)


def _failover(data: dict) -> list[str]:
    from bench.failover import markdown

    return markdown(data)


def _startup(data: dict) -> list[str]:
    from bench.startup import markdown

    return markdown(data)


SECTIONS = {"latency": _latency, "big_plan": _big_plan, "latency_corpus": _latency_corpus, "scaling": _scaling, "big": _big, "fjsp": _fjsp,
            "sim": _sim, "demo": _demo, "estimates": _estimates, "security": _security, "adapt": _adapt,
            "soak": _soak, "startup": _startup, "people": _people,
            "trace_monitor": _trace_monitor, "missions_in_a_row": _missions_in_a_row, "safety": _safety,
            "failover": _failover}


def write_markdown(results: dict) -> str:
    lines = ["# Benchmark results", "", f"Machine: {results.get('machine')}", ""]
    for key, section in SECTIONS.items():
        data = results.get(key)
        # Sections written before the solver's rework lack the fields their tables need now.
        if data is not None and _current(key, data):
            lines += section(data)
    return "\n".join(lines)


def _current(key: str, data: dict) -> bool:
    if key == "scaling":
        return "repeat" in data
    if key == "fjsp":
        return "matched_mean_gap_to_best_known" in data
    return True
