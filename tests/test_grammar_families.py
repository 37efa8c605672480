"""The offline grammar, family by family, in phrasings of our own composed by hypothesis: the
families the fourth held-out corpus found (objective wordings, labels and passive limits,
possessive jobs, negated orders, counted parts and colours that could attach two ways asked
back, bare placements, letters named side by side, unrelated extra requests refused)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_service.domain.world import default_world
from planner_service.errors import NotUnderstood
from planner_service.domain.targets import select_cells
from planner_service.grounding import ground
from planner_service.grounding.rules import assigned_cells, colour_of_cells as _colour_of_cells
from planner_service.interpret.grammar import parse_mission
from readings import meaning, question


GOALS = [("Build an L", "L"), ("Make a T", "T"), ("Could you build an E", "E"), ("I'd like an H", "H"),
         ("Assemble the letter F", "F")]
JOINS = ["; ", ". ", ", ", " and "]
AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the cobot"]}

FAST_FORMS = ["minimise the time it takes", "optimize for speed", "as quickly as you can", "minimize makespan",
              "in the shortest time", "focus on speed", "speed is the priority", "reduce the total build time",
              "keep the makespan minimal", "in as little time as possible", "as early as possible",
              "optimise for the shortest time", "prioritise speed", "minimise the overall duration"]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(JOINS), st.sampled_from(FAST_FORMS))
def test_time_as_the_objective_in_any_phrasing(goal, join, form):
    mission = f"{goal[0]}{join}{form}"
    assert meaning(mission) == [f"build the letter {goal[1]}", "as fast as possible"], mission
    assert not [w for w in parse_mission(mission).ignored if w in form], mission  # every word of it understood


LIMIT_FORMS = ["{A}: max {n} blocks", "{A}: at most {n}", "{A} - no more than {n} blocks", "{A} – {n} blocks max",
               "at most {n} blocks placed by {a}", "no more than {n} blocks should be done by {a}",
               "a maximum of {n} blocks may be placed by {a}"]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(LIMIT_FORMS), st.sampled_from(sorted(AGENTS)), st.sampled_from([1, 2, 3, 4]), st.data())
def test_limits_as_labels_and_in_the_passive(form, kind, n, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    word = data.draw(st.sampled_from([str(n), ["one", "two", "three", "four"][n - 1]]))
    mission = f"Build an E. {form.format(A=agent.capitalize(), a=agent, n=word)}"
    block = "block" if n == 1 else "blocks"
    assert meaning(mission) == ["build the letter E", f"the {kind} places at most {n} {block}"], mission


JOB_FORMS = ["{p} is {a}'s job", "{p} is {a}'s task", "{p} are {a}'s responsibility", "{a}'s job is {p}",
             "{p} goes to {a}", "{p} belongs to {a}", "{p} is up to {a}"]
PARTS = {"the stem": "the stem", "the corners": "the corners", "the foot": "the bottom bar",
         "the top row": "the top row"}


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(JOB_FORMS), st.sampled_from(sorted(AGENTS)), st.sampled_from(sorted(PARTS)),
       st.sampled_from(JOINS[:3]), st.data())
def test_whose_job_a_part_is(form, kind, part, join, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"Build an L{join}{form.format(p=part, a=agent)}"
    assert meaning(mission) == ["build the letter L", f"the {kind} places {PARTS[part]}"], mission


NEGATED_ORDERS = ["don't start {b} until {a} is finished", "do not begin {b} until {a} is complete",
                  "{b} must not come before {a}", "never place {b} before {a}", "{b} can't start until {a} is done",
                  "don't place {b} before {a} is done", "don't do {a} after {b}"]
T_PARTS = [("the top bar", "the top bar"), ("the stem", "the stem"), ("the crossbar", "the top bar"),
           ("the vertical stroke", "the vertical strokes")]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(NEGATED_ORDERS), st.sampled_from(T_PARTS), st.sampled_from(T_PARTS),
       st.sampled_from(JOINS[:3]))
def test_a_negated_order_is_the_other_way_round(form, a, b, join):
    if a[1] == b[1]:
        return
    mission = f"Build a T{join}{form.format(a=a[0], b=b[0])}"
    assert meaning(mission) == ["build the letter T", f"{a[1]} before {b[1]}"], mission


@pytest.mark.parametrize("mission,asks", [
    ("Build an L with one blue corner", "Which corner do you mean? The L has 3 corners"),
    ("Build an L with two red corners", "Which corners do you mean? The L has 3 corners"),
    ("Build an L; the human places two corners", "Which corners do you mean?"),
    ("Build an E; the robot places two bars", "Which bars do you mean? The E has 3 bars"),
    ("Build an F; the human places the three bars", "Which bars do you mean? The F has 2 bars"),
    ("Build an H, red on the left", "Do you mean the left of the H in red, or all of it in red"),
    ("Build an L, blue at the bottom", "Do you mean the bottom of the L in blue"),
    ("Build a T with green at the top", "Do you mean the top of the T in green"),
    ("Build a U with blue in the bottom left corner", "Do you mean the bottom left corner of the U in blue"),
])
def test_what_could_be_read_two_ways_is_asked_back(mission, asks):
    assert question(mission).startswith(asks)


@pytest.mark.parametrize("mission,means", [
    ("Build an E; the human places the three bars", ["build the letter E", "the human places the horizontal strokes"]),
    ("Build an H; the robot places the two legs", ["build the letter H", "the robot places the vertical strokes"]),
    ("Build an L in red on the left", ["build the letter L", "anchored left", "all blocks in red"]),
    ("Build a 3 in the bottom right corner in blue", ["build the digit 3", "anchored bottom right",
                                                      "all blocks in blue"]),
    ("Build an L; the human places fewer than half of the blocks", ["build the letter L",
                                                                    "the robot places most of the blocks"]),
])
def test_what_says_which_is_not_asked(mission, means):
    assert meaning(mission) == means


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(["top left", "top-right", "bottom left corner", "bottom right",
                                                "top left corner of the grid"]),
       st.sampled_from(["", " in red"]))
def test_a_corner_said_on_its_own_places_the_glyph(goal, corner, colour):
    mission = f"{goal[0]}{colour}, {corner}"
    anchor = corner.replace("-", " ").replace(" corner of the grid", "").replace(" corner", "")
    assert f"anchored {anchor}" in meaning(mission), mission


@pytest.mark.parametrize("edge", ["flush against the right edge", "up against the right wall", "pushed to the right",
                                  "aligned to the right", "against the right side"])
def test_a_glyph_against_an_edge(edge):
    assert meaning(f"Build an L {edge}") == ["build the letter L", "anchored right"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([("H", "I"), ("O", "K"), ("A", "B")]), st.sampled_from(["{x} and {y}", "an {x} and an {y}"]),
       st.sampled_from(["side by side", "next to each other", "beside each other", "next to one another"]),
       st.sampled_from(["Build", "Put", "Make"]))
def test_letters_named_side_by_side_are_one_word(pair, named, joined, verb):
    x, y = pair
    article = "an" if x in "AHO" else "a"
    mission = f"{verb} {named.format(x=x, y=y).replace('an ' + x, article + ' ' + x)} {joined}"
    mission = mission.replace("an B", "a B").replace("an K", "a K")
    assert meaning(mission) == [f"build the word {x}{y}"], mission


def test_letters_named_together_without_saying_so_are_asked_back():
    assert question("Build H and I").startswith("I build one thing at a time: the letter H or the letter I?")
    assert meaning("Build an L and I want it red") == ["build the letter L", "all blocks in red"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from([" and then ", " and also ", ", then ", " and after that "]),
       st.sampled_from(["clean the kitchen", "water the plants", "go to the shop", "order a pizza",
                        "wash the dishes", "book a meeting room", "walk the dog"]))
def test_an_unrelated_extra_request_is_refused(goal, join, extra):
    with pytest.raises(NotUnderstood) as err:
        parse_mission(f"{goal[0]}{join}{extra}")
    assert extra.split()[-1] in err.value.message and "I can build" in err.value.message


@pytest.mark.parametrize("mission", ["Build an L and thanks heaps", "Build an L and make it nice for the kids",
                                     "Build an L and then the robot does the stem"])
def test_a_polite_or_meaningful_tail_is_not_an_extra_request(mission):
    assert parse_mission(mission).goal is not None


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


# --- the fifth round's families (heldout5) ---------------------------------------------------------

SOCIAL = ["No pressure, take your time.", "Good luck everyone!", "I'm new here, so bear with me.", "Have a nice day!",
          "We've had a busy week.", "Best of luck!", "No rush, take it easy.", "Hope you're well."]
ERRANDS = ["Bake a cake.", "Please bake a cake.", "Do the dishes.", "Water the plants.", "Fly to the moon.",
           "Walk the dog."]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(SOCIAL), st.booleans())
def test_a_social_sentence_beside_a_request_is_ignored_and_listed(goal, social, before):
    mission = f"{social} {goal[0]}." if before else f"{goal[0]}. {social}"
    spec = parse_mission(mission)
    assert spec.meaning() == [f"build the letter {goal[1]}"], mission
    assert spec.ignored, mission  # said as ignored, so a misread can be caught


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(GOALS), st.sampled_from(ERRANDS))
def test_a_request_of_its_own_beside_the_goal_is_still_refused(goal, errand):
    with pytest.raises(NotUnderstood):
        parse_mission(f"{goal[0]}. {errand}")


EACH_FORMS = ["{a} and {b} may each place at most {n} blocks", "neither {a} nor {b} should place more than {n} blocks",
              "{a} and {b} should both place no more than {n} blocks", "{a} and {b} can each place up to {n} blocks"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(EACH_FORMS), st.sampled_from(AGENTS["robot"]), st.sampled_from(AGENTS["human"]),
       st.sampled_from([2, 3, 5]), st.booleans())
def test_a_limit_for_two_agents_applies_to_each(form, robot, human, n, robot_first):
    a, b = (robot, human) if robot_first else (human, robot)
    mission = f"Build an E; {form.format(a=a, b=b, n=n)}"
    assert sorted(meaning(mission)) == sorted(["build the letter E", f"the human places at most {n} blocks",
                                               f"the robot places at most {n} blocks"]), mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["Don't make {a} place more than {n}", "don't let {a} place more than {n} blocks",
                        "do not have {a} place more than {n} blocks"]),
       st.sampled_from(sorted(AGENTS)), st.sampled_from([1, 2, 4]), st.data())
def test_a_negated_causative_is_a_limit(form, kind, n, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    mission = f"Build an I. {form.format(a=agent, n=n).capitalize()}."
    who = "the human" if kind == "human" else "the robot"
    assert meaning(mission) == ["build the letter I", f"{who} places at most {n} block{'s' if n != 1 else ''}"], mission


@pytest.mark.parametrize("said", ["with zero blocks placed by {a}", "with no blocks placed by {a}"])
@pytest.mark.parametrize("kind", sorted(AGENTS))
def test_no_blocks_placed_by_an_agent_leaves_it_all_to_the_other(said, kind):
    other = "robot" if kind == "human" else "human"
    for agent in AGENTS[kind]:
        mission = f"Build an O {said.format(a=agent)}"
        assert meaning(mission) == ["build the letter O", f"only the {other} places blocks"], mission


@pytest.mark.parametrize("mission", ["Build a T but nobody may place any blocks", "Build an L; no one should place a single block",
                                     "Build a T; the robot and the human may each place at most 3 blocks"])
def test_limits_that_leave_too_few_blocks_are_refused_with_the_count(mission):
    from planner_service.errors import InfeasibleMission

    with pytest.raises(InfeasibleMission, match=r"needs \d+ blocks; the limits let the agents place at most \d+"):
        ground(parse_mission(mission), default_world())


@pytest.mark.parametrize("goal", ["T", "7", "L", "E", "2"])
@pytest.mark.parametrize("n", [2, 3, 4])
def test_a_limit_on_the_arm_moves_the_glyph_to_where_it_can_hold(goal, n):
    """The arm cannot reach some rows: the glyph goes where no more than n cells are the arm's alone."""
    from planner_service.errors import InfeasibleMission

    world = default_world()
    spec = parse_mission(f"Build the {'number' if goal.isdigit() else 'letter'} {goal}; the robot places at most {n} blocks")
    try:
        grounded = ground(spec, world)
    except InfeasibleMission as exc:
        assert "can be placed only by" in exc.message  # no position works: said with the count
        return
    humans = [a for a in world.agents if a.kind == "human"]
    only_robot = [c for c in grounded.target.cells if not any(a.reaches(world.grid.cell_center_m(c)) for a in humans)]
    assert len(only_robot) <= n


