"""The offline grammar: what each class of request means, in phrasings of our own (parametrised and
composed by hypothesis), typos, number words, questions back, refusals, number ranges, follow-up
fragments, and answers for any text (a documented kind, within a generous time bound)."""

from __future__ import annotations

import random
import string
from datetime import timedelta

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.domain.spec import AssignRule, MissionSpec, OrderRule, SequenceRule
from planner_service.errors import ClarificationNeeded, InvalidMission, MissionError, NotUnderstood
from planner_service.interpret.grammar import parse_fragment, parse_mission, read

# --- every class, in phrasings of our own ---------------------------------------------------------

L, T, E, H = ("build the letter L",), ("build the letter T",), ("build the letter E",), ("build the letter H",)

CASES = {
    "goal": [
        ("Build the letter L within the grid", L),
        ("build the letter l", L),
        ("Make an L", L),
        ("Could you assemble an H for me?", H),
        ("I'd like a capital E", E),
        ("I want an L-shaped figure", L),
        ("Let's make a 3", ("build the digit 3",)),
        ("Build the letters H and I", ("build the word HI",)),
        ("write the word 'ok'", ("build the word OK",)),
        ("Build OK", ("build the word OK",)),
        ("spell hello", ("build the word HELLO",)),
        ("An H, please.", H),
        ("I'd love to see a big K on the table", ("build the letter K",)),
        ("Put together the letter P for me", ("build the letter P",)),
        ("BUILD THE LETTER T", T),
        ("A 3 in the bottom right corner in blue", ("build the digit 3", "anchored bottom right", "all blocks in blue")),
        ("7 please", ("build the digit 7",)),
        ("Make it an E", E),
        ("Could you form the number 5?", ("build the digit 5",)),
    ],
    "filler": [
        ("Hey! Please build a T out of blocks on the table, thanks!", T),
        ("pls build an L", L),
        ("Hi there, could you maybe make me a nice L? Cheers", L),
        ("Okay, so, I'd really like the letter E, thank you very much", E),
        ("Would you mind building an H for us today?", H),
        ("Build an L for my daughter's birthday please", L),
        ("Build an H and be fast about it", (*H, "as fast as possible")),
    ],
    "typos": [
        ("buidl the lettr L", L),
        ("Build the leter T", T),
        ("bulid an H with the robto only", (*H, "only the robot places blocks")),
        ("Build an E, the humna places at most 2 blocks", (*E, "the human places at most 2 blocks")),
        ("Make the nubmer 7", ("build the digit 7",)),
        ("Make an E using only teh robot", (*E, "only the robot places blocks")),
        ("Build a T, the top bar befor the stem", (*T, "the top bar before the stem")),
    ],
    "numbers": [
        ("Build the number nine", ("build the digit 9",)),
        ("Make a zero", ("build the digit 0",)),
        ("Build a seven", ("build the digit 7",)),
        ("build number 4", ("build the digit 4",)),
        ("Build the number 12", ("build the number 12",)),
        ("Build an E; the human places at most two blocks", (*E, "the human places at most 2 blocks")),
        ("Build an E and let the robot do the three bars", (*E, "the robot places the horizontal strokes")),
        ("Build an L with three robots", (*L, "with 3 arms")),
        ("Build an L within twenty five seconds", (*L, "everything done within 25 s")),
    ],
    "parts": [
        ("Build a T; the robot places the crossbar", (*T, "the robot places the top bar")),
        ("Build an H and the human does the crossbar", (*H, "the human places the middle bar")),
        ("Build an A; the human places the crossbar", ("build the letter A", "the human places the middle bar")),
        ("Build an L; the robot does the foot", (*L, "the robot places the bottom bar")),
        ("Build a T; the robot does the bar", (*T, "the robot places the top bar")),
        ("Build an E; the human does the arms", (*E, "the human places the horizontal strokes")),
        ("Build an L; the human places the top of the L", (*L, "the human places the top row")),
        ("Build an L; the robot places the vertical part and the human the horizontal part",
         (*L, "the robot places the vertical strokes", "the human places the horizontal strokes")),
        ("Build an L; the robot does the stem and the human the rest",
         (*L, "the robot places the stem", "the human places everything but the stem")),
        ("Build an L; the human places the stem and the foot", (*L, "the human places the stem and the bottom bar")),
        ("Spell OK; the robot does the O and the person the K",
         ("build the word OK", "the robot places letter 1", "the human places letter 2")),
        ("Spell HI; the robot does the second letter", ("build the word HI", "the robot places letter 2")),
        ("Build a T; the human places the bottom half", (*T, "the human places the bottom half")),
        ("Build an H: first the left leg, then the crossbar, then the right leg",
         (*H, "in order: the left column, then the middle bar, then the right column")),
        ("Build an L; r1 places row 3", (*L, "r1 places row 3")),
        ("Build an L; the human places cells (1, 2) and (1, 3)", (*L, "the human places cells [1, 2], [1, 3]")),
        ("Build an L; the human places the bottom left corner", (*L, "the human places the bottom left corner")),
        ("Build an H; the robot places the top corners",
         (*H, "the robot places the top left corner and the top right corner")),
    ],
    "order": [
        ("Build a T. Place the top bar before the stem.", (*T, "the top bar before the stem")),
        ("Build a T, the top bar has to be done before the stem", (*T, "the top bar before the stem")),
        ("Build a T; the stem comes after the top bar", (*T, "the top bar before the stem")),
        ("Build a T: the stem must wait until the top bar is done", (*T, "the top bar before the stem")),
        ("Build a T, first the top bar, then the stem", (*T, "the top bar before the stem")),
        ("Build a T. The top bar first, then the stem.", (*T, "the top bar before the stem")),
        ("After the top bar, place the stem; build a T", (*T, "the top bar before the stem")),
        ("Build a T; once the top bar is done, place the stem", (*T, "the top bar before the stem")),
        ("Build an L, starting with the vertical stroke", (*L, "the vertical strokes first")),
        ("Build an L; begin with the stem", (*L, "the stem first")),
        ("Make a T and do the top bar first", (*T, "the top bar first")),
        ("Build an L, the corners go last", (*L, "the corners last")),
        ("Build an E, leave the middle bar for last", (*E, "the middle bar last")),
        ("Build an L and finish with the bottom row", (*L, "the bottom row last")),
        ("Build an E: first the stem, then the bars from top to bottom",
         (*E, "in order: the stem, then the horizontal strokes top to bottom")),
        ("Build an E: first the stem, then the top bar, then the middle bar, then the bottom bar",
         (*E, "in order: the stem, then the top bar, then the middle bar, then the bottom bar")),
        ("Build an E; the stem before the top bar; the top bar before the middle bar; the middle bar before the bottom bar",
         (*E, "in order: the stem, then the top bar, then the middle bar, then the bottom bar")),
        ("Build an H from the bottom up", (*H, "in order: everything bottom to top")),
        ("Build an L row by row from the top", (*L, "in order: everything top to bottom")),
        ("Build an L; the stem and the foot before the corners", (*L, "the stem and the bottom bar before the corners")),
        ("Build an E: the top, middle and bottom bars in that order",
         (*E, "in order: the top bar, then the middle bar, then the bottom bar")),
        ("Build an L and place the foot only once the stem is complete", (*L, "the stem before the bottom bar")),
        ("Build a T: top bar, then stem", (*T, "the top bar before the stem")),
        ("Build an L with the stem first and the foot second", (*L, "the stem before the bottom bar")),
        ("Build a T; the top bar should be finished before the stem is started", (*T, "the top bar before the stem")),
    ],
    "who": [
        ("Build the letter E using only the robot", (*E, "only the robot places blocks")),
        ("Build an E, robot arm only", (*E, "only the robot places blocks")),
        ("Build an F by hand", ("build the letter F", "only the human places blocks")),
        ("Build an H with no human involvement", (*H, "only the robot places blocks")),
        ("make an E without the robot", (*E, "only the human places blocks")),
        ("Build a T without any help from the robot", (*T, "only the human places blocks")),
        ("Build a T and leave the robot out of it", (*T, "only the human places blocks")),
        ("Build a T; the robot doesn't help", (*T, "only the human places blocks")),
        ("The robot should build an L by itself", (*L, "only the robot places blocks")),
        ("Have the robot build an L", (*L, "only the robot places blocks")),
        ("Build a T and let the person do everything", (*T, "only the human places blocks")),
        ("Build a T, the human should build it alone", (*T, "only the human places blocks")),
        ("Build an L; the robot should not do anything", (*L, "only the human places blocks")),
        ("Build an L and let the robot handle the stem", (*L, "the robot places the stem")),
        ("Build an L. The corners should be placed by the person.", (*L, "the human places the corners")),
        ("Build an L; give the corners to h1", (*L, "h1 places the corners")),
        ("Build an L, let me do the corners", (*L, "the human places the corners")),
        ("Build an L; the human should only do the bottom row", (*L, "the human places nothing but the bottom row")),
        ("Build the letter L, and keep the human away from the top of the letter", (*L, "the human never places the top row")),
        ("Build an L; the robot must not touch the corners", (*L, "the robot never places the corners")),
        ("Build an L; don't let the robot touch the foot", (*L, "the robot never places the bottom bar")),
        ("Build an L and never let the robot near the foot", (*L, "the robot never places the bottom bar")),
        ("Build an L, no robot on the corners", (*L, "the robot never places the corners")),
        ("Build an L; the corners are not for the robot", (*L, "the robot never places the corners")),
        ("Build an L; the human should avoid the corners", (*L, "the human never places the corners")),
        ("Build a T; the stem should not be placed by the person", (*T, "the human never places the stem")),
        ("Build an H; the robot does most of the work", (*H, "the robot places most of the blocks")),
        ("Build an L; let the robot do most of it", (*L, "the robot places most of the blocks")),
        ("Build an H, only use the robot", (*H, "only the robot places blocks")),
        ("Build an L; the robot places the L", (*L, "only the robot places blocks")),
        ("Build an L, the human places the two corners at the top",
         (*L, "the human places the top left corner and the top right corner")),
        ("Build an L and make the human place only the corners", (*L, "the human places nothing but the corners")),
        ("Build an L. Robot: the vertical bar. Human: everything else.",
         (*L, "the robot places the vertical strokes", "the human places everything but the vertical strokes")),
    ],
    "limits": [
        ("Build the letter E; the human places at most 2 blocks", (*E, "the human places at most 2 blocks")),
        ("Build an E; no more than three blocks for the robot", (*E, "the robot places at most 3 blocks")),
        ("Build an E, limit the person to two blocks", (*E, "the human places at most 2 blocks")),
        ("Build an L, the human may place only one", (*L, "the human places at most 1 block")),
        ("Build an L; the human should not place more than 2 blocks", (*L, "the human places at most 2 blocks")),
        ("Build an H; the robot places fewer than 5 blocks", (*H, "the robot places at most 4 blocks")),
        ("Build an E; max 2 blocks for the human", (*E, "the human places at most 2 blocks")),
        ("Build an E; the human can do 3 blocks at most", (*E, "the human places at most 3 blocks")),
    ],
    "time": [
        ("Build an L within 2 minutes", (*L, "everything done within 120 s")),
        ("Build an L; everything must be done within 30 seconds", (*L, "everything done within 30 s")),
        ("Build an L and finish within a minute", (*L, "everything done within 60 s")),
        ("Build a T and finish it in under a minute", (*T, "everything done within 60 s")),
        ("Build an L; the deadline is 45 seconds", (*L, "everything done within 45 s")),
        ("Build an L, you have 60 seconds", (*L, "everything done within 60 s")),
        ("Build an L within 30s", (*L, "everything done within 30 s")),
        ("Build an L within 1.5 minutes", (*L, "everything done within 90 s")),
        ("Build a T; the stem must be done within 20 s", (*T, "the stem done within 20 s")),
        ("Build an L; keep 2 cells between the human and the robot",
         (*L, "a person and an arm never work within 2 cells of each other")),
        ("Build an H and keep the person at least 2 cells from the robot at all times",
         (*H, "a person and an arm never work within 2 cells of each other")),
        ("Build an H; the human and the robot stay 3 cells apart",
         (*H, "a person and an arm never work within 3 cells of each other")),
        ("Build an H, don't let the human get within 2 cells of the robot",
         (*H, "a person and an arm never work within 2 cells of each other")),
        ("Build an L in under a minute and a half", (*L, "everything done within 90 s")),
        ("Build a T; it must not take longer than 2 minutes", (*T, "everything done within 120 s")),
        ("Build an H, keeping the person 3 cells away from the arm",
         (*H, "a person and an arm never work within 3 cells of each other")),
    ],
    "colour": [
        ("Build an L in red with blue corners", (*L, "all blocks in red", "the corners in blue")),
        ("Build a red T", (*T, "all blocks in red")),
        ("Build an L out of green blocks", (*L, "all blocks in green")),
        ("Build an L, corners blue, rest red", (*L, "the corners in blue", "everything but the corners in red")),
        ("Build an L with a blue foot and a red stem", (*L, "the bottom bar in blue", "the stem in red")),
        ("Build an L; the stem should be red and the foot blue", (*L, "the stem in red", "the bottom bar in blue")),
        ("Build an L using red blocks for the stem", (*L, "the stem in red")),
        ("Build a T, paint the top bar yellow", (*T, "the top bar in yellow")),
        ("Build an L, make it red", (*L, "all blocks in red")),
        ("Build a 3 in the bottom right corner in blue", ("build the digit 3", "anchored bottom right", "all blocks in blue")),
        ("Build a blue 3 in the top right corner", ("build the digit 3", "anchored top right", "all blocks in blue")),
    ],
    "size": [
        ("Build a small T", (*T, "as small as fits")),
        ("Build an L 10 cells tall", (*L, "10 cells tall")),
        ("Build a T 5 blocks tall", (*T, "5 cells tall")),
        ("Build an L with a height of 7 cells", (*L, "7 cells tall")),
        ("Build an L twice as big", (*L, "at scale 2")),
        ("Build a T in the 3x5 font", (*T, "in the 3x5 font")),
        ("Build a small T in the top left corner", (*T, "as small as fits", "anchored top left")),
        ("Build the letter T in the middle of the grid", (*T, "centred")),
        ("Build an L on the right side of the grid", (*L, "anchored right")),
        ("Place the L in the upper left corner", (*L, "anchored top left")),
        ("Build a T at cell [2, 1]", (*T, "top-left corner at [2, 1]")),
        ("Build a T with its top left corner at [3, 2]", (*T, "top-left corner at [3, 2]")),
    ],
    "objective": [
        ("Build the letter C as fast as possible", ("build the letter C", "as fast as possible")),
        ("Build a C quickly", ("build the letter C", "as fast as possible")),
        ("Build an L and spare the human", (*L, "spare the human (effort weighs 3)")),
        ("Build an L, I'm tired", (*L, "spare the human (effort weighs 3)")),
        ("Build an L, balance the work evenly", (*L, "balance the work")),
        ("Build a U with two robots and one person", ("build the letter U", "with 1 person and 2 arms")),
    ],
}


