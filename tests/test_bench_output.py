"""A benchmark run to look never rewrites the tracked bench/results/: without --save its figures go
to eval-results/bench/ under the current folder, and it says where (issue 22)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from conftest import ROOT

from bench.results_dir import RESULTS, results_dir


def test_without_save_the_figures_go_elsewhere_and_the_run_says_where(tmp_path):
    before = {p.name: p.stat().st_mtime_ns for p in RESULTS.iterdir() if p.is_file()}
    proc = subprocess.run([sys.executable, "-m", "bench", "sim"], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    folder = tmp_path / "eval-results" / "bench"
    assert proc.stdout.splitlines()[-1] == f"figures written to {folder}/ (--save writes them to bench/results/)"
    assert json.loads((folder / "sim.json").read_text())["rows"], "the figures are there"
    assert {"summary.json", "README.md"} <= {p.name for p in folder.iterdir()}
    assert {p.name: p.stat().st_mtime_ns for p in RESULTS.iterdir() if p.is_file()} == before


def test_save_means_the_tracked_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert results_dir(True) == RESULTS == ROOT / "bench" / "results"
    assert results_dir(False) == tmp_path / "eval-results" / "bench"
