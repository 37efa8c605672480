"""Five scenarios of the soak (bench/soak.py), real processes on loopback: three `tessera demo
--speed max` runs with seeded faults, one kill -9 and restart of `tessera serve`, one outage of an
external router during a repair. Every plan revision is checked by the bench's own observer.

It tests the truth of the closed loop, not a wish: what it finds is what the planner does."""

from __future__ import annotations

from bench.soak import run_soak

SEED = 0


def _what(row: dict) -> str:
    return f"scenario {row['scenario']} ({row['kind']}, {row['mission']}, {', '.join(row['faults'])})"


def test_five_soak_scenarios_end_well_and_every_revision_passes_the_observer(tmp_path):
    result = run_soak(5, SEED, baseline=False, services=("restart", "outage"), workdir=tmp_path, log=lambda line: None)
    rows = result["rows"]
    assert len(rows) == 5 and {r["kind"] for r in rows} == {"demo", "restart", "outage"}
    assert all(r["observer"] is not None for r in rows), \
        f"the observer joined every run's router: {[(_what(r), r['outcome'], r['message']) for r in rows]}"

    # Every finding at once: a run can fail several checks, and each says something different.
    problems = [(r, p) for r in rows for p in r["observer"]["problems"]]
    findings = {
        "hung runs": [_what(r) for r in rows if r["outcome"] == "hung"],
        "revisions that failed the observer's check": [f"{_what(r)}: {p['message']}" for r, p in problems
                                                       if p["check"] != "false_failure"],
        "revisions the planner itself counted as failing its check": [
            f"{_what(r)}: {r['revisions_failed_check']}" for r in rows if r.get("revisions_failed_check")],
        "false failures": [f"{_what(r)}: {p['message']}" for r, p in problems if p["check"] == "false_failure"],
        "tasks run twice": [f"{_what(r)}: {t}" for r in rows for t in (r.get("runs") or {}).get("ran_twice", [])],
        "runs neither verified nor correctly impossible": [
            f"{_what(r)}: {r['outcome']} ({r['message']})" for r in rows
            if not (r["outcome"] == "verified" or (r["outcome"] == "impossible" and r["impossible_correct"]))],
    }
    found = {what: items for what, items in findings.items() if items}
    assert not found, "\n".join(f"{what} ({len(items)}): " + "; ".join(items[:4]) for what, items in found.items())