@pytest.mark.parametrize("mission,means", [case for cases in CASES.values() for case in cases],
                         ids=[f"{cls}: {m}" for cls, cases in CASES.items() for m, _ in cases])
def test_what_each_class_of_request_means(mission, means):
    assert meaning(mission) == list(means)


# --- composed phrasings: filler, goal and rule in any combination --------------------------------

GOALS = [("Build the letter L", "L"), ("make an L", "L"), ("could you build me an L", "L"), ("I'd like an L", "L"),
         ("assemble the letter L", "L"), ("Build a T", "T"), ("draw a T", "T"), ("I want the letter T", "T")]
OPENERS = ["", "Please ", "Hey, ", "Hi there! ", "Okay, ", "Kindly "]
CLOSERS = ["", ", thanks", " please", ", thank you!", " on the table", " with the blocks", " on the grid, cheers", " :)"]
JOINS = ["; ", ". ", ", ", " and "]
AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the manipulator", "the cobot"]}
PARTS = {"corners": "the corners", "the corner blocks": "the corners", "the top row": "the top row",
         "the bottom row": "the bottom row", "the top": "the top row", "the stem": "the stem",
         "the left column": "the left column", "the vertical stroke": "the vertical strokes"}
WHO_FORMS = [
    ("{a} places {p}", "{k} places {s}"), ("{a} should place {p}", "{k} places {s}"),
    ("let {a} do {p}", "{k} places {s}"), ("{a} takes care of {p}", "{k} places {s}"),
    ("{p} should be placed by {a}", "{k} places {s}"), ("have {a} handle {p}", "{k} places {s}"),
    ("keep {a} away from {p}", "{k} never places {s}"), ("{a} must not touch {p}", "{k} never places {s}"),
    ("don't let {a} place {p}", "{k} never places {s}"), ("{a} should never do {p}", "{k} never places {s}"),
]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(OPENERS), st.sampled_from(GOALS), st.sampled_from(JOINS), st.sampled_from(WHO_FORMS),
       st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(sorted(PARTS)), st.sampled_from(CLOSERS))
