"""Issue 27's promise over the whole corpora, not a sample: every refused case of the public corpus
and of bench/corpus that says the mission cannot be done in this world gets at least one suggestion,
and every mission text offered plans as offered (planned again from scratch, read back as the spec
it was made for). The same sweep as `python -m bench.suggestions`, run two cases at a time."""

from __future__ import annotations

import os

import cp_models as cp
from bench.suggestions import refused_cases, summarise, sweep

# One solver worker per process, two processes: the machine's two cores, and each case's search
# bounded as a user's would be (its own time limit plus at most 1 s).
PARAMS = cp.SolveParameters(time_limit_s=2, workers=1, seed=0)


def test_every_refusal_in_scope_offers_a_mission_that_plans():
    cases = refused_cases()
    rows = sweep(cases, PARAMS, processes=min(2, os.cpu_count() or 1))
    summary = summarise(rows)
    assert len(rows) == len(cases)
    # The corpora hold a couple of hundred refusals about the world; a sweep that found far fewer
    # would be a broken corpus reader, not a pass.
    assert summary["in_scope"] >= 200, summary
    assert summary["without_suggestion"] == [], summary["without_suggestion"]
    assert summary["missions_not_planning"] == [], summary["missions_not_planning"]
    assert summary["missions_offered"] >= summary["in_scope"] // 2, summary