OPENERS = [("First, lay down {p}.", "first"), ("Before anything else, place {p}.", "first"),
           ("To begin with, {p}.", "first"), ("Finally, {p}.", "last"), ("Last of all, place {p}.", "last")]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(OPENERS), st.sampled_from([("the bottom row", "the bottom row"), ("the stem", "the stem"),
                                                  ("the foot", "the bottom bar")]))
def test_an_order_word_opening_a_sentence_before_a_comma(opener, part):
    form, where = opener
    mission = f"Build an L. {form.format(p=part[0])}"
    assert meaning(mission) == ["build the letter L", f"{part[1]} {where}"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["{c} on the {p}", "{c} for the {p}", "{c} along the {p}", "{c} in the {p}"]),
       st.sampled_from(["red", "blue"]), st.sampled_from(["left column", "top row", "bottom row"]))
def test_a_colour_with_a_part_after_a_preposition_colours_that_part(form, colour, part):
    mission = f"Build the letter E, {form.format(c=colour, p=part)}"
    assert meaning(mission) == ["build the letter E", f"the {part} in {colour}"], mission


@pytest.mark.parametrize("mission", ["Build an O with red corners and a blue bottom row",
                                     "Build an L with a red stem and a blue bottom row"])
def test_two_colours_on_shared_cells_are_asked_back(mission):
    from planner_service.errors import ClarificationNeeded

    with pytest.raises(ClarificationNeeded, match="which colour should"):
        ground(parse_mission(mission), default_world())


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


