"""Benchmarks: figures go to result files, never into tests: bench/results/ (tracked, what the README
quotes) with --save, else eval-results/bench/ (bench/results_dir.py)."""
