"""The offline grammar on colours: a colour with a part after a preposition, two colours on shared cells, the
rest of a coloured part, a colour after parts an agent was given."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.domain.targets import select_cells
from planner_service.domain.world import default_world
from planner_service.errors import ClarificationNeeded
from planner_service.grounding import ground
from planner_service.grounding.rules import colour_of_cells as _colour_of_cells
from planner_service.interpret.grammar import parse_mission

PART_COLOURS = [("make {p} of the {g} {c}", "{m} in {c}"), ("paint {p} of the {g} {c}", "{m} in {c}"),
                ("{p} of the {g} in {c}", "{m} in {c}")]

T_OR_L = [("T", "the top bar", "the top bar"), ("T", "the stem", "the stem"), ("L", "the foot", "the bottom bar"),
          ("L", "the stem", "the stem")]

AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the cobot"]}

COLOUR_REST = ["Build an L with {a} corners and everything else in {b}", "Build an L with {a} corners, the rest {b}",
               "build an L {a} corners rest in {b}", "Build an L with {a} corners and the rest in {b}"]

def _cell_colours(mission: str, blocks: int = 20) -> dict[tuple[int, int], str]:
    """The colour each cell is built in: the one colour of every block its options may take."""
    problem = ground(parse_mission(mission), default_world(blocks=blocks)).problem
    out = {}
    for task in problem.tasks:
        colours = {c for o in task.options for c in ("red", "blue") if f"_{c}_" in f"{o.source_id}_"}
        assert len(colours) == 1, task
        out[tuple(task.cell)] = colours.pop()
    return out


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["{c} on the {p}", "{c} for the {p}", "{c} along the {p}", "{c} in the {p}"]),
       st.sampled_from(["red", "blue"]), st.sampled_from(["left column", "top row", "bottom row"]))
def test_a_colour_with_a_part_after_a_preposition_colours_that_part(form, colour, part):
    mission = f"Build the letter E, {form.format(c=colour, p=part)}"
    assert meaning(mission) == ["build the letter E", f"the {part} in {colour}"], mission


@pytest.mark.parametrize("mission", ["Build an O with red corners and a blue bottom row",
                                     "Build an L with a red stem and a blue bottom row"])
def test_two_colours_on_shared_cells_are_asked_back(mission):
    with pytest.raises(ClarificationNeeded, match="which colour should"):
        ground(parse_mission(mission), default_world())


@pytest.mark.parametrize("colour", ["red", "blue"])
@pytest.mark.parametrize("digit", ["3", "7"])
def test_a_digit_after_an_article_and_a_colour_is_the_goal_in_that_colour(colour, digit):
    assert meaning(f"A {colour} {digit} at the bottom") == [f"build the digit {digit}", "anchored bottom",
                                                            f"all blocks in {colour}"]


@pytest.mark.parametrize("mission", ["Build a T with the robot on the left", "Build an H with the person at the top",
                                     "Build the L with red blocks on the left", "Build an L, blue blocks at the bottom"])
def test_a_place_after_an_agent_or_coloured_blocks_is_asked_back(mission):
    assert question(mission).startswith("Do you mean")


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(PART_COLOURS), st.sampled_from(T_OR_L), st.sampled_from(["red", "blue"]))
def test_a_part_named_with_its_glyph_takes_the_colour(form, part, colour):
    said, means = form
    letter, p, m = part
    mission = said.format(p=p, g=letter, c=colour)
    assert meaning(mission) == [f"build the letter {letter}", means.format(m=m, c=colour)], mission


@pytest.mark.parametrize("rest", ["the rest red", "everything else red", "the rest in red"])
def test_the_rest_of_a_coloured_part_is_every_other_cell(rest):
    spec = parse_mission(f"the foot of the L in blue, {rest}")
    assert spec.meaning() == ["build the letter L", "the bottom bar in blue", "everything but the bottom bar in red"]
    grounded = ground(spec, default_world())  # 3 blue and 4 red of the 6 and 6: no colour runs short
    colours = _colour_of_cells(spec, grounded.target)
    foot = select_cells(spec.blocks[0].selector, grounded.target)
    assert foot and all(colours[c] == "blue" for c in foot)
    assert all(colours[c] == "red" for c in set(grounded.target.cells) - foot)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from([("T", "the top bar", "the stem"), ("L", "the stem", "the foot"),
                                                        ("H", "the legs", "the crossbar")]),
       st.sampled_from(["red", "blue"]), st.data())
def test_a_colour_after_parts_an_agent_was_given_is_asked_back(kind, glyph, colour, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    letter, a, b = glyph
    asked = question(f"Build a {letter}, {agent} does {a} and {b} in {colour}")
    assert asked.startswith(f"Do you mean only {b} in {colour}")


@pytest.mark.parametrize("mission,means", [
    ("Build a T in red, the robot does the top bar and the stem",
     ["all blocks in red", "the robot places the top bar and the stem"]),
    ("Build a T, the robot does the stem in red", ["the stem in red", "the robot places the stem"]),
    ("Build an L; the stem and the foot in blue", ["the stem and the bottom bar in blue"])])
def test_a_colour_that_attaches_one_way_is_not_asked(mission, means):
    assert meaning(mission)[1:] == means


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(COLOUR_REST), st.sampled_from([("blue", "red"), ("red", "blue")]))
def test_the_rest_after_a_coloured_part_is_the_rest(form, colours):
    a, b = colours
    mission = form.format(a=a, b=b)
    assert meaning(mission) == ["build the letter L", f"the corners in {a}", f"everything but the corners in {b}"], \
        mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([("top row", "bottom row"), ("bottom row", "top row"), ("top bar", "stem")]),
       st.sampled_from([("red", "blue"), ("blue", "green")]), st.sampled_from(["blocks", "bricks"]))
def test_coloured_ones_for_a_part_colour_that_part(parts, colours, noun):
    (p, q), (a, b) = parts, colours
    mission = f"Make an E, {a} {noun} for the {p} and {b} ones for the {q}"
    said = {"top bar": "the top bar", "stem": "the stem"}
    assert meaning(mission) == ["build the letter E", f"{said.get(p, 'the ' + p)} in {a}",
                                f"{said.get(q, 'the ' + q)} in {b}"], mission


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(["the corners", "the legs", "the top row"]), st.sampled_from([("red", "blue"), ("blue", "red")]))
def test_one_part_in_two_colours_is_asked_back(part, colours):
    mission = f"Build an H with {part} {colours[0]} and {colours[1]}"
    assert f"Which blocks should be {colours[0]} and which {colours[1]}" in question(mission)


@pytest.mark.parametrize(("mission", "junction_colour"), [
    ("Build a T with a red top bar and a blue stem", "red"),
    ("Build a T with a blue stem and a red top bar", "red"),
    ("Make a T: the top bar blue and the stem red", "blue")])
def test_a_shared_cell_is_coloured_as_the_part_that_runs_through_it(mission, junction_colour):
    colours = _cell_colours(mission)
    top = min(r for _, r in colours)
    stem = {c for (c, r) in colours if r == top + 1}
    assert len(stem) == 1
    assert colours[(stem.pop(), top)] == junction_colour, mission


@pytest.mark.parametrize(("word", "colour"), [("blu", "blue")])
@pytest.mark.parametrize("form", ["Only use {w} blocks. Build the number 7.", "Build a T in {w}",
                                  "Use only {w} blocks for an L."])
def test_a_colour_with_its_last_letter_left_off_is_that_colour(word, colour, form):
    spec = parse_mission(form.format(w=word))
    assert f"all blocks in {colour}" in spec.meaning() and spec.read_as == {word: colour}


@pytest.mark.parametrize("mission", ["Build an L for the man", "Build an L with a pin",
                                     "Build an L in gre"])
def test_other_three_letter_words_are_not_read_as_colours(mission):
    spec = parse_mission(mission)
    assert not any("blocks in" in m for m in spec.meaning()) and not spec.read_as, mission


@pytest.mark.parametrize("mission, means", [
    ("Build an L with green bricks for the stem and yellow ones for the foot",
     ["build the letter L", "the stem in green", "the bottom bar in yellow"]),
    ("Make a T with blue blocks on the top row and red ones on the stem",
     ["build the letter T", "the top row in blue", "the stem in red"]),
])
def test_ones_after_a_colour_are_the_blocks_said_before(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Build an L; if you can't use only blue blocks, red is fine too",
                                     "Build an L in blue if possible, otherwise red",
                                     "Build an L, preferably blue, but red is fine too"])
def test_a_fallback_colour_is_either_colour(mission):
    """A second colour said as a fallback for the first: either will do, so no colour rule, and the words are read
    (said in read-as), never listed as ignored."""
    spec = parse_mission(mission)
    assert spec.goal is not None and spec.blocks == [] and not spec.ignored and spec.read_as, spec


def test_two_colours_for_the_same_blocks_without_a_fallback_stay_two():
    assert "Which blocks should be blue" in question("Build an L in blue and red")


@pytest.mark.parametrize(
    "mission, said",
    [
        ("Build an H, don't use red", "don't use red"),
        ("Build an H, do not use red", "do not use red"),
        ("Build an H, no red blocks", "no red blocks"),
        ("Build an H, avoid the red ones", "avoid the red ones"),
        ("Build an H in anything but red", "anything but red"),
        ("Build an H in any colour but red", "any colour but red"),
        ("Build an H without red", "without red"),
        ("Build an H except red blocks", "except red blocks"),
        ("Build an H, red is forbidden", "red is forbidden"),
        ("No red. Build an L", "No red"),
        ("Build an H, everything but red", "everything but red"),
        ("Build an H with zero red blocks", "zero red blocks"),
        ("Build an L with no red or blue", "no red or blue"),
        ("Build an L, neither red nor blue", "neither red nor blue"),
    ],
)
def test_a_colour_left_out_is_asked_back_never_painted(mission, said):
    """'don't use red' is never 'all of it in red': the spec names the colour blocks are of and never rules one
    out, so which other colour is meant is asked back, quoting the words."""
    asked = question(mission)
    assert f"'{said}'" in asked and "Which colour should" in asked, asked


@pytest.mark.parametrize(
    "mission", ["Build an H in blue, not red", "Build an H in blue, no red blocks", "Build an H with no red, in blue"]
)
def test_a_colour_left_out_beside_the_colour_said_agrees_with_it(mission):
    spec = parse_mission(mission)
    assert spec.meaning() == ["build the letter H", "all blocks in blue"], spec.understood()
    assert any("no red blocks" in note for note in spec.reading_notes()), spec.understood()


@pytest.mark.parametrize("mission", ["Build an H in red, don't use red", "Build an L in red; avoid red"])
def test_a_colour_said_and_left_out_is_asked_back(mission):
    assert "leaves red out" in question(mission)


def test_a_part_left_without_a_colour_is_asked_of_that_part():
    assert "Which colour should the corners be" in question("Build an H, no red corners")


def test_the_colour_offered_is_none_of_those_left_out():
    assert "for example 'in green'" in question("Build an L with no red or blue")


_LEFT_OUT = ["don't use {c}", "no {c} blocks", "avoid the {c} ones", "anything but {c}", "without {c}", "{c} is forbidden"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["red", "blue", "green", "yellow"]), st.sampled_from("LTHE7"), st.sampled_from(_LEFT_OUT))
def test_no_colour_left_out_is_ever_painted(colour, glyph, phrasing):
    """Whatever the words that leave a colour out, no plan paints blocks that colour: a question, quoting them."""
    spec = parse_mission(f"Build a {glyph}, {phrasing.format(c=colour)}")
    assert spec.goal is None and spec.clarification, spec.understood()
    assert all(b.color != colour for b in spec.blocks)


@pytest.mark.parametrize("mark", [": ", " = ", "=", " - "])
@pytest.mark.parametrize("mission, means", [
    ("Build an H. corners{m}red", ["build the letter H", "the corners in red"]),
    ("H; corners{m}blue; robot only", ["build the letter H", "the corners in blue", "only the robot places blocks"]),
    ("Build a T, stem{m}green", ["build the letter T", "the stem in green"]),
])
def test_a_part_labelled_with_a_colour_is_that_part_in_it(mission, means, mark):
    """'corners: red' was read as the whole glyph in red (the label's part dropped): on the default table a
    clear 'not enough red', on a table with enough red a plan of the wrong colours."""
    assert meaning(mission.format(m=mark)) == means


@pytest.mark.parametrize("mission, n, colour", [("Build an L, use 3 blue blocks", 3, "blue"),
                                                ("Build an H with 4 red blocks", 4, "red"),
                                                ("Build an L with 2 red blocks and the rest blue", 2, "red")])
def test_a_count_of_blocks_of_one_colour_asks_which(mission, n, colour):
    """'use 3 blue blocks' was read as all of it in blue (then 'the plan needs 7 blue blocks')."""
    assert f"Which {n} blocks should be {colour}" in question(mission)


def test_a_count_of_coloured_blocks_that_is_the_glyphs_size_is_all_of_it():
    assert meaning("Build an E with 11 red blocks") == ["build the letter E", "in the 3x5 font", "all blocks in red"]


@pytest.mark.parametrize("mission", ["Make a colourful H", "Build a colorful T please", "Build a colourful L for the kids"])
def test_colours_wished_for_and_none_named_are_asked(mission):
    """'a colourful H' was filler: the plan took the blocks as they lay (all red, often)."""
    assert "Which colours should the" in question(mission)
