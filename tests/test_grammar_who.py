"""The offline grammar on who does what: jobs, agents out of it or looking on, taking part, an agent handling the
whole glyph, hands kept off a part, parts going to an agent."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.domain.targets import select_cells
from planner_service.domain.world import default_world
from planner_service.grounding import ground
from planner_service.grounding.rules import assigned_cells
from planner_service.interpret.grammar import parse_mission

JOINS = ["; ", ". ", ", ", " and "]

AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the cobot"]}

JOB_FORMS = ["{p} is {a}'s job", "{p} is {a}'s task", "{p} are {a}'s responsibility", "{a}'s job is {p}",
             "{p} goes to {a}", "{p} belongs to {a}", "{p} is up to {a}"]

PARTS = {"the stem": "the stem", "the corners": "the corners", "the foot": "the bottom bar",
         "the top row": "the top row"}

OUT_OF_IT = ["{a} stays out of it", "{a} keeps out of this one", "keep {a} out of it", "{a} should stay out of it"]

AGENTS_R10 = {"human": ["the human", "the person", "the operator"], "robot": ["the robot", "the arm", "the robot arm"]}

HANDS_OFF = ["{a} must keep {p} hands off {x}", "{a} keeps {p} hands off {x}", "{a} should keep {p} hands off {x}"]

L_PARTS = {"the corners": "the corners", "the foot": "the bottom bar", "the stem": "the stem"}

OTHER = {"human": "robot", "robot": "human"}

ROBOTS = ["the robot", "the arm", "the robot arm"]

HUMANS = ["the human", "the person", "the operator"]

KIND = {"robot": ROBOTS, "human": HUMANS}

L_PARTS_R11 = {"the stem": "the stem", "the foot": "the bottom bar", "the corners": "the corners"}

AGENTS_R12 = [(a, "robot") for a in ROBOTS] + [(a, "human") for a in HUMANS]

# (letter, the plural part as said, the part as the meaning says it)
PLURAL_PARTS = [("H", "the corners", "the corners"), ("E", "the three bars", "the horizontal strokes"),
                ("H", "the legs", "the vertical strokes"), ("O", "the corners", "the corners")]

def _cap(text: str) -> str:
    return text[:1].upper() + text[1:]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(JOB_FORMS), st.sampled_from(sorted(AGENTS)), st.sampled_from(sorted(PARTS)),
       st.sampled_from(JOINS[:3]), st.data())
def test_whose_job_a_part_is(form, kind, part, join, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"Build an L{join}{form.format(p=part, a=agent)}"
    assert meaning(mission) == ["build the letter L", f"the {kind} places {PARTS[part]}"], mission


@pytest.mark.parametrize("mission,means", [
    ("Have the person build the whole L", ["build the letter L", "only the human places blocks"]),
    ("Let the robot make the entire T", ["build the letter T", "only the robot places blocks"]),
    ("Build the whole letter F", ["build the letter F"]),
    ("I'll do the corners of the L myself, the robot does the rest",
     ["build the letter L", "the human places the corners", "the robot places everything but the corners"]),
    ("Build a T; I'll place the stem", ["build the letter T", "the human places the stem"]),
    ("If it's not too much trouble, I'd like a capital U", ["build the letter U"]),
    ("ok so i want an L and the robot should do the tall part and the human the bottom part",
     ["build the letter L", "the robot places the vertical strokes", "the human places the bottom row"]),
])
def test_more_phrasings_of_who_and_what(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission,junction_to", [
    ("Build an H: the robot places the crossbar, the person both legs", "human"),  # the legs run through it
    ("Build an H: the person places both legs, the robot the crossbar", "human"),
    ("Build a T; the robot places the stem and the person the crossbar", "human"),  # the T's bar runs through
    ("Build an L; the robot places the stem and the person the foot", "manipulator"),  # both end there: first named
    ("Build an L; the person places the foot and the robot the stem", "human"),
])
def test_a_shared_cell_goes_to_the_part_that_runs_through_it(mission, junction_to):
    spec = parse_mission(mission)
    target = ground(spec, default_world()).target
    bound = assigned_cells(spec, target)
    (a, cells_a), (b, cells_b) = bound
    shared = select_cells(a.selector, target) & select_cells(b.selector, target)
    assert shared and not cells_a & cells_b, mission
    owner = a if shared <= cells_a else b
    assert shared <= (cells_a if owner is a else cells_b) and owner.agent_kind == junction_to, mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["{a} and {b} should both take part", "both {a} and {b} should be involved",
                        "with {a} and {b} working together", "{a} and {b} should work together"]),
       st.sampled_from(AGENTS["robot"]), st.sampled_from(AGENTS["human"]))
def test_both_taking_part_is_the_balanced_workload(form, robot, human):
    mission = f"Build an O, {form.format(a=robot, b=human)}"
    assert meaning(mission) == ["build the letter O", "balance the work"], mission


@pytest.mark.parametrize("kind", sorted(AGENTS))
def test_an_agent_that_should_not_take_part_leaves_it_to_the_other(kind):
    other = "robot" if kind == "human" else "human"
    for agent in AGENTS[kind]:
        assert meaning(f"Build an O; {agent} shouldn't take part") == ["build the letter O", f"only the {other} places blocks"]


@pytest.mark.parametrize("mission", ["The whole E has to be finished in 100 seconds",
                                     "The entire E must be done within 100 seconds"])
def test_the_whole_glyph_as_the_subject_is_the_goal(mission):
    assert meaning(mission) == ["build the letter E", "everything done within 100 s"]


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from(["have {a} handle the whole L", "let {a} do the whole L",
                                                          "{a} should take care of the entire L"]))
def test_an_agent_handling_the_whole_glyph_does_it_alone(kind, form):
    agent = AGENTS[kind][0]
    who = "the robot" if kind == "robot" else "the human"
    assert meaning(form.format(a=agent)) == ["build the letter L", f"only {who} places blocks"]


@pytest.mark.parametrize("kind", sorted(AGENTS))
@pytest.mark.parametrize("verb", ["just watches", "observes", "only supervises", "stands by"])
def test_an_agent_that_looks_on_leaves_the_blocks_to_the_other(kind, verb):
    other = "the human" if kind == "robot" else "the robot"
    assert meaning(f"Build an L; {AGENTS[kind][1]} {verb}") == ["build the letter L", f"only {other} places blocks"]
    assert meaning(f"Build an L; {AGENTS[kind][0]} shouldn't place a single block") == [
        "build the letter L", f"only {other} places blocks"]


def test_the_stem_named_alone_is_its_whole_column():
    spec = parse_mission("T: the stem is for the human")
    assert spec.meaning() == ["build the letter T", "the human places the stem"]
    problem = ground(spec, default_world())
    target = problem.target
    column = {c for c in target.cells if c[0] == min(x for x, _ in target.cells) + 2}
    (rule, cells), = assigned_cells(spec, target)
    assert cells == column  # the junction with the top bar too


@pytest.mark.parametrize("label", ["The robot's task:", "Robot's job:", "The robot's responsibility:"])
def test_a_label_with_a_job_noun(label):
    assert meaning(f"Build a T. {label} the top bar. The person's job: the rest.") == [
        "build the letter T", "the robot places the top bar", "the human places everything but the top bar"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(OUT_OF_IT), st.sampled_from(sorted(AGENTS)), st.sampled_from(JOINS[:3]), st.data())
def test_an_agent_out_of_it_leaves_everything_to_the_other(form, kind, join, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    other = "robot" if kind == "human" else "human"
    mission = f"Build an H{join}{form.format(a=agent)}"
    assert meaning(mission) == ["build the letter H", f"only the {other} places blocks"], mission


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(HANDS_OFF), st.sampled_from(sorted(AGENTS_R10)), st.sampled_from(sorted(L_PARTS)),
       st.sampled_from(["its", "their"]), st.data())
def test_hands_kept_off_a_part_are_the_agents_own(form, kind, part, possessive, data):
    agent = data.draw(st.sampled_from(AGENTS_R10[kind]))
    mission = f"Build an L; {form.format(a=agent, p=possessive, x=part)}"
    assert meaning(mission) == ["build the letter L", f"the {kind} never places {L_PARTS[part]}"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS_R10)), st.data(), st.sampled_from(["puts in", "places", "does"]))
def test_an_agent_puts_in_a_part(kind, data, verb):
    first = data.draw(st.sampled_from(AGENTS_R10[kind]))
    second = data.draw(st.sampled_from(AGENTS_R10[OTHER[kind]]))
    mission = f"I'd like an H where {first} {verb} the crossbar and {second} does everything else"
    assert meaning(mission) == ["build the letter H", f"the {kind} places the middle bar",
                                f"the {OTHER[kind]} places everything but the middle bar"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(KIND)), st.sampled_from(sorted(L_PARTS_R11)), st.sampled_from(["those", "that", "them"]),
       st.sampled_from(["can do", "will do", "should place"]), st.data())
def test_those_after_a_part_kept_from_one_agent_go_to_the_other(kind, part, pronoun, verb, data):
    kept = data.draw(st.sampled_from(KIND[OTHER[kind]]))
    doer = data.draw(st.sampled_from(KIND[kind]))
    mission = f"Build an L, but keep {kept} off {part}, {doer} {verb} {pronoun}."
    assert meaning(mission) == ["build the letter L", f"the {OTHER[kind]} never places {L_PARTS_R11[part]}",
                                f"the {kind} places {L_PARTS_R11[part]}"], mission


def test_i_as_the_person_talking_is_still_context():
    spec = parse_mission("Yesterday I finished an L. Build a T")
    assert spec.meaning() == ["build the letter T"] and spec.ignored


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(AGENTS_R12), st.sampled_from(PLURAL_PARTS), st.sampled_from(["go", "fall", "belong"]),
       st.sampled_from(["Build the {g}; ", "Build an {g}. ", "{g} please, "]))
def test_plural_parts_go_to_an_agent(agent, part, verb, opening):
    mission = f"{opening.format(g=part[0])}{_cap(part[1])} {verb} to {agent[0]}"
    assert meaning(mission) == [f"build the letter {part[0]}", f"the {agent[1]} places {part[2]}"], mission


@pytest.mark.parametrize("mission, means", [
    ("Human he is tired today, give him maximum two blocks. Build T.",
     ["build the letter T", "the human places at most 2 blocks", "spare the human (effort weighs 3)"]),
    ("The robot it is slow today, give it the stem. Build a T", ["build the letter T", "the robot places the stem"]),
    ("Build an L. The person is new, so keep her away from it.", ["build the letter L", "only the robot places blocks"]),
    ("Build a T; the person is great, give her the top bar", ["build the letter T", "the human places the top bar"]),
])
def test_a_pronoun_after_keep_or_give_is_the_agent_named_before(mission, means):
    """'keep them out of it', 'give him two blocks': the pronoun stands where only an agent can, so it is the last
    agent named; an agent said again as a pronoun ('Human he is tired') is one subject."""
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("T, stem → person, rest → robot", ["build the letter T", "the human places the stem",
                                        "the robot places everything but the stem"]),
    ("L, foot = robot", ["build the letter L", "the robot places the bottom bar"]),
    ("T top bar: robot", ["build the letter T", "the robot places the top bar"]),
    ("the robot it doesn't touch the up line, letter T", ["build the letter T", "the robot never places the top bar"]),
    ("Build an L, but not with the person.", ["build the letter L", "only the robot places blocks"]),
    ("Build a T. ONLY. THE. ROBOT.", ["build the letter T", "only the robot places blocks"]),
])
def test_who_places_what_in_fragments_signs_and_emphasis(mission, means):
    """An arrow or '=' between a part and an agent is a label, a label may follow the glyph, the subject said twice
    ('the robot it'), 'not with' is 'without', one word a sentence is one statement."""
    assert meaning(mission) == means


def test_an_agent_that_opens_a_fragment_on_a_part_is_given_it():
    # issue 20 round 16: "T, arm on the top bar": the arm places the top bar; "the robot on the left" is still asked
    assert meaning("Build an H. The person on the crossbar.") == ["build the letter H", "the human places the middle bar"]
    assert "the robot on the left" in question("Build a T, the robot on the left")


@pytest.mark.parametrize("mission, meant", [
    ("The human builds alone the H", ["build the letter H", "only the human places blocks"]),
    ("I want that the arm makes solo the number 4", ["build the digit 4", "only the robot places blocks"]),
    ("Build an O, the robot put the corners and the human the other",
     ["build the letter O", "the robot places the corners", "the human places everything but the corners"])])
def test_word_orders_of_other_languages_are_read(mission, meant):
    # issue 20 round 16: 'makes alone the T', 'the robot the other' (the rest)
    assert meaning(mission) == meant


@pytest.mark.parametrize("mission, meant", [
    ("Make an H using just the two robots", ["build the letter H", "only the robot places blocks", "with 2 arms"]),
    ("Build an E with just the two people", ["build the letter E", "only the human places blocks", "with 2 people"]),
    ("Build a T with the two robots and only one person", ["build the letter T", "with 1 person and 2 arms"])])
def test_only_before_the_team_named_is_that_kind_alone(mission, meant):
    # issue 20 round 16: 'using only the two robots' was read as the team alone, the person still placing
    assert meaning(mission) == meant


@pytest.mark.parametrize("mission", ["Make a Y with both agents", "Build a Y; both agents must help",
                                     "it is necessary that both agents work. Build a Y", "Y please, both the agents work on it"])
def test_the_team_said_as_a_whole_takes_part(mission):
    # issue 20 round 17: 'both agents', said of the team rather than of a kind, is both taking part
    assert meaning(mission) == ["build the letter Y", "balance the work"]


def test_the_team_said_with_a_word_of_no_rule_is_asked_back():
    assert "both of them take part" in question("Build a Y with all agents, said nicely")


@pytest.mark.parametrize("mission", ["Make a Y using the two agents", "Y / both agents", "Build a Y; everyone in the team places some blocks"])
def test_the_team_as_the_goals_company_or_a_list_item(mission):
    assert meaning(mission) == ["build the letter Y", "balance the work"]


def test_the_team_as_a_subject_says_no_rule():
    assert meaning("I was hoping the team could build a Y today") == ["build the letter Y"]


@pytest.mark.parametrize("mission", [
    "Build an H, let all of them work on it.",
    "Build the T; all of them should help.",
    "Build the E, let them both build it",
    "Build an L, let them both work on it.",
])
def test_every_agent_said_as_a_pronoun_takes_part(mission):
    # "all of them work on it" is the team, as "both agents work" is: never a part of the glyph, never planned past
    spec = parse_mission(mission)
    assert spec.meaning()[1:] == ["balance the work"] and not spec.ignored, mission


@pytest.mark.parametrize("mission", [
    "Build an O with both the person and the robot placing blocks.",
    "Build an O with the robot and the human working on it",
    "Make an E with both the arm and the person helping",
    "Build a T with the human and the robot building it",
    "Can you all help build an H?", "you all help build an H", "Build a 7, and could you both work on it",
])
def test_both_named_at_work_take_part(mission):
    # issue 20 round 19: 'with both the person and the robot placing blocks', 'you all help': every agent has a share
    spec = parse_mission(mission)
    assert spec.meaning()[1:] == ["balance the work"] and not spec.ignored, (mission, spec.understood())


def test_both_named_with_a_part_each_is_no_share():
    assert "balance the work" not in (parse_mission("Build an L with the person and the robot placing the corners")
                                      .understood())


@pytest.mark.parametrize("mission, team", [
    ("Build the letter O with the three robots and the person.", "with 1 person and 3 arms"),
    ("Build an O with the person and the two robots", "with 1 person and 2 arms"),
    ("Build an L using 2 arms and a human", "with 1 person and 2 arms"),
    ("Make a U with the robot and 2 people", "with 2 people and 1 arm"),
])
def test_a_team_counted_and_an_agent_named_beside_it(mission, team):
    # issue 20 round 19: "the three robots and the person": one person beside the count of robots, never asked
    spec = parse_mission(mission)
    assert spec.meaning()[1:] == [team] and not spec.ignored, (mission, spec.understood())


@pytest.mark.parametrize("mission, means", [
    # an agent said as an emoji, a digit then one agent alone, a form's label for who builds
    ("H, 🧑 only", ["build the letter H", "only the human places blocks"]),
    ("4 robot only", ["build the digit 4", "only the robot places blocks"]),
    ("8 person alone", ["build the digit 8", "only the human places blocks"]),
    ("U | agent: robot", ["build the letter U", "only the robot places blocks"]),
    ("goal: U\nwho: person", ["build the letter U", "only the human places blocks"]),
    # the subject said first and taken up by 'both' or 'they'; working on it together
    ("Build an I, robot and human, they both work on it", ["build the letter I", "balance the work"]),
    ("I need an O. Robot and person both must work on it.", ["build the letter O", "balance the work"]),
    # the share said without what it is of
    ("Build an H, the person does the bulk", ["build the letter H", "the human places most of the blocks"]),
    ("Build an H; the robot does the lion's share", ["build the letter H", "the robot places most of the blocks"]),
    # the team as it is today, said without naming anyone
    ("The arm is down today, build an H with whoever is around", ["build the letter H", "only the human places blocks"]),
    # arms counted beside people are the team's robots
    ("Build the letter H with the two arms and the person.", ["build the letter H", "with 1 person and 2 arms"]),
    ("Make a K using the 2 arms and 1 person", ["build the letter K", "with 1 person and 2 arms"]),
])
def test_who_builds_said_in_other_forms(mission, means):
    assert meaning(mission) == means


def test_a_count_of_robots_and_the_letters_arms_still_read():
    assert meaning("Build an E with the three arms in red")[1:] == ["the horizontal strokes in red"]
    assert meaning("Build a U with two robots and one person") == ["build the letter U", "with 1 person and 2 arms"]


@pytest.mark.parametrize("mission", ["Build a U with all three of them working on it.",
                                     "Build a U and all three of them should help",
                                     "Build a U, all three agents work on it",
                                     "Build a U with all of them working on it."])
def test_all_of_a_counted_team_takes_part(mission):
    """'all three of them', 'all three agents': every agent of the team takes part (the balanced workload)."""
    assert "balance the work" in meaning(mission)


@pytest.mark.parametrize(
    "mission, said",
    [
        ("Build an H; both place the corners", "both place the corners"),
        ("Build an H; they both place the corners", "they both place the corners"),
        ("Build an H; each of them places the corners", "each of them places the corners"),
        ("Build an H; either places the corners", "either places the corners"),
        ("Build an H, the two of them do the corners", "the two of them do the corners"),
        ("Build an H; the human and the robot place the corners", "the human and the robot place the corners"),
    ],
)
def test_a_part_given_to_both_is_asked_back(mission, said):
    """'both place the corners' says who may place the part, not who places which block of it: asked back, quoting
    it and offering a split the grammar reads, never planned past."""
    asked = question(mission)
    assert f"'{said}'" in asked and "Who places which" in asked, asked


@pytest.mark.parametrize(
    "mission",
    [
        "Build an H, the robot places any of the corners",
        "Build an H, the robot can place any of the corners",
        "Build an H, the robot can do any corner",
        "Build an H, the person may place any of the corners",
    ],
)
def test_any_of_a_part_for_one_agent_is_asked_back(mission):
    """'the robot places any of the corners': the corners for the robot, or a choice it may make? Never 'only the
    robot places blocks'."""
    assert "Do you mean that the" in question(mission)


