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


DAYS = ["tomorrow", "on Monday", "on Thursday", "tomorrow afternoon", "this evening", "next week", "next Tuesday"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(DAYS), st.sampled_from(["Make an H {d}", "could you spell OK {d}?", "{d}, build a T please",
                                               "an L {d} please", "I need a 4 {d}"]))
def test_a_day_to_come_said_of_the_building_is_asked_back(day, phrasing):
    """No 'by' or 'until' before it, the day is still no time the mission clock can keep: the building starts when
    the plan runs, so a duration is offered, never a plan that drops the day."""
    asked = question(phrasing.format(d=day))
    assert asked.lower().startswith(f"'{day.lower()}' is a day or a time to come") and "within 10 minutes" in asked


@pytest.mark.parametrize("mission", ["My sister's wedding is on Saturday. Build an L.",
                                     "We had a great demo on Friday. Build an E.",
                                     "For my class demo tomorrow I need the letter C.",
                                     "The arm is serviced this afternoon, so build an H without it"])
def test_a_day_in_the_story_or_of_someones_event_is_no_time_for_the_plan(mission):
    assert parse_mission(mission).goal is not None


@pytest.mark.parametrize("date", ["by 3 March", "by the 21st of June", "before October 5", "until 1 Jan",
                                  "on 14 February", "in August", "by Christmas"])
def test_a_day_of_the_calendar_said_of_the_building_is_asked_back(date):
    # issue 20 round 16: a date is no time on the mission's clock; never planned past
    asked = question(f"Build a K {date}, the robot only")
    assert date.split()[-1].lower() in asked.lower() and "duration" in asked


def test_may_and_march_without_a_day_number_are_no_date():
    assert meaning("You may build a K") == ["build the letter K"]
    assert meaning("It's my birthday on 3 May. Build an F.") == ["build the letter F"]  # the story's date


@pytest.mark.parametrize("mission, said", [
    # an event of the day is a time on the wall clock, as 'lunch' is
    ("build a T by the afternoon break", "by the afternoon break"),
    ("Can you do an H before my next call?", "before my next call"),
    ("Make an L before the stand-up please", "before the stand-up"),
    ("Have an E ready before the presentation", "before the presentation"),
])
def test_an_event_of_the_day_is_a_time_on_the_clock(mission, said):
    assert f"'{said}' is a time on the clock" in question(mission)


@pytest.mark.parametrize("mission, means", [
    # a thing's own time, in a statement about it that asks nothing: the story's
    ("The meeting room is booked until 3pm. Build a T.", ["build the letter T"]),
    ("I'm on the ferry, which docks at 14:30 and is always late. Build an E with the robot only.",
     ["build the letter E", "only the robot places blocks"]),
    ("Our shuttle bus is due at 17:45 and the canteen will be shut for an hour. Please make a U.",
     ["build the letter U"]),
])
def test_the_time_of_a_thing_that_is_no_agent_is_the_storys(mission, means):
    assert meaning(mission) == means


def test_a_time_said_of_the_building_is_still_asked():
    assert "'by 5pm' is a time on the clock" in question("Build an L by 5pm")
    assert "'at 5pm' is a time on the clock" in question("The robot is slow at 5pm. Build an L")


@pytest.mark.parametrize("mission, means", [
    ("Build an L; the stem within the first 30 seconds", ["build the letter L", "the stem done within 30 s"]),
    ("Make a T, the top bar in the first minute", ["build the letter T", "the top bar done within 60 s"]),
])
def test_in_the_first_n_seconds_is_a_deadline(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("said", ["by 10.15", "before 9.30", "at 14.45", "ahead of our 2 o'clock meeting",
                                  "ahead of the meeting", "in time for lunch", "prior to the 3pm demo"])
@pytest.mark.parametrize("form", ["Please finish an O {s}", "Can you have a T ready {s}?", "Build an L {s}, thanks"])
def test_a_clock_time_with_a_dot_or_after_ahead_of_is_asked_back(said, form):
    assert "time on the clock" in question(form.format(s=said))


@pytest.mark.parametrize("mission, means", [
    ("Build an O within 2.50 minutes", ["build the letter O", "everything done within 150 s"]),
    ("Build an L, the stem ahead of the foot", ["build the letter L", "the stem before the bottom bar"]),
])
def test_a_duration_with_a_dot_and_an_order_with_ahead_of_stay_what_they_are(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, said", [("Build an L before 3", "before 3"), ("Build an L by 4", "by 4"),
                                           ("build an H until 10", "until 10"), ("T by 5 please", "by 5"),
                                           ("Build an O by eleven.", "by eleven")])
def test_a_bare_hour_after_by_or_before_is_asked_back(mission, said):
    """A whole number that can be an hour, alone after 'by', 'before' or 'until': a time on the clock (or a duration
    with its unit unsaid), asked back offering a duration, never planned past."""
    assert f"'{said}' is a time on the clock" in question(mission)


@pytest.mark.parametrize("mission", ["Build a 5 by 7 L", "Build an L, scale it by 2"])
def test_by_between_sizes_is_no_hour(mission):
    assert parse_mission(mission).clarification is None or "time on the clock" not in parse_mission(mission).clarification
