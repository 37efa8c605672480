"""The offline grammar, family by family, in phrasings of our own composed by hypothesis: the families
the ninth and eleventh blind corpora found (a pronoun for an agent or for parts named before; two colours
on one part; a shared coloured cell; a count with 'at most' after it, 'over N', 'N of its blocks'; a
three-letter colour typo; 'letter i')."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_service.domain.world import default_world
from planner_service.errors import ClarificationNeeded
from planner_service.grounding import ground
from planner_service.interpret.grammar import parse_mission
from readings import meaning, question

ROBOTS = ["the robot", "the arm", "the robot arm"]
HUMANS = ["the human", "the person", "the operator"]
KIND = {"robot": ROBOTS, "human": HUMANS}
OTHER = {"human": "robot", "robot": "human"}
STORIES = ["{a} is being serviced this afternoon, so", "{a} is broken today, so", "{a} is busy.",
           "{A} has a meeting at noon; please"]
GOALS = [("build an H", "H"), ("make a T", "T"), ("build an L", "L")]


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.sampled_from(STORIES), st.sampled_from(GOALS), st.data())
def test_without_a_pronoun_is_without_the_agent_named_before(kind, story, goal, data):
    agent = data.draw(st.sampled_from(KIND[kind]))
    pronoun = data.draw(st.sampled_from(["it", "them"] if kind == "robot" else ["them", "him", "her"]))
    mission = f"{story.format(a=_cap(agent), A=_cap(agent))} {goal[0]} without {pronoun}."
    spec = parse_mission(mission)
    assert spec.meaning() == [f"build the letter {goal[1]}", f"only the {OTHER[kind]} places blocks"], mission
    assert spec.read_as == {pronoun: agent}, mission  # the pronoun is said as who it stood for


L_PARTS = {"the stem": "the stem", "the foot": "the bottom bar", "the corners": "the corners"}


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.sampled_from(sorted(L_PARTS)), st.sampled_from(["let", "have"]), st.data())
def test_let_a_pronoun_do_a_part_gives_it_to_the_agent_named_before(kind, part, let, data):
    agent = data.draw(st.sampled_from(KIND[kind]))
    pronoun = data.draw(st.sampled_from(["it", "them"] if kind == "robot" else ["them", "her"]))
    mission = f"{_cap(agent)} is good at this, so {let} {pronoun} do {part} of the L."
    assert meaning(mission) == ["build the letter L", f"the {kind} places {L_PARTS[part]}"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.sampled_from(sorted(L_PARTS)), st.sampled_from(["those", "that", "them"]),
       st.sampled_from(["can do", "will do", "should place"]), st.data())
def test_those_after_a_part_kept_from_one_agent_go_to_the_other(kind, part, pronoun, verb, data):
    kept = data.draw(st.sampled_from(KIND[OTHER[kind]]))
    doer = data.draw(st.sampled_from(KIND[kind]))
    mission = f"Build an L, but keep {kept} off {part}, {doer} {verb} {pronoun}."
    assert meaning(mission) == ["build the letter L", f"the {OTHER[kind]} never places {L_PARTS[part]}",
                                f"the {kind} places {L_PARTS[part]}"], mission


@pytest.mark.parametrize("mission", ["Build an L without it.", "Make a T without them"])
def test_a_pronoun_with_no_agent_before_is_asked_not_guessed(mission):
    assert "Who do you mean" in question(mission)


@pytest.mark.parametrize("mission", ["Build an L and have it done in 30 seconds", "Make an H and let it be red",
                                     "Build an L, then the person does it"])
def test_a_pronoun_for_the_glyph_stays_the_glyph(mission):
    spec = parse_mission(mission)
    assert spec.goal is not None and "it" not in spec.read_as, mission


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(["the corners", "the legs", "the top row"]), st.sampled_from([("red", "blue"), ("blue", "red")]))
def test_one_part_in_two_colours_is_asked_back(part, colours):
    mission = f"Build an H with {part} {colours[0]} and {colours[1]}"
    assert f"Which blocks should be {colours[0]} and which {colours[1]}" in question(mission)


def _cell_colours(mission: str, blocks: int = 20) -> dict[tuple[int, int], str]:
    """The colour each cell is built in: the one colour of every block its options may take."""
    problem = ground(parse_mission(mission), default_world(blocks=blocks)).problem
    out = {}
    for task in problem.tasks:
        colours = {c for o in task.options for c in ("red", "blue") if f"_{c}_" in f"{o.source_id}_"}
        assert len(colours) == 1, task
        out[tuple(task.cell)] = colours.pop()
    return out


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


def test_two_parts_meeting_at_a_corner_are_still_asked_back():
    with pytest.raises(ClarificationNeeded):
        ground(parse_mission("Build an L with a red stem and a blue foot"), default_world(blocks=20))


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.integers(1, 5), st.sampled_from(["does", "places", "puts down"]),
       st.sampled_from(["where", ",", " and"]), st.data())
def test_a_count_with_at_most_after_it_is_a_limit(kind, n, verb, join, data):
    agent = data.draw(st.sampled_from(KIND[kind]))
    mission = f"I want an X{join if join == ',' else ' ' + join.strip()} {agent} {verb} {n} at most"
    assert meaning(mission) == ["build the letter X", f"the {kind} places at most {n} block{'s' * (n > 1)}"], mission


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.sampled_from([(2, "two"), (3, "three"), (4, "four"), (4, "4")]),
       st.sampled_from(["shouldn't place", "must not place", "may not place", "should not do"]),
       st.sampled_from(["of its blocks", "blocks", "of the blocks"]), st.data())
def test_over_n_under_a_negation_is_at_most_n(kind, count, verb, tail, data):
    agent = data.draw(st.sampled_from(KIND[kind]))
    mission = f"Build a T, and {agent} {verb} over {count[1]} {tail}."
    assert meaning(mission) == ["build the letter T", f"the {kind} places at most {count[0]} blocks"], mission


def test_over_before_a_time_is_no_limit():
    assert "places at most" not in " ".join(parse_mission("Build an L, the robot does the corners, done in over 30 "
                                                          "seconds is fine").meaning() or [""])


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


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(["finished", "done", "completed", "built"]), st.sampled_from([30, 60, 90]),
       st.sampled_from(["letter i", "the letter i", "letter i,"]))
def test_a_lower_case_i_after_letter_is_the_letter(verb, seconds, head):
    mission = f"{head} {verb} within {seconds} seconds pls"
    assert meaning(mission) == ["build the letter I", f"everything done within {seconds} s"], mission


def test_i_as_the_person_talking_is_still_context():
    spec = parse_mission("Yesterday I finished an L. Build a T")
    assert spec.meaning() == ["build the letter T"] and spec.ignored
