"""What to build when a mission names several glyphs or a count of one: 'two Ls' asked back (the word LL,
or one L?), every word in capitals after 'spell' ("Spell HI YO"), a word after 'my name:', a digit named as a
'letter', a digit opening the message as its noun phrase, and a number after a limit that is no goal."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.interpret.grammar import parse_mission

COUNTS = {"two": 2, "2": 2, "three": 3, "a pair of": 2, "a couple of": 2}


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(COUNTS)), st.sampled_from("LTHEUX"), st.sampled_from(["{s}", "{s}'s", "{s}"]),
       st.sampled_from(["make {c} {g}", "build {c} {g} please", "{c} {g} please", "could you do {c} {g}?"]))
def test_a_count_of_one_glyph_is_asked_back(count, glyph, plural, phrasing):
    said = plural.format(s=glyph + "s") if plural == "{s}" else plural.format(s=glyph)
    mission = phrasing.format(c=count, g=said)
    n = COUNTS[count]
    assert f"as the word {glyph * n}, or one {glyph}?" in question(mission), mission


def test_a_count_of_agents_is_no_count_of_glyphs():
    assert meaning("Build an L with two robots") == ["build the letter L", "with 2 arms"]


@pytest.mark.parametrize("mission, word", [("Spell HI YO", "HI YO"), ("spell CAT", "CAT"),
                                           ("spell my name: ANA", "ANA"), ("Spell HELLO WORLD", "HELLO WORLD")])
def test_words_in_capitals_after_spell(mission, word):
    assert meaning(mission) == [f"build the word {word}"]


def test_spell_stops_at_the_first_word_not_in_capitals():
    assert meaning("Spell HI please") == ["build the word HI"]


@pytest.mark.parametrize("mission, means", [
    ("arm: 0 blocks. letter 7", ["build the digit 7", "the robot places at most 0 blocks"]),
    ("7 at the top, robot alone", ["build the digit 7", "anchored top", "only the robot places blocks"]),
    ("H (person cap: 4)", ["build the letter H", "the human places at most 4 blocks"]),
])
def test_numbers_as_goals_and_as_limits(mission, means):
    assert meaning(mission) == means


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([("two", 2), ("three", 3), ("2", 2)]), st.sampled_from("LTHEI"),
       st.sampled_from(["next to each other", "side by side", "in a row"]),
       st.sampled_from(["Build {n} {g}s {j}.", "{n} {g}'s {j} please", "make {n} {g}'s {j}"]))
def test_several_of_one_glyph_side_by_side_is_the_word(count, glyph, joined, phrasing):
    """A count of one glyph said side by side is that letter again and again, as a word; said alone it is asked
    back ('make two Ls': the word LL, or one L?)."""
    said, n = count
    if glyph == "I" and "{g}s" in phrasing:
        phrasing = phrasing.replace("{g}s", "{g}'s")  # 'Is' is a word
    assert meaning(phrasing.format(n=said, g=glyph, j=joined)) == [f"build the word {glyph * n}"]


@pytest.mark.parametrize("mission", ["Two sevens please", "make two Ls", "three T's please"])
def test_several_of_one_glyph_alone_is_asked_back(mission):
    assert "side by side, as the word" in question(mission)


@pytest.mark.parametrize("mission, word", [("Spell the word IT.", "IT"), ("write the word NO", "NO"),
                                           ("Write the two words HI and LO.", "HI LO"),
                                           ("Spell the words OK, GO and UP", "OK GO UP")])
def test_the_words_named_in_capitals_are_spelt_whatever_they_mean(mission, word):
    assert meaning(mission) == [f"build the word {word}"]


@pytest.mark.parametrize("mission, word", [("build a T and then an L to its right", "TL"),
                                           ("Build an H, then an I next to it", "HI"),
                                           ("make an O and a K beside it", "OK"),
                                           ("Build an H, then an I to the left of it", "IH"),
                                           ("an E and an F on its left", "FE")])
def test_a_second_glyph_put_beside_the_first_makes_one_word(mission, word):
    assert meaning(mission) == [f"build the word {word}"]


@pytest.mark.parametrize("mission, means", [("Build an I (the letter, not the number one)", "build the letter I"),
                                            ("make a 0 (the digit, not the letter O)", "build the digit 0"),
                                            ("an O (the letter) please", "build the letter O"),
                                            ("Build an O (the digit)", "build the digit 0"),
                                            ("Build a 1 (the letter)", "build the letter I")])
def test_an_aside_that_says_the_glyphs_kind_confirms_it_or_makes_it_its_lookalike(mission, means):
    assert meaning(mission)[0] == means


@pytest.mark.parametrize("mission, text", [
    ("Build the letter L twice, side by side.", "LL"),
    ("Build an H three times in a row", "HHH"),
    ("Make the T 2 times next to each other", "TT"),
    ("Build an O twice, as one word", "OO"),
])
def test_a_glyph_said_again_and_again_side_by_side_is_the_word(mission, text):
    # issue 20 round 19: 'twice' after the glyph counts it, it is no scale
    spec = parse_mission(mission)
    assert spec.goal.text == text and spec.goal.scale is None and not spec.ignored, (mission, spec.understood())


@pytest.mark.parametrize("mission", ["Build the letter L twice", "Make an E two times", "Spell HI twice",
                                     "Build a 7 three times"])
def test_a_glyph_said_again_and_again_alone_is_asked(mission):
    # one of it, or that many side by side? never a scale planned past
    assert "do you mean" in question(mission)


@pytest.mark.parametrize("mission", ["Build an L twice as big", "Build a T at twice the size",
                                     "Make an H three times the size", "Build an L, twice the normal size"])
def test_twice_as_big_is_still_the_size(mission):
    assert parse_mission(mission).goal.scale in (2, 3)


@pytest.mark.parametrize("mission, text", [("Build the year 2024.", "2024"), ("Could you make the year 1999 in red", "1999"),
                                           ("Spell the year 2025 please", "2025")])
def test_a_year_is_its_digits(mission, text):
    # issue 20 round 19: "the year 2024" names the number to build
    assert parse_mission(mission).goal.text == text


def test_a_year_in_a_story_is_no_goal():
    assert meaning("Last year we built an L. Build a T") == ["build the letter T"]


@pytest.mark.parametrize("mission, goal", [
    # glyphs named as a list, one after another, or counted as letters: one word, in the order named
    ("Write X, Y and Z side by side", "XYZ"),
    ("Build an H followed by an I", "HI"),
    ("Build two letters: an O and a K", "OK"),
    ("make three digits: 4, 5 and 6", "456"),
    # a glyph in quotes, alone
    ("'H', robot only", "H"),
    ("\"7\", top right, asap", "7"),
])
def test_glyphs_said_as_one_word_or_quoted(mission, goal):
    assert parse_mission(mission).goal.text == goal


def test_two_glyphs_with_nothing_that_joins_them_are_still_asked():
    assert "one thing at a time" in question("Build an L and a T")
    assert "one thing at a time" in question("Write X, Y and Z")


@pytest.mark.parametrize("mission, named", [
    ("Build 3 letters H and I", "named 2: H and I"),
    ("write 2 letters: A, B and C", "named 3: A, B and C"),
    ("Spell three words: HI and LO", "named 2: HI and LO"),
    ("build the two digits 4, 2 and 1", "named 3: 4, 2 and 1"),
    ("build the 4 letters HELLO", "named 5"),
    ("make 2 words: HI", "named 1: HI"),
])
def test_a_count_of_glyphs_that_is_not_theirs_is_asked(mission, named):
    """A count before the glyphs' plural noun that does not count the glyphs named: which was meant is asked, the
    count never dropped in silence."""
    asked = question(mission)
    assert asked.startswith("You said ") and named in asked, asked


@pytest.mark.parametrize("mission, glyph", [("Build two letters: H and I", "HI"), ("build the 5 letters HELLO", "HELLO"),
                                            ("Build the two digits 4 and 2", "42"), ("the 2 letters H and I please", "HI")])
def test_a_count_of_glyphs_that_is_theirs_is_read(mission, glyph):
    spec = parse_mission(mission)
    assert spec.goal is not None and spec.goal.text == glyph and not spec.clarification, spec


@pytest.mark.parametrize("mission, means", [
    ("E letter, robot should not touching bottom row, thank you.", ["build the letter E", "the robot never places the bottom row"]),
    ("E letter", ["build the letter E"]),
    ("Make 7 digit please", ["build the digit 7"]),
    ("Build a T letter", ["build the letter T"]),
    ("H letter in the top left", ["build the letter H", "anchored top left"]),
])
def test_the_glyph_said_before_its_noun(mission, means):
    """'E letter': the glyph before its noun, as learners and terse messages order them."""
    assert meaning(mission) == means


@pytest.mark.parametrize(
    "mission, quoted",
    [
        ("Build an E, fifty blocks", "fifty blocks"),
        ("Build an E with 50 blocks", "with 50 blocks"),
        ("Build an E using 3 blocks", "using 3 blocks"),
        ("Build an H with the 12 blocks", "with the 12 blocks"),
        ("We only have 8 blocks, build an E", "8 blocks"),
    ],
)
def test_a_count_of_blocks_the_glyph_takes_at_no_size_is_asked_back(mission, quoted):
    """A count of blocks for the whole glyph that it takes in no font and scale is never planned past: asked back,
    quoting it and saying how many blocks the glyph does take."""
    asked = question(mission)
    assert f"'{quoted}'" in asked and "blocks in the 3x5 font" in asked, asked


@pytest.mark.parametrize(
    "mission, font",
    [
        ("Build an E with 11 blocks", "3x5"),
        ("Build an E out of 11 blocks", "3x5"),
        ("Build an E, 11 blocks in total", "3x5"),
        ("Build an E using exactly 18 blocks", "5x7"),
        ("Build an L with 11 blocks", "5x7"),
    ],
)
def test_a_count_of_blocks_the_glyph_takes_is_its_size(mission, font):
    spec = parse_mission(mission)
    assert f"in the {font} font" in spec.meaning(), spec.understood()
    assert any("blocks)" in note for note in spec.reading_notes()), spec.understood()


def test_a_count_of_blocks_against_the_size_said_is_asked_back():
    assert "which do you mean" in question("Build an E in the 5x7 font with 11 blocks")


@pytest.mark.parametrize("mission", ["Build an E, the robot places 3 blocks", "Build an E, at most 3 blocks by the robot"])
def test_a_count_of_blocks_beside_an_agent_is_the_agents(mission):
    assert "the robot places at most 3 blocks" in meaning(mission)


@pytest.mark.parametrize(
    "mission, word",
    [
        ("Build HI and HO", "HI HO"),
        ("Build HI and then HO", "HI HO"),
        ("Build HI, then HO", "HI HO"),
        ("Make OK and GO", "OK GO"),
        ("Build HI and HO in red", "HI HO"),
    ],
)
def test_words_in_capitals_listed_after_build_are_all_built(mission, word):
    """'Build HI and HO' builds both words, as 'Spell HI and HO' does, never refuses the second."""
    assert meaning(mission)[0] == f"build the word {word}"


def test_words_that_do_not_fit_the_grid_say_so():
    from planner_service.domain.world import default_world
    from planner_service.errors import InvalidMission
    from planner_service.grounding import ground

    with pytest.raises(InvalidMission, match="'HI HO' is too big for the 8x8 grid"):
        ground(parse_mission("Build HI and HO"), default_world())


@pytest.mark.parametrize(
    "mission, reading",
    [
        ("Build an E with 11 red blocks", "in the 3x5 font"),
        ("Build an E, 50 blue blocks", None),
        ("Build an E using all 12 blocks", None),
    ],
)
def test_a_count_of_coloured_blocks_is_a_count_too(mission, reading):
    """'11 red blocks': the colour is read, and so is the count, never dropped."""
    if reading is None:
        assert "blocks in the 3x5 font" in question(mission)
    else:
        assert reading in meaning(mission)


@pytest.mark.parametrize("mission", ["Build an I, maximum two blocks", "Build an I, no more than 3 blocks", "Build an I; 3 blocks max"])
def test_a_limit_of_blocks_with_no_agent_is_no_total(mission):
    """'maximum two blocks': a limit whose agent is missing, asked as one (the meaning gate), not a size."""
    asked = question(mission)
    assert "a limit" in asked and "blocks in the 3x5 font" not in asked, asked


@pytest.mark.parametrize("mission, means", [
    ("Spell HI, H in red, I in blue", ["build the word HI", "letter 1 in red", "letter 2 in blue"]),
    ("Spell HI, I in blue", ["build the word HI", "letter 2 in blue"]),
    ("Spell HI, the I by the human", ["build the word HI", "the human places letter 2"]),
])
def test_the_capital_i_of_a_word_is_its_letter(mission, means):
    """'I in blue' in 'Spell HI' was the writer: all of the word in blue."""
    assert meaning(mission) == means


@pytest.mark.parametrize(("mission", "glyph"), [
    # heldout22 multi_glyph-9: a mark named after the word is built with it (the fonts draw - + ! ? .)
    ("Spell HI! with the exclamation mark", "HI!"), ("Spell HI with an exclamation mark", "HI!"),
    ("Spell OK with a question mark at the end", "OK?"), ("Spell GO followed by a dot", "GO."),
    ("Spell HI and then a question mark", "HI?"), ("Spell HI with a plus sign", "HI+"),
    ("Spell HI with an exclamation mark in front", "!HI"), ("spell 'HI!'", "HI!"), ('Spell "OK?" please', "OK?"),
])
def test_a_mark_named_with_the_word_is_built_with_it(mission, glyph):
    spec = parse_mission(mission)
    assert spec.goal is not None and spec.goal.text == glyph, spec


@pytest.mark.parametrize(("mission", "name"), [("Spell HI, with a comma", "comma"), ("Spell HI with a heart", "heart"),
                                               ("Spell OK and a smiley", "smiley"), ("Spell HI with an asterisk", "asterisk")])
def test_a_mark_the_fonts_do_not_draw_is_asked_back_naming_it(mission, name):
    asked = question(mission)
    assert f"no {name}" in asked and "'Spell" in asked, asked


@pytest.mark.parametrize("mission", ["Spell HI!", "Build an L. Thanks!", "Spell HI. Thanks!", "Build a T with a dash of red"])
def test_a_mark_that_ends_the_sentence_is_not_built(mission):
    spec = parse_mission(mission)
    assert spec.goal is not None and not any(c in spec.goal.text for c in "!?."), spec