def test_who_does_what_in_any_phrasing(opener, goal, join, form, kind, data, part, closer):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    said, means = form
    rule = said.format(a=agent, p=PARTS.get(part) if part.startswith("corners") else part)
    mission = f"{opener}{goal[0]}{join}{rule}{closer}"
    expected = means.format(k=f"the {kind}", s=PARTS[part])
    assert meaning(mission) == [f"build the letter {goal[1]}", expected], mission


ONLY_FORMS = [("using only {a}", True), ("with just {a}", True), ("{a} only", True), ("{a} alone", True),
              ("{a} does everything", True), ("{a} should do it all", True), ("without {o}", False),
              ("no {o} involvement", False), ("with no help from {o}", False), ("{o} should not do anything", False)]


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(JOINS[:3]), st.sampled_from(ONLY_FORMS), st.sampled_from(sorted(AGENTS)),
       st.sampled_from(CLOSERS))
def test_one_kind_for_everything_in_any_phrasing(goal, join, form, kind, closer):
    other = "human" if kind == "robot" else "robot"
    said, direct = form
    bare = {"human": "human", "robot": "robot"}
    rule = said.format(a=f"the {kind}", o=bare[other] if said.startswith("no ") else f"the {other}")
    mission = f"{goal[0]}{join}{rule}{closer}"
    assert meaning(mission) == [f"build the letter {goal[1]}", f"only the {kind} places blocks"], mission


