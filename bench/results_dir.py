"""Where a benchmark writes its figures. bench/results/ is tracked (the README quotes it), so it is
written only with `--save`; without it, a run that was only meant to look writes to
eval-results/bench/ under the current folder (git ignores eval-results/), and says so."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["RESULTS", "SCRATCH", "add_save_flag", "results_dir"]

RESULTS = Path(__file__).resolve().parent / "results"
SCRATCH = Path("eval-results") / "bench"


def add_save_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--save", action="store_true",
                        help=f"write the figures to bench/results/ (tracked: what the README quotes); "
                             f"default {SCRATCH}/")


def results_dir(save: bool) -> Path:
    """bench/results/ with --save, else the scratch folder; created if missing, and absolute (benches
    hand it to processes that run elsewhere)."""
    folder = (RESULTS if save else SCRATCH).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    return folder
