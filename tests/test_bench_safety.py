"""`python -m bench safety` (issue 25) is slow by design (50 paced demos): its runs are
tests/test_safety_e2e.py's. Here, fast, what it makes of its rows: the figures the issue asks for,
a run that timed out counted as not verified and left out of the spreads."""

from __future__ import annotations

from bench.safety import _row, markdown, summarise


def _demo(makespan: float, stops: int, violations: float = 0.0, verified: bool = True) -> dict:
    return {
        "verified": verified,
        "message": "verified",
        "actual_makespan_s": makespan,
        "planned_makespan_s": 28.3,
        "wall_s": 40.0,
        "replans": [],
        "rules": {"ok": True},
        "faults": [{"note": "h1 reached into [1, 1]"}],
        "safety": {
            "monitored": True,
            "violations_s": violations,
            "min_separation_m": 0.05 + stops / 100,
            "protective_distance_m": 0.078,
            "stops": stops,
            "reduced_speed_s": 30.0,
            "stopped_s": 5.0,
            "monitor_p50_ms": 0.9,
            "monitor_p99_ms": 4.0 + stops,
            "monitor_over_budget": 0,
            "pose_age_p99_ms": 9.0,
        },
    }


def test_the_rows_become_the_figures_the_issue_asks_for():
    rows = [
        _row("intrusion", 0, "intrude:h1:1,1@3.0s", _demo(60.0, 5)),
        _row("intrusion", 1, "intrude:h1:1,2@9.0s", _demo(70.0, 7)),
        _row("intrusion", 2, "intrude:h1:1,3@5.0s", {"timeout": True, "wall_s": 400.0}),
        _row("no intrusion", 0, None, _demo(50.0, 3)),
        _row("no monitor", 0, None, {**_demo(30.0, 0), "safety": {"monitored": False}}),
    ]
    r = summarise(rows, [(1, 1), (1, 2), (1, 3)])
    assert r["runs"] == {"intrusion": 3, "no_intrusion": 1, "no_monitor": 1}
    assert r["verified"] == {"intrusion": 2, "no_intrusion": 1, "no_monitor": 1}
    assert r["violations_s"] == {"total": 0.0, "runs_with_any": 0}
    assert r["min_separation"]["m"] == 0.08 and r["min_separation"]["protective_distance_m"] == 0.078
    assert r["stops_per_run"]["intrusion"]["n"] == 2 and r["intrusion_cost_s"]["p50"] == 15.0
    assert r["monitor_cost_s"] == 20.0 and r["monitor_latency_ms"]["p99"]["max"] == 11.0
    text = "\n".join(markdown(r))
    assert "**violations**: 0.0 s" in text and "Verified: 2/3, 1/1, 1/1" in text