@pytest.mark.parametrize("said", ["a teeny tiny", "a super tiny", "an extra small", "an ultra small"])
def test_an_intensified_size_is_the_size(said):
    spec = parse_mission(f"make {said} T")
    assert spec.meaning() == ["build the letter T", "as small as fits"]


@pytest.mark.parametrize("mission", ["Spell a word for me", "Spell a word for us", "Build a letter of your choice",
                                     "Could you spell a word of your choosing?"])
def test_a_thing_to_build_left_unnamed_is_asked_back(mission):
    assert question(mission).startswith("Which")


@pytest.mark.parametrize("mission", ["The whole E has to be finished in 100 seconds",
                                     "The entire E must be done within 100 seconds"])
def test_the_whole_glyph_as_the_subject_is_the_goal(mission):
    assert meaning(mission) == ["build the letter E", "everything done within 100 s"]


@pytest.mark.parametrize("where,means", [("right at the top", "anchored top"), ("right in the middle", "centred"),
                                         ("just at the bottom", "anchored bottom")])
def test_an_intensified_place_is_the_place(where, means):
    spec = parse_mission(f"Build a T {where} of the grid")
    assert spec.meaning() == ["build the letter T", means]


# --- the sixth round's families (heldout7) ------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(st.sampled_from("BCDEFHKLNPTUXZ"),
       st.sampled_from([("in the top left corner", "anchored top left"), ("at the bottom of the grid", "anchored bottom"),
                        ("out of red blocks", "all blocks in red"), ("with the robot only", "only the robot places blocks"),
                        ("in blue", "all blocks in blue")]))
