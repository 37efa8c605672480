"""Spoken forms, as dictation software writes them and as people say them: punctuation said as words
("comma", "full stop", "new line", "question mark"), letters said by their English names ("the letter el",
"spell aitch eye"), comparison signs for limits ("robot <= 4 blocks") and a slash between fragments."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.interpret.grammar import parse_mission
from planner_service.interpret.grammar.lexicon import LETTER_NAMES, PLAIN_LETTER_NAMES

# a letter name that is also an everyday word is read as a letter only where a letter is expected
NAMES = sorted(LETTER_NAMES.items())
PLAIN = sorted((n, g) for n, g in LETTER_NAMES.items() if n in PLAIN_LETTER_NAMES)


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(NAMES), st.sampled_from(["build the letter {n}", "the letter {n} please", "letter {n}",
                                                "could you make the letter {n}?", "I'd like the capital letter {n}"]))
def test_a_letter_said_by_its_name_after_letter(name, phrasing):
    spoken, glyph = name
    spec = parse_mission(phrasing.format(n=spoken))
    assert spec.meaning() == [f"build the letter {glyph}"], phrasing
    assert spec.read_as == {spoken: glyph}


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(PLAIN), st.sampled_from(["build an {n}", "make a {n} please", "{n}, robot only"]))
def test_a_name_nobody_uses_otherwise_is_a_letter_anywhere(name, phrasing):
    spoken, glyph = name
    assert meaning(phrasing.format(n=spoken))[0] == f"build the letter {glyph}"


@pytest.mark.parametrize("mission, word", [("spell aitch eye", "HI"), ("spell see ay tee", "CAT"),
                                           ("spell oh kay", "OK"), ("the letters aitch and eye", "HI")])
def test_names_in_a_row_spell_a_word(mission, word):
    assert meaning(mission) == [f"build the word {word}"]


def test_everyday_words_stay_words_where_no_letter_is_expected():
    spec = parse_mission("could you build a T for me? see you")
    assert spec.meaning() == ["build the letter T"]
    assert meaning("Build an L, I want to see it") == ["build the letter L"]


@pytest.mark.parametrize("said, mission", [
    ("comma", "build the letter el comma stem first then the foot"),
    ("full stop", "please build the letter el full stop the person places the bottom row first full stop"),
    ("new line", "hey there new line build the letter el with the robot only"),
])
def test_dictated_punctuation_cuts_statements(said, mission):
    assert meaning(mission)[0] == "build the letter L", said


def test_dictated_punctuation_ends_a_statement_as_the_mark_does():
    assert meaning("the human places at most two blocks full stop build the letter tee") == \
        meaning("the human places at most two blocks. build the letter T")
    assert meaning("eff comma the human does the top bar full stop") == ["build the letter F",
                                                                          "the human places the top bar"]


@pytest.mark.parametrize("sign, means", [("<=", "at most 4"), ("≤", "at most 4"), ("<", "at most 3")])
def test_a_comparison_sign_is_a_limit(sign, means):
    assert meaning(f"robot {sign} 4 blocks. T") == ["build the letter T", f"the robot places {means} blocks"]


def test_a_spaced_slash_separates_fragments():
    assert meaning("person up to 5 blocks / robot up to 6 / build the O") == [
        "build the letter O", "the human places at most 5 blocks", "the robot places at most 6 blocks"]


@pytest.mark.parametrize("mission, means", [
    ("build the letter el period", ["build the letter L"]),
    ("Build an H period The robot does the legs period", ["build the letter H", "the robot places the vertical strokes"]),
    ("build a cee on the right hand side", ["build the letter C", "anchored right"]),
    ("an L on the left-hand side please", ["build the letter L", "anchored left"]),
])
def test_dictated_period_and_the_hand_side(mission, means):
    """'period' is dictation's full stop (only at the end of what is said: 'a period of 2 minutes' is a time), and
    'the right hand side' is a side, not a person's hand."""
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, glyph", [("make me a kay", "K"), ("draw a bee, please", "B"),
                                            ("build a cue comma quickly", "Q"), ("build an oh", "O")])
def test_a_letter_name_after_a_building_verb_and_its_article_is_the_letter(mission, glyph):
    """What is built is a glyph, so a name that is also an everyday word ('bee', 'cue', 'oh') is a letter there."""
    assert meaning(mission)[0] == f"build the letter {glyph}"


def test_two_letter_names_joined_by_or_are_two_readings_asked_back():
    # issue 20 round 16: "the letter jay or kay": two letters offered, one built at a time
    asked = question("build the letter jay or kay")
    assert "K" in asked


@pytest.mark.parametrize("mission, meant", [
    ("Build a T in the _bottom left_ corner", ["build the letter T", "anchored bottom left"]),
    ("**Make an E** with the `robot only`", ["build the letter E", "only the robot places blocks"]),
    ("Build an X *in blue*", ["build the letter X", "all blocks in blue"]),
    ("* letter: K\n* human only", ["build the letter K", "only the human places blocks"])])
def test_markdown_emphasis_is_read_as_the_words_it_marks(mission, meant):
    # issue 20 round 16: a chat's *emphasis* inside a place or a rule is no question
    assert meaning(mission) == meant


