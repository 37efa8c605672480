"""A slow person learned over real execution: `tessera demo --db` twice as subprocesses (a Zenoh
router, MuJoCo workers, a real SQLite file), h1 slowed 1.6x by the sim's fault. The first mission
books the world's priors and runs late; the file keeps h1's tasks; the second books what was
learned, promises a makespan the team keeps, and runs without a late repair. `tessera agents show|reset` read and reset it."""

from __future__ import annotations

import json
import subprocess

from conftest import ROOT
from e2e import ENV, TESSERA, demo


def agents(*args: str) -> dict:
    proc = subprocess.run([*TESSERA, "agents", *args, "--json"], capture_output=True, text=True, env=ENV, cwd=ROOT, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def h1_tasks(run: dict) -> int:
    return next(a["tasks"] for a in run["agents"] if a["id"] == "h1")


def test_the_next_demo_books_a_slow_persons_learned_times(tmp_path):
    db = str(tmp_path / "people.db")
    code, first, err = demo(tmp_path / "one", "--db", db, "--fault", "slow:h1:1.6@0s")
    assert code == 0 and first["verified"], err[-2000:]
    assert any(r["reason"] == "late" for r in first["replans"]), first["replans"]
    shown = agents("show", "h1", "--db", db)
    assert shown["model"]["observations"] == h1_tasks(first) >= 3
    assert shown["model"]["pace"] > 1.3 and shown["model"]["booked_factor"] > 1.5

    code, second, err = demo(tmp_path / "two", "--db", db, "--fault", "slow:h1:1.6@0s")
    assert code == 0 and second["verified"], err[-2000:]
    assert any("h1's learned model" in n for n in second["notes"]), second["notes"]
    assert second["planned_makespan_s"] > 1.15 * first["planned_makespan_s"]  # the promise is kept ...
    assert abs(second["executed_makespan_s"] - second["planned_makespan_s"]) < abs(
        first["executed_makespan_s"] - first["planned_makespan_s"]
    )  # ... closer than the priors' was
    assert not any(r["reason"] == "late" for r in second["replans"]), second["replans"]

    reset = agents("reset", "h1", "--db", db)
    assert reset["observations_forgotten"] == h1_tasks(first) + h1_tasks(second)
    assert reset["agent"]["model"]["observations"] == 0


def test_a_simulated_person_who_tires_is_learned_from_a_demo(tmp_path):
    """`tessera demo --fatigue 0.5`: the MuJoCo person slows by 50 % per minute of work; one mission
    of theirs alone moves the learned fatigue rate well past the literature's prior (0.005)."""
    db = str(tmp_path / "people.db")
    code, run, err = demo(tmp_path / "tired", "Build the letter L, only the human", "--db", db, "--fatigue", "0.5")
    assert code == 0 and run["verified"], err[-2000:]
    model = agents("show", "h1", "--db", db)["model"]
    assert model["observations"] == h1_tasks(run) >= 8
    assert model["fatigue"]["rate_per_min"] > 0.1, model["fatigue"]
