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


DRAWN = ["mirrored", "flipped", "rotated", "in italics", "upside-down", "with a shadow", "diagonally", "slanted",
         "in 3D", "reversed"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(DRAWN), st.sampled_from("LTHEF"), st.sampled_from(["Build an {g}, {s}.", "make the {g} {s} please",
                                                                          "{g} {s}", "Put an {g} on the grid, {s}"]))
def test_a_way_of_drawing_said_anywhere_is_asked_back(style, glyph, phrasing):
    """A word of the lexicon's DRAWING_STYLES, wherever it stands in a span no rule read, is asked back quoting it."""
    asked = question(phrasing.format(g=glyph, s=style))
    assert f"the {glyph} as I draw it" in asked and style.split()[-1].lower() in asked.lower(), asked


VERBS = ["glue", "tape", "nail", "stack", "wobble", "weld", "bolt"]
OBJECTS = ["the blocks", "the corners", "the stem", "the top bar"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(VERBS), st.sampled_from(OBJECTS), st.sampled_from(["Build an L and {v} {o} together.",
                                                                          "Build a T but {v} {o} a little",
                                                                          "Make an H. Then {v} {o}."]))
def test_a_verb_it_does_not_know_on_the_blocks_is_asked_back_not_refused(verb, thing, phrasing):
    """An unknown verb acting on the mission's blocks or parts says something of the mission: a question that
    quotes it (never a plan, never 'I can't understand')."""
    asked = question(phrasing.format(v=verb, o=thing))
    assert f"'{verb}'" in asked, asked


@pytest.mark.parametrize("mission, verb", [("Build a C and then photograph it for the newsletter.", "photograph"),
                                           ("Make an H, then laminate it", "laminate"),
                                           ("Spell HI and then frame it", "frame")])
def test_what_is_done_to_the_glyph_after_building_is_asked_back(mission, verb):
    assert f"I can't '{verb}' it" in question(mission)


@pytest.mark.parametrize("mission, name", [("Build an H; Pedro will place the corners.", "Pedro"),
                                           ("Build a T. Ana does the stem.", "Ana"),
                                           ("Build an O. Tom is off today.", "Tom"),
                                           ("Lucia is on holiday this week. Build an E.", "Lucia"),
                                           ("Mike builds the L", "Mike"), ("Sarah makes an H", "Sarah"),
                                           ("Mike will build the L", "Mike"),
                                           ("Build an L, Mike builds the stem", "Mike")])
def test_a_name_opening_its_statement_where_an_agent_goes_is_asked_back(mission, name):
    """A person not in the team, doing a part or away today, is asked about: who is it, the human or the robot?"""
    assert question(mission).startswith(f"Who is '{name}' in '")


@pytest.mark.parametrize("typed", ["purpose", "stack", "train", "control", "tower", "water"])
def test_an_everyday_english_word_is_no_typo_of_a_lexicon_word(typed):
    from planner_service.interpret.grammar.lexicon import closest
    assert closest(typed) is None


@pytest.mark.parametrize("typed, meant", [("bloks", "blocks"), ("robto", "robot"), ("leter", "letter"),
                                          ("gird", "grid"), ("missions", "mission"), ("broke", "broken")])
def test_slips_and_inflections_are_still_read_as_the_lexicon_word(typed, meant):
    from planner_service.interpret.grammar.lexicon import closest
    assert closest(typed) == meant


@pytest.mark.parametrize("mission, said", [
    ("Use the drone to carry the blocks and build a T", "I have no 'drone'"),
    ("Build an E with the bricks glued together", "I don't know 'glued'"),
    ("Build an O and text me a picture of it", "I can't 'text' it"),
    ("Build a T and spray the cubes green", "I don't know 'spray'"),
    ("Make an L, with the blocks piled three high", "I don't know 'piled'"),
])
def test_what_cannot_be_done_with_the_blocks_is_asked_back(mission, said):
    """A tool the team does not have, a verb said of the blocks (after 'to', or describing them), a change to the
    blocks themselves, something done with the glyph after it is built: asked back quoting it, never planned past."""
    assert said in question(mission)


@pytest.mark.parametrize("mission, material", [
    ("Make an E out of paper cups", "paper"), ("Build a T made of cardboard, the robot only", "cardboard"),
    ("Build a 5 out of the old wooden beams", "wooden"), ("Assemble an X from popsicle sticks", "popsicle")])
