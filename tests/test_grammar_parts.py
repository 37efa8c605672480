"""The offline grammar on parts of letters: shared cells, a letter's one bar, one of several parts, a part and
nothing else, an H's uprights."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.domain.world import default_world
from planner_service.errors import ClarificationNeeded
from planner_service.grounding import ground
from planner_service.interpret.grammar import parse_mission

AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the cobot"]}

L_PARTS = {"the corners": "the corners", "the foot": "the bottom bar", "the stem": "the stem"}

LAST_FORMS = ["leave {p} for the very end", "leave {p} for last", "save {p} for the end", "{p} goes at the end",
              "leave {p} until the end"]

ROBOTS = ["the robot", "the arm", "the robot arm"]

HUMANS = ["the human", "the person", "the operator"]

AGENTS_R12 = [(a, "robot") for a in ROBOTS] + [(a, "human") for a in HUMANS]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["{a} places the bottom row and nothing else", "{a} places the bottom row, nothing more",
                        "{a} does the bottom row but nothing else", "{a} handles the bottom row and no other part"]),
       st.sampled_from(sorted(AGENTS)), st.data())
def test_a_part_and_nothing_else_is_that_part_only(form, kind, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    who = "robot" if kind == "robot" else "human"
    mission = f"Build a U; {form.format(a=agent)}"
    assert meaning(mission) == ["build the letter U", f"the {who} places the bottom row",
                                f"the {who} places nothing but the bottom row"], mission


@pytest.mark.parametrize("mission,means", [("Build an L; the robot places no corners", "the robot never places the corners"),
                                           ("Build an L; the human places none of the corners",
                                            "the human never places the corners")])
def test_no_part_or_none_of_a_part_is_an_exclusion(mission, means):
    assert meaning(mission) == ["build the letter L", means]


@pytest.mark.parametrize("mission,pieces", [("Build an X with a blue corner", "The X has 4 corners"),
                                            ("Build an E with a red corner", "The E has 4 corners"),
                                            ("Build an L; the robot places a corner", "The L has 3 corners"),
                                            ("Build an E with a blue bar", "The E has 3 bars")])
def test_one_of_several_parts_is_asked_back(mission, pieces):
    assert pieces in question(mission)


@pytest.mark.parametrize("mission,means", [("Build an L with a red stem", "the stem in red"),
                                           ("Build a T with a blue bar", "the top bar in blue")])
def test_one_of_a_single_part_is_that_part(mission, means):
    assert meaning(mission)[1] == means


@pytest.mark.parametrize("letter,bar", [("H", "middle bar"), ("T", "top bar"), ("L", "bottom bar"), ("4", "middle bar")])
def test_a_letters_one_bar_is_named_where_it_lies(letter, bar):
    noun = "number" if letter.isdigit() else "letter"
    assert meaning(f"Build the {noun} {letter}; the robot places the bar")[1] == f"the robot places the {bar}"


def test_a_bare_thing_that_is_no_glyph_is_not_built():
    spec = parse_mission("the biggest cake you can bake")
    assert spec.goal is None and spec.clarification


def test_out_of_a_part_is_an_exclusion():
    assert meaning("Build an L; keep the robot out of the top row")[1] == "the robot never places the top row"


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(LAST_FORMS), st.sampled_from(sorted(L_PARTS)), st.sampled_from([" and ", ", ", ". "]))
def test_a_part_left_for_the_end_goes_last(form, part, join):
    mission = f"Build an L{join}{form.format(p=part)}"
    assert meaning(mission) == ["build the letter L", f"{L_PARTS[part]} last"], mission


@pytest.mark.parametrize("blocks", [12, 30])
def test_the_four_corners_of_an_o_are_all_of_them_in_a_font_that_has_corners(blocks):
    spec = parse_mission("Build the letter O; the robot places the four corners")
    assert spec.meaning() == ["build the letter O", "the robot places the corners"]
    grounded = ground(spec, default_world(blocks=blocks))
    assert grounded.target.font == "3x5"  # the 5x7 O is round: no corners to place


def test_two_parts_meeting_at_a_corner_are_still_asked_back():
    with pytest.raises(ClarificationNeeded):
        ground(parse_mission("Build an L with a red stem and a blue foot"), default_world(blocks=20))


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(AGENTS_R12), st.sampled_from(["the two uprights", "both uprights", "the uprights"]),
       st.sampled_from(["does", "places", "builds"]))
def test_an_h_s_uprights_are_its_vertical_strokes(agent, parts, verb):
    mission = f"H please, {agent[0]} {verb} {parts}"
    assert meaning(mission) == ["build the letter H", f"the {agent[1]} places the vertical strokes"], mission


def test_one_upright_is_still_the_stem():
    assert meaning("T: the human places the upright") == ["build the letter T", "the human places the stem"]


def test_up_and_down_before_a_parts_noun_say_where_it_lies():
    """'the up part', 'the down line', as non-native speakers say the top and the bottom."""
    assert meaning("Build letter L. First make the down part, after the rest.") == [
        "build the letter L", "the bottom row before everything but the bottom row"]
    assert meaning("For the letter U, the person makes the down line") == [
        "build the letter U", "the human places the bottom bar"]


@pytest.mark.parametrize("mission, means", [
    ("We need the letter U, the person do the line of the bottom.", ["build the letter U", "the human places the bottom bar"]),
    ("Build a T; the robot places the bar of the top", ["build the letter T", "the robot places the top bar"]),
    ("Make an E, the human does the line of the middle", ["build the letter E", "the human places the middle bar"]),
    ("Build an F but the human not touch the line of the top.", ["build the letter F", "the human never places the top bar"]),
    ("Build an H, the robot does the lines vertical", ["build the letter H", "the robot places the vertical strokes"]),
    ("Build a T, the person places the bar horizontal", ["build the letter T", "the human places the horizontal strokes"]),
])
def test_a_place_or_a_way_said_after_the_part_noun(mission, means):
    # issue 20 round 19: 'the line of the bottom', 'the line vertical', as speakers of languages that put the
    # adjective after the noun write them
    spec = parse_mission(mission)
    assert spec.meaning() == means and not spec.ignored, (mission, spec.understood())


def test_of_the_top_of_the_grid_is_still_a_place_on_the_grid():
    assert meaning("Build an L and put the bar at the top of the grid")[:1] == ["build the letter L"]


@pytest.mark.parametrize("mission, means", [
    # 'under' and 'over' before a part's noun, as non-native English says 'bottom' and 'top'
    ("Build the U, the person does the under row.", ["build the letter U", "the human places the bottom row"]),
    ("Build an E; the robot places the over bar", ["build the letter E", "the robot places the top bar"]),
    # 'becomes' and 'receives' for 'gets' (German 'bekommt')
    ("Build an L, the arm becomes the foot", ["build the letter L", "the robot places the bottom bar"]),
    ("Build a T; the person receives the top bar", ["build the letter T", "the human places the top bar"]),
])
def test_a_part_said_as_non_native_english_says_it(mission, means):
    assert meaning(mission) == means


def test_under_before_a_time_is_still_a_deadline():
    assert meaning("Build an L under 2 minutes") == ["build the letter L", "everything done within 120 s"]


@pytest.mark.parametrize("mission, means", [
    ("Build a U; the person must not place any of the top row", "the human never places the top row"),
    ("Build an H; the robot shouldn't touch any of the corners", "the robot never places the corners"),
    ("Build a T; the human must not place any of the top bar", "the human never places the top bar"),
    ("Build an L; don't let the human place any of the stem", "the human never places the stem"),
    ("Build an E, the robot may not do any of the bottom row", "the robot never places the bottom row"),
])
def test_any_of_a_part_after_a_negation_is_the_part(mission, means):
    """'must not place any of the top row': 'any of' after 'not' says none of the part, read as the part excluded."""
    assert meaning(mission)[1:] == [means]


@pytest.mark.parametrize("mission, means", [
    ("I; top+bottom = robot", "the robot places the top row and the bottom row"),
    ("I; top and bottom: robot", "the robot places the top row and the bottom row"),
    ("I; top bar and bottom bar: robot", "the robot places the top bar and the bottom bar"),
    ("H; corners+stem: human", "the human places the corners and the stem"),
])
def test_a_label_of_several_parts_names_who_places_them(mission, means):
    """'top+bottom = robot': a label's parts listed with 'and' or '+', then the agent who places them all."""
    assert meaning(mission)[1:] == [means]


@pytest.mark.parametrize(("mission", "means"), [
    # heldout22 nonnative-3: the part one kind places and nothing else is its part, when the other kind has the rest
    ("Human make only corner of letter U, robot make other.",
     ["build the letter U", "the human places nothing but the corners", "the robot places everything but the corners",
      "the human places the corners"]),
    ("Human make only the corners of the U, robot make the rest.",
     ["build the letter U", "the human places nothing but the corners", "the robot places everything but the corners",
      "the human places the corners"]),
    ("The robot places only the stem of a T and the human the rest",
     ["build the letter T", "the robot places nothing but the stem", "the human places everything but the stem",
      "the robot places the stem"]),
    ("Human do corners of U, robot do other",
     ["build the letter U", "the human places the corners", "the robot places everything but the corners"]),
])
def test_only_a_part_and_the_other_for_the_other_kind(mission, means):
    assert meaning(mission) == means