@pytest.mark.parametrize(
    "mission, means",
    [
        ("Build an H, the robot must not place any of the top row", "the robot never places the top row"),
        ("Build an H, the robot places the corners in any order", "the robot places the corners"),
        ("Build an H, both of them take part", "balance the work"),
    ],
)
def test_any_and_both_elsewhere_keep_their_reading(mission, means):
    assert means in meaning(mission)


@pytest.mark.parametrize(
    "mission",
    ["Build an H; the corners are shared", "Build an H, the corners are done by both", "Build an H, the top bar is split between them"],
)
def test_a_part_said_to_be_shared_is_asked_back(mission):
    """'the corners are shared' is no balance of the whole work: who places which blocks of the part is asked."""
    assert "Who places which blocks" in question(mission)


def test_the_work_shared_is_still_balanced():
    assert "balance the work" in meaning("Build an H, the work is shared")


@pytest.mark.parametrize(
    "mission",
    [
        "Build an H, the robot can place any block",
        "Build an H, the robot places any blocks it can reach",
        "Build an H, the robot may place any of the blocks",
    ],
)
def test_any_block_for_one_agent_is_asked_back(mission):
    """'the robot can place any block' is a permission or every block: asked, never 'only the robot' in silence."""
    assert "places every block ('only the robot')" in question(mission)