def test_a_glyph_opening_the_message_is_the_goal(letter, said):
    words, means = said
    assert meaning(f"{letter} {words}") == [f"build the letter {letter}", means]


@pytest.mark.parametrize("colour", ["red", "blue"])
@pytest.mark.parametrize("digit", ["3", "7"])
def test_a_digit_after_an_article_and_a_colour_is_the_goal_in_that_colour(colour, digit):
    assert meaning(f"A {colour} {digit} at the bottom") == [f"build the digit {digit}", "anchored bottom",
                                                            f"all blocks in {colour}"]


@pytest.mark.parametrize("count", ["one", "a single"])
def test_one_glyph_counts_the_glyph(count):
    assert meaning(f"I'd like {count} T, built by the robot only")[:2] == ["build the letter T",
                                                                           "only the robot places blocks"]


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(["whenever you get a sec", "when you get a second", "if you have a minute", "when you have a sec"]),
       st.sampled_from(GOALS))
def test_a_time_without_a_number_in_a_social_phrase_is_no_deadline(social, goal):
    opener, letter = goal
    assert meaning(f"{social}, {opener.lower()}") == [f"build the letter {letter}"]
    assert meaning(f"{opener}, you get 30 seconds")[1] == "everything done within 30 s"


@pytest.mark.parametrize("story", ["My daughter is learning her alphabet.", "Our kids are studying letters today.",
                                   "Her name starts with that letter.", "Thanking you in advance.",
                                   "You choose the colours.", "The colour is up to you."])
