"""The offline grammar, family by family, in phrasings of our own composed by hypothesis: the families
the ninth and tenth blind corpora found (who does what said as wanting someone out or on a letter, hands
kept off a part, an object before its verb and agent; orders said as a place in time; the rest after a
coloured part; a count that is all of a part's pieces in some font; 'inside' a time; typos of small words)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_service.domain.world import default_world
from planner_service.grounding import ground
from planner_service.interpret.grammar import parse_mission
from readings import meaning, question

AGENTS = {"human": ["the human", "the person", "the operator"], "robot": ["the robot", "the arm", "the robot arm"]}
OTHER = {"human": "robot", "robot": "human"}
GOALS = [("Build an L", "L"), ("Make a T", "T"), ("okay build an E", "E"), ("I'd like an H", "H")]
JOINS = [", and ", " and ", ". ", "; "]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(JOINS), st.sampled_from(sorted(AGENTS)), st.data())
def test_someone_not_wanted_involved_leaves_everything_to_the_other(goal, join, kind, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    form = data.draw(st.sampled_from(["I don't want {a} involved at all", "I do not want {a} involved",
                                      "I don't want {a} to help", "I don't want {a} involved in it"]))
    mission = f"{goal[0]}{join}{form.format(a=agent)}"
    assert meaning(mission) == [f"build the letter {goal[1]}", f"only the {OTHER[kind]} places blocks"], mission


def test_something_else_not_wanted_is_no_rule():
    spec = parse_mission("Build an L and I don't want the kitchen involved")
    assert spec.meaning() == ["build the letter L"] and spec.ignored  # listed, never a rule


def test_something_not_wanted_of_an_agent_is_asked_back():
    # "the human to wait" speaks of an agent: asked back, quoting it (issue 20), neither dropped nor a rule
    assert "'don't want the human to wait'" in question("Build an L and I don't want the human to wait")


HANDS_OFF = ["{a} must keep {p} hands off {x}", "{a} keeps {p} hands off {x}", "{a} should keep {p} hands off {x}"]
L_PARTS = {"the corners": "the corners", "the foot": "the bottom bar", "the stem": "the stem"}


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(HANDS_OFF), st.sampled_from(sorted(AGENTS)), st.sampled_from(sorted(L_PARTS)),
       st.sampled_from(["its", "their"]), st.data())
def test_hands_kept_off_a_part_are_the_agents_own(form, kind, part, possessive, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"Build an L; {form.format(a=agent, p=possessive, x=part)}"
    assert meaning(mission) == ["build the letter L", f"the {kind} never places {L_PARTS[part]}"], mission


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


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["make", "does", "do", "builds"]))
def test_the_rest_before_its_verb_and_agent(kind, data, verb):
    first = data.draw(st.sampled_from(AGENTS[kind]))
    second = data.draw(st.sampled_from([a for a in AGENTS[OTHER[kind]] if a != "the arm"]))  # "does the arm": a part
    mission = f"Build letter T, the top bar is for {first} and the rest {verb} {second}"
    assert meaning(mission) == ["build the letter T", f"the {kind} places the top bar",
                                f"the {OTHER[kind]} places everything but the top bar"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["puts in", "places", "does"]))
def test_an_agent_puts_in_a_part(kind, data, verb):
    first = data.draw(st.sampled_from(AGENTS[kind]))
    second = data.draw(st.sampled_from(AGENTS[OTHER[kind]]))
    mission = f"I'd like an H where {first} {verb} the crossbar and {second} does everything else"
    assert meaning(mission) == ["build the letter H", f"the {kind} places the middle bar",
                                f"the {OTHER[kind]} places everything but the middle bar"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from([(1, "one block"), (2, "two blocks"),
                                                                    (3, "3 blocks")]),
       st.sampled_from(["gets to place just", "gets to place only", "has to place at most"]))
def test_an_agent_who_gets_to_place_n_blocks(kind, data, count, form):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"{agent.capitalize()} {form} {count[1]}. Build a C."
    block = "block" if count[0] == 1 else "blocks"
    assert meaning(mission) == ["build the letter C", f"the {kind} places at most {count[0]} {block}"], mission


LAST_FORMS = ["leave {p} for the very end", "leave {p} for last", "save {p} for the end", "{p} goes at the end",
              "leave {p} until the end"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(LAST_FORMS), st.sampled_from(sorted(L_PARTS)), st.sampled_from([" and ", ", ", ". "]))
def test_a_part_left_for_the_end_goes_last(form, part, join):
    mission = f"Build an L{join}{form.format(p=part)}"
    assert meaning(mission) == ["build the letter L", f"{L_PARTS[part]} last"], mission


ROWS = [("top row", "the top row"), ("bottom row", "the bottom row"), ("the left column", "the left column")]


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


COLOUR_REST = ["Build an L with {a} corners and everything else in {b}", "Build an L with {a} corners, the rest {b}",
               "build an L {a} corners rest in {b}", "Build an L with {a} corners and the rest in {b}"]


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


@pytest.mark.parametrize("blocks", [12, 30])
def test_the_four_corners_of_an_o_are_all_of_them_in_a_font_that_has_corners(blocks):
    spec = parse_mission("Build the letter O; the robot places the four corners")
    assert spec.meaning() == ["build the letter O", "the robot places the corners"]
    grounded = ground(spec, default_world(blocks=blocks))
    assert grounded.target.font == "3x5"  # the 5x7 O is round: no corners to place


@pytest.mark.parametrize("mission,asks", [("Build an O; the robot places two corners", "The O has 4 corners"),
                                          ("Build an L; the human places two corners", "The L has 3 corners")])
def test_a_count_that_is_not_all_the_corners_is_still_asked_back(mission, asks):
    assert asks in question(mission)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["inside", "inside of", "within"]), st.sampled_from([("one minute", 60), ("90 seconds", 90),
                                                                          ("2 minutes", 120), ("a minute", 60)]),
       st.sampled_from(["build a T, all done {w} {t}", "letter T finished {w} {t} pls", "make a T {w} {t}"]))
def test_inside_a_time_is_a_deadline(word, time, form):
    mission = form.format(w=word, t=time[0])
    assert meaning(mission) == ["build the letter T", f"everything done within {time[1]} s"], mission


def test_inside_the_grid_is_no_deadline():
    assert meaning("Build an L inside the grid") == ["build the letter L"]
    assert "Within 30 what" in question("Build an L inside 30")


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from(["shoud not", "should not", "shuold not"]),
       st.sampled_from(["more then", "more than"]), st.sampled_from(["bloks", "blocks", "blcoks"]),
       st.sampled_from([2, 3, 4]))
def test_typos_of_small_words_in_a_limit(kind, should, than, blocks, n):
    agent = AGENTS[kind][0]
    mission = f"Make the leter C, {agent} {should} place {than} {n} {blocks}"
    assert meaning(mission) == ["build the letter C", f"the {kind} places at most {n} blocks"], mission


@pytest.mark.parametrize("mission,means", [
    ("Build the leter T, first the top bar and than the stem", "the top bar before the stem"),
    ("Build an L, the stem first, than the foot", "the stem before the bottom bar")])
def test_than_for_then_after_and_or_a_comma(mission, means):
    assert means in meaning(mission)


@pytest.mark.parametrize("typed,digit", [("eigth", "8"), ("sevn", "7"), ("fuor", "4"), ("nien", "9"), ("thre", "3")])
def test_misspelt_number_words_after_digit(typed, digit):
    assert meaning(f"can you build the digit {typed}") == [f"build the digit {digit}"]
