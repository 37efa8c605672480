"""An agent that cannot work today, in the words people use for a machine or a person: the other kind places
every block (never a story dropped in silence); said of the past or the future, it makes no rule."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.interpret.grammar import parse_mission

ROBOTS = ["the robot", "the arm", "our robot arm", "the cobot", "robot"]
HUMANS = ["the person", "the human", "our operator", "the human operator", "person"]
MACHINE_DOWN = ["is broken today", "is down for maintenance", "is in the shop", "offline", "is not working",
                "is out of order", "is being recalibrated", "is unavailable", "crashed this morning"]
PERSON_OUT = ["is off sick today", "is on holiday this week", "went home sick", "can't come in today", "is away",
              "is busy", "is not here today", "called in sick"]
GOALS = [("build an L", "L"), ("E please", "E"), ("letter T", "T")]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(ROBOTS), st.sampled_from(MACHINE_DOWN), st.sampled_from(GOALS), st.booleans())
def test_a_machine_that_cannot_work_leaves_the_people(robot, state, goal, first):
    said = f"{robot} {state}"
    mission = f"{said}. {goal[0]}" if first else f"{goal[0]}. {said[0].upper()}{said[1:]}."
    assert meaning(mission) == [f"build the letter {goal[1]}", "only the human places blocks"], mission


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(HUMANS), st.sampled_from(PERSON_OUT), st.sampled_from(GOALS), st.booleans())
def test_a_person_who_cannot_work_leaves_the_machines(person, state, goal, first):
    said = f"{person} {state}"
    mission = f"{said}. {goal[0]}" if first else f"{goal[0]}. {said[0].upper()}{said[1:]}."
    assert meaning(mission) == [f"build the letter {goal[1]}", "only the robot places blocks"], mission


@pytest.mark.parametrize("mission, means", [
    ("Sam (the person who usually works next to the arm) is off sick today. Build an H please.",
     ["build the letter H", "only the robot places blocks"]),
    ("the gripper on the arm snapped this morning. X please", ["build the letter X", "only the human places blocks"]),
    ("the person is away and the robot is limited to 5 blocks; build an L",
     ["build the letter L", "only the robot places blocks", "the robot places at most 5 blocks"]),
])
def test_who_cannot_work_is_the_subject(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Our robot was serviced yesterday and it works fine again. Build an L.",
                                     "The arm is due for maintenance next week. Build an L.",
                                     "Build an L and keep the human away from the top"])
def test_the_past_the_future_and_requests_make_no_unavailability(mission):
    assert "only the human places blocks" not in meaning(mission)
    assert "only the robot places blocks" not in meaning(mission)


@pytest.mark.parametrize("mission, means", [
    ("The human has a sprained wrist, so keep them out of it: build a 7.", ["build the digit 7", "only the robot places blocks"]),
    ("our operator has an injury today. T please", ["build the letter T", "only the robot places blocks"]),
    ("The arm has a jammed gripper. Build an L", ["build the letter L", "only the human places blocks"]),
    ("the robot wont work today (firmware update). letter I", ["build the letter I", "only the human places blocks"]),
    ("the arm isnt working, build an E", ["build the letter E", "only the human places blocks"]),
    ("the person cant come in today. H please", ["build the letter H", "only the robot places blocks"]),
    ("Robot is rebooting (software update). Make an L", ["build the letter L", "only the human places blocks"]),
])
def test_injuries_updates_and_contractions_typed_without_apostrophes(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("The person cannot work today. Build an A.", ["build the letter A", "only the robot places blocks"]),
    ("the arm can't be used this morning, build an L", ["build the letter L", "only the human places blocks"]),
])
def test_an_agent_that_cannot_work_in_more_words(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("said", ["is turned off", "is powered down", "has been shut down", "is out of battery"])
def test_a_machine_without_power_cannot_work(said):
    # issue 20 round 16: "the robot is switched off" says the robot places nothing
    assert meaning(f"Build a Y; the arm {said}.") == ["build the letter Y", "only the human places blocks"]


def test_a_name_said_absent_beside_one_kind_alone_needs_no_answer():
    # who Priya is changes nothing when the mission says the robot builds alone
    assert meaning("Priya is off sick, so only the arm builds the E.") == ["build the letter E",
                                                                           "only the robot places blocks"]
    assert "Who is 'Priya'" in question("Priya is off sick. Build an E.")


@pytest.mark.parametrize("mission, means", [
    ("Build a K. The cobot has an issue this morning.", ["build the letter K", "only the human places blocks"]),
    ("our arm is having problems, make a 4", ["build the digit 4", "only the human places blocks"]),
    ("The robot broke down. Build an N.", ["build the letter N", "only the human places blocks"]),
    ("the operator has a cold today; build a W", ["build the letter W", "only the robot places blocks"]),
])
def test_a_fault_or_an_illness_said_as_something_the_agent_has(mission, means):
    # issue 20 round 17: "the manipulator has a fault" is no story to drop
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("Build an M, the arm isn't needed today", ["build the letter M", "only the human places blocks"]),
    ("make a Z; person not required", ["build the letter Z", "only the robot places blocks"]),
    ("Build a 2, robot no touch please", ["build the digit 2", "only the human places blocks"]),
    ("the human is not involved at all. Build an E", ["build the letter E", "only the robot places blocks"]),
])
def test_an_agent_said_to_have_no_part_in_the_work(mission, means):
    # issue 20 round 17: 'the robot is not need', 'human not touch', as non-native speakers write it
    assert meaning(mission) == means


def test_not_touching_a_part_is_no_unavailability():
    assert "only the robot places blocks" not in meaning("Build a T; the human must not touch the top bar")


@pytest.mark.parametrize("mission, means", [
    ("Build a V; the arm will not be available this afternoon.", ["build the letter V", "only the human places blocks"]),
    ("our operator won't be around today. Make a P", ["build the letter P", "only the robot places blocks"]),
    ("The person won't be here today, so build an N", ["build the letter N", "only the robot places blocks"]),
    ("make a 5, the cobot will be offline today", ["build the digit 5", "only the human places blocks"]),
    ("The human can't make it today. K please", ["build the letter K", "only the robot places blocks"]),
])
def test_an_absence_said_in_the_future_of_today(mission, means):
    # issue 20 round 19: "won't be available today" is today's state, not a story of the future
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("The arm is out of order till Friday. Build a J.", ["build the letter J", "only the human places blocks"]),
    ("the person is on leave until next week, could you make a W?", ["build the letter W", "only the robot places blocks"]),
    ("Robot broken until 4pm; build an E please", ["build the letter E", "only the human places blocks"]),
])
def test_an_absence_until_a_time_is_no_deadline(mission, means):
    # issue 20 round 19: "offline until tomorrow" says when the agent is back, not when the plan must end
    assert meaning(mission) == means


def test_a_time_said_of_the_building_is_still_asked_beside_an_absence():
    assert "'by 5pm' is a time on the clock" in question("The robot is off until Monday. Build an L by 5pm.")
    assert "'by 3pm' is a time on the clock" in question("the person is working, build a T by 3pm")


@pytest.mark.parametrize("mission, means", [
    # issue 20 round 21: a subject a quantifier says of the team, none of a kind present or all of it out
    ("Build a T. None of the humans can come in today.", ["build the letter T", "only the robot places blocks"]),
    ("neither operator is here this morning, so build an E", ["build the letter E", "only the robot places blocks"]),
    ("Both arms are down for maintenance. Build an O.", ["build the letter O", "only the human places blocks"]),
    ("Build an L; none of our robots is available", ["build the letter L", "only the human places blocks"]),
])
def test_a_kind_quantified_as_absent_leaves_the_other(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Build an H, one of them is out sick.", "Build a 7. Either of the two is off today.",
                                     "One of the arms is broken; build an F.", "Build an E. Neither of you is around."])
def test_some_of_the_team_absent_without_saying_who_is_asked(mission):
    said = question(mission)
    assert "Which one" in said or "Who is" in said, said


def test_a_quantified_subject_said_well_makes_no_rule():
    assert meaning("Neither of them is sick. Build an L.") == ["build the letter L"]


@pytest.mark.parametrize("mission, means", [
    ("Build an H. The person can only stay for 2 blocks.", ["build the letter H", "the human places at most 2 blocks"]),
    ("the robot is available for four blocks only. Build an E", ["build the letter E", "the robot places at most 4 blocks"]),
])
def test_an_agent_present_for_some_blocks_only_is_a_limit(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Nobody's at the table this morning, build a 7 with the robot",
                                     "The person is off sick today. Make a 7 using the arm"])
def test_with_the_agent_left_says_again_who_builds(mission):
    assert meaning(mission) == ["build the digit 7", "only the robot places blocks"]


def test_with_the_agent_alone_is_still_asked():
    question("Build a 7 with the robot")


@pytest.mark.parametrize("who, kind", [("The person", "robot"), ("Both people", "robot"), ("The operator", "robot")])
@pytest.mark.parametrize("away", ["is at lunch", "are at lunch", "is on a break", "is on lunch break", "is in a meeting"])
def test_away_from_the_table_for_a_while_is_unavailable(who, kind, away):
    assert meaning(f"{who} {away}; build a U") == ["build the letter U", f"only the {kind} places blocks"]


@pytest.mark.parametrize("mission, means", [
    ("Build an O, the two arms should share the work", ["build the letter O", "balance the work", "with 2 arms"]),
    ("Both people are at lunch; the two arms build a U", ["build the letter U", "only the robot places blocks", "with 2 arms"]),
    ("Build an E; the three arms should be red", ["build the letter E", "the horizontal strokes in red"]),
])
def test_the_team_s_arms_counted_as_the_subject_of_building_are_the_robots(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, quoted", [
    ("The robot is broken today, build a 7 with the robot", "with the robot"),
    ("Robot offline today. Build a T using the robot", "using the robot"),
    ("The arm is being repaired, make an L using the arm", "using the arm"),
    ("The arm is down for maintenance; have the arm place the corners of the L", "have the arm place the corners"),
    ("The person is off sick. Build an H, the human does the top bar", "the human does the top bar"),
    ("The robot is broken today, so build a 7 with the robot only", "the robot only"),
    ("The person is off today; build an O, the person places more than the robot", "the person places more"),
    ("the human is on holiday, build an L with the person and the robot", "the human and the robot"),
])
def test_work_given_to_an_agent_said_to_be_out_is_asked_back(mission, quoted):
    """An agent said to be out today, then given work (the whole glyph, a part, most of the blocks, a place in the
    team): the two statements contradict each other, so the answer quotes both and asks which holds."""
    asked = question(mission)
    assert asked.startswith("You said '") and quoted in asked and "working today after all" in asked, asked


@pytest.mark.parametrize("mission, means", [
    ("The robot is broken today, build a 7 with the person", ["build the digit 7", "only the human places blocks"]),
    ("The robot is broken today. Build an L, the robot places at most 3 blocks",
     ["build the letter L", "only the human places blocks", "the robot places at most 3 blocks"]),
    ("The person is away today; build an E, keep the person away from the top row",
     ["build the letter E", "only the robot places blocks", "the human never places the top row"]),
    ("Nobody's at the table this morning, build a 7 with the robot", ["build the digit 7", "only the robot places blocks"]),
])
def test_rules_that_agree_with_an_absence_are_read(mission, means):
    """Keeping the absent agent away, limiting it, or naming the agent that does work: no contradiction."""
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("Our robot is getting a software update this morning. Please build a C.", "only the human places blocks"),
    ("The arm is undergoing an inspection today, build an L", "only the human places blocks"),
    ("The human has a sore wrist today, so build the L with the robot", "only the robot places blocks"),
    ("the person has a sore back, build a T", "only the robot places blocks"),
])
def test_a_machine_being_serviced_or_a_person_hurt_cannot_work(mission, means):
    """What is being done to a machine ('getting an update', 'undergoing an inspection') or what a person has ('a sore
    wrist'): out today."""
    assert means in meaning(mission)


@pytest.mark.parametrize("mission", ["The arm got a firmware update yesterday and works great. Build a 4.",
                                     "The robot will get an update next week. Build an H.",
                                     "Two of us are here and the arm is a bit slow after the update. Build the letter O"])
def test_a_service_in_the_past_or_the_future_makes_no_absence(mission):
    assert not any(m.startswith("only the") for m in meaning(mission)), mission


@pytest.mark.parametrize("mission, means", [
    ("The two people are at a safety training all day. Please build a 1.", "only the robot places blocks"),
    ("The operator is on a course today, build an L", "only the robot places blocks"),
    ("our human is at the dentist this morning. Build a T", "only the robot places blocks"),
    ("The person is at a first-aid workshop. Build an H", "only the robot places blocks"),
])
def test_a_person_away_at_an_event_cannot_work(mission, means):
    """'at a safety training', 'on a course', 'at the dentist': away from the table for an event (lexicon AWAY_EVENTS)."""
    assert means in meaning(mission)


def test_a_person_at_the_table_is_no_absence():
    assert not any(m.startswith("only the") for m in meaning("The person is at the table. Build a T"))


@pytest.mark.parametrize("mission, means", [
    ("The robot does not work today. Build an L", "only the human places blocks"),
    ("Build an L. The robot does not help.", "only the human places blocks"),
    ("Build an L. The person does not touch it.", "only the robot places blocks"),
])
def test_an_agent_out_said_with_does_not_apart(mission, means):
    """'does not' is one negation as 'doesn't' is (lexicon): the phrases of being out still read it."""
    assert meaning(mission)[1:] == [means]


@pytest.mark.parametrize("mission, means", [
    ("Our operator had to leave for a doctor's appointment, so it's robot only: build a J", "only the robot places blocks"),
    ("The operator had to go home. Build a J.", "only the robot places blocks"),
    ("The person left early today, build an L", "only the robot places blocks"),
    ("The human had to step out, so build a T", "only the robot places blocks"),
])
def test_an_agent_gone_said_as_leaving(mission, means):
    """'had to leave', 'had to go home', 'left early': the agent is out today."""
    assert meaning(mission)[1:] == [means]


@pytest.mark.parametrize("mission", ["The robot has to leave the stem to the human. Build an L",
                                     "Build an L; the robot has to go first"])
def test_leaving_with_an_object_or_an_order_after_it_is_no_absence(mission):
    question(mission)


@pytest.mark.parametrize("mission, means", [
    ("Robot's not working today 🙁 could the human do a 4 by themselves?", ["build the digit 4", "only the human places blocks"]),
    ("The arm is broken 😢 please build an H with the person", ["build the letter H", "only the human places blocks"]),
    ("Build an H 🙂 the robot places the corners", ["build the letter H", "the robot places the corners"]),
])
def test_an_emoji_between_sentences_ends_the_first(mission, means):
    """A face or a pictograph between two sentences is their full stop (an agent's emoji still names the agent)."""
    assert meaning(mission) == means


@pytest.mark.parametrize(
    "mission, means",
    [
        ("The person is out today, so the 7 is built with the robot", ["build the digit 7", "only the robot places blocks"]),
        ("The person is out today, so the 7 is built by the robot", ["build the digit 7", "only the robot places blocks"]),
        ("The human is off sick; the 7 gets built by the robot", ["build the digit 7", "only the robot places blocks"]),
        ("The person is away, so the 7 needs to be made with the robot", ["build the digit 7", "only the robot places blocks"]),
        ("The person is out today, so the H is built with the robot", ["build the letter H", "only the robot places blocks"]),
    ],
)
def test_the_glyph_said_in_the_passive_after_an_absence(mission, means):
    """'so the 7 is built with the robot': the glyph named with 'the' and a participle of building is the goal, and
    the agent left is the one who builds it."""
    spec = parse_mission(mission)
    assert spec.meaning() == means and not spec.ignored, spec.understood()


@pytest.mark.parametrize("mission, means", [
    ("Nobody's at the table today. Build a T, the left column goes first",
     ["build the letter T", "only the robot places blocks", "the left column first"]),
    ("The robot is broken today. Build an L within 2 minutes",
     ["build the letter L", "only the human places blocks", "everything done within 120 s"]),
])
def test_an_absence_beside_an_order_or_a_deadline(mission, means):
    """An order or a deadline gives no one work: the check of work given to an absent agent read their agent kind,
    which they have not, and the interpreter failed with an internal error."""
    assert meaning(mission) == means


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([("Person 2", "h2"), ("person #2", "h2"), ("Human number 1", "h1"), ("Robot 1", "r1"),
                        ("arm 2", "r2"), ("operator 2", "h2")]),
       st.sampled_from(["has gone home", "is off sick today", "is broken", "can't work today", "went home"]),
       st.sampled_from(["; build an O with the others", ". Build an O", ", so build an O with the others"]))