def test_a_story_or_a_free_choice_beside_a_request_asks_for_nothing(story):
    assert meaning(f"Build an E. {story}") == ["build the letter E"]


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


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["Nobody places more than {n} blocks", "neither agent may place more than {n} blocks",
                        "each agent places at most {n} blocks", "no one should place more than {n} blocks",
                        "neither of them may place more than {n}"]), st.integers(1, 9))
def test_a_limit_said_of_every_agent_caps_each_kind(form, n):
    blocks = "block" if n == 1 else "blocks"
    assert meaning(f"Build an H. {form.format(n=n)}.") == [
        "build the letter H", f"the human places at most {n} {blocks}", f"the robot places at most {n} {blocks}"]


@pytest.mark.parametrize("said", ["touching the top edge", "touching the top edge of the grid", "flush with the top edge",
                                  "lined up with the top side", "hugging the top edge"])
def test_the_glyph_against_an_edge_said_with_a_verb_is_anchored(said):
    assert meaning(f"Build an L {said}") == ["build the letter L", "anchored top"]


def test_touching_a_part_is_no_place():
    assert meaning("Build an L; don't let the robot touch the top") == ["build the letter L",
                                                                         "the robot never places the top row"]


@pytest.mark.parametrize("mission", ["Build a T with the robot on the left", "Build an H with the person at the top",
                                     "Build the L with red blocks on the left", "Build an L, blue blocks at the bottom"])
def test_a_place_after_an_agent_or_coloured_blocks_is_asked_back(mission):
    assert question(mission).startswith("Do you mean")


def test_the_stem_named_alone_is_its_whole_column():
    spec = parse_mission("T: the stem is for the human")
    assert spec.meaning() == ["build the letter T", "the human places the stem"]
    problem = ground(spec, default_world())
    target = problem.target
    column = {c for c in target.cells if c[0] == min(x for x, _ in target.cells) + 2}
    (rule, cells), = assigned_cells(spec, target)
    assert cells == column  # the junction with the top bar too

# The sixth round's families (heldout6): intensified places, parts an agent places and nothing else,
# limits kept to a number or said as 'placing no blocks', one of several parts ('a blue corner'),
# orders said of a part an agent was given, a letter's one bar named where it lies, labels with a
# job noun, nobody taking part.

@pytest.mark.parametrize("where,means", [("at the very top", "anchored top"), ("on the far left", "anchored left"),
                                         ("all the way at the bottom", "anchored bottom"),
                                         ("in the very far top right corner", "anchored top right"),
                                         ("at the extreme bottom", "anchored bottom"),
                                         ("right at the very top", "anchored top")])
def test_an_intensified_place_is_the_place_whatever_the_intensifier(where, means):
    assert meaning(f"Build a T {where} of the grid") == ["build the letter T", means]


def test_the_person_alone_at_the_very_top_is_refused_with_the_reach():
    from planner_service.errors import InfeasibleMission

    spec = parse_mission("The person builds an E by themselves at the very top of the grid")
    assert spec.meaning() == ["build the letter E", "anchored top", "only the human places blocks"]
    with pytest.raises(InfeasibleMission):
        ground(spec, default_world())


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["{a} places the bottom row and nothing else", "{a} places the bottom row, nothing more",
                        "{a} does the bottom row but nothing else", "{a} handles the bottom row and no other part"]),
       st.sampled_from(sorted(AGENTS)), st.data())
def test_a_part_and_nothing_else_is_that_part_only(form, kind, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    who = "robot" if kind == "robot" else "human"
    mission = f"Build a U; {form.format(a=agent)}"
    assert meaning(mission) == ["build the letter U", f"the {who} places the bottom row",
                                f"the {who} places nothing but the bottom row"], mission


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([("keep {a} to {n} blocks or fewer", 0), ("keep {a} to {n} blocks", 0),
                        ("limit {a} to {n} blocks or less", 0), ("{a} places {n} blocks or fewer", 0),
                        ("keep {a} under {n} blocks", 1), ("hold {a} below {n} blocks", 1)]),
       st.sampled_from(sorted(AGENTS)), st.sampled_from([3, 4, 5]), st.data())
def test_a_limit_kept_to_a_number(form, kind, n, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    who = "robot" if kind == "robot" else "human"
    mission = f"Build an L and {form[0].format(a=agent, n=n)}"
    assert meaning(mission) == ["build the letter L", f"the {who} places at most {n - form[1]} blocks"], mission


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(["with {a} placing no blocks at all", "with {a} placing zero blocks", "; {a} places no blocks",
                        "; {a} should place no blocks whatsoever", "; {a} places none of the blocks",
                        "; {a} does nothing"]),
       st.sampled_from(sorted(AGENTS)), st.data())
