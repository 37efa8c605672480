"""The offline grammar on context around a request, in phrasings of our own composed by hypothesis: stories,
reasons, times, introductions and sign-offs are ignored and listed (and make no rule, even when they name agents,
parts or order words), while a request stays a request; and messages too vague to plan are asked back."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_service.errors import NotUnderstood
from planner_service.interpret.grammar import parse_mission
from readings import meaning, question

REQUESTS = [("Build an L", ["build the letter L"]),
            ("Build a T; the human places the top bar", ["build the letter T", "the human places the top bar"]),
            ("Make an H with the robot only", ["build the letter H", "only the robot places blocks"]),
            ("Build an E and the human places at most 2 blocks", ["build the letter E", "the human places at most 2 blocks"]),
            ("Build a T and start with the top bar", ["build the letter T", "the top bar first"])]

# Context that names agents, parts, order words, numbers and times: none of it may become a rule.
STORIES = ["Last time the stem went down first and the crossbar fell over.",
           "When we did this yesterday, the robot placed the corners and the human watched.",
           "The last F looked crooked because the stem went down first.",
           "We're saving the blue ones for the workshop next week.",
           "Everyone is in the safety briefing for the next half hour.",
           "Tomasz has been on his feet all morning.",
           "Our robot was serviced yesterday and it works fine again.",
           "It's my daughter's seventh birthday on Saturday.",
           "Hello, this is Marta from the front office.",
           "The person at the table is new and a bit nervous.",
           "I'm Jonas from the lab downstairs."]
SIGN_OFFS = ["", " Best regards, Marta", " Kind regards, Jonas", " Thanks!", " Cheers"]


@settings(max_examples=120, deadline=None)
@given(st.sampled_from(STORIES), st.sampled_from(REQUESTS), st.sampled_from(SIGN_OFFS))
def test_context_around_a_request_is_listed_and_makes_no_rule(story, request, sign_off):
    mission = f"{story} {request[0]}.{sign_off}"
    spec = parse_mission(mission)
    assert spec.meaning() == request[1], mission
    shown = " ".join(spec.ignored)
    first_words = story.split(",")[0].split(" because")[0].rstrip(".")
    assert first_words.split()[-1] in shown, (mission, spec.ignored)  # listed, not dropped silently


REASONS = ["since the foot is the reference", "because the stem went down first last time",
           "as we did it this way yesterday"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(REASONS), st.sampled_from(REQUESTS))
def test_a_reason_clause_makes_no_rule(reason, request):
    mission = f"{request[0]}, {reason}."
    assert meaning(mission) == request[1], mission


def test_a_reason_that_an_agent_cannot_work_is_read():
    # issue 20: an agent said to be unavailable is never dropped as a story
    assert meaning("Build an L, since the operator is busy with a delivery.") == [
        "build the letter L", "only the robot places blocks"]


REFUSED = ["Please bake a cake.", "Bake a cake for the visitors.", "Can you water the plants?",
           "I promised the kids we would bake a cake."]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(STORIES), st.sampled_from(REFUSED), st.booleans())
def test_a_request_outside_the_domain_is_still_refused_beside_context(story, refused, before):
    mission = f"{refused} {story} Build an L." if before else f"{story} Build an L. {refused}"
    with pytest.raises(NotUnderstood):
        parse_mission(mission)


def test_a_polite_request_in_the_past_tense_is_still_a_request():
    assert meaning("I was wondering whether it would be possible to build the letter T?") == ["build the letter T"]


def test_a_preference_is_read_as_the_rule_it_is_or_listed():
    assert meaning("I'd rather the robot stayed away from the top row. Build an E.") == [
        "build the letter E", "the robot never places the top row"]
    spec = parse_mission("I'd rather the arm stayed away from the front edge. Build an L.")
    assert spec.meaning() == ["build the letter L"]
    assert any("front edge" in x for x in spec.ignored)


TOGETHER = ["{a} and {b} to build the letter U together", "{a} and {b} should build a U together",
            "{a} and {b} build a U as a team", "could {a} and {b} both build a U?"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(TOGETHER), st.sampled_from(["the robot", "the arm"]), st.sampled_from(["the person", "the human"]),
       st.booleans())
def test_two_kinds_building_together_both_take_part(form, robot, human, swap):
    a, b = (human, robot) if swap else (robot, human)
    mission = ("I'd like " if form.startswith("{a} and {b} to") else "") + form.format(a=a, b=b)
    assert meaning(mission) == ["build the letter U", "balance the work"], mission


def test_together_without_two_agents_is_no_rule():
    assert meaning("Let's build an H together") == ["build the letter H"]


SPEED = ["and make it snappy", "and make it quick", "make it snappy please"]


@settings(max_examples=20, deadline=None)
@given(st.sampled_from(SPEED))
def test_speed_words_are_time_as_the_objective(form):
    assert meaning(f"Build a U, {form}") == ["build the letter U", "as fast as possible"]


VAGUE = [("can you bulid me a letter?", "Which letter"), ("could you mkae me a digit?", "Which digit"),
         ("Spell a word for the visitors", "Which word"), ("Write a word for the kids", "Which word"),
         ("build a nubmer in blue at the top", "Which digit"), ("Surprise me with the blocks", "What should I build"),
         ("Surprise us", "What should I build"), ("hi, I've got a job for you, are you free?", "What should I build"),
         ("hey, I have a task for you, do you have a minute?", "What should I build")]


@pytest.mark.parametrize(("mission", "asks"), VAGUE)
def test_too_vague_to_plan_is_asked_back(mission, asks):
    assert question(mission).startswith(asks), mission


def test_a_vague_opener_beside_a_goal_is_no_question():
    assert meaning("Surprise me: build the letter K") == ["build the letter K"]


@pytest.mark.parametrize("mission", ["xyzzy plugh", "Bake a cake", "fly to the moon"])
def test_words_we_do_not_know_are_still_not_understood(mission):
    with pytest.raises(NotUnderstood):
        parse_mission(mission)
