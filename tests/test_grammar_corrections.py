"""Self-corrections in the words people use to take back what they just said: the last request wins, whatever
was corrected (the glyph, a number, a colour, a place, an agent, a part, a whole statement), and the answer says
it read the correction."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.interpret.grammar import parse_mission

MARKERS = ["no wait,", "wait no,", "sorry,", "I mean", "or rather", "scratch that,", "correction:", "no sorry,",
           "actually no,", "my mistake,", "hmm no,"]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(MARKERS), st.sampled_from([("T", "L"), ("E", "F"), ("H", "U"), ("X", "O")]),
       st.sampled_from(["build a {a}, {m} an {b}", "I want the letter {a}. {M} I want the letter {b}.",
                        "{a} please, {m} {b}"]))
def test_the_glyph_said_last_is_built(marker, glyphs, phrasing):
    a, b = glyphs
    mission = phrasing.format(a=a, b=b, m=marker, M=marker[0].upper() + marker[1:])
    spec = parse_mission(mission)
    assert spec.meaning() == [f"build the letter {b}"], mission
    assert any(v.endswith(b) for v in spec.read_as.values()), (mission, spec.read_as)  # said, not silent


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(MARKERS), st.sampled_from([(4, 3), (5, 2), (2, 1)]),
       st.sampled_from(["T. human max {a} - {m} {b}", "robot max {a} blocks, {m} make that {b}. letter T"]))
def test_the_number_said_last_is_the_limit(marker, numbers, phrasing):
    a, b = numbers
    spec = parse_mission(phrasing.format(a=a, b=b, m=marker))
    assert spec.meaning()[1].endswith(f"places at most {b} block{'s' if b != 1 else ''}"), spec.meaning()


@pytest.mark.parametrize("mission, means", [
    ("put the H in the top left, I mean top right", ["build the letter H", "anchored top right"]),
    ("Build an L in the top left, no wait, in the bottom right", ["build the letter L", "anchored bottom right"]),
    ("Build an L on the left, sorry, on the right", ["build the letter L", "anchored right"]),
    ("a 7 in red... scratch that, make it blue", ["build the digit 7", "all blocks in blue"]),
    ("L: foot first. no, stem first", ["build the letter L", "the stem first"]),
    ("Build the L with the robot only. Actually make it the person, not the robot.",
     ["build the letter L", "only the human places blocks"]),
    ("the person alone builds the T.. hmm no, let both of them work on it", ["build the letter T", "balance the work"]),
    ("Make an L in blue. Nah, forget the colour, any blocks are fine.", ["build the letter L"]),
    ("build the letter tee comma correction comma the letter eye", ["build the letter I"]),
])
def test_each_kind_of_thing_can_be_taken_back(mission, means):
    spec = parse_mission(mission)
    assert spec.meaning() == means, mission
    assert spec.read_as, mission


@pytest.mark.parametrize("mission, means", [
    ("the human alone builds the L. Wait, no, let the robot do it.", ["build the letter L", "only the robot places blocks"]),
    ("Build a T in red. Sorry, no, make it blue.", ["build the letter T", "all blocks in blue"]),
    ("Build an L in the top left, oops, no, in the bottom right", ["build the letter L", "anchored bottom right"]),
    ("only the person places blocks for the E.. hmm, wait, let both of them work on it",
     ["build the letter E", "balance the work"]),
])
def test_openers_said_one_after_another_are_one_correction(mission, means):
    # "wait, no," is one correction, as "wait no," is: the statement after it still replaces the one before
    spec = parse_mission(mission)
    assert spec.meaning() == means, mission
    assert spec.read_as and not spec.ignored, mission


@pytest.mark.parametrize("mission", ["No, build an L", "Sorry, build an L please", "Actually, build an L"])
def test_with_nothing_said_before_nothing_is_taken_back(mission):
    spec = parse_mission(mission)
    assert spec.meaning() == ["build the letter L"] and not spec.read_as, mission


AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the cobot"]}


CORRECTIONS = ["{a} does the stem... I mean the foot", "{a} places the stem, sorry, I mean the foot",
               "{a} does the stem, I mean the foot", "{a} handles the stem, or rather the foot"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(CORRECTIONS), st.sampled_from(sorted(AGENTS)), st.data())
def test_i_mean_replaces_the_part_just_said(form, kind, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"Build an L: {form.format(a=agent)}"
    assert meaning(mission) == ["build the letter L", f"the {kind} places the bottom bar"], mission


@pytest.mark.parametrize("mission,means", [
    ("Build an L; the robot places the corners, or rather the person", ["the human places the corners"]),
    ("Build an L in red, I mean blue", ["all blocks in blue"]),
    ("F: the person puts down the foot of the stem... I mean the bottom of the letter, and the arm does the top arm",
     ["the human places the bottom row", "the robot places the top bar"]),
    ("Build an E. I mean it, the robot does the stem.", ["the robot places the stem"])])
def test_i_mean_replaces_the_agent_or_colour_and_i_mean_it_replaces_nothing(mission, means):
    assert meaning(mission)[1:] == means


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([("C", "O"), ("T", "L"), ("E", "F")]),
       st.sampled_from(["Build a {a}. Wait, not a {a}, an {b}.", "Build a {a}. No, not a {a} but an {b}.",
                        "{a} please. Hmm, not the {a}, the {b}."]))
def test_not_what_was_said_but_another_replaces_it(glyphs, phrasing):
    """'not X, Y' after X was said: X is taken back and Y built (said in read-as)."""
    a, b = glyphs
    spec = parse_mission(phrasing.format(a=a, b=b))
    assert spec.meaning() == [f"build the letter {b}"] and spec.read_as


@pytest.mark.parametrize("mission, means", [
    ("Make the L red. No, not red but blue.", ["build the letter L", "all blocks in blue"]),
    ("Use only the arm for the X. Hmm, on second thought, let the human do it by herself.",
     ["build the letter X", "only the human places blocks"]),
    ("The person places the corners of the L. I take that back, the robot places the corners.",
     ["build the letter L", "the robot places the corners"]),
    ("Build an H with the robot only. I changed my mind, the human does it all.",
     ["build the letter H", "only the human places blocks"]),
])
def test_a_whole_statement_taken_back_in_other_words(mission, means):
    """'on second thought', 'I take that back', 'I changed my mind': the statement before is taken back, but for
    what it builds, and the statement after is read (its subject may come before its verb)."""
    assert meaning(mission) == means


def test_a_not_no_rule_read_before_what_a_rule_read_is_asked_back():
    from readings import question
    asked = question("Build an L, not in red")  # (a colour left out: which colour, then? test_grammar_colours.py)
    assert "'not in red'" in asked and "Which colour" in asked, asked


@pytest.mark.parametrize("mission, means", [
    ("Build an L, the robot places at most 4 blocks. Correction: at most 3.",
     ["build the letter L", "the robot places at most 3 blocks"]),
    ("Make an E with the robot, um, I mean without the robot", ["build the letter E", "only the human places blocks"]),
    ("Spell NO. Hmm, no, just an N.", ["build the letter N"]),
    ("Build a T with the person only. Let me correct that: only the robot.",
     ["build the letter T", "only the robot places blocks"]),
    ("Build an H and begin with the legs. To rephrase: begin with the bar.", ["build the letter H", "the middle bar first"]),
])
def test_corrections_in_more_words_the_last_request_wins(mission, means):
    """A limit said again with its new number, who takes part said whole ('with' / 'without'), a word spelt taken
    back for a letter, a statement taken back by one that opens with 'only' or an order word."""
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Make a P... actually, not sure yet", "Build an F, I'm unsure",
                                     "Spell OK, or, hmm, not sure which", "Build a Z. Undecided."])
def test_a_request_the_writer_has_not_settled_is_asked_back(mission):
    # issue 20 round 16: 'I'm not sure yet' is never planned on a guess
    assert "decided" in question(mission)


def test_not_sure_about_something_else_is_no_question():
    assert meaning("I'm not sure this will work, but build an L") == ["build the letter L"]


@pytest.mark.parametrize("mission, meant", [
    ("Spell GO, I mean OK", ["build the word OK"]),
    ("Build the letter K. On second thought, make it a 9.", ["build the digit 9"]),
    ("Make a 2. Actually, make it an 8", ["build the digit 8"]),
    ("Build a 6. Sorry, a 3", ["build the digit 3"]),
    ("Build an X on the right, er, make that the top", ["build the letter X", "anchored top"]),
    ("Build an F; the robot places at most 3 blocks, sorry, I meant the human places at most 3",
     ["build the letter F", "the human places at most 3 blocks"])])
def test_a_correction_that_says_the_whole_thing_again_replaces_it(mission, meant):
    # issue 20 round 16: a word spelt, a digit built, a bare place or a statement said again after 'I mean'
    assert meaning(mission) == meant


@pytest.mark.parametrize("mission, glyph", [("Oops - not the Q, I want the O", "build the letter O"),
                                            ("not an M but an N", "build the letter N")])
def test_a_glyph_said_not_to_be_built_before_the_one_meant(mission, glyph):
    assert meaning(mission) == [glyph]


@pytest.mark.parametrize("mission, meant", [
    ("Build the number 7, I mean the letter T", ["build the letter T"]),
    ("make the letter O. sorry, the digit 0", ["build the digit 0"]),
    ("Build the digit 5, no wait, the letter S", ["build the letter S"])])
def test_a_glyph_of_another_kind_replaces_the_one_said(mission, meant):
    # issue 20 round 17: a digit taken back for a letter (and the other way round), each said with its kind
    assert meaning(mission) == meant


@pytest.mark.parametrize("mission, meant", [
    ("Build a 3 with the robot only. no: the human only", ["build the digit 3", "only the human places blocks"]),
    ("Make a V with the person only. Hmm, sorry: the robot only", ["build the letter V", "only the robot places blocks"])])
def test_a_correction_opened_with_a_colon(mission, meant):
    # issue 20 round 17: 'no:' takes back like 'no,'
    assert meaning(mission) == meant


@pytest.mark.parametrize("mission, meant", [
    ("Build an E, the middle bar after the stem. hmm, no, reverse that: the stem after the middle bar",
     ["build the letter E", "the middle bar before the stem"]),
    ("The stem first, then the bar; sorry, vice versa: the bar first. Build a T.", ["build the letter T", "the top bar first"]),
    ("Build an L with the foot first, then the stem. Sorry, the other way round.",
     ["build the letter L", "the stem before the bottom bar"]),
    ("L: the stem before the foot... no wait, the other way around", ["build the letter L", "the bottom bar before the stem"])])
def test_an_order_said_the_other_way_round(mission, meant):
    # issue 20 round 17: 'the other way round' takes back the order before it; alone, its two parts swap
    assert meaning(mission) == meant


@pytest.mark.parametrize("mission, place", [
    ("Build an O in the centre — correction, in the top right corner.", "anchored top right"),
    ("Make a T at the top left - sorry, at the bottom right corner", "anchored bottom right"),
    ("Put an H in the middle, I mean in the bottom left corner", "anchored bottom left"),
    ("Build an E in the top left corner, or rather in the top right corner", "anchored top right"),
])
def test_a_place_said_again_whole_with_its_noun_replaces_the_place(mission, place):
    # issue 20 round 19: "— correction, in the top right corner" is the place, its preposition and noun with it
    spec = parse_mission(mission)
    assert spec.meaning()[1:] == [place] and not spec.ignored, (mission, spec.understood())
    assert spec.read_as, mission


@pytest.mark.parametrize("mission, means", [
    ("Build the letter H at the bottom of the grid. Forget the bottom, put it at the top.",
     ["build the letter H", "anchored top"]),
    ("Make an X in the top left. Never mind the top left, put it in the bottom right.",
     ["build the letter X", "anchored bottom right"]),
    ("An E on the left. Ignore the position, in the middle.", ["build the letter E", "centred"]),
    ("Build a T in red. Forget the red, make it green.", ["build the letter T", "all blocks in green"]),
    ("Build an L in the top right. Forget about the top right.", ["build the letter L"]),
])
def test_forgetting_the_place_or_colour_said_takes_it_back(mission, means):
    # issue 20 round 19: 'forget the bottom', 'never mind the top left', 'ignore the position', with or without what
    # replaces it: the last request wins, and the reading says what was taken back
    spec = parse_mission(mission)
    assert spec.meaning() == means and not spec.ignored, (mission, spec.understood())
    assert spec.read_as, mission


@pytest.mark.parametrize("mission", ["Build an H at the top. Forget the bottom.", "Build an H at the top. Forget the bottom row.",
                                     "Make a T in blue. Never mind the red.", "Make a T. Forget the red."])
def test_forgetting_what_was_never_said_takes_nothing_back_and_is_asked(mission):
    assert "I'm not sure what" in question(mission)


@pytest.mark.parametrize("mission, means", [
    # what was just said called a slip, in the words people use for one
    ("Build a T. Whoops, it should have been an H.", ["build the letter H"]),
    ("Build an L; the human does the foot. Hang on, I got it wrong: the robot does the foot.",
     ["build the letter L", "the robot places the bottom bar"]),
    ("Make the letter E with the person. Hold on, the robot should do it instead.",
     ["build the letter E", "only the robot places blocks"]),
    # a statement taken back keeps what it builds, with its verb
    ("The robot alone makes this H. Scratch that: only the person.", ["build the letter H", "only the human places blocks"]),
    ("Have the arm build an X. Actually no, let the human do it.", ["build the letter X", "only the human places blocks"]),
    # the correction said after what replaces, at the end of its statement
    ("Make an H in green, um, yellow I meant", ["build the letter H", "all blocks in yellow"]),
    ("Build an L in the top left... the bottom right, I mean.", ["build the letter L", "anchored bottom right"]),
    ("Build an L, the human places at most 3, uh, 2 blocks I mean", ["build the letter L", "the human places at most 2 blocks"]),
])
def test_a_slip_and_a_correction_said_after_what_replaces(mission, means):
    assert meaning(mission) == means
    assert parse_mission(mission).read_as, mission  # the correction is said


def test_i_mean_it_takes_nothing_back():
    assert meaning("Build an L in red I mean it") == ["build the letter L", "all blocks in red"]


@pytest.mark.parametrize("mission, glyph", [
    # issue 20 round 21: dictation writes the hesitation, not the comma, before a take-back opener
    ("make a bee uh no a dee", "D"),
    ("build a T er sorry an L", "L"),
    ("build the letter el um sorry the letter eff", "F"),
])
def test_a_dictated_correction_without_marks_takes_the_glyph_back(mission, glyph):
    spec = parse_mission(mission)
    assert spec.goal is not None and spec.goal.text == glyph, spec
    assert spec.read_as, mission


@pytest.mark.parametrize("mission, glyph", [("Build an E - no - an F", "F"), ("Build a T. Sorry – an L.", "L"),
                                            ("Make an H. Hmm, no — make an A instead.", "A")])
def test_a_dash_after_a_take_back_opener_is_the_same_pause_as_a_comma(mission, glyph):
    spec = parse_mission(mission)
    assert spec.goal is not None and spec.goal.text == glyph, spec


@pytest.mark.parametrize("mission", ["Build an L. Hmm, not the L. Let me think.", "Make a 7 - no, not the 7",
                                     "Build an E; actually no, something different",
                                     "Spell HI. Wait, not HI, something else."])
def test_a_glyph_taken_back_with_nothing_in_its_place_is_asked(mission):
    assert "I'm not sure what" in question(mission)


@pytest.mark.parametrize("mission, means", [
    ("Build an H. The human does the corners.\nEdit: the robot does the corners, not the human.",
     ["build the letter H", "the robot places the corners"]),
    ("Build an H, the human does the corners. EDIT: the robot does the corners", ["build the letter H", "the robot places the corners"]),
    ("Could you build a U? Oh, forget the U, let's have an O.", ["build the letter O"]),
    ("Build a U. Forget the U, build an O instead.", ["build the letter O"]),
    ("Build a T, forget the T, an L", ["build the letter L"]),
    ("Build a U. Oh, forget that, build an O.", ["build the letter O"]),
    ("Build an F in the top left. Ignore what I said about the top left, centre it.", ["build the letter F", "centred"]),
    ("Build an F in red. Forget what I said about the colour.", ["build the letter F"]),
])
def test_an_edit_mark_and_forgetting_by_name_take_back_what_was_said(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Build a U in red. Forget the U.", "Build a U. Never mind the U.", "Build an L, skip the L"])
def test_the_glyph_forgotten_with_nothing_in_its_place_is_asked(mission):
    question(mission)


@pytest.mark.parametrize("mission, means", [
    ("Build the 7 — scrap that, build the 1", "build the digit 1"),
    ("Build the 7. Scrap that, build the 1", "build the digit 1"),
    ("Build an L. Cancel that, a T please", "build the letter T"),
    ("Build an H, nix that, an A", "build the letter A"),
])
def test_a_verb_of_throwing_away_takes_back_what_was_said(mission, means):
    """'scrap that', 'cancel that', 'nix that' (lexicon DISCARD_VERBS): the last request wins."""
    assert meaning(mission)[0] == means


@pytest.mark.parametrize("mission, means", [
    ("Put an O in the top left... sorry, bottom right I mean", "anchored bottom right"),
    ("Build a red T, sorry, blue I mean", "all blocks in blue"),
    ("Put an L in the top left, no sorry, the top right I meant.", "anchored top right"),
])
def test_a_correction_said_on_both_sides_of_what_replaces(mission, means):
    """'sorry, bottom right I mean': one correction, the marker before and after what replaces it."""
    assert means in meaning(mission)


@pytest.mark.parametrize("mission, means", [
    ("Build a T, er, an L, not a T", ["build the letter L"]),
    ("Build the number 7, um, the letter T, not the 7", ["build the letter T"]),
    ("Build an H in red, er, blue, not red", ["build the letter H", "all blocks in blue"]),
    ("Build an H in the top left, er, the top right, not the top left", ["build the letter H", "anchored top right"]),
    ("Build a C in the centre, uh, on the left, not the centre", ["build the letter C", "anchored left"]),
])
def test_what_replaces_said_first_then_not_what_it_takes_back(mission, means):
    """'X, er, Y, not X': the replacement, then 'not' and the thing taken back at the end of the statement: the
    last request wins, and the answer says it read the correction."""
    spec = parse_mission(mission)
    assert spec.meaning() == means, spec.clarification
    assert spec.read_as, mission  # said, not silent


@pytest.mark.parametrize("mission, means", [
    ("Build an H on the right. On second thought, put it on the left.", "anchored left"),
    ("Build an H on the right. I changed my mind, move it to the left.", "anchored left"),
    ("Build a T at the top. Actually no, put it at the bottom.", "anchored bottom"),
    ("Put an O in the centre. Hmm, on second thoughts, place it in the top right corner.", "anchored top right"),
])
def test_a_verb_of_placing_said_of_the_glyph_after_a_correction(mission, means):
    """'on second thought, put it on the left': 'put it' says no more than 'make it'; the place after it wins."""
    spec = parse_mission(mission)
    assert means in spec.meaning(), spec.clarification
    assert spec.read_as, mission


@pytest.mark.parametrize("mission", [
    "Build an L... or maybe not, let me think about it.",
    "Build an L, or maybe not",
    "Build an H... perhaps not.",
    "Build an L. Let me think about it.",
    "Build an H, I'll get back to you on the colour",
])
def test_a_request_put_off_or_taken_back_as_soon_as_said_is_asked(mission):
    """'or maybe not', 'let me think about it': the request is not settled; asked back, never planned on a guess."""
    assert "wait until you have decided" in question(mission)


@pytest.mark.parametrize("mission, glyph", [("Build an L, wait, make it a T, no, an L", "L"),
                                            ("Build an L, wait, make it a T, no, an O", "O"),
                                            ("Build an L, no, a T, not the L", "T"),
                                            ("Build an L, no, a T, not L", "T")])
def test_a_correction_of_a_correction_wins(mission, glyph):
    """', no, an L' after a correction was taken for the ', not the L' that takes back what was said (and dropped
    unread: the T was built); a ', not X' at the mission's end made the interpreter fail."""
    assert meaning(mission)[0].endswith(f" {glyph}")