ORDER_FORMS = ["{a} before {b}", "place {a} before {b}", "{b} after {a}", "first {a}, then {b}",
               "{a} first, then {b}", "start with {a}, then {b}", "{a} has to be done before {b}",
               "do {a} and then {b}", "begin with {a} and then do {b}", "{b} must wait until {a} is done"]
T_PARTS = [("the top bar", "the top bar"), ("the stem", "the stem"), ("the crossbar", "the top bar"),
           ("the top row", "the top row"), ("the vertical stroke", "the vertical strokes")]


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(ORDER_FORMS), st.sampled_from(T_PARTS), st.sampled_from(T_PARTS), st.sampled_from(JOINS[:3]),
       st.sampled_from(OPENERS))
def test_orders_in_any_phrasing(form, a, b, join, opener):
    if a[1] == b[1]:
        return
    mission = f"{opener}Build a T{join}{form.format(a=a[0], b=b[0])}"
    assert meaning(mission) == ["build the letter T", f"{a[1]} before {b[1]}"], mission


LIMIT_FORMS = ["{a} places at most {n} blocks", "{a} places no more than {n} blocks", "at most {n} blocks for {a}",
               "limit {a} to {n} blocks", "{a} should not place more than {n} blocks", "no more than {n} blocks for {a}",
               "{a} may place only {n}", "{a} places up to {n} blocks", "max {n} blocks for {a}"]
