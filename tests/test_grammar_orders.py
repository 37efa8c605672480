"""The offline grammar on orders: negated orders, an order word opening a sentence, orders after phrasal verbs,
orders said as a place in time, an order said of a part an agent places, sweeps."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning

JOINS = ["; ", ". ", ", ", " and "]

NEGATED_ORDERS = ["don't start {b} until {a} is finished", "do not begin {b} until {a} is complete",
                  "{b} must not come before {a}", "never place {b} before {a}", "{b} can't start until {a} is done",
                  "don't place {b} before {a} is done", "don't do {a} after {b}"]

T_PARTS = [("the top bar", "the top bar"), ("the stem", "the stem"), ("the crossbar", "the top bar"),
           ("the vertical stroke", "the vertical strokes")]

OPENERS = [("First, lay down {p}.", "first"), ("Before anything else, place {p}.", "first"),
           ("To begin with, {p}.", "first"), ("Finally, {p}.", "last"), ("Last of all, place {p}.", "last")]

AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the cobot"]}

AGENTS_R10 = {"human": ["the human", "the person", "the operator"], "robot": ["the robot", "the arm", "the robot arm"]}

OTHER = {"human": "robot", "robot": "human"}

ROWS = [("top row", "the top row"), ("bottom row", "the bottom row"), ("the left column", "the left column")]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(NEGATED_ORDERS), st.sampled_from(T_PARTS), st.sampled_from(T_PARTS),
       st.sampled_from(JOINS[:3]))
def test_a_negated_order_is_the_other_way_round(form, a, b, join):
    if a[1] == b[1]:
        return
    mission = f"Build a T{join}{form.format(a=a[0], b=b[0])}"
    assert meaning(mission) == ["build the letter T", f"{a[1]} before {b[1]}"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(OPENERS), st.sampled_from([("the bottom row", "the bottom row"), ("the stem", "the stem"),
                                                  ("the foot", "the bottom bar")]))
def test_an_order_word_opening_a_sentence_before_a_comma(opener, part):
    form, where = opener
    mission = f"Build an L. {form.format(p=part[0])}"
    assert meaning(mission) == ["build the letter L", f"{part[1]} {where}"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from([("first", "the stem first"), ("last", "the stem last")]),
       st.sampled_from(["does", "places", "handles"]), st.data())
def test_an_order_said_of_a_part_an_agent_places(kind, when, verb, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    who = "robot" if kind == "robot" else "human"
    mission = f"Build an L; {agent} {verb} the stem {when[0]}"
    assert meaning(mission) == ["build the letter L", f"the {who} places the stem", when[1]], mission


@pytest.mark.parametrize("mission,means", [("Build an L; the corner blocks go in before anything else", "the corners first"),
                                           ("Build an L; the corners get put down first", "the corners first"),
                                           ("Build an L; the stem goes in last", "the stem last")])
def test_an_order_after_a_phrasal_verb(mission, means):
    assert meaning(mission) == ["build the letter L", means]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS_R10)), st.data(), st.sampled_from(["make", "does", "do", "builds"]))
def test_the_rest_before_its_verb_and_agent(kind, data, verb):
    first = data.draw(st.sampled_from(AGENTS_R10[kind]))
    second = data.draw(st.sampled_from([a for a in AGENTS_R10[OTHER[kind]] if a != "the arm"]))  # "does the arm": a part
    mission = f"Build letter T, the top bar is for {first} and the rest {verb} {second}"
    assert meaning(mission) == ["build the letter T", f"the {kind} places the top bar",
                                f"the {OTHER[kind]} places everything but the top bar"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(ROWS), st.sampled_from(ROWS), st.sampled_from(["C", "E"]))
def test_first_is_x_last_is_y(a, b, letter):
    if a == b:
        return
    mission = f"Make {letter}. First is {a[0]}, last is {b[0]}."
    assert meaning(mission) == [f"build the letter {letter}", f"{a[1]} before {b[1]}"], mission


@settings(max_examples=30, deadline=None)
@given(st.sampled_from([("H", "I", 1, 2), ("I", "H", 2, 1)]), st.sampled_from(["finish", "do", "build"]),
       st.sampled_from(["you start on", "you start", "starting on", "you begin"]))
def test_one_letter_finished_before_the_other_is_started(pair, verb, start):
    mission = f"so um spell HI and {verb} the {pair[0]} before {start} the {pair[1]}"
    assert f"letter {pair[2]} before letter {pair[3]}" in meaning(mission), mission


@pytest.mark.parametrize("mission", ["H: both uprights before the crossbar",
                                     "Build an H with the two uprights first, then the crossbar",
                                     "H, the uprights before the middle bar"])
def test_uprights_before_the_crossbar(mission):
    assert meaning(mission) == ["build the letter H", "the vertical strokes before the middle bar"]


@pytest.mark.parametrize("glyph", ["T", "L", "E"])
@pytest.mark.parametrize("sweep", ["from the top dwon", "from the top down"])
def test_top_dwon_is_the_top_to_bottom_sweep(glyph, sweep):
    assert meaning(f"build the {glyph} {sweep}") == [f"build the letter {glyph}", "in order: everything top to bottom"]


@pytest.mark.parametrize("mission, sweep", [
    ("Build an H from the top row down", "top to bottom"),
    ("Make a U from the bottom edge upwards", "bottom to top"),
    ("Build an E from the left column across", "left to right"),
    ("Spell HI from the right side to the left", "right to left")])
def test_a_sweep_that_names_the_row_or_column_it_starts_from(mission, sweep):
    # issue 20 round 16: "from the bottom row up" is an order, not a place
    assert f"in order: everything {sweep}" in meaning(mission)


@pytest.mark.parametrize("mission, means", [
    ("Build the L, begin with the line vertical and after the line horizontal.",
     ["build the letter L", "the vertical strokes before the horizontal strokes"]),
    ("Build a T, start with the top bar and after the stem", ["build the letter T", "the top bar before the stem"]),
    ("Make an L: first the stem and afterwards the foot", ["build the letter L", "the stem before the bottom bar"]),
])
def test_after_joined_by_and_is_the_next_step_of_the_order(mission, means):
    # issue 20 round 19: "begin with X and after Y" is X then Y, as "first X, after Y" is
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("Build an L at the bottom left, the human places the bottom row, vertical stroke first, all done within 5 minutes.",
     ["build the letter L", "anchored bottom left", "the human places the bottom row", "everything done within 300 s",
      "the vertical strokes first"]),
    ("Build an L, the human places the bottom row, the stem first",
     ["build the letter L", "the human places the bottom row", "the stem first"]),
    ("Build a T, the robot does the stem, the top bar last",
     ["build the letter T", "the robot places the stem", "the top bar last"]),
])
def test_an_order_after_a_comma_is_its_own_statement(mission, means):
    # issue 20 round 19: 'the human places the bottom row, vertical stroke first' is no list of two parts for the
    # human first: the order is a statement of its own
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    # 'first' before the agent that places the part: the part is the first step, the agent places it
    ("Build a T: first the person places the stem, then the rest.",
     ["build the letter T", "the human places the stem", "the stem before everything but the stem"]),
    ("Build an H, first the robot does the bar and then the legs",
     ["build the letter H", "the robot places the middle bar", "the middle bar before the vertical strokes"]),
])
def test_first_before_an_agent_orders_the_part_it_places(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    # issue 20 round 21: after a statement with its verb, a part with a verb of going and an order word is an order of
    # its own, not one more part of the list
    ("Build an L; the human places the bottom row, the left column goes first",
     ["build the letter L", "the human places the bottom row", "the left column first"]),
    ("Build a T; the robot places the stem, the top bar should be placed first",
     ["build the letter T", "the robot places the stem", "the top bar first"]),
])
def test_a_part_with_its_own_verb_after_a_comma_is_its_own_order(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("arrow", ["→", "->", "=>", "➡", "⟶"])
@pytest.mark.parametrize("mission, means", [
    ("Build an L, stem {a} foot", ["build the letter L", "the stem before the bottom bar"]),
    ("Build a T, bar {a} stem", ["build the letter T", "the top bar before the stem"]),
    ("Build an E: top row {a} bottom row", ["build the letter E", "the top row before the bottom row"]),
    ("H please. the left side {a} the crossbar {a} the right side",
     ["build the letter H", "in order: the left column, then the middle bar, then the right column"]),
])
def test_an_arrow_between_two_parts_is_their_order(mission, means, arrow):
    """An arrow between two parts says one, then the other; it was a mark between two words no rule read, and
    both parts were listed as ignored while the plan went ahead (between a part and an agent it stays a label)."""
    assert meaning(mission.format(a=arrow)) == means


@pytest.mark.parametrize("arrow", ["→", "➡"])
def test_an_arrow_between_a_part_and_an_agent_is_still_who_places_it(arrow):
    assert meaning(f"Build an L, stem {arrow} robot") == ["build the letter L", "the robot places the stem"]