def test_an_agent_placing_no_blocks_leaves_everything_to_the_other(form, kind, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    other = "human" if kind == "robot" else "robot"
    mission = f"Build an O {form.format(a=agent)}"
    assert meaning(mission) == ["build the letter O", f"only the {other} places blocks"], mission


@pytest.mark.parametrize("mission,means", [("Build an L; the robot places no corners", "the robot never places the corners"),
                                           ("Build an L; the human places none of the corners",
                                            "the human never places the corners")])
def test_no_part_or_none_of_a_part_is_an_exclusion(mission, means):
    assert meaning(mission) == ["build the letter L", means]


@pytest.mark.parametrize("mission,pieces", [("Build an X with a blue corner", "The X has 4 corners"),
                                            ("Build an E with a red corner", "The E has 4 corners"),
                                            ("Build an L; the robot places a corner", "The L has 3 corners"),
                                            ("Build an E with a blue bar", "The E has 3 bars")])
def test_one_of_several_parts_is_asked_back(mission, pieces):
    assert pieces in question(mission)


@pytest.mark.parametrize("mission,means", [("Build an L with a red stem", "the stem in red"),
                                           ("Build a T with a blue bar", "the top bar in blue")])
def test_one_of_a_single_part_is_that_part(mission, means):
    assert meaning(mission)[1] == means


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from([("first", "the stem first"), ("last", "the stem last")]),
       st.sampled_from(["does", "places", "handles"]), st.data())
def test_an_order_said_of_a_part_an_agent_places(kind, when, verb, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    who = "robot" if kind == "robot" else "human"
    mission = f"Build an L; {agent} {verb} the stem {when[0]}"
    assert meaning(mission) == ["build the letter L", f"the {who} places the stem", when[1]], mission


@pytest.mark.parametrize("mission,means", [("Build an L; the corner blocks go in before anything else", "the corners first"),
                                           ("Build an L; the corners get put down first", "the corners first"),
                                           ("Build an L; the stem goes in last", "the stem last")])
def test_an_order_after_a_phrasal_verb(mission, means):
    assert meaning(mission) == ["build the letter L", means]


@pytest.mark.parametrize("letter,bar", [("H", "middle bar"), ("T", "top bar"), ("L", "bottom bar"), ("4", "middle bar")])
def test_a_letters_one_bar_is_named_where_it_lies(letter, bar):
    noun = "number" if letter.isdigit() else "letter"
    assert meaning(f"Build the {noun} {letter}; the robot places the bar")[1] == f"the robot places the {bar}"


@pytest.mark.parametrize("label", ["The robot's task:", "Robot's job:", "The robot's responsibility:"])
def test_a_label_with_a_job_noun(label):
    assert meaning(f"Build a T. {label} the top bar. The person's job: the rest.") == [
        "build the letter T", "the robot places the top bar", "the human places everything but the top bar"]


@pytest.mark.parametrize("mission", ["Build an L; neither the robot nor the human takes part",
                                     "Build an L but nobody takes part", "Build an L; no one should join in"])
def test_nobody_taking_part_is_refused(mission):
    from planner_service.errors import InfeasibleMission

    spec = parse_mission(mission)
    assert spec.meaning() == ["build the letter L", "the human places at most 0 blocks",
                              "the robot places at most 0 blocks"]
    with pytest.raises(InfeasibleMission):
        ground(spec, default_world())


@pytest.mark.parametrize("said", ["the worker", "a worker", "the workers"])
def test_a_worker_is_any_agent_so_a_rule_for_one_is_asked_back(said):
    spec = parse_mission(f"Build a T; {said} places the top bar")
    assert spec.clarification and "the human or the robot" in spec.clarification


@pytest.mark.parametrize("quantifier", ["No worker places more than", "Each worker places at most"])
def test_a_limit_said_of_every_worker_holds_for_every_agent(quantifier):
    spec = parse_mission(f"Build an L. {quantifier} 4 blocks.")
    assert sorted((r.agent_kind, r.max_blocks) for r in spec.rules) == [("human", 4), ("manipulator", 4)]


# --- the eighth round's families (heldout8) ------------------------------------------------------
# A story around the request, a glyph after an adjective with no verb, a part coloured with its glyph
# named, 'I mean' correcting what was just said, 'stays out of it', limits said with a bare count,
# elided or followed by parts, durations with fractions, a colour after parts an agent was given.

STORIES = ["ok so my daughter is obsessed with the letter {g} and I promised her we'd see one... can we just build a {g}? thx",
           "so my son is really into the letter {g} and I told him we'd see one, can you make a {g}? ty",
           "As part of today's lesson on shapes I would like my class to watch you build the letter {g}. Thank you so much.",
           "For our open day I would like the visitors to watch you build the letter {g}. Many thanks."]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(STORIES), st.sampled_from("BEHKLOTUZ"))
