"""A planner-only install (`pip install tessera`, no extras) plans: `tessera plan`, `solve`,
`interpret`, `eval` and `--help` never import MuJoCo, rerun, Pillow or the web stack, and a command
that needs an extra says which (issue 22).

The commands run in a fresh interpreter in which those modules cannot be imported, exactly as in a
virtualenv without them (a meta-path finder raises ModuleNotFoundError for them, as the import
system does for a module that is not there). A real planner-only virtualenv was built by hand once
(`pip install -e .` without extras; see the report of issue 22); building one here would download
the wheels on every run."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib

import pytest
from conftest import FJSP_DIR, ROOT

from planner_service.cli import EXTRA_OF

OPTIONAL = sorted(EXTRA_OF)

WITHOUT_EXTRAS = f"""
import importlib.abc, sys

class NotInstalled(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {OPTIONAL!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None

sys.meta_path.insert(0, NotInstalled())
from planner_service.cli import main
code = main(sys.argv[1:])
loaded = sorted(m for m in sys.modules if m.split(".")[0] in {OPTIONAL!r})
print("LOADED", loaded, file=sys.stderr)
sys.exit(code)
"""


def without_extras(tmp_path, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", WITHOUT_EXTRAS, *argv], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})


def test_the_core_dependencies_carry_neither_mujoco_nor_rerun_nor_the_web_stack():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = " ".join(project["dependencies"])
    for heavy in ("mujoco", "rerun-sdk", "fastapi", "uvicorn", "pillow"):
        assert heavy not in core, heavy
    extras = project["optional-dependencies"]
    assert any(d.startswith("mujoco") for d in extras["sim"]) and any(d.startswith("rerun-sdk") for d in extras["record"])
    assert any(d.startswith("fastapi") for d in extras["service"])
    assert extras["all"] == ["tessera[service,sim,record]"]
    assert extras["postgres"] == ["psycopg[binary]>=3.2,<4"] and "tessera[postgres]" in extras["service"], (
        "every service (and so `make setup`'s all) can use a PostgreSQL store")
    assert "'.[all,test]'" in (ROOT / "Makefile").read_text(), "make setup installs everything for the demo and tests"


@pytest.mark.parametrize("argv", [
    ["plan", "Build the letter L within the grid", "--time-limit", "2", "--json"],
    ["solve", str(FJSP_DIR / "mk01.fjs"), "--time-limit", "2", "--json"],
    ["interpret", "Build a T; the human places the stem", "--json"],
    ["eval", "--case", "L-default", "--time-limit", "2", "--json"],
    ["protocol", "--schema"],
])
def test_the_planner_runs_without_any_extra(tmp_path, argv):
    proc = without_extras(tmp_path, *argv)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "LOADED []" in proc.stderr
    json.loads(proc.stdout)


def test_plan_for_a_services_database_needs_no_extra_either(tmp_path):
    from planner_service.service.store import SQLiteStore

    SQLiteStore(tmp_path / "t.db").close()
    proc = without_extras(tmp_path, "plan", "Build the letter T", "--db", "t.db", "--time-limit", "2")
    assert proc.returncode == 0 and "Understood: build the letter T" in proc.stdout, proc.stderr[-2000:]


@pytest.mark.parametrize("argv, extra", [
    (["demo", "--speed", "max", "--time-limit", "2"], "sim"),
    (["demo", "--fault", "kill:r1@0s"], "sim"),  # read while the flags are parsed
    (["worker", "human", "--id", "h1"], "sim"),
    (["serve", "--port", "1"], "service"),
    # A store on PostgreSQL: psycopg, imported only for a URL (a SQLite --db needs no extra, above).
    (["plan", "Build an L", "--db", "postgresql://tessera@127.0.0.1:1/tessera"], "postgres"),
    (["db", "copy", "--from", "postgresql://tessera@127.0.0.1:1/tessera", "--to", "t.db"], "postgres"),
])
def test_a_command_that_needs_an_extra_says_which(tmp_path, argv, extra):
    proc = without_extras(tmp_path, *argv)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert f"needs the '{extra}' extra" in proc.stderr and f"pip install 'tessera[{extra}]'" in proc.stderr