NUMBERS = {1: ["1", "one"], 2: ["2", "two"], 3: ["3", "three"], 4: ["4", "four"], 5: ["5", "five"], 7: ["7", "seven"]}


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(LIMIT_FORMS), st.sampled_from(sorted(AGENTS)), st.sampled_from(sorted(NUMBERS)), st.data())
def test_limits_in_any_phrasing(form, kind, n, data):
    word = data.draw(st.sampled_from(NUMBERS[n]))
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"Build an E; {form.format(a=agent, n=word)}"
    block = "block" if n == 1 else "blocks"
    assert meaning(mission) == ["build the letter E", f"the {kind} places at most {n} {block}"], mission


DEADLINE_FORMS = ["within {d}", "in under {d}", "in less than {d}", "and finish within {d}",
                  "; everything must be done within {d}", "; you have {d}", ", the deadline is {d}"]
DURATIONS = [("30 seconds", 30), ("45 s", 45), ("a minute", 60), ("2 minutes", 120), ("90 sec", 90),
             ("one minute", 60), ("half a minute", 30), ("1.5 minutes", 90)]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(DEADLINE_FORMS), st.sampled_from(DURATIONS))
def test_deadlines_in_any_phrasing(form, duration):
    mission = f"Build an L {form.format(d=duration[0])}".replace(" ;", ";").replace(" ,", ",")
    assert meaning(mission) == ["build the letter L", f"everything done within {duration[1]} s"], mission


