"""The offline grammar, family by family, in phrasings of our own composed by hypothesis: the families
the twelfth blind corpus found ('the bars go to the robot'; an H's uprights; 'from the top dwon'; a bare
letter 'in the middle'; a typo'd vague goal and 'any size' asked back)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_service.errors import NotUnderstood
from planner_service.interpret.grammar import parse_mission
from readings import meaning, question

ROBOTS = ["the robot", "the arm", "the robot arm"]
HUMANS = ["the human", "the person", "the operator"]
AGENTS = [(a, "robot") for a in ROBOTS] + [(a, "human") for a in HUMANS]
# (letter, the plural part as said, the part as the meaning says it)
PLURAL_PARTS = [("H", "the corners", "the corners"), ("E", "the three bars", "the horizontal strokes"),
                ("H", "the legs", "the vertical strokes"), ("O", "the corners", "the corners")]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(AGENTS), st.sampled_from(PLURAL_PARTS), st.sampled_from(["go", "fall", "belong"]),
       st.sampled_from(["Build the {g}; ", "Build an {g}. ", "{g} please, "]))
def test_plural_parts_go_to_an_agent(agent, part, verb, opening):
    mission = f"{opening.format(g=part[0])}{_cap(part[1])} {verb} to {agent[0]}"
    assert meaning(mission) == [f"build the letter {part[0]}", f"the {agent[1]} places {part[2]}"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(AGENTS), st.sampled_from(["the two uprights", "both uprights", "the uprights"]),
       st.sampled_from(["does", "places", "builds"]))
def test_an_h_s_uprights_are_its_vertical_strokes(agent, parts, verb):
    mission = f"H please, {agent[0]} {verb} {parts}"
    assert meaning(mission) == ["build the letter H", f"the {agent[1]} places the vertical strokes"], mission


@pytest.mark.parametrize("mission", ["H: both uprights before the crossbar",
                                     "Build an H with the two uprights first, then the crossbar",
                                     "H, the uprights before the middle bar"])
def test_uprights_before_the_crossbar(mission):
    assert meaning(mission) == ["build the letter H", "the vertical strokes before the middle bar"]


def test_one_upright_is_still_the_stem():
    assert meaning("T: the human places the upright") == ["build the letter T", "the human places the stem"]


@pytest.mark.parametrize("glyph", ["T", "L", "E"])
@pytest.mark.parametrize("sweep", ["from the top dwon", "from the top down"])
def test_top_dwon_is_the_top_to_bottom_sweep(glyph, sweep):
    assert meaning(f"build the {glyph} {sweep}") == [f"build the letter {glyph}", "in order: everything top to bottom"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from("TLXHEFU"), st.sampled_from(["in the middle", "in the centre", "in the center", "centred"]),
       st.sampled_from(["", " pls", " please"]))
def test_a_bare_glyph_in_the_middle(glyph, place, filler):
    spec = parse_mission(f"{glyph} {place}{filler}")
    assert spec.goal is not None and spec.goal.text == glyph
    assert "centred" in spec.meaning()


def test_something_unrelated_in_the_middle_is_still_refused():
    with pytest.raises(NotUnderstood):
        parse_mission("put a cake in the middle")


@pytest.mark.parametrize("mission, start", [
    ("put some blokcs on the grid", "What should I build"),
    ("place some blokcs on the grid", "What should I build"),
    ("i want to make a leter but im not sure which one", "What should I build"),
    ("I'd like to build a leter, not sure which", "Which letter should I build"),
    ("Build a digit, any size", "Which digit should I build"),
    ("Build a letter, whatever size", "Which letter should I build"),
])
def test_vague_goals_with_typos_or_any_size_are_asked_back(mission, start):
    assert question(mission).startswith(start)


@pytest.mark.parametrize("mission", ["Build a digit, any size, and bake a cake", "build a leter and bake a cake"])
def test_a_vague_goal_with_an_unrelated_request_is_refused(mission):
    with pytest.raises(NotUnderstood):
        parse_mission(mission)


def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]
