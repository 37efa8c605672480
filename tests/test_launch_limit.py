"""`tessera plan` and `tessera solve` count the wall-clock stop from the process's launch (cli/options.py)."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

from planner_service.cli.options import MIN_SOLVE_WALL_S, parameters, process_age_s


def _args(**kw) -> argparse.Namespace:
    base = {"time_limit": 10.0, "workers": 2, "seed": 0, "fast": False, "wall_limit": None}
    return argparse.Namespace(**(base | kw))


def test_the_process_age_grows_with_the_clock():
    before = process_age_s()
    time.sleep(0.05)
    assert process_age_s() >= before + 0.04
    assert before > 0  # this process has been running pytest for a while


def test_a_launch_counted_stop_is_the_limit_less_the_time_already_run():
    limit_s = process_age_s() + 100.0  # this process (pytest) may have run for minutes already
    age = process_age_s()
    wall = parameters(_args(time_limit=limit_s), from_launch=True).wall_limit_s
    assert wall is not None
    assert limit_s - process_age_s() - 0.01 <= wall <= limit_s - age + 0.01


def test_other_commands_and_an_explicit_wall_limit_are_left_as_given():
    assert parameters(_args()).wall_limit_s is None
    assert parameters(_args(wall_limit=300.0), from_launch=True).wall_limit_s == 300.0


def test_a_start_slower_than_the_limit_still_leaves_the_solve_its_least_time():
    assert parameters(_args(time_limit=0.001), from_launch=True).wall_limit_s == 0.001
    assert parameters(_args(time_limit=1e-6 + MIN_SOLVE_WALL_S), from_launch=True).wall_limit_s >= MIN_SOLVE_WALL_S


def test_plan_reports_the_stop_it_gave_the_solve():
    out = subprocess.run(
        [sys.executable, "-m", "planner_service.cli", "plan", "Build the letter L", "--json", "--time-limit", "5"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    parameters_given = json.loads(out)["schedule"]["parameters"]
    assert parameters_given["time_limit_s"] == 5.0
    assert 0 < parameters_given["wall_limit_s"] < 5.0