def test_no_block_at_all_stays_a_rule():
    assert "the robot places no blocks" in meaning("Build an H, the robot never places any block")


@pytest.mark.parametrize("mission", ["Build an H fast, I don't care who does it", "Build an H, I don't care who does it",
                                     "Build an H. I do not mind who does what"])
def test_the_writer_leaving_who_to_us_is_no_person(mission):
    """'I don't care who does it' was read as the writer (a person) doing it: only the human placed blocks."""
    assert not any("human" in m for m in meaning(mission))


@pytest.mark.parametrize(("mission", "means"), [
    # heldout22 control_world-4: agents counted as the subject of building are who builds, and 'together' says each
    # takes part
    ("Could the two people build an O together?", ["build the letter O", "only the human places blocks",
                                                   "balance the work", "with 2 people"]),
    ("Both people should build the O together", ["build the letter O", "only the human places blocks",
                                                 "balance the work", "with 2 people"]),
    ("the two humans build an L as a team", ["build the letter L", "only the human places blocks",
                                             "balance the work", "with 2 people"]),
    ("The two robots build a U", ["build the letter U", "only the robot places blocks", "with 2 arms"]),
    ("the 2 people should make a T", ["build the letter T", "only the human places blocks", "with 2 people"]),
    ("the two humans and the robot build an L together", ["build the letter L", "balance the work",
                                                          "with 2 people and 1 arm"]),
    ("The two people should not build the O", ["build the letter O", "only the robot places blocks", "with 2 people"]),
])
def test_agents_counted_as_who_builds_are_the_builders(mission, means):
    assert sorted(meaning(mission)) == sorted(means)