# --- typos, number words and counts --------------------------------------------------------------

def _swap(word: str, i: int) -> str:
    return word[:i] + word[i + 1] + word[i] + word[i + 2:]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(["build", "letter", "robot", "human", "corners", "places", "before", "only"]), st.data())
def test_a_typo_in_a_key_word_is_read_as_the_word(word, data):
    i = data.draw(st.integers(1, len(word) - 2))
    typo = _swap(word, i)
    if typo == word:
        return
    mission = {
        "build": f"{typo} the letter L", "letter": f"Build the {typo} L", "only": f"Build an L, {typo} the robot",
        "robot": f"Build an L, only the {typo}", "human": f"Build an L; the {typo} places the corners",
        "corners": f"Build an L; the human places the {typo}", "places": f"Build an L; the human {typo} the corners",
        "before": f"Build a T; the top bar {typo} the stem",
    }[word]
    spec = parse_mission(mission)
    clean = parse_mission(mission.replace(typo, word))
    assert spec.meaning() == clean.meaning(), mission
    assert typo in spec.read_as and spec.read_as[typo] in (word, word.rstrip("s")), spec.read_as


@pytest.mark.parametrize("mission", ["Bake a cake", "Bake a chocolate cake", "Make me a coffee", "Build a tower",
                                     "Build a house", "Fly to the moon", "What is the weather like?"])
def test_words_close_to_no_lexicon_word_stay_unknown(mission):
    with pytest.raises(NotUnderstood) as err:
        parse_mission(mission)
    assert err.value.message.startswith("I can't understand '") and "I can build" in err.value.message


@pytest.mark.parametrize("word,n", [("zero", 0), ("one", 1), ("two", 2), ("three", 3), ("four", 4), ("five", 5),
                                    ("six", 6), ("seven", 7), ("eight", 8), ("nine", 9)])
def test_number_words_are_digits_after_number_and_counts_before_nouns(word, n):
    assert meaning(f"Build the number {word}") == [f"build the digit {n}"]
    assert meaning(f"Make a {word}") == [f"build the digit {n}"]
    if n >= 2:
        assert meaning(f"Build an L; the human places at most {word} blocks") == [*L, f"the human places at most {n} blocks"]
        assert meaning(f"Build an L with {word} robots") == [*L, f"with {n} arms"]


def test_a_count_in_a_sentence_is_never_the_digit():
    assert meaning("Build an E; the robot places the three bars") == [*E, "the robot places the horizontal strokes"]
    assert question("Build three blocks").startswith("What should I build")


# --- questions back and refusals ------------------------------------------------------------------

@pytest.mark.parametrize("mission,asks", [
    ("Build a letter", "Which letter should I build?"),
    ("Build a number", "Which digit should I build?"),
    ("Spell a word", "Which word should I spell?"),
    ("Build something nice", "What should I build?"),
    ("make something", "What should I build?"),
    ("Build a shape", "What should I build?"),
    ("build", "What should I build?"),
    ("can you help?", "What should I build?"),
    ("What can you do?", "What should I build?"),
    ("Build an L and a T", "I build one thing at a time: the letter L or the letter T?"),
    ("Build an L within 30", "Within 30 what: seconds or minutes?"),
    ("Build an L in red and blue", "Which blocks should be red and which blue?"),
    ("Build an L with red at the top", "Do you mean the top of the L in red, or all of it in red"),
    ("Build an L in the corner", "Which corner:"),
    ("Build an L on the side", "Which side:"),
    ("Build an E; the robot places the bar", "The E has 3 bars"),
    ("Spell HELLO; the robot places the L", "HELLO has 2 Ls"),
])
def test_vague_or_ambiguous_missions_are_asked_back(mission, asks):
    assert question(mission).startswith(asks)


@pytest.mark.parametrize("mission,shown", [
    ("Bake a chocolate cake", "Bake a chocolate cake"),
    ("Build a chocolate cake", "Build a chocolate cake"),
    ("Build an L, and make coffee", "make coffee"),
    ("make me a sandwich", "make me a sandwich"),
    ("Build an L and fly to the moon", "fly to the moon"),
    ("Build an L and then dance", "dance"),
    ("asdf qwer", "asdf qwer"),
    ("DROP TABLE missions;", "DROP TABLE missions"),
])
def test_what_cannot_be_done_is_refused_naming_the_words(mission, shown):
    with pytest.raises(NotUnderstood) as err:
        parse_mission(mission)
    assert err.value.message.startswith(f"I can't understand '{shown}'; I can build")