def test_a_story_around_a_request_asks_for_nothing_more(story, letter):
    assert meaning(story.format(g=letter)) == [f"build the letter {letter}"], story


@pytest.mark.parametrize("mission", ["As part of the lesson I promised the kids we would bake a cake. Build an L.",
                                     "my daughter loves the letter A and I promised her one, so please wash the car"])
def test_a_story_with_a_request_of_its_own_is_refused(mission):
    with pytest.raises(NotUnderstood):
        parse_mission(mission)


@pytest.mark.parametrize("mission", ["Build the letters H and I", "Build the letter H and I",
                                     "Build the letters H and I side by side"])
def test_letters_named_with_and_are_still_a_word(mission):
    assert meaning(mission) == ["build the word HI"]


BARE = [("{c} {g} in the bottom left corner", ["anchored bottom left", "all blocks in {c}"]),
        ("the biggest {g} you can do, {c} only", ["all blocks in {c}"]),
        ("largest {g} possible using only {c} blocks", ["all blocks in {c}"]),
        ("the tallest {g} you can make with the {c} ones", ["all blocks in {c}"]),
        ("the smallest {g} you can do", ["as small as fits"]),
        ("{g} in under a minute", ["everything done within 60 s"])]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(BARE), st.sampled_from("CEHLTXZ"), st.sampled_from(["red", "blue"]))
def test_a_glyph_after_an_adjective_with_no_verb_is_the_goal(form, letter, colour):
    said, means = form
    mission = said.format(g=letter, c=colour)
    assert meaning(mission) == [f"build the letter {letter}", *(m.format(c=colour) for m in means)], mission
    assert not parse_mission(mission).ignored, mission  # 'you can do', 'possible' say the size


@pytest.mark.parametrize("mission", ["the smallest A you can do", "red A in the top left corner"])
def test_a_capital_a_after_an_adjective_is_the_letter(mission):
    assert meaning(mission)[0] == "build the letter A"


def test_a_bare_thing_that_is_no_glyph_is_not_built():
    spec = parse_mission("the biggest cake you can bake")
    assert spec.goal is None and spec.clarification


PART_COLOURS = [("make {p} of the {g} {c}", "{m} in {c}"), ("paint {p} of the {g} {c}", "{m} in {c}"),
                ("{p} of the {g} in {c}", "{m} in {c}")]
T_OR_L = [("T", "the top bar", "the top bar"), ("T", "the stem", "the stem"), ("L", "the foot", "the bottom bar"),
          ("L", "the stem", "the stem")]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(PART_COLOURS), st.sampled_from(T_OR_L), st.sampled_from(["red", "blue"]))
def test_a_part_named_with_its_glyph_takes_the_colour(form, part, colour):
    said, means = form
    letter, p, m = part
    mission = said.format(p=p, g=letter, c=colour)
    assert meaning(mission) == [f"build the letter {letter}", means.format(m=m, c=colour)], mission


@pytest.mark.parametrize("rest", ["the rest red", "everything else red", "the rest in red"])
def test_the_rest_of_a_coloured_part_is_every_other_cell(rest):
    spec = parse_mission(f"the foot of the L in blue, {rest}")
    assert spec.meaning() == ["build the letter L", "the bottom bar in blue", "everything but the bottom bar in red"]
    grounded = ground(spec, default_world())  # 3 blue and 4 red of the 6 and 6: no colour runs short
    colours = _colour_of_cells(spec, grounded.target)
    foot = select_cells(spec.blocks[0].selector, grounded.target)
    assert foot and all(colours[c] == "blue" for c in foot)
    assert all(colours[c] == "red" for c in set(grounded.target.cells) - foot)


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


