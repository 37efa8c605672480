"""A least time is not a deadline: the planner finishes by a deadline (every block placed by then) and never plans
to take at least some time, so 'in at least 30 seconds', 'no less than a minute', '30 seconds or more' are asked
back, quoting the span and offering the deadline reading."""

from __future__ import annotations

import pytest
from readings import meaning, question


@pytest.mark.parametrize(
    "mission, quoted",
    [
        ("Build an H in at least 30 seconds", "in at least 30 seconds"),
        ("Build an H in no less than a minute", "in no less than a minute"),
        ("Build an H taking a minimum of 45 seconds", "a minimum of 45 seconds"),
        ("Build an H, 30 seconds minimum", "30 seconds minimum"),
        ("Build an H in 30 seconds or more", "in 30 seconds or more"),
        ("Build an H, it should take at least 30 seconds", "at least 30 seconds"),
        ("T: not less than 2 minutes please", "not less than 2 minutes"),
    ],
)
def test_a_least_time_is_asked_back(mission, quoted):
    asked = question(mission)
    assert f"'{quoted}'" in asked and "within" in asked, asked


@pytest.mark.parametrize(
    "mission, within_s", [("Build an H within 30 seconds", 30), ("Build an H in under a minute", 60), ("Build an H, 90 seconds max", 90)]
)
def test_an_upper_bound_stays_a_deadline(mission, within_s):
    assert f"everything done within {within_s} s" in meaning(mission)


def test_a_least_count_beside_a_deadline_is_no_least_time():
    assert meaning("Build an H; at least 2 blocks by the robot, within 30 seconds") == [
        "build the letter H",
        "the robot places at least 2 blocks",
        "everything done within 30 s",
    ]