def test_a_glyph_of_another_material_is_asked_back_quoting_it():
    """Round 16: a material that is not blocks is a span with meaning for the goal, so the answer
    quotes it and offers the reading the planner can do, rather than refusing the whole request."""
    spec = parse_mission("Build an L made of cheese")
    assert spec.goal is None and "'made of cheese'" in spec.clarification and "blocks only" in spec.clarification


@pytest.mark.parametrize("mission, shown", [
    ("Build an L and the robot places the dragon", "the robot places the dragon"),
    ("Build an L, the robot places the first three blocks of the stem", "the robot places the first three blocks of the stem"),
])
def test_what_cannot_be_read_of_an_agent_is_asked_back_quoting_it(mission, shown):
    # an agent in it: never refused as noise nor planned past (issue 20), a question that quotes the words
    assert question(mission).startswith(f"I'm not sure what '{shown}' asks of the plan. Did you mean")


def test_words_that_cannot_be_drawn_are_named():
    for mission, char in (("build the letter ß", "ß"), ("Build the letter Ω", "Ω")):
        with pytest.raises(NotUnderstood, match=f"I can't draw '{char}'; I can draw the letters A-Z"):
            parse_mission(mission)


def test_empty_mission():
    with pytest.raises(NotUnderstood, match="empty"):
        parse_mission("   \n\t ")


# --- numbers out of range: invalid, saying the range ---------------------------------------------

@pytest.mark.parametrize("mission,says", [
    ("Build an E; the human places at most 10000000000000000000000000 blocks",
     "a number of blocks must be from 0 to 4096; the mission says '10000000000000000000000000 blocks'"),
    ("Build an L within 100000000000000000000 seconds", "a deadline must be more than 0 s and at most 86400 s"),
    ("Build an L within 0 seconds", "a deadline must be more than 0 s and at most 86400 s (24 hours); the mission says '0 seconds'"),
    ("Build an L within -5 seconds", "the mission says '-5 seconds'"),
    ("Build an L with 1000 robots", "a team has at most 64 agents of each kind; the mission says '1000 robots'"),
    ("Spell ABCDEFGHIJKLMNOPQ", "I can build at most 16 characters; 'ABCDEFGHIJKLMNOPQ' has 17"),
    ("Build an L 100 cells tall", "a glyph height must be from 1 to 64"),
    ("Build an L at scale 9", "a scale must be from 1 to 8"),
    ("Build an L; keep 20 cells between the human and the robot", "a separation must be from 1 to 16"),
    ("Build an E; the human places at most 2.5 blocks", "a whole number from 0 to 4096"),
    ("Build an L; r1 places row 99999999999999999999", "a row or column must be from 0 to 63"),
    ("Build an L at cell [99999999999999999999, 0]", "a cell coordinate must be from 0 to 63"),
])
def test_numbers_out_of_range_are_invalid_and_say_the_range(mission, says):
    with pytest.raises(InvalidMission) as err:
        parse_mission(mission)
    assert says in err.value.message


def test_numbers_at_the_edges_of_their_ranges_are_taken():
    assert meaning("Spell ABCDEFGHIJKLMNOP") == ["build the word ABCDEFGHIJKLMNOP"]
    assert meaning("Build an L within 86400 seconds") == [*L, "everything done within 86400 s"]
    assert meaning("Build an L with 64 robots") == [*L, "with 64 arms"]
    assert meaning("Build an L; the human places at most 0 blocks") == [*L, "the human places at most 0 blocks"]


# --- what was understood, ignored and corrected ---------------------------------------------------

def test_filler_is_ignored_and_listed():
    spec = parse_mission("Hey, could you build an L out of blocks on the table, thanks")
    assert spec.meaning() == list(L)
    assert spec.ignored == ["Hey", "could you", "out of blocks on the table", "thanks"]
    assert spec.understood()[-1] == "ignored 'Hey', 'could you', 'out of blocks on the table', 'thanks'"


def test_typos_are_reported_as_read():
    spec = parse_mission("buidl the lettr L with the robto only")
    assert spec.read_as == {"buidl": "build", "lettr": "letter", "robto": "robot"}
    assert "read 'buidl' as 'build', 'lettr' as 'letter', 'robto' as 'robot'" in spec.understood()