def test_a_team_led_by_with_is_no_subject():
    assert meaning("Build a U with two robots and one person") == ["build the letter U", "with 1 person and 2 arms"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["Robot is make the letter I and human is help him little",
                        "The robot makes the letter I and the human helps a little",
                        "Robot builds an I, human helps a bit", "Build an I, the robot does it and the person helps a little bit"]),
       st.sampled_from([", maximum two block.", ", at most two blocks", ", max 2 blocks"]))
def test_one_kind_helping_a_little_places_some_and_the_other_most(helped, limit):
    # heldout22 nonnative-7: the human helps (at least one block), a little (the robot places most), and the limit
    # said alone after it is the human's
    assert sorted(meaning(helped + limit)) == sorted([
        "build the letter I", "the human places at least 1 block", "the robot places most of the blocks",
        "the human places at most 2 blocks"])


@pytest.mark.parametrize(("mission", "means"), [
    ("Build an E; the person should help the robot", ["build the letter E", "the human places at least 1 block"]),
    ("Build an I; the human takes part", ["build the letter I", "the human places at least 1 block"]),
    ("Build an L; the arm can pitch in", ["build the letter L", "the robot places at least 1 block"]),
    ("Build an L, the human places the top bar, at most 2 blocks",
     ["build the letter L", "the human places the top bar", "the human places at most 2 blocks"]),
])
def test_one_agent_helping_takes_part(mission, means):
    assert meaning(mission) == means