@pytest.mark.parametrize("mission", ["Build an H, corners: human. Scratch that: corners: robot",
                                     "Build an H, corners: human. Sorry: corners: robot"])
def test_a_label_taken_back_and_said_again_is_replaced_whole(mission):
    """The part said again ('corners') was taken for what changed, and the new agent was left alone, asked back."""
    assert meaning(mission) == ["build the letter H", "the robot places the corners"]


@pytest.mark.parametrize("mission, means", [
    ("Build a K. Disregard the previous message — build an X instead.", ["build the letter X"]),
    ("Build a K. Ignore my last message, build an X", ["build the letter X"]),
    ("Build a 3, actually scrap the 3 and do a 5.", ["build the digit 5"]),
    ("Build a 3. Cancel the 3, build a 5", ["build the digit 5"]),
    ("Build a 3, please forget the 3, do a 5", ["build the digit 5"]),
    ("Build an O on the left side. On reflection, the right side works better.", ["build the letter O", "anchored right"]),
    ("Build an O on the left. Actually the top would be better.", ["build the letter O", "anchored top"]),
])
def test_what_was_said_thrown_away_in_other_words(mission, means):
    """'disregard the previous message', 'scrap the 3' (a digit built, thrown away by name), 'on reflection, ...
    works better': the last request wins (they were asked back, or refused as not understood)."""
    assert meaning(mission) == means


def test_a_count_forgotten_with_no_rule_to_take_back_is_asked():
    """'Forget the 3, make it 2' was ignored, and the limit of 3 planned."""
    assert "'Forget the 3'" in question("Build a 7 with 3 blocks for the human. Forget the 3, make it 2")