def test_a_material_that_is_not_blocks_is_asked_back(mission, material):
    # issue 20 round 16: I build with blocks only; never planned past
    asked = question(mission)
    assert material in asked and "blocks only" in asked


@pytest.mark.parametrize("mission", ["Build an X out of wooden blocks", "Make an H out of bricks",
                                     "Build a T out of the red blocks", "Build an L from the top down"])
def test_blocks_said_as_the_material_are_no_question(mission):
    assert meaning(mission)[0].startswith("build the")


@pytest.mark.parametrize("doer", ["the parrot", "the janitor", "my neighbour"])
def test_a_doer_who_is_no_agent_is_asked_back(doer):
    asked = question(f"Let {doer} place the blocks of a K")
    assert doer.split()[-1] in asked and "human or the robot" in asked


# The eighteenth round: drawing, not building, is asked back, never planned past (a surface drawn on, a tool that
# draws, a verb of paint with no colour nor blocks), and so are blocks of a kind the world lacks and a doer with an
# adjective before the noun ('the new intern').
@pytest.mark.parametrize("mission, says", [
    ("Sketch a K onto a sheet of paper.", "can't draw on the 'sheet'"),
    ("put an E on the blackboard please", "can't draw on the 'blackboard'"),
    ("Make an F using a thick pen", "I have no 'pen'"),
    ("write an O in chalk", "I have no 'chalk'"),
    ("Could you paint an A for me?", "I can't 'paint' it"),
    ("an X out of magnetic cubes", "magnetic cubes"),
    ("Build a U with transparent bricks", "transparent bricks"),
])
def test_drawing_or_other_blocks_is_asked_back(mission, says):
    assert says in question(mission)


@pytest.mark.parametrize("mission, name", [("Let our summer student build a T", "student"),
                                           ("have the old janitor place the blocks for an L", "janitor")])
def test_a_doer_after_adjectives_is_asked_back(mission, name):
    assert question(mission).startswith(f"Who is '{name}' in '")


@pytest.mark.parametrize("mission, means", [("paint the stem of the T blue", "in blue"),
                                            ("Draw a Z with the blocks", "build the letter Z")])
def test_paint_with_a_colour_or_blocks_still_builds(mission, means):
    assert any(means in m for m in meaning(mission))


@pytest.mark.parametrize("said", ["two layers high", "with a second layer", "in three tiers", "in two layers"])
def test_blocks_stacked_on_blocks_are_asked_never_planned_flat(said):
    assert "one layer" in question(f"Build an X {said}")


@pytest.mark.parametrize("said", ["the same size as last time", "as big as last time", "like yesterday", "like last week",
                                  "like the last one", "same as before"])
def test_a_build_copied_from_an_earlier_one_is_asked(said):
    question(f"Build an H {said}")


@pytest.mark.parametrize("mission", ["Construct a letter for the fair, which one I will say you later.",
                                     "Build a letter, which one I'll decide later", "Build a letter, I will tell you which later"])
def test_the_choice_put_off_to_later_is_asked_and_the_pronoun_i_is_no_letter(mission):
    question(mission)


@pytest.mark.parametrize("mission", ["Build an L, don't place the corners first", "Build an L, never place the corners first",
                                     "Build an L, do not put the stem first"])
def test_a_negated_order_is_asked_never_planned_as_said_without_the_negation(mission):
    assert "opposite" in question(mission)


@pytest.mark.parametrize("mission, quoted", [
    ("Build an E, and let the human handle the part he likes", "the part he likes"),
    ("Build an E; the robot does the bit she prefers", "the bit she prefers"),
    ("Build an E, the human does whichever part he wants", "whichever part"),
    ("Build an E; the person places his favourite part", "favourite part"),
])
def test_a_part_left_to_someones_choice_is_asked(mission, quoted):
    """'the part he likes', 'whichever bit she wants': a part no rule can name, asked back (a part you name)."""
    asked = question(mission)
    assert quoted in asked and "a part you name" in asked, asked


@pytest.mark.parametrize(
    "mission, word",
    [
        ("Build an H with sparkles", "sparkles"),
        ("Build an H with sprinkles", "sprinkles"),
        ("Build an H with glitter", "glitter"),
        ("Build an H with stripes", "stripes"),
        ("Build an H, sparkles please", "sparkles"),
    ],
)
def test_a_decoration_is_asked_back_never_read_as_a_near_word(mission, word):
    """'sparkles' is two edits from 'spares': too far for a word of its length, so it is no typo, and a
    decoration the glyph cannot have is asked back, quoting it."""
    assert f"'{word}" in question(mission)


