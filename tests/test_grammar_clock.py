"""Clock times and dates: the planner has a mission clock, not a wall clock, so 'by 5pm' is asked back
offering a duration, never planned past; beside a duration, the duration is the deadline and the clock time
is listed."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from planner_service.interpret.grammar import parse_mission
from readings import meaning, question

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