OUT_OF_IT = ["{a} stays out of it", "{a} keeps out of this one", "keep {a} out of it", "{a} should stay out of it"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(OUT_OF_IT), st.sampled_from(sorted(AGENTS)), st.sampled_from(JOINS[:3]), st.data())
def test_an_agent_out_of_it_leaves_everything_to_the_other(form, kind, join, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    other = "robot" if kind == "human" else "human"
    mission = f"Build an H{join}{form.format(a=agent)}"
    assert meaning(mission) == ["build the letter H", f"only the {other} places blocks"], mission


def test_out_of_a_part_is_an_exclusion():
    assert meaning("Build an L; keep the robot out of the top row")[1] == "the robot never places the top row"


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from([1, 2, 3]), st.sampled_from(["can only do", "may only place"]),
       st.data())
def test_a_bare_count_after_only_is_a_limit_not_a_digit(kind, n, verb, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    other = data.draw(st.sampled_from(AGENTS["robot" if kind == "human" else "human"]))
    mission = f"{agent} {verb} {n}, {other} does the rest. Build an I."
    block = "block" if n == 1 else "blocks"
    assert meaning(mission) == ["build the letter I", f"the {kind} places at most {n} {block}"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([2, 3, 4]), st.sampled_from([2, 3, 4]), st.sampled_from([" blocks", ""]))
def test_a_second_limit_elided_after_the_first_is_kept(n, m, unit):
    spec = parse_mission(f"Build an F and limit the arm to {n} blocks and the human to {m}{unit}")
    assert sorted((r.agent_kind, r.max_blocks) for r in spec.rules) == [("human", m), ("manipulator", n)]


def test_two_limits_the_glyph_cannot_meet_are_refused():
    from planner_service.errors import InfeasibleMission, InvalidMission

    spec = parse_mission("build an F and limit the arm to three blocks and the human to three")
    with pytest.raises((InfeasibleMission, InvalidMission)):
        ground(spec, default_world())


@pytest.mark.parametrize("letter,part", [("L", "all the corners"), ("H", "the corners")])
def test_parts_after_a_limit_are_the_same_agents_and_can_contradict_it(letter, part):
    from planner_service.errors import InfeasibleMission, InvalidMission

    spec = parse_mission(f"Build an {letter}; the person places at most 2 blocks and {part}")
    assert spec.meaning()[1:] == ["the human places at most 2 blocks", "the human places the corners"]
    with pytest.raises((InfeasibleMission, InvalidMission)):
        ground(spec, default_world())


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from([("one block", 1), ("two blocks", 2), ("3 blocks", 3)]),
       st.data())
def test_n_blocks_for_an_agent_is_a_limit(kind, count, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    said, n = count
    block = "block" if n == 1 else "blocks"
    assert meaning(f"Build a T; {said} for {agent}") == ["build the letter T", f"the {kind} places at most {n} {block}"]


DURATIONS = [("one and a half minutes", 90), ("a minute and a half", 90), ("half a minute", 30),
             ("two and a half minutes", 150), ("an hour and a quarter", 4500), ("three quarters of a minute", 45),
             ("a quarter of an hour", 900), ("2 and a half minutes", 150), ("one minute and a quarter", 75)]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(DURATIONS), st.sampled_from(["within", "in under", "in less than"]),
       st.sampled_from(GOALS))
def test_a_duration_with_a_fraction(duration, prep, goal):
    said, seconds = duration
    mission = f"{goal[0]} {prep} {said}"
    assert meaning(mission) == [f"build the letter {goal[1]}", f"everything done within {seconds} s"], mission


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from([("T", "the top bar", "the stem"), ("L", "the stem", "the foot"),
                                                        ("H", "the legs", "the crossbar")]),
       st.sampled_from(["red", "blue"]), st.data())
def test_a_colour_after_parts_an_agent_was_given_is_asked_back(kind, glyph, colour, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    letter, a, b = glyph
    asked = question(f"Build a {letter}, {agent} does {a} and {b} in {colour}")
    assert asked.startswith(f"Do you mean only {b} in {colour}")


@pytest.mark.parametrize("mission,means", [
    ("Build a T in red, the robot does the top bar and the stem",
     ["all blocks in red", "the robot places the top bar and the stem"]),
    ("Build a T, the robot does the stem in red", ["the stem in red", "the robot places the stem"]),
    ("Build an L; the stem and the foot in blue", ["the stem and the bottom bar in blue"])])
def test_a_colour_that_attaches_one_way_is_not_asked(mission, means):
    assert meaning(mission)[1:] == means
