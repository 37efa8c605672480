"""A mission's safety figures in the service (planner_service/service/safety_report.py): the
monitor counts from its start, so the mission's counts are the difference of its summaries before
and after, and its least separation is the mission's only when it fell during it."""

from __future__ import annotations

from agents.protocol import SafetySummary
from planner_service.service.safety_report import over_mission


def summary(monitor: str = "m1", since: float = 100.0, **figures) -> SafetySummary:
    return SafetySummary(monitor=monitor, since_wall_s=since, **figures)


def test_the_missions_counts_are_the_difference_of_one_monitors_summaries():
    before = summary(violations_s=0.5, stops=4, reduced_speed_s=30.0, stopped_s=8.0, min_separation_m=0.05, protective_distance_m=0.078)
    after = summary(
        violations_s=0.5, stops=7, reduced_speed_s=42.5, stopped_s=11.0, min_separation_m=0.05, protective_distance_m=0.078, monitor_p99_ms=6.0
    )
    got = over_mission(before, after)
    assert got["counted_from"] == "mission" and got["violations_s"] == 0.0 and got["stops"] == 3
    assert got["reduced_speed_s"] == 12.5 and got["stopped_s"] == 3.0 and got["monitor_p99_ms"] == 6.0
    assert got["min_separation_m"] is None, "the least separation came before this mission"
    closer = after.model_copy(
        update={"min_separation_m": 0.01, "protective_distance_m": 0.09, "min_separation_arm": "r1", "min_separation_person": "h1"}
    )
    got = over_mission(before, closer)
    assert (got["min_separation_m"], got["protective_distance_m"], got["min_separation_arm"]) == (0.01, 0.09, "r1")


def test_a_monitor_that_restarted_or_was_not_asked_before_counts_from_its_start():
    after = summary("m2", since=200.0, violations_s=0.25, stops=2, min_separation_m=0.1, protective_distance_m=0.078)
    for before in (summary("m1", stops=9), summary("m2", since=150.0, stops=9), None):
        got = over_mission(before, after)
        assert got["counted_from"] == "monitor start" and got["stops"] == 2 and got["violations_s"] == 0.25
        assert got["min_separation_m"] == 0.1
