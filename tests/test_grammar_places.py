"""Where the glyph goes on the grid, in every form people write it: an edge, a side, a half, a corner, the
first or last column or row of the grid, with or without 'please' or a comma, before or after the glyph, a
part of the glyph said to lie there, and a place said not to be the glyph's."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.domain.world import default_world
from planner_service.grounding import ground
from planner_service.interpret.grammar import parse_mission

SIDES = {"top": "anchored top", "bottom": "anchored bottom", "left": "anchored left", "right": "anchored right"}
CORNERS = {"top left": "anchored top left", "top right": "anchored top right", "bottom left": "anchored bottom left",
           "bottom right": "anchored bottom right", "lower right": "anchored bottom right",
           "upper left": "anchored top left", "down left": "anchored bottom left"}


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(sorted(SIDES)), st.sampled_from(["edge", "side", "half"]),
       st.sampled_from(["", " of the grid", " of the table"]), st.sampled_from(["", " pls", " please"]),
       st.sampled_from(["{p}. letter L", "{p}, an L", "{p} - L", "Build an L, {p}"]))
def test_a_side_of_the_grid_on_its_own(side, noun, of, filler, phrasing):
    place = f"{side} {noun}{of}{filler}"
    assert meaning(phrasing.format(p=place)) == ["build the letter L", SIDES[side]], phrasing.format(p=place)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(SIDES)), st.sampled_from(["on the {s} edge", "along the {s} edge", "on the {s} side",
                                                        "along the grid's {s} edge", "in the {s} half of the grid",
                                                        "on {s} side of grid", "on the very {s}"]),
       st.booleans())
def test_a_side_with_a_preposition_before_or_after_the_glyph(side, place, before):
    where = place.format(s=side)
    mission = f"{where}, build a T" if before else f"Build a T {where}"
    assert meaning(mission) == ["build the letter T", SIDES[side]], mission


@pytest.mark.parametrize("corner", sorted(CORNERS))
@pytest.mark.parametrize("phrasing", ["{c} corner pls. letter L", "L in the {c} corner", "In the corner {c} I want a L."])
def test_corners(corner, phrasing):
    assert meaning(phrasing.format(c=corner)) == ["build the letter L", CORNERS[corner]]


@pytest.mark.parametrize("ordinal, line, means", [("first", "column", "anchored left"), ("last", "column", "anchored right"),
                                                  ("first", "row", "anchored top"), ("last", "row", "anchored bottom")])
def test_the_first_or_last_column_or_row_of_the_grid_is_its_side(ordinal, line, means):
    assert meaning(f"Build an H in the very {ordinal} {line} of the grid") == ["build the letter H", means]


@pytest.mark.parametrize("mission, means", [
    ("E please, with its stem in the very first column of the grid", ["build the letter E", "anchored left"]),
    ("the T's bar should lie on the top row of the grid", ["build the letter T", "anchored top"]),
    ("build an L with its foot along the grid's bottom edge", ["build the letter L", "anchored bottom"]),
])
def test_a_part_of_the_glyph_said_to_lie_at_a_place_of_the_grid(mission, means):
    assert meaning(mission) == means


def test_the_top_row_of_the_letter_is_still_a_part():
    assert meaning("Build a T, the robot places the top row") == ["build the letter T", "the robot places the top row"]


def test_a_place_said_not_to_be_the_glyphs():
    assert meaning("Please make the letter E on left side from the grid, not in middle.") == [
        "build the letter E", "anchored left"]
    assert question("Build an L, not in the middle").startswith("Where should the L go? 'not in the middle'")


GOALS = [("Build an L", "L"), ("Make a T", "T"), ("Could you build an E", "E"), ("I'd like an H", "H"),
         ("Assemble the letter F", "F")]


AGENTS = {"human": ["the human", "the person", "the operator"], "robot": ["the robot", "the arm", "the robot arm"]}


OTHER = {"human": "robot", "robot": "human"}


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(["top left", "top-right", "bottom left corner", "bottom right",
                                                "top left corner of the grid"]),
       st.sampled_from(["", " in red"]))
def test_a_corner_said_on_its_own_places_the_glyph(goal, corner, colour):
    mission = f"{goal[0]}{colour}, {corner}"
    anchor = corner.replace("-", " ").replace(" corner of the grid", "").replace(" corner", "")
    assert f"anchored {anchor}" in meaning(mission), mission


@pytest.mark.parametrize("edge", ["flush against the right edge", "up against the right wall", "pushed to the right",
                                  "aligned to the right", "against the right side"])
def test_a_glyph_against_an_edge(edge):
    assert meaning(f"Build an L {edge}") == ["build the letter L", "anchored right"]


@pytest.mark.parametrize("where,means", [("right at the top", "anchored top"), ("right in the middle", "centred"),
                                         ("just at the bottom", "anchored bottom")])
def test_an_intensified_place_is_the_place(where, means):
    spec = parse_mission(f"Build a T {where} of the grid")
    assert spec.meaning() == ["build the letter T", means]


@pytest.mark.parametrize("said", ["touching the top edge", "touching the top edge of the grid", "flush with the top edge",
                                  "lined up with the top side", "hugging the top edge"])
def test_the_glyph_against_an_edge_said_with_a_verb_is_anchored(said):
    assert meaning(f"Build an L {said}") == ["build the letter L", "anchored top"]


def test_touching_a_part_is_no_place():
    assert meaning("Build an L; don't let the robot touch the top") == ["build the letter L",
                                                                         "the robot never places the top row"]


@pytest.mark.parametrize("where,means", [("at the very top", "anchored top"), ("on the far left", "anchored left"),
                                         ("all the way at the bottom", "anchored bottom"),
                                         ("in the very far top right corner", "anchored top right"),
                                         ("at the extreme bottom", "anchored bottom"),
                                         ("right at the very top", "anchored top")])
def test_an_intensified_place_is_the_place_whatever_the_intensifier(where, means):
    assert meaning(f"Build a T {where} of the grid") == ["build the letter T", means]


def test_the_person_alone_at_the_very_top_is_refused_with_the_reach():
    from planner_service.errors import InfeasibleMission

    spec = parse_mission("The person builds an E by themselves at the very top of the grid")
    assert spec.meaning() == ["build the letter E", "anchored top", "only the human places blocks"]
    with pytest.raises(InfeasibleMission):
        ground(spec, default_world())


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["I want", "I'd like"]))
def test_an_agent_put_on_a_letter_of_the_word_places_it(kind, data, want):
    first = data.draw(st.sampled_from(AGENTS[kind]))
    second = data.draw(st.sampled_from(AGENTS[OTHER[kind]]))
    mission = f"Spell HI. {want} {first} on the H, and {second} on the I."
    assert meaning(mission) == ["build the word HI", f"the {kind} places letter 1",
                                f"the {OTHER[kind]} places letter 2"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["have", "let"]),
       st.sampled_from([("the number 7", "digit 7"), ("the letter L", "letter L"), ("the whole T", "letter T")]))
def test_an_agent_handling_the_goal_alone_places_every_block(kind, data, verb, goal):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"{verb} {agent} handle {goal[0]} alone"
    assert meaning(mission) == [f"build the {goal[1]}", f"only the {kind} places blocks"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from("TLXHEFU"), st.sampled_from(["in the middle", "in the centre", "in the center", "centred"]),
       st.sampled_from(["", " pls", " please"]))
def test_a_bare_glyph_in_the_middle(glyph, place, filler):
    spec = parse_mission(f"{glyph} {place}{filler}")
    assert spec.goal is not None and spec.goal.text == glyph
    assert "centred" in spec.meaning()


@pytest.mark.parametrize("mission, glyph", [("Please center a T", "the letter T"),
                                            ("center the number 8 on the table", "the digit 8"),
                                            ("could you centre an E and make it blue", "the letter E")])
def test_centre_said_as_a_verb_places_the_glyph_in_the_middle(mission, glyph):
    assert meaning(mission)[:2] == [f"build {glyph}", "centred"]


def test_the_centre_as_a_part_is_still_a_part():
    assert meaning("the centre of the T in red") == ["build the letter T", "the centre column in red"]


@pytest.mark.parametrize("mission", ["Build an E anywhere except in the top left corner",
                                     "make an X anywhere but in a corner", "build an L, not in the bottom right corner"])
def test_a_place_avoided_alone_leaves_the_glyph_centred(mission):
    """Without a place the glyph is centred; a place said only as where not to go keeps that, said as 'centred'
    (the centre avoided alone is still asked: "not in the middle", above)."""
    assert meaning(mission)[1] == "centred"


def test_right_next_to_it_puts_the_second_glyph_beside_the_first():
    assert meaning("Build an O. Also build a K right next to it.") == ["build the word OK"]


@pytest.mark.parametrize("mission, anchored", [
    ("letter: H; placement: top", "anchored top"),
    ("F / left / arm only", "anchored left"),
    ("- digit: 5\n- middle\n- human only", "centred"),
    ("location: right; letter: K", "anchored right")])
def test_a_lone_side_word_as_a_list_item_or_a_place_label_s_value_is_the_glyph_s_place(mission, anchored):
    # issue 20 round 16: a fragment list says where with one word; it is the place, not a part to ask about
    assert anchored in meaning(mission)


def test_a_lone_side_word_in_an_order_is_still_a_part():
    assert meaning("Build an L: top, then bottom") == ["build the letter L", "the top row before the bottom row"]
    # two side words in a row are parts in some order, never a place: asked back, not anchored
    assert "top" in question("Build an E; order: top / bottom")


@pytest.mark.parametrize("mission, means", [
    ("Make the letter J in the down of the board", ["build the letter J", "anchored bottom"]),
    ("build a 5 at the up", ["build the digit 5", "anchored top"]),
    ("Put the letter Y in the corner right of down", ["build the letter Y", "anchored bottom right"]),
    ("an S in the up left please", ["build the letter S", "anchored top left"]),
])
def test_up_and_down_said_as_the_names_of_places(mission, means):
    # issue 20 round 17: 'in the down of the grid', 'the corner left of down', as some languages say it
    assert meaning(mission) == means


def test_a_glyph_put_down_is_no_place():
    assert "anchored bottom" not in meaning("Build the T from the top down")


@pytest.mark.parametrize("mission, anchor", [("Is possible to make the number 7 in the high right corner?", "top right"),
                                             ("Build an L in the low left corner", "bottom left"),
                                             ("put a T high left please", "top left")])
def test_high_and_low_before_a_side_are_the_top_and_the_bottom(mission, anchor):
    assert f"anchored {anchor}" in parse_mission(mission).meaning(), mission


@pytest.mark.parametrize("mission, means", [
    ("\"1\" – top right – asap", ["build the digit 1", "anchored top right", "as fast as possible"]),
    ("E — bottom left — quickly", ["build the letter E", "anchored bottom left", "as fast as possible"]),
])
def test_a_spaced_dash_before_a_place_separates_as_a_comma(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("C, centre, color: blue for the top row", ["build the letter C", "centred", "the top row in blue"]),
    ("C - middle - robot only", ["build the letter C", "centred", "only the robot places blocks"]),
    ("H, center", ["build the letter H", "centred"]),
])
def test_the_centre_said_alone_as_a_fragment_is_the_place(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("X pls, bottom", ["build the letter X", "anchored bottom"]),
    ("X, bottom", ["build the letter X", "anchored bottom"]),
    ("T please, left", ["build the letter T", "anchored left"]),
    ("H, centre", ["build the letter H", "centred"]),
    ("O please, top", ["build the letter O", "anchored top"]),
])
def test_a_lone_side_word_after_the_glyph_and_a_comma_is_its_place(mission, means):
    """'X pls, bottom': a terse message, the glyph then where it goes; 'T, top, then bottom' stays an order."""
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, anchor", [
    ("Build an L at the bottom centre", "anchored bottom"), ("Build an L in the top middle", "anchored top"),
    ("Build an L bottom-centre", "anchored bottom"), ("Build an L middle left", "anchored left"),
    ("Build an L dead centre", "centred"),
])
def test_the_middle_of_an_edge_is_that_edge(mission, anchor):
    """'at the bottom centre' was read as centred, the 'bottom' dropped without a word."""
    assert meaning(mission) == ["build the letter L", anchor]


def test_a_cell_between_two_parts_is_asked():
    """'the top middle block' was the top row, the 'middle' dropped."""
    assert "Which cells do you mean by 'top middle'" in question("Build an H, the robot places the top middle block")


@pytest.mark.parametrize("mission", ["Build an L, put it high up", "Build an L in the north-east corner"])
def test_a_place_in_words_no_rule_reads_is_asked(mission):
    assert "a place on the grid" in question(mission)


@pytest.mark.parametrize("mission, means", [
    ("letter: T\nwhere: left\nwho: robot only", ["build the letter T", "anchored left", "only the robot places blocks"]),
    ("Hi,\n\n* letter: T\n* where: left\n* who: robot only\n\nThanks",
     ["build the letter T", "anchored left", "only the robot places blocks"]),
    ("Please build:\n- the letter E\n- robot does the top bar\n- finish in 2 minutes",
     ["build the letter E", "the robot places the top bar", "everything done within 120 s"]),
    ("Build an L: left; robot only; quick",
     ["build the letter L", "anchored left", "only the robot places blocks", "as fast as possible"]),
])
def test_a_form_or_a_bullet_list_is_a_statement_per_line(mission, means):
    """A line of a form ('where: left') ended by a new line, and bullets ('- ', '* ', '• ') opening lines, were
    read as one run on statement: asked back."""
    assert meaning(mission) == means


@pytest.mark.parametrize(("mission", "means"), [
    ("Build the number 2 tucked into the top left corner", "anchored top left"),
    ("Build an H nestled in the bottom right corner", "anchored bottom right"),
    ("Put a T squeezed into the top right corner", "anchored top right"),
    ("Build an L wedged against the left edge", "anchored left"),
])
def test_how_the_glyph_sits_in_a_place_says_no_more_than_the_place(mission, means):
    assert means in meaning(mission), mission


@pytest.mark.parametrize(("mission", "means"), [
    ("Build an R using the leftmost columns of the grid", "anchored left"),
    ("Build an E occupying the top rows of the board", "anchored top"),
    ("Build a T filling the right half of the grid", "anchored right"),
    ("Build an F spanning the bottom rows of the grid", "anchored bottom"),
])
def test_a_glyph_taking_a_place_of_the_grid_said_with_a_verb(mission, means):
    assert means in meaning(mission), mission


def test_a_glyph_using_a_part_is_no_place():
    assert "anchored left" not in (parse_mission("Build an L using the left bar").meaning() or [])


@pytest.mark.parametrize(("mission", "means"), [
    ("Build an S with its bottom touching the lower edge", "anchored bottom"),
    ("Build a T with its top touching the top edge of the grid", "anchored top"),
    ("Build an L with its stem touching the left edge", "anchored left"),
])
def test_a_part_of_the_glyph_touching_an_edge_places_the_glyph(mission, means):
    assert means in meaning(mission), mission


@pytest.mark.parametrize(("mission", "means"), [
    ("Put a Y up top, centred left to right.", "anchored top"),
    ("Put a Y up top", "anchored top"),
    ("Build a T at the top, centred horizontally", "anchored top"),
    ("Build an H down low, centered side to side", "anchored bottom"),
    ("Build an H on the left, centred vertically", "anchored left"),
])
def test_a_side_said_as_an_idiom_or_centred_on_the_other_axis(mission, means):
    assert means in meaning(mission), mission


@pytest.mark.parametrize(("mission", "means"), [
    ("make the number 3 in the part of the right", "anchored right"),
    ("build an H on the side of the left", "anchored left"),
    ("put a T in the part of the top", "anchored top"),
    ("an A in the corner at the bottom at left", "anchored bottom left"),
    ("a K in the corner on the top on the right", "anchored top right"),
    ("build E in the corner at top, left", "anchored top left"),
])
def test_a_place_said_in_learners_order(mission, means):
    assert means in meaning(mission), mission


@pytest.mark.parametrize(("mission", "means"), [
    ("7 top edge thx", ["build the digit 7", "anchored top"]),
    ("3 bottom left corner", ["build the digit 3", "anchored bottom left"]),
    ("5 left side pls", ["build the digit 5", "anchored left"]),
    ("2 top left", ["build the digit 2", "anchored top left"]),
])
def test_a_bare_digit_opening_a_fragment_then_its_place(mission, means):
    assert meaning(mission) == means, mission