def test_helping_beside_the_other_alone_is_no_share_of_the_rest():
    assert meaning("Build an L; the human doesn't help") == ["build the letter L", "only the robot places blocks"]


def test_a_limit_said_alone_after_a_comparison_is_the_subjects():
    # (heldout21 comparison-12: 'the robot' compared with is no subject; the limit is the human's)
    assert meaning("Build an L. The human should do more than the robot, but no more than three blocks.") == [
        "build the letter L", "the human places most of the blocks", "the human places at most 3 blocks"]


@pytest.mark.parametrize(("mission", "means"), [
    ("Build an A, and every one of the three robots should place at least one block",
     "the robot places at least 1 block"),
    ("Build an A, and each of the three robots should place at least one block", "the robot places at least 1 block"),
    ("Build an H; each of the two people places at most 4 blocks", "the human places at most 4 blocks"),
    ("Build a T. Every one of the robots must place at least 2 blocks", "the robot places at least 2 blocks"),
])
def test_each_of_a_counted_kind_of_agent_is_each_agent_of_it(mission, means):
    assert means in meaning(mission), mission


@pytest.mark.parametrize(("mission", "means"), [
    ("Please build me a Z, and the human shall only the corners make.", "the human places nothing but the corners"),
    ("Build a Z; the robot must the top bar place.", "the robot places the top bar"),
    ("Build an H. The person should the stem and the crossbar do.", "the human places the stem"),
    ("Build an L, the robot may not the corners touch.", "the robot never places the corners"),
])
def test_a_verb_said_last_after_a_modal_and_the_parts(mission, means):
    assert any(m.startswith(means) for m in meaning(mission)), (mission, meaning(mission))