def test_rules_keep_the_missions_own_words():
    (rule,) = parse_mission("Build the letter L; the human places the corner blocks").rules
    assert isinstance(rule, AssignRule) and rule.source == "the human places the corner blocks"


def test_chained_orders_over_shared_cells_become_one_sequence():
    spec = parse_mission("Build an E; the stem before the top bar; the top bar before the middle bar")
    (rule,) = spec.rules
    assert isinstance(rule, SequenceRule) and [s.selector.kind for s in rule.steps] == ["stem", "top_bar", "middle_bar"]
    cycle = parse_mission("Build a T. Place the top bar before the stem; place the stem before the top bar")
    assert [type(r) for r in cycle.rules] == [OrderRule, OrderRule], "a real cycle stays two rules, to be refused"


# --- follow-ups in a conversation -----------------------------------------------------------------

def test_fragments_of_a_follow_up():
    only = parse_fragment("only the robot")
    assert [r.describe() for r in only.rules] == ["only the robot places blocks"] and only.goal is None
    part = parse_fragment("the human should do the bottom row")
    assert [r.describe() for r in part.rules] == ["the human places the bottom row"]
    assert parse_fragment("I'm tired").objective == {"effort": 3.0}
    assert parse_fragment("now a T").goal.text == "T"
    assert [b.describe() for b in parse_fragment("make it red").blocks] == ["all blocks in red"]
    crossbar = parse_fragment("the robot places the crossbar", "T")
    assert [r.describe() for r in crossbar.rules] == ["the robot places the top bar"]
    with pytest.raises(NotUnderstood, match="bake me a cake"):
        parse_fragment("bake me a cake")
    with pytest.raises(InvalidMission, match="at most 64"):
        parse_fragment("with 1000 robots")
    with pytest.raises(ClarificationNeeded, match="3 bars"):
        parse_fragment("the robot does the bar", "E")


# --- any text: an answer of a documented kind, at once ---------------------------------------------

def _answer(text: str) -> str:
    try:
        spec = parse_mission(text)
    except MissionError as exc:
        # a Python traceback, not the word: the message may quote a text that says "Traceback"
        assert exc.message and "Traceback (most recent call last)" not in exc.message.replace(text, "")
        return exc.kind
    assert isinstance(spec, MissionSpec)
    return "plan" if spec.goal is not None else "clarification"


@settings(max_examples=200, deadline=timedelta(seconds=1))
@given(st.text(max_size=2000))
def test_any_text_gets_an_answer_within_a_second(text):
    assert _answer(text) in ("plan", "clarification", "not_understood", "invalid")


WORDS = ["build", "the", "letter", "robot", "human", "me", "please", "before", "after", "then", "and", "not", "only",
         "corners", "top", "bar", ",", ".", "at", "most", "2", "within", "seconds", "L", "T", "x", "in", "red", "keep"]


@settings(max_examples=200, deadline=timedelta(seconds=1))
@given(st.lists(st.sampled_from(WORDS), max_size=400).map(" ".join))
def test_any_mix_of_lexicon_words_gets_an_answer_within_a_second(text):
    assert _answer(text) in ("plan", "clarification", "not_understood", "invalid")


@pytest.mark.parametrize("text,kind", [
    ("me  " * 14 + "x", "clarification"),
    ("x" * 20_000, "not_understood"),
    ("".join(random.Random(1).choice(string.printable) for _ in range(20_000)), "not_understood"),
    ("Build an L " * 2000, "not_understood"),
    ("建一个L", "not_understood"),
    ("\x00\x01\x02", "clarification"),
])
def test_long_and_hostile_texts_get_their_answer(text, kind):
    assert _answer(text) == kind


def test_a_text_longer_than_a_mission_is_refused_before_it_is_read_but_the_parser_reads_it_too():
    with pytest.raises(NotUnderstood, match="The mission is 22000 characters long"):
        parse_mission("Build an L " * 2000)
    r = read("Build an L; the human places the corners. " * 500)  # 21 kB, read in one linear pass
    assert r.goal_text == "L" and [x.describe() for x in r.rules] == ["the human places the corners"]


def test_an_l_with_emoji_is_an_l():
    assert meaning("Build an L 🚀🚀") == list(L)
