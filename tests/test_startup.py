"""A CLI that starts in a blink: what each command path imports, read from `python -X importtime`
(the modules a fresh process really loaded), never from a wall clock. bench/startup.py measures
the times."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest
from conftest import ROOT

# Nothing of these may load before a command runs: --help, a bad flag.
HEAVY = ("ortools", "pandas", "numpy", "mujoco", "zenoh", "rerun", "httpx", "fastapi", "uvicorn", "starlette",
         "rich", "yaml", "sim", "rapidfuzz", "planner_service.interpret.grammar", "planner_service.pipeline",
         "planner_service.interpret.llm.offline", "planner_service.interpret.llm.openai_chat",
         "planner_service.interpret.llm.ollama_chat", "cp_models.solver", "cp_models.model")
# `tessera plan --json` plans: OR-Tools and the grammar, but no simulation, messaging, web stack or
# network adapter, not pandas (cp_models/cp_sat.py), and neither rich (it prints JSON), YAML (no
# world file) nor the cassettes (nothing recorded), nor the suggestions (only a refused mission has them).
NOT_FOR_PLANNING = ("pandas", "pyarrow", "mujoco", "zenoh", "rerun", "httpx", "fastapi", "uvicorn", "starlette",
                    "sim", "PIL", "pebble", "agents.protocol", "planner_service.service",
                    "planner_service.execution.dispatcher", "rich", "yaml", "planner_service.render",
                    "planner_service.interpret.llm.cassette", "planner_service.suggestions",
                    "planner_service.interpret.llm.openai_chat", "planner_service.interpret.llm.ollama_chat")
_LINE = re.compile(r"^import time:\s+\d+ \|\s+\d+ \|\s*(\S+)$")


def imported(*argv: str, code: int = 0) -> set[str]:
    """The modules `tessera ARGV` imports, by name, and each of their parent packages."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    proc = subprocess.run([sys.executable, "-X", "importtime", "-m", "planner_service.cli", *argv],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == code, proc.stdout + proc.stderr[-2000:]
    names = {m.group(1) for line in proc.stderr.splitlines() if (m := _LINE.match(line))}
    assert "planner_service.cli" in names, proc.stderr[-2000:]  # the output is what we think it is
    return names | {name.rsplit(".", k)[0] for name in names for k in range(1, name.count(".") + 1)}


def loaded(names: set[str], forbidden: tuple[str, ...]) -> list[str]:
    return [m for m in forbidden if m in names]


@pytest.mark.parametrize("argv", [["--help"], ["plan", "--help"], ["serve", "--help"], ["demo", "--help"]])
def test_help_imports_nothing_heavy(argv):
    assert loaded(imported(*argv), HEAVY) == []


@pytest.mark.parametrize("argv", [["--help"], ["-h"]])
def test_the_list_of_commands_imports_not_even_the_settings(argv):
    """`tessera --help` builds no command's flags, so it reads no settings: pydantic and
    pydantic-settings were most of its start-up (bench/startup.py has the times)."""
    assert loaded(imported(*argv), ("pydantic", "pydantic_settings", "planner_service.settings", "rich",
                                    "importlib.metadata")) == []


@pytest.mark.parametrize("argv", [["plan", "--workers", "x", "Build an L"], ["plan", "--json", "--grid", "9"],
                                  ["no-such-command"], []])
def test_a_bad_flag_imports_nothing_heavy(argv):
    assert loaded(imported(*argv, code=2), HEAVY) == []


def test_plan_imports_what_planning_needs_and_nothing_else():
    names = imported("plan", "Build the letter L", "--json", "--time-limit", "5")
    assert loaded(names, NOT_FOR_PLANNING) == []
    assert {"ortools.sat.python.cp_model", "planner_service.interpret.grammar", "cp_models.solver"} <= names


def test_cp_model_without_pandas_keeps_its_pandas_helpers():
    """cp_models/cp_sat.py imports cp_model against a stand-in for pandas; the series helpers that
    need the real one still work, and the stand-in is gone."""
    script = """
import sys
from cp_models.cp_sat import cp_model
assert "pandas" not in sys.modules, "cp_model imported pandas"
m = cp_model.CpModel()
x = m.new_int_var(0, 7, "x")
m.maximize(x)
solver = cp_model.CpSolver()
assert solver.solve(m) == cp_model.OPTIMAL and solver.value(x) == 7
import pandas as pd
assert type(sys.modules["pandas"]).__name__ == "module" and hasattr(pd, "DataFrame")
xs = m.new_int_var_series("y", pd.Index(range(3)), 0, 4)
m.maximize(xs.sum())
assert solver.solve(m) == cp_model.OPTIMAL
print(solver.values(xs).tolist())
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == [4, 4, 4]


def test_the_list_of_commands_is_every_command_the_cli_has():
    """`tessera --help` lists COMMAND_HELP without building the flags: a command added to the parsers
    and not to that list would be missing from the overview."""
    from planner_service.cli import build_parser
    from planner_service.cli.commands import COMMAND_HELP
    from planner_service.settings import Settings

    parser = build_parser(Settings())
    sub = next(a for a in parser._actions if a.dest == "command")
    full = {choice.dest: choice.help for choice in sub._choices_actions}
    assert full == COMMAND_HELP


def test_in_process_main_leaves_the_garbage_collector_alone():
    """A process of its own freezes what start-up made and skips the exit's collections (cli/main);
    a caller of main(argv) in its own process (these tests, the bench) keeps its collector as it was."""
    import gc

    from planner_service.cli import main

    frozen = gc.get_freeze_count()
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    assert main(["plan", "Bake a chocolate cake", "--json"]) == 2  # past start-up, into the command
    assert gc.isenabled() and gc.get_freeze_count() == frozen
