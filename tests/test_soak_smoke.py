"""The soak (bench/soak.py) in two scenarios, real processes on loopback: a `tessera demo --speed
max` run with three seeded faults (a dropped grasp, a slowed person, a killed arm), and one outage
of an external router during a repair. Every plan revision is checked by the bench's own observer.

They are the faults and the outage of the seeded list's first five (seed 0), the three faults in one
run instead of three runs; its kill -9 and restart of `tessera serve` is tests/test_restart_revisions.py
(the soak's own Service and observer, with repairs on both sides of the kill, and these verdicts).
The five themselves, with their fault-free baselines, are `python -m bench soak --scenarios 5` (and
the soak proper `python -m bench soak`).

It tests the truth of the closed loop, not a wish: what it finds is what the planner does."""

from __future__ import annotations

from bench.soak import FAULT_KINDS, MISSIONS, Scenario, plan_scenarios, run_soak

SEED = 0
L, T = "Build the letter L within the grid", "Build the letter T"
SCENARIOS = [
    Scenario(0, "demo", L, faults=("drop:r1@0s", "slow:h1:2@1.5s", "kill:r2@5done"), seed=SEED),
    Scenario(2, "outage", T, seed=SEED),
]


def _what(row: dict) -> str:
    return f"scenario {row['scenario']} ({row['kind']}, {row['mission']}, {', '.join(row['faults'])})"


def test_the_seeded_list_has_every_kind_of_scenario_and_cycles_through_every_fault_kind():
    every = plan_scenarios(110, SEED)
    assert [sum(s.kind == k for s in every) for k in ("demo", "restart", "outage")] == [100, 5, 5]
    demos = [s for s in every if s.kind == "demo"]
    assert {s.mission for s in every} <= set(MISSIONS) and all(1 <= len(s.faults) <= 3 for s in demos)
    assert [s.faults[0].split(":")[0] for s in demos[:6]] == list(FAULT_KINDS), "each demo starts with the next kind"
    assert all(2 <= s.kill_after_done < 7 for s in every if s.kind == "restart")
    chosen = plan_scenarios(5, SEED, services=("restart", "outage"))
    assert sorted(s.kind for s in chosen) == ["demo", "demo", "demo", "outage", "restart"]
    # The smoke test's two are the first five's: their faults and their outage.
    assert {f for s in chosen for f in s.faults} == set(SCENARIOS[0].faults)
    assert [(s.index, s.mission) for s in chosen if s.kind == "outage"] == [(s.index, s.mission) for s in SCENARIOS[1:]]


def test_a_demo_and_an_outage_end_well_and_every_revision_passes_the_observer(tmp_path):
    result = run_soak(len(SCENARIOS), SEED, baseline=False, scenario_list=SCENARIOS, workdir=tmp_path, log=lambda line: None)
    rows = result["rows"]
    assert [r["kind"] for r in rows] == ["demo", "outage"]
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