@pytest.mark.parametrize("word", ["sparkles", "sprinkles", "sparkly", "bricked"])
def test_two_edits_from_a_short_word_are_no_typo(word):
    from planner_service.interpret.grammar.lexicon import closest

    assert closest(word) in (None, word), closest(word)


@pytest.mark.parametrize("typo, word", [("horizntl", "horizontal"), ("cornres", "corners"), ("vertcal", "vertical"),
                                        ("robto", "robot")])
def test_slips_in_a_long_enough_word_are_still_typos(typo, word):
    from planner_service.interpret.grammar.lexicon import closest

    assert closest(typo) == word


@pytest.mark.parametrize("mission, span", [
    ("Build an L. stem, foot", "stem, foot"),
    ("Build an L; the stem, the foot.", "the stem, the foot"),
    ("Build a T. top bar, stem", "top bar, stem"),
    ("Build an L, stem", "stem"),
    ("Build an L, the stem and the foot", "the stem and the foot"),
])
def test_parts_said_alone_are_asked_never_ignored(mission, span):
    """A statement of parts and nothing else (an order, an assignment or a colour cut short) speaks of the glyph's
    cells: it was listed as ignored and the plan went ahead."""
    assert f"'{span}'" in question(mission)


def test_a_part_inside_a_statement_that_says_more_is_not_a_bare_part():
    assert meaning("Hello! Kindly arrange the blocks into the letter H for the visitors' corner. Regards, Marta") \
        == ["build the letter H"]


@pytest.mark.parametrize("mission, span, offer", [
    ("Build an L, mix the colours", "mix the colours", "colours by part"),
    ("Build an L, each row a different colour", "each row a different colour", "colours by part"),
    ("Build an L in two colours", "two colours", "colours by part"),
    ("Build an H, skip the crossbar", "skip the crossbar", "I can't leave a part out"),
    ("Build an H but omit the crossbar", "omit the crossbar", "I can't leave a part out"),
    ("Build an L with a gap in the middle", "with a gap in the middle", "the blocks of the L themselves always touch"),
])
def test_colours_left_parts_and_gaps_are_asked_never_ignored(mission, span, offer):
    """The noun 'colour' (the lexicon's verb 'colour an L'), a part left out and a gap spoke of the mission and
    were listed as ignored (the gap's 'in the middle' even read as the glyph's place)."""
    asked = question(mission)
    assert f"'{span}'" in asked and offer in asked


@pytest.mark.parametrize("mission", ["Build an L, any colour is fine", "Build an L, you choose the colour",
                                     "Build an L, colours don't matter", "Build an L, you pick the colours",
                                     "Build an L in whatever colours you have"])
def test_a_colour_left_to_us_is_no_question(mission):
    assert meaning(mission) == ["build the letter L"]


def test_the_rest_after_a_part_is_still_everything_else():
    assert meaning("Build an L, the robot places the corners and the human every other block") == [
        "build the letter L", "the robot places the corners", "the human places everything but the corners"]


@pytest.mark.parametrize("mission, span", [("Build an L on a 10x10 grid", "a 10x10 grid"),
                                           ("Build an L, the grid is 6 by 6", "the grid is 6 by 6"),
                                           ("Build an L on the 12x12 board", "the 12x12 board")])
def test_a_size_of_the_grid_is_asked(mission, span):
    """The grid is the world's (--grid, the service's world): a size said in the mission was ignored, and the plan
    went ahead on whatever grid there was."""
    asked = question(mission)
    assert f"'{span}'" in asked and "--grid" in asked


def test_a_font_said_as_its_size_is_no_grid():
    assert meaning("Build an L 5x7") == ["build the letter L", "in the 5x7 font"]


@pytest.mark.parametrize("mission", ["Build an L the way Maria likes it", "Build an L the way I like it",
                                     "Build a T the way my boss likes it"])
def test_a_look_someone_has_in_mind_is_asked(mission):
    """'the way Maria likes it' was ignored and the L planned as drawn (heldout23 cannot_honour-7)."""
    assert "as I draw it" in question(mission)


def test_a_way_left_to_us_is_no_question():
    assert meaning("Build an L, any way you like") == ["build the letter L"]
