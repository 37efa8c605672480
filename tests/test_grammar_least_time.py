"""A least time is not a deadline: the planner finishes by a deadline (every block placed by then) and never plans
to take at least some time, so 'in at least 30 seconds', 'no less than a minute', '30 seconds or more' are asked
back, quoting the span and offering the deadline reading."""

from __future__ import annotations

import pytest
from readings import meaning, question

from planner_service.interpret.grammar import parse_mission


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


@pytest.mark.parametrize(
    "mission, quoted",
    [
        ("Build an H, not faster than 30 seconds", "not faster than 30 seconds"),
        ("Build an H, no quicker than 30 s", "no quicker than 30 s"),
        ("Build an H, not under 30 seconds", "not under 30 seconds"),
        ("Build an H, no sooner than a minute", "no sooner than a minute"),
        ("Build an H; it must not be done in under a minute", "not be done in under a minute"),
        ("Build an H, not in less than 30 seconds", "not in less than 30 seconds"),
    ],
)
def test_an_upper_bound_said_not_to_hold_is_a_least_time(mission, quoted):
    """'not under', 'no faster than': a deadline word with a 'not' before it asks for a least time, never a deadline."""
    asked = question(mission)
    assert f"'{quoted}'" in asked and "at least that long" in asked, asked


def test_a_negated_longer_than_stays_a_deadline():
    assert "everything done within 30 s" in meaning("Build an H; it must not take longer than 30 seconds")


@pytest.mark.parametrize(
    "mission",
    [
        "Build an H, not fast",
        "Build an H, don't hurry",
        "Build an H, no need to be quick",
        "Build an H but not as fast as possible",
        "Build an H, speed doesn't matter",
        "Build an H, I don't care about speed",
    ],
)
def test_speed_said_not_to_matter_is_no_fastest_objective(mission):
    """A 'not' beside a word of speed takes it back: the default objective, said as read, never 'as fast as possible'."""
    spec = parse_mission(mission)
    assert spec.goal is not None and "as fast as possible" not in spec.meaning(), spec.understood()
    assert any("no need to hurry" in note for note in spec.reading_notes()), spec.understood()


@pytest.mark.parametrize(
    "mission, quoted", [("Build an E, minimum 30 seconds", "minimum 30 seconds"), ("Build an E, min 2 minutes", "min 2 minutes")]
)
def test_a_minimum_before_a_time_is_a_least_time(mission, quoted):
    assert f"'{quoted}' asks the build to take at least" in question(mission)
