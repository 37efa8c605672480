"""What the grammar cannot do, said of the mission, is asked back quoting it, never planned past nor refused as
noise: a way to draw the glyph ('make the L hollow', 'an H in cursive', 'a mirrored L'), a name where an agent
goes ('let Maria do the corners'), a unit of length ('2 cm'), another build referred to ('like the one on my
whiteboard'), which of the agents ('the third robot'); and the context around a request never makes it refused
('Hope your day is going well', a story in the past)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from readings import meaning, question

STYLES = ["hollow", "glowing", "sparkly", "wobbly", "italic"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(STYLES), st.sampled_from("LTHEF"), st.sampled_from(["make the {g} {s}", "an {g} in {s}",
                                                                           "build a {s} {g}"]))
def test_a_way_of_drawing_the_glyph_is_asked_back(style, glyph, phrasing):
    asked = question(phrasing.format(g=glyph, s=style))
    assert f"the {glyph} as I draw it" in asked and f"'{style}'" in asked


@pytest.mark.parametrize("mission, name", [("Build the L with the robot and the person, and let Maria do the corners.",
                                            "Maria"),
                                           ("L with the robot, and Kevin from accounting does the foot", "Kevin")])
def test_a_name_where_an_agent_goes_is_asked_back(mission, name):
    assert question(mission).startswith(f"Who is '{name}' in '")


@pytest.mark.parametrize("mission, says", [
    ("Build the letter U, with 2 cm between the blocks", "a number of cells"),
    ("a 7 like the one on my whiteboard", "I can't see the one you mean"),
    ("T with the third robot doing the bar", "an agent by its id"),
])
def test_what_cannot_be_read_is_asked_back(mission, says):
    assert says in question(mission)


@pytest.mark.parametrize("mission, means", [
    ("Hi there! Hope your day is going well. could you build a J for her?", ["build the letter J"]),
    ("Last week we built an H and it looked great. This week let's try an E.", ["build the letter E"]),
    ("Long story short, the last group of students left the grid a mess, but it's clean now. Please do a C with "
     "the person placing the corners.", ["build the letter C", "the human places the corners"]),
    ("Hello, I am new in this lab. I would like to have a letter T, built only by the human.",
     ["build the letter T", "only the human places blocks"]),
])
def test_context_never_makes_a_request_refused(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Bulid an X fro me?", "Build an L. Thanks a lot for the lesson I gave."])
def test_no_style_in_a_word_for_someone(mission):
    assert meaning(mission)[0].startswith("build the letter")