def test_one_agent_named_by_its_number_is_that_agent(agent, out, request):
    # heldout22 unavailable-9: "Person 2 has gone home": that one agent places nothing, not its whole kind
    said, agent_id = agent
    assert meaning(f"{said} {out}{request}") == ["build the letter O", f"{agent_id} places no blocks"]


@pytest.mark.parametrize(("mission", "means"), [
    ("person 2 places the top row. Build an O", ["build the letter O", "h2 places the top row"]),
    ("Build an O without human 1", ["build the letter O", "h1 places no blocks"]),
    ("Build an L; the human 2 blocks at most", ["build the letter L", "the human places at most 2 blocks"]),
])
def test_a_number_after_an_agent_is_its_id_only_where_the_agent_acts(mission, means):
    assert meaning(mission) == means


def test_a_kind_and_a_count_stay_a_limit():
    assert "limit the human to 2 blocks" in question("Build an O, human 2 blocks")


@pytest.mark.parametrize(("mission", "means"), [
    ("Arm 2 is locked out until the technician has looked at it, so do the O with arm 1 and the person",
     "r2 places no blocks"),
    ("Robot 1 is tagged out. Build an L.", "r1 places no blocks"),
    ("Build an O using robot 2 only", "only r2 places blocks"),
    ("Build an H with robot 1 and the human.", "build the letter H"),
])
def test_an_agent_named_by_its_number_after_with_or_using(mission, means):
    assert means in meaning(mission), mission


def test_a_numbered_kind_after_with_and_a_comma_stays_a_limit():
    assert "limit the robot to 3 blocks" in question("Build an H with robot 3, human 2")
