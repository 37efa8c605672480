"""Clock times and dates: the planner has a mission clock, not a wall clock, so 'by 5pm' is asked back
offering a duration, never planned past; beside a duration, the duration is the deadline and the clock time
is listed."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.interpret.grammar import parse_mission

TIMES = ["5pm", "5 pm", "3 o'clock", "noon", "lunch", "tomorrow", "monday", "half past ten", "end of day", "14:00",
         "four thirty pm", "my meeting at 14:00", "the weekend", "midnight"]
PREPS = ["by", "before", "until"]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(PREPS), st.sampled_from(TIMES), st.sampled_from(["Build an L {t}", "{t}, an L please",
                                                                        "could the robot do an L {t}?"]))
def test_a_time_on_the_clock_is_asked_back_offering_a_duration(prep, time, phrasing):
    said = f"{prep} {time}"
    asked = question(phrasing.format(t=said))
    assert asked.startswith(f"'{said}' is a time on the clock") and "within 10 minutes" in asked, said


def test_beside_a_duration_the_duration_is_the_deadline():
    spec = parse_mission("We have visitors at noon. Build an L before lunch, within 90 seconds.")
    assert spec.meaning() == ["build the letter L", "everything done within 90 s"]
    assert "before lunch" in spec.ignored


def test_before_a_part_is_an_order_not_a_time():
    assert meaning("Build a T, the stem before the top bar") == ["build the letter T", "the stem before the top bar"]
    assert meaning("Build an L by hand") == ["build the letter L", "only the human places blocks"]


HOURS = ["14:30", "3pm", "9:15", "four o'clock", "11am"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["at", "for", "around"]), st.sampled_from(HOURS),
       st.sampled_from(["I need an H ready {t}.", "Build an L {t} please", "T {t}"]))
def test_an_hour_after_at_or_for_is_asked_back(prep, hour, phrasing):
    said = f"{prep} {hour}"
    assert question(phrasing.format(t=said)).startswith(f"'{said}' is a time on the clock")


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(["by", "before", "until"]), st.sampled_from(["3 this afternoon", "10 tomorrow", "9 tonight",
                                                                     "4 this evening"]))
def test_an_hour_with_a_part_of_the_day_is_a_time_on_the_clock(prep, time):
    said = f"{prep} {time}"
    assert question(f"build a T {said}").startswith(f"'{said}' is a time on the clock")


def test_an_hour_said_on_its_own_is_asked_back():
    assert question("Build an L. 14:30 latest").startswith("'14:30 latest' is a time on the clock")


@pytest.mark.parametrize("mission, goal", [
    ("Hello! Quick one before I leave for the weekend. Build the letter X.", "build the letter X"),
    ("We have visitors at 14:00. Build an L.", "build the letter L"),
    ("Sorry, I only got in at 10am today. Could you do an I?", "build the letter I"),
])
def test_a_clock_time_in_a_sentence_that_asks_nothing_is_the_story(mission, goal):
    assert meaning(mission)[0] == goal
