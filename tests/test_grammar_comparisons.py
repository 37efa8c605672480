"""Comparisons and shares between the two kinds of agent ('more than', 'fewer than', 'at least as many as',
'twice as many', 'half as many', 'the same number'): each a share of the glyph's blocks."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

AGENTS = {"robot": ["the robot", "the arm", "robot"], "human": ["the person", "the human", "human"]}
OTHER = {"robot": "human", "human": "robot"}


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["places more than", "does more than",
                                                                    "must make more blocks than",
                                                                    "should place more blocks then"]))
def test_more_than_the_other_is_most_of_the_blocks(kind, data, says):
    a, b = data.draw(st.sampled_from(AGENTS[kind])), data.draw(st.sampled_from(AGENTS[OTHER[kind]]))
    assert meaning(f"Build an L; {a} {says} {b}") == ["build the letter L", f"the {kind} places most of the blocks"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["does less than", "places fewer blocks than",
                                                                    "places fewer than"]))
def test_fewer_than_the_other_leaves_the_other_most(kind, data, says):
    a, b = data.draw(st.sampled_from(AGENTS[kind])), data.draw(st.sampled_from(AGENTS[OTHER[kind]]))
    assert meaning(f"Build an L; {a} {says} {b}") == ["build the letter L", f"the {OTHER[kind]} places most of the blocks"]


@pytest.mark.parametrize("says, whose, share", [
    ("at least as many blocks as", "other", "half"), ("twice as many blocks as", "other", "a third"),
    ("at least three times as many blocks as", "other", "a quarter"), ("half as many as", "self", "a third"),
])
def test_as_many_as(says, whose, share):
    who = "human" if whose == "other" else "robot"
    assert meaning(f"Build an O; the robot places {says} the person") == [
        "build the letter O", f"the {who} places at most {share} of the blocks"]


def test_the_same_number_is_each_at_most_half():
    assert meaning("robot and human the same number of blocks. build an O") == [
        "build the letter O", "the robot places at most half of the blocks", "the human places at most half of the blocks"]


def test_a_difference_of_blocks_is_asked_back():
    assert "as a difference of blocks" in question("the robot places 3 more blocks than the human. L")


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["must not place more blocks than",
                                                                    "should not do more than", "shouldn't place more than",
                                                                    "places no more blocks than"]))
def test_not_more_than_the_other_is_at_most_half(kind, data, says):
    """A comparison said with 'not' is the other way round: not more than the other is at most as many."""
    a, b = data.draw(st.sampled_from(AGENTS[kind])), data.draw(st.sampled_from(AGENTS[OTHER[kind]]))
    assert meaning(f"Build an X; {a} {says} {b}") == ["build the letter X",
                                                      f"the {kind} places at most half of the blocks"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.data(), st.sampled_from(["places no fewer blocks than",
                                                                    "must not place fewer blocks than",
                                                                    "should not do less than"]))
def test_no_fewer_than_the_other_leaves_the_other_at_most_half(kind, data, says):
    a, b = data.draw(st.sampled_from(AGENTS[kind])), data.draw(st.sampled_from(AGENTS[OTHER[kind]]))
    assert meaning(f"Build an I; {a} {says} {b}") == ["build the letter I",
                                                      f"the {OTHER[kind]} places at most half of the blocks"]


@pytest.mark.parametrize("mission", ["Build a T; the robot and the human should split the blocks as evenly as they can.",
                                     "the arm and the person divide the work equally, build a T",
                                     "Build a T using both the person and the robot.",
                                     "Build a T with both the robot and the human"])
def test_two_kinds_sharing_the_work_is_the_balanced_workload(mission):
    assert meaning(mission) == ["build the letter T", "balance the work"]


@pytest.mark.parametrize("mission, means", [
    ("Build an O and share the blocks evenly between the robot and the human.",
     ["build the letter O", "balance the work"]),
    ("the person should place more pieces than the arm, build an H",
     ["build the letter H", "the human places most of the blocks"]),
])
def test_shares_said_between_two_agents_and_of_pieces(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("tolerance", ["give or take one", "give or take a block", "more or less"])
def test_an_even_split_with_a_tolerance_balances_the_work(tolerance):
    # issue 20 round 16: an odd glyph has no exact even split; 'give or take one' asks for balance, not halves
    assert meaning(f"Build a 5; the arm and the person place the same number of blocks, {tolerance}") == [
        "build the digit 5", "balance the work"]


def test_an_even_split_without_a_tolerance_is_each_at_most_half():
    assert meaning("Build a 5; the arm and the person place the same number of blocks") == [
        "build the digit 5", "the robot places at most half of the blocks", "the human places at most half of the blocks"]


@pytest.mark.parametrize("mission, means", [
    ("Make a T; the person does half of it and the arm the rest",
     ["build the letter T", "the human places at most half of the blocks", "the robot places at most half of the blocks"]),
    ("Build an H, the robot does a quarter of the work, the human the rest",
     ["build the letter H", "the robot places at most a quarter of the blocks", "the human places at most three quarters of the blocks"]),
])
def test_a_share_said_without_a_limit_word_is_that_share(mission, means):
    # issue 20 round 17: 'the human does a third of it, the robot the rest'
    assert meaning(mission) == means


def test_a_limit_with_more_than_does_not_compare_with_the_next_agent():
    assert meaning("Build an F; the arm won't do more than 3 blocks and the person must not do more than 6") == [
        "build the letter F", "the robot places at most 3 blocks", "the human places at most 6 blocks"]


@pytest.mark.parametrize("mission, means", [
    # issue 20 round 21: a share with its bound said after it, and a share said with a number ('three quarters')
    ("Build a 1 with the robot doing three quarters of the blocks or more.",
     ["build the digit 1", "the human places at most a quarter of the blocks"]),
    ("Build an E, the human does two thirds of the blocks or above", ["build the letter E",
                                                                     "the robot places at most a third of the blocks"]),
    ("Build an H; the person places half the blocks or fewer", ["build the letter H",
                                                                "the human places at most half of the blocks"]),
    ("Build a T; the robot does three quarters of the blocks",
     ["build the letter T", "the robot places at most three quarters of the blocks",
      "the human places at most a quarter of the blocks"]),
])
def test_a_share_with_its_bound_after_it(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("said", ["the robot doing double what the person does, or more",
                                  "the robot places double what the person does",
                                  "the robot places twice as many blocks as the person, or more",
                                  "the robot should place twice the person's number of blocks, or more"])
def test_double_what_the_other_does_is_at_least_twice_as_many(said):
    assert meaning(f"Build a 7, {said}") == ["build the digit 7", "the human places at most a third of the blocks"]


@pytest.mark.parametrize("said, means", [
    ("the two people together should do more than the robot", "the human places most of the blocks"),
    ("the two humans together place more than the robot", "the human places most of the blocks"),
])
def test_a_team_counted_together_compared_with_the_other_kind(said, means):
    assert means in meaning(f"Build an L; {said}")


@pytest.mark.parametrize("mission, kind", [
    ("Build an O, the 2 people combined place more than the robot", "human"),
    ("the 2 people combined place more than the robot. Build an O", "human"),
    ("Build an O; between them the two people place more than the robot", "human"),
    ("Build an O; the robot places more than the 2 people combined", "robot"),
    ("Build an O, the two people together should do more than the robot", "human"),
    ("Build an O; the two people as a team place fewer than the robot", "robot"),
])
def test_a_group_of_agents_compared_as_one(mission, kind):
    """A count of one kind said as a group ('combined', 'together', 'between them', 'as a team'), compared with the
    other kind: the kind as a whole places most of the blocks (never a story in the past for its '-ed')."""
    assert f"the {kind} places most of the blocks" in meaning(mission), mission


def test_a_group_compared_with_at_least_as_many():
    assert "the robot places at most half of the blocks" in meaning(
        "Build an O; the 2 people in total place at least as many as the robot")


@pytest.mark.parametrize("mission, says", [
    ("Build the number 7, and the arm should handle two blocks for every one the person handles.",
     "the human places at most a third of the blocks"),
    ("Build an O, the robot does three blocks for every one the human does", "the human places at most a quarter"),
    ("Build an O, the human places one block for every two the robot places", "the human places at most a third"),
])
def test_a_ratio_of_blocks_between_agents(mission, says):
    """'N blocks for every M the other places': at least N/M times as many (a share for the other)."""
    means = meaning(mission)
    assert any(m.startswith(says) for m in means), means


def test_the_team_arms_compared_as_a_group():
    """'the two arms together': the team's arms (not the glyph's), compared with the person as one."""
    assert "the robot places most of the blocks" in meaning(
        "Build the letter I. The two arms together should place more than the person.")


@pytest.mark.parametrize("mission", [
    "Build the digit 1, with the robot and the human splitting it fifty-fifty",
    "Build a 1, split it fifty-fifty",
    "Build an H, the robot and the person splitting the work",
    "Build an L, split the work 50/50",
])
def test_the_work_split_evenly_in_everyday_words(mission):
    """'splitting it fifty-fifty', '50/50': the work balanced between the agents."""
    assert meaning(mission)[1:] == ["balance the work"]


@pytest.mark.parametrize("said, share", [
    # heldout22 comparison-4: a factor written with a times sign, as chat writes it, is the factor said in words
    ("give the robot at least 2x as many blocks as the human", "a third"),
    ("the robot places at least 2× as many blocks as the person", "a third"),
    ("the arm does 3x as many blocks as the human", "a quarter"),
    ("the robot places at least 3X as many as the person", "a quarter"),
])
def test_a_factor_written_with_a_times_sign_is_that_factor(said, share):
    assert meaning(f"Build a 7 and {said}") == ["build the digit 7", f"the human places at most {share} of the blocks"]


@pytest.mark.parametrize(("mission", "scale"), [("Build a T at 2x scale", 2), ("Build an L 2x bigger", 2),
                                                ("Build an H x3 bigger", 3)])
def test_a_size_written_with_a_times_sign_is_that_scale(mission, scale):
    assert f"at scale {scale}" in meaning(mission)