@pytest.mark.parametrize("mission, meant", [
    ("**Goal:** H\n**Human max:** 3", ["build the letter H", "the human places at most 3 blocks"]),
    ("**Target:** the letter T\n**Robot max:** 4", ["build the letter T", "the robot places at most 4 blocks"]),
    ("- Glyph: 7\n- where: top left", ["build the digit 7", "anchored top left"]),
    ("## Task: E\n_robot only_", ["build the letter E", "only the robot places blocks"]),
    ("Letter: K. Robot only.", ["build the letter K", "only the robot places blocks"]),
])
def test_a_form_in_markdown_labels_its_lines(mission, meant):
    # issue 20 round 19: '**Goal:** H' on a line of its own: the label says the goal, the markdown says nothing
    spec = parse_mission(mission)
    assert spec.meaning() == meant and not spec.ignored, (mission, spec.understood())


def test_a_label_for_the_goal_with_nothing_named_asks_what_to_build():
    assert question("Goal: something nice").startswith("What should I build")


@pytest.mark.parametrize("said, glyph", [("eks", "X"), ("ecks", "X"), ("aych", "H"), ("emm", "M"), ("enn", "N"),
                                         ("arr", "R"), ("dubya", "W"), ("kyoo", "Q"), ("zedd", "Z")])
def test_a_letter_name_spelt_as_it_sounds(said, glyph):
    # issue 20 round 19: dictation and spelling by ear write 'eks' for X, 'aych' for H
    for mission in (f"build the letter {said} new line the human places at most three blocks", f"make an {said} please"):
        spec = parse_mission(mission)
        assert spec.meaning()[0] == f"build the letter {glyph}", (mission, spec.understood())
        assert spec.read_as.get(said) == glyph, spec.read_as


@pytest.mark.parametrize("mission, goal", [
    ("the letter double u please", "W"),
    ("spell oh double you", "OW"),
    ("build the letter double you comma quickly period", "W"),
])
def test_double_you_said_in_two_words_is_w(mission, goal):
    spec = parse_mission(mission)
    assert spec.goal.text == goal and spec.read_as, mission


def test_double_before_a_size_is_still_the_size():
    assert parse_mission("build an L double size").goal.scale == 2


@pytest.mark.parametrize("mission, glyphs", [
    # issue 20 round 21: after a letter's noun in the plural, a run of names is one word
    ("spell the letters aitch eye", "HI"), ("build the letters oh kay", "OK"), ("the letters bee ee please", "BE"),
])
def test_letter_names_after_the_plural_noun_are_spelt_together(mission, glyphs):
    spec = parse_mission(mission)
    assert spec.goal is not None and spec.goal.text == glyphs, spec


def test_a_letter_said_by_name_and_taken_back_is_replaced_by_the_next_name():
    spec = parse_mission("build an ex um sorry an oh")
    assert spec.goal is not None and spec.goal.text == "O", spec


@pytest.mark.parametrize("code, letter", [("echo", "E"), ("oscar", "O"), ("uniform", "U"), ("x-ray", "X"),
                                          ("lima", "L"), ("tango", "T"), ("hotel", "H"), ("kilo", "K")])
@pytest.mark.parametrize("form", ["build the letter {c}", "the letter {c} in the top right corner please",
                                  "tessera new mission build the letter {c} robot does the corners"])
def test_the_spelling_alphabet_names_a_letter_after_its_noun(code, letter, form):
    assert meaning(form.format(c=code))[0] == f"build the letter {letter}"


@pytest.mark.parametrize("mission, word", [("okay tessera spell hotel india", "HI"), ("spell tango oscar", "TO"),
                                           ("spell the letters hotel india", "HI")])
def test_a_run_of_the_spelling_alphabet_after_spell_is_a_word_of_its_letters(mission, word):
    assert meaning(mission)[0] == f"build the word {word}"


@pytest.mark.parametrize("mission, means", [("spell hotel", "build the word HOTEL"), ("Spell HOTEL", "build the word HOTEL"),
                                            ("Build an L, Victor places the corners", None)])
def test_a_spelling_alphabet_word_alone_or_as_a_name_is_no_letter(mission, means):
    spec = parse_mission(mission)
    if means is None:
        assert spec.goal is not None and "V" not in spec.meaning()[0] or spec.clarification
    else:
        assert spec.meaning()[0] == means


@pytest.mark.parametrize("mission, word", [("spell eich eye", "HI"), ("spell eitch eyy", "HI"),
                                           ("spell jay oh bee", "JOB")])
def test_a_name_spelt_by_ear_in_a_run_of_names_is_its_letter(mission, word):
    """In a run of letter names after 'spell', a word one edit from exactly one name ('eich' for 'eitch') is that
    letter, as dictation spells it by ear; a word alone after 'spell' stays the word."""
    assert meaning(mission)[0] == f"build the word {word}"


@pytest.mark.parametrize("mission", ["spell kat", "spell bobb"])
def test_one_word_after_spell_stays_the_word(mission):
    assert meaning(mission)[0].startswith("build the word ")


def test_a_letter_name_left_after_the_word_is_asked():
    assert "to build I" in question("spell zorp eye")
