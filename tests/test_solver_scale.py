"""The solver at scale and its promises: reproducible schedules, valid bounds, big problems near
their LP bound. Every schedule goes through the independent checker; the figures (how near, how
fast, how much memory) are measured by `python -m bench scaling`, not here."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import FJSP_DIR

import cp_models as cp
from bench.stock_zones import stock_zone_problem
from cp_models.bounds import workload_relaxation
from cp_models.decompose import DECOMPOSE_ABOVE_OPTIONS, worth_decomposing
from planner_service.cli.solve import load_problem

TESSERA = str(Path(sys.executable).with_name("tessera"))
# A wall-clock cap far above the work budget: the schedules must match however loaded the machine.
GENEROUS = {"wall_limit_s": 300}


def assignments(schedule) -> list[tuple]:
    data = schedule if isinstance(schedule, dict) else schedule.model_dump(mode="json")
    return [(a["task_id"], a["agent_id"], a["block_id"], a["start_s"], a["end_s"]) for a in data["assignments"]]


def generated(tmp_path: Path, tasks: int, agents: int, **kwargs) -> Path:
    """A problem written as plain JSON in the public schema, as an outside tool would."""
    path = tmp_path / f"stock_zones_{tasks}x{agents}.json"
    path.write_text(json.dumps(stock_zone_problem(tasks, agents, **kwargs)))
    return path


def tessera(*argv: str, hash_seed: str) -> dict:
    # Another string-hash salt per run: set iteration order must not leak into the schedule.
    env = {**os.environ, "PYTHONHASHSEED": hash_seed}
    proc = subprocess.run([TESSERA, *argv, "--json"], capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return json.loads(proc.stdout)


def test_tessera_solve_is_reproducible_across_processes(tmp_path):
    path = generated(tmp_path, 120, 8, seed=3)
    runs = [tessera("solve", str(path), "--time-limit", "1", "--workers", "2", "--seed", "0", "--wall-limit", "300",
                    hash_seed=h)["schedule"] for h in ("1", "2")]
    problem = json.loads(path.read_text())
    for schedule in runs:
        assert cp.check_schedule(problem, schedule) == []
        assert schedule["reproducible"] is True
        assert schedule["parameters"]["reproducible"] is True
    assert assignments(runs[0]) == assignments(runs[1])


@pytest.mark.parametrize("mission,flags,limit", [
    # The issue's two cases: the L's task order (proven optimal at once), and "Spell OK"'s makespan
    # (never proven: the answer is whatever the searches' work budgets reach).
    ("Build the letter L within the grid", [], "10"),
    ("Spell OK", ["--grid", "14x9", "--blocks", "40", "--humans", "2", "--robots", "2"], "0.5"),
])
def test_tessera_plan_is_reproducible_across_processes(mission, flags, limit):
    # The wall-clock stop lifted (--wall-limit), as the benchmarks do: the clock never decides.
    argv = ["plan", mission, *flags, "--time-limit", limit, "--workers", "2", "--seed", "0", "--wall-limit", "300"]
    first, second = (tessera(*argv, hash_seed=h) for h in ("3", "4"))
    assert cp.check_schedule(first["problem"], first["schedule"]) == []
    assert first["problem"] == second["problem"]
    assert first["schedule"]["reproducible"] and second["schedule"]["reproducible"]
    assert first["schedule"]["stopped_by"] == second["schedule"]["stopped_by"] != "time_limit"
    assert assignments(first["schedule"]) == assignments(second["schedule"])
    assert first["schedule"]["makespan_s"] == second["schedule"]["makespan_s"]


def test_neighbourhood_search_is_reproducible_in_process():
    # mk06 is never proven optimal in a second: the answer is the neighbourhood searches' own.
    problem = cp.to_problem(cp.read_fjsp(FJSP_DIR / "mk06.fjs"))
    parameters = cp.SolveParameters(time_limit_s=1, workers=2, seed=5, **GENEROUS)
    first, second = cp.solve(problem, parameters), cp.solve(problem, parameters)
    assert first.status == cp.SolveStatus.FEASIBLE and first.reproducible
    assert assignments(first) == assignments(second)
    assert cp.check_schedule(problem, first) == []
    assert first.makespan_s <= cp.greedy_schedule(problem).makespan_s


def test_one_worker_and_fast_mode_give_checked_schedules():
    problem = cp.to_problem(cp.read_fjsp(FJSP_DIR / "mk01.fjs"))
    for parameters in (cp.SolveParameters(time_limit_s=1, workers=1, seed=0, **GENEROUS),
                       cp.SolveParameters(time_limit_s=1, workers=2, seed=0, reproducible=False)):
        schedule = cp.solve(problem, parameters)
        assert schedule.has_solution and cp.check_schedule(problem, schedule) == []
        assert schedule.parameters == parameters
        assert schedule.makespan_bound_s <= schedule.makespan_s


def test_big_problem_is_decomposed_near_its_lp_bound(tmp_path):
    # 600 tasks x 12 agents, 12 options each: past the decomposition threshold, loaded through
    # `tessera solve`'s own loader (the public schema).
    problem = load_problem(generated(tmp_path, 600, 12, seed=1, neighbour="nearest", jitter_m=0.6, capacity=1.0))
    assert sum(len(t.options) for t in problem.tasks) > DECOMPOSE_ABOVE_OPTIONS and worth_decomposing(problem)
    parameters = cp.SolveParameters(time_limit_s=2, workers=2, seed=0, **GENEROUS)
    schedule = cp.solve(problem, parameters)
    assert schedule.has_solution and cp.check_schedule(problem, schedule) == []
    lp = workload_relaxation(problem)
    assert schedule.makespan_bound_s == pytest.approx(lp.bound_ms / 1000)
    assert schedule.makespan_bound_s <= schedule.makespan_s
    assert schedule.makespan_gap <= 0.05  # the bar at 1000 x 20; the bench has the figures
    assert schedule.first_solution_s is not None and schedule.first_solution_s <= schedule.solve_time_s
    assert schedule.makespan_s < cp.greedy_schedule(problem).makespan_s
    assert assignments(cp.solve(problem, parameters)) == assignments(schedule)


def test_lp_bound_never_exceeds_a_proven_optimum():
    # Two identical machines and six jobs: the LP splits the work evenly, the optimum cannot beat it.
    agents = [cp.Agent(id=a, kind="machine") for a in ("m1", "m2")]
    durations = [3000, 3000, 2000, 2000, 2000, 1000]
    tasks = [cp.Task(id=f"t{i}", options=[cp.Option(agent_id=a.id, duration_ms=d) for a in agents])
             for i, d in enumerate(durations)]
    problem = cp.SchedulingProblem(agents=agents, tasks=tasks)
    schedule = cp.solve(problem, cp.SolveParameters(time_limit_s=2, workers=2, seed=0))
    assert schedule.status == cp.SolveStatus.OPTIMAL and schedule.makespan_s == 7.0
    assert workload_relaxation(problem).bound_ms == 6500
    assert schedule.makespan_bound_s == 7.0  # the proof makes the bound exact


def test_solve_flags_for_reproducibility(capsys, tmp_path):
    from planner_service.cli import main

    path = generated(tmp_path, 30, 4, seed=2)
    code = main(["solve", str(path), "--time-limit", "1", "--wall-limit", "-1", "--json"])
    assert code == 2 and "solver parameters" in json.loads(capsys.readouterr().out)["error"]["message"]
    code = main(["solve", str(path), "--time-limit", "1", "--fast", "--json"])
    schedule = json.loads(capsys.readouterr().out)["schedule"]
    assert code == 0 and schedule["parameters"]["reproducible"] is False and schedule["reproducible"] is False
    assert cp.check_schedule(json.loads(path.read_text()), schedule) == []
