"""The offline grammar on limits: labels and passives, limits said of several agents or of every agent, negated
causatives, counts before or after their limit, 'N blocks for an agent', limits the glyph cannot meet refused
with the count."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from readings import meaning, question

from planner_service.domain.world import default_world
from planner_service.grounding import ground
from planner_service.interpret.grammar import parse_mission

AGENTS = {"human": ["the human", "the person", "the operator", "the coworker"],
          "robot": ["the robot", "the arm", "the robot arm", "the cobot"]}

LIMIT_FORMS = ["{A}: max {n} blocks", "{A}: at most {n}", "{A} - no more than {n} blocks", "{A} – {n} blocks max",
               "at most {n} blocks placed by {a}", "no more than {n} blocks should be done by {a}",
               "a maximum of {n} blocks may be placed by {a}"]

EACH_FORMS = ["{a} and {b} may each place at most {n} blocks", "neither {a} nor {b} should place more than {n} blocks",
              "{a} and {b} should both place no more than {n} blocks", "{a} and {b} can each place up to {n} blocks"]

AGENTS_R10 = {"human": ["the human", "the person", "the operator"], "robot": ["the robot", "the arm", "the robot arm"]}

ROBOTS = ["the robot", "the arm", "the robot arm"]

HUMANS = ["the human", "the person", "the operator"]

KIND = {"robot": ROBOTS, "human": HUMANS}


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(LIMIT_FORMS), st.sampled_from(sorted(AGENTS)), st.sampled_from([1, 2, 3, 4]), st.data())
def test_limits_as_labels_and_in_the_passive(form, kind, n, data):
    agent = data.draw(st.sampled_from(AGENTS[kind]))
    word = data.draw(st.sampled_from([str(n), ["one", "two", "three", "four"][n - 1]]))
    mission = f"Build an E. {form.format(A=agent.capitalize(), a=agent, n=word)}"
    block = "block" if n == 1 else "blocks"
    assert meaning(mission) == ["build the letter E", f"the {kind} places at most {n} {block}"], mission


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


@pytest.mark.parametrize("count", ["one", "a single"])
def test_one_glyph_counts_the_glyph(count):
    assert meaning(f"I'd like {count} T, built by the robot only")[:2] == ["build the letter T",
                                                                           "only the robot places blocks"]


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["Nobody places more than {n} blocks", "neither agent may place more than {n} blocks",
                        "each agent places at most {n} blocks", "no one should place more than {n} blocks",
                        "neither of them may place more than {n}"]), st.integers(1, 9))
def test_a_limit_said_of_every_agent_caps_each_kind(form, n):
    blocks = "block" if n == 1 else "blocks"
    assert meaning(f"Build an H. {form.format(n=n)}.") == [
        "build the letter H", f"the human places at most {n} {blocks}", f"the robot places at most {n} {blocks}"]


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


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(sorted(AGENTS_R10)), st.data(), st.sampled_from([(1, "one block"), (2, "two blocks"),
                                                                    (3, "3 blocks")]),
       st.sampled_from(["gets to place just", "gets to place only", "has to place at most"]))
def test_an_agent_who_gets_to_place_n_blocks(kind, data, count, form):
    agent = data.draw(st.sampled_from(AGENTS_R10[kind]))
    mission = f"{agent.capitalize()} {form} {count[1]}. Build a C."
    block = "block" if count[0] == 1 else "blocks"
    assert meaning(mission) == ["build the letter C", f"the {kind} places at most {count[0]} {block}"], mission


@pytest.mark.parametrize("mission,asks", [("Build an O; the robot places two corners", "The O has 4 corners"),
                                          ("Build an L; the human places two corners", "The L has 3 corners")])
def test_a_count_that_is_not_all_the_corners_is_still_asked_back(mission, asks):
    assert asks in question(mission)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(AGENTS_R10)), st.sampled_from(["shoud not", "should not", "shuold not"]),
       st.sampled_from(["more then", "more than"]), st.sampled_from(["bloks", "blocks", "blcoks"]),
       st.sampled_from([2, 3, 4]))
def test_typos_of_small_words_in_a_limit(kind, should, than, blocks, n):
    agent = AGENTS_R10[kind][0]
    mission = f"Make the leter C, {agent} {should} place {than} {n} {blocks}"
    assert meaning(mission) == ["build the letter C", f"the {kind} places at most {n} blocks"], mission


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


@pytest.mark.parametrize("mission, means", [
    ("max robot=2. letter: H", ["build the letter H", "the robot places at most 2 blocks"]),
    ("E, 90 s max", ["build the letter E", "everything done within 90 s"]),
    ("build H, the robot must place not more of 3 blocks", ["build the letter H", "the robot places at most 3 blocks"]),
])
def test_limits_as_signs_after_a_time_and_as_non_native_speakers_say_them(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, limit", [
    ("Letter P. Cap: human 3 blocks", "the human places at most 3 blocks"),
    ("Max - arm 5 blocks. Build an H", "the robot places at most 5 blocks"),
    ("Build a U, person 2 blocks max", "the human places at most 2 blocks")])
def test_an_agent_and_a_count_under_a_limit_header_or_before_max_is_a_limit(mission, limit):
    # issue 20 round 16: 'Limit: robot 4 blocks' says the limit in its header
    assert limit in meaning(mission)


def test_an_agent_and_a_count_with_nothing_that_says_a_limit_is_asked_back():
    assert "at most 4 blocks" in question("Letter J. robot 4 blocks")


@pytest.mark.parametrize("mission, limit", [
    ("Build an E, the robot keeps it below 5 blocks", "the robot places at most 4 blocks"),
    ("Build an E; the person keeps to 3 blocks", "the human places at most 3 blocks")])
def test_an_agent_that_keeps_its_own_count_under_a_number_is_limited(mission, limit):
    assert limit in meaning(mission)


@pytest.mark.parametrize("mission, seconds", [("7 / 90s", 90), ("H. 2 minutes.", 120), ("T / 45 s / robot only", 45),
                                              ("Build an L, 30 seconds", 30)])
def test_a_time_said_as_a_fragment_of_its_own_is_the_time_limit(mission, seconds):
    spec = parse_mission(mission)
    assert f"everything done within {seconds} s" in spec.meaning() and not spec.ignored, mission


@pytest.mark.parametrize("mission, means", [
    ("Build a U, with the person placing the bottom row and at most 4 blocks in total",
     ["build the letter U", "the human places at most 4 blocks", "the human places the bottom row"]),
    ("Build an L, the robot does the corners and no more than 6 blocks",
     ["build the letter L", "the robot places at most 6 blocks", "the robot places the corners"]),
    ("Build an E; the human places the stem and fewer than 5 blocks overall",
     ["build the letter E", "the human places at most 4 blocks", "the human places the stem"]),
])
def test_a_limit_joined_to_the_part_an_agent_places(mission, means):
    # issue 20 round 19: "... placing the bottom row and at most 4 blocks in total": the same agent's limit
    spec = parse_mission(mission)
    assert spec.meaning() == means and not spec.ignored, (mission, spec.understood())


@pytest.mark.parametrize("tail", ["in total", "overall", "in all", "altogether"])
def test_in_total_after_a_limit_is_part_of_it(tail):
    spec = parse_mission(f"Build a U; the person places at most 4 blocks {tail}")
    assert spec.meaning() == ["build the letter U", "the human places at most 4 blocks"] and not spec.ignored


@pytest.mark.parametrize("mission, means", [
    # a verb of building as the verb of a limit, and 'maximal' as 'maximum'
    ("Build a L, the human builds at most 3 blocks", ["build the letter L", "the human places at most 3 blocks"]),
    ("Build a T; the robot makes maximal 2 blocks", ["build the letter T", "the robot places at most 2 blocks"]),
    ("I want an H and the person make maximal 4 pieces", ["build the letter H", "the human places at most 4 blocks"]),
])
def test_a_limit_said_with_a_verb_of_building(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["O, at least 2 agents", "Build an H, min 2 agents", "H, two agents minimum",
                                     "`T`, 2 agents min"])
def test_a_least_number_of_agents_makes_both_take_part(mission):
    assert meaning(mission)[1:] == ["balance the work"]


@pytest.mark.parametrize("mission, means", [
    # issue 20 round 21: a form's label with the limit said first, then whose it is; 'key=value' as 'key: value'
    ("Letter: T\nMax for the robot: 2 blocks", ["build the letter T", "the robot places at most 2 blocks"]),
    ("Goal: H. max person: 3", ["build the letter H", "the human places at most 3 blocks"]),
    ("glyph=7; robot max=3", ["build the digit 7", "the robot places at most 3 blocks"]),
    ("letter=E; who=robot", ["build the letter E", "only the robot places blocks"]),
])
def test_limit_labels_in_either_order_and_key_value_pairs(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission, means", [
    ("The operator is new, so keep her under 3 blocks. Build an L.", ["build the letter L", "the human places at most 2 blocks"]),
    ("The person is new here; keep them to 2 blocks at most. Build an X.", ["build the letter X", "the human places at most 2 blocks"]),
])
def test_keep_them_to_a_count_is_a_limit_for_the_agent_named_before(mission, means):
    assert meaning(mission) == means


@pytest.mark.parametrize("mission", ["Build an H and keep them to 2 blocks", "Build an L. Keep it to 3 blocks."])
def test_keep_to_a_count_for_no_agent_named_is_asked(mission):
    question(mission)


LEAST_FORMS = ["{a} places at least {n} blocks", "{a} should place no fewer than {n} blocks",
               "{a} places a minimum of {n} blocks", "{a} places {n} blocks or more", "at least {n} blocks for {a}",
               "a minimum of {n} blocks by {a}", "{a} has to do at least {n} blocks"]

LEAST_EACH_FORMS = ["{a} and {b} should each place at least {n} blocks", "{a} and {b} place at least {n} blocks apiece",
                    "each of them places at least {n} blocks", "both agents place at least {n} blocks",
                    "at least {n} blocks each", "no fewer than {n} blocks per agent",
                    "every agent places {n} blocks or more", "a minimum of {n} blocks for each of them",
                    "{a} and {b} both place at least {n} blocks"]

LEAST_KIND = {"human": "the human places at least {n} block{s}", "robot": "the robot places at least {n} block{s}"}


def _least(kind: str, n: int) -> str:
    return LEAST_KIND[kind].format(n=n, s="s" if n != 1 else "")


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(LEAST_FORMS), st.sampled_from(sorted(KIND)), st.sampled_from([1, 2, 3]), st.data())
def test_a_least_count_for_an_agent_is_a_least_count_never_a_cap(form, kind, n, data):
    agent = data.draw(st.sampled_from(KIND[kind]))
    word = data.draw(st.sampled_from([str(n), ["one", "two", "three"][n - 1]]))
    glyph = data.draw(st.sampled_from(["L", "T", "X", "H"]))
    assert meaning(f"Build an {glyph}; {form.format(a=agent, n=word)}") == [f"build the letter {glyph}", _least(kind, n)]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(LEAST_EACH_FORMS), st.sampled_from(ROBOTS), st.sampled_from(HUMANS), st.sampled_from([2, 3]),
       st.booleans())
def test_a_least_count_for_each_agent_is_one_for_every_kind(form, robot, human, n, robot_first):
    a, b = (robot, human) if robot_first else (human, robot)
    said = form.format(a=a, b=b, n=n)
    means = meaning(f"Build an X; {said}")
    assert sorted(means) == sorted(["build the letter X", _least("human", n), _least("robot", n)]), said


@pytest.mark.parametrize("mission, glyph, least", [
    ("Build an X; the robot and the human should each place at least 3 blocks.", "X", {"human": 3, "manipulator": 3}),
    ("Build an L; the robot places at least 6 blocks", "L", {"manipulator": 6}),
    ("Build a T; at least 4 blocks for the person", "T", {"human": 4}),
])
def test_the_plan_holds_a_least_count_as_a_cap_on_the_others(capsys, mission, glyph, least):
    """The judge's own check on the plan: each other kind places at most the glyph's blocks less the least count."""
    import json

    from planner_service.cli import main
    from planner_service.evaluation.rules import check_case

    code = main(["plan", mission, "--time-limit", "3", "--workers", "2", "--seed", "0", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out
    cells = len(out["target_cells"])
    other = {"human": "manipulator", "manipulator": "human"}
    expect = {"glyph": glyph, "max_for_kind": {other[kind]: cells - n for kind, n in least.items()}}
    assert not check_case(expect, code, out)


@pytest.mark.parametrize("mission, says", [
    ("Build an L; the human places at least 12 blocks", "needs only 7 blocks"),
    ("Build an L; only the robot places blocks and the human places at least 2 blocks", "can be placed only by"),
])
def test_a_least_count_no_plan_can_keep_is_refused(mission, says):
    from planner_service.errors import InfeasibleMission

    with pytest.raises(InfeasibleMission, match=says):
        ground(parse_mission(mission), default_world())


@pytest.mark.parametrize("mission", ["Build an L. max: 3", "Build a T. Limit = 4", "Build an H. cap: 2"])
def test_a_limit_label_with_no_agent_is_asked_never_ignored(mission):
    assert "I'm not sure what" in question(mission)


@pytest.mark.parametrize("said", ["the human's share should be one third at most", "the robot's share is at most half",
                                  "the human's share should be at most a third"])
def test_an_agents_share_said_as_a_noun_is_asked_never_planned_as_balance(said):
    question(f"Build the letter U; {said}")


@pytest.mark.parametrize("mission, robot, human", [
    ("robot 60%, human 40%, letter H", "60%", "40%"),
    ("letter H. robot: 60%, human: 40%", "60%", "40%"),
    ("Build an H, the robot 30 %", "30%", "70%"),
    ("H / arm two thirds", "two thirds", "a third"),
])
def test_a_share_said_as_a_label(mission, robot, human):
    """An agent and a share with no verb ('robot: 60%'): that share, the other kind the rest."""
    means = meaning(mission)
    assert f"the robot places at most {robot} of the blocks" in means and \
        f"the human places at most {human} of the blocks" in means, means


@pytest.mark.parametrize("mission, limit", [
    ("Build a C. Neither should place more than 6.", 6),
    ("Build a C. Both place at most 6 blocks.", 6),
    ("Build a C; each may place at most 5 blocks", 5),
    ("Build an H, neither may place more than 7 blocks", 7),
])
def test_a_limit_said_of_neither_both_or_each_alone(mission, limit):
    """'neither should place more than 6': the quantifier alone is the subject, meaning both agents."""
    assert meaning(mission)[1:] == [f"the human places at most {limit} blocks", f"the robot places at most {limit} blocks"]


@pytest.mark.parametrize("mission, means", [
    ("Build an L; the human places no more than 2 blocks and none of the corners",
     ["the human places at most 2 blocks", "the human never places the corners"]),
    ("Build an H; the robot places at most 5 blocks and no corners",
     ["the robot places at most 5 blocks", "the robot never places the corners"]),
    ("Build a T, the person does at most 3 blocks and none of the top bar",
     ["the human places at most 3 blocks", "the human never places the top bar"]),
    ("Build an L; the human places 2 blocks at most and none of the foot",
     ["the human places at most 2 blocks", "the human never places the bottom bar"]),
])
def test_a_limit_and_a_negated_part_of_the_same_agent(mission, means):
    """'... at most 2 blocks and none of the corners': the parts after 'and none of' the same agent never places."""
    assert meaning(mission)[1:] == means


@pytest.mark.parametrize("mission, means", [
    ("Build for me one T, but the person he does not put more of three blocks.", "the human places at most 3 blocks"),
    ("Build a T, the person does not place more than 3 blocks.", "the human places at most 3 blocks"),
    ("Build an H; the human did not do more than 2 blocks", "the human places at most 2 blocks"),
    ("Build an H; the human she can place at most 3 blocks", "the human places at most 3 blocks"),
    ("Build an L, the robot it places less of 5 blocks", "the robot places at most 4 blocks"),
])
def test_a_limit_in_a_learners_words(mission, means):
    """'does not' said apart is one negation as 'doesn't' is; 'the person he ...' takes the subject up again; 'more
    of three' is 'more than three'."""
    assert meaning(mission)[1:] == [means]


@pytest.mark.parametrize("mission, means", [
    ("Build an H, robot >= 8", "the robot places at least 8 blocks"),
    ("Build an H, robot ≥ 8", "the robot places at least 8 blocks"),
    ("Build an H, robot at least 8", "the robot places at least 8 blocks"),
    ("Build an H. Robot: at least 8", "the robot places at least 8 blocks"),
    ("Build an H, robot: 8 or more", "the robot places at least 8 blocks"),
    ("Build an H, human 3 blocks or more", "the human places at least 3 blocks"),
])
def test_a_least_count_said_as_a_label_or_a_fragment(mission, means):
    """The fragments caps are read in ('human max 3', 'Human: 3 max'), said of a least count; they were asked back
    with the opposite reading offered ('at most 8')."""
    assert meaning(mission) == ["build the letter H", means]


@pytest.mark.parametrize("mission, who", [
    ("Build an H, the robot places more than 8 blocks", "the robot places at least 9 blocks"),
    ("Build an H; the person should place more than 2", "the human places at least 3 blocks"),
    ("Build an H, robot > 8", "the robot places at least 9 blocks"),
    ("Build an H, robot more than 8", "the robot places at least 9 blocks"),
])
def test_more_than_a_count_is_a_least_count_one_above_it(mission, who):
    assert meaning(mission) == ["build the letter H", who]


@pytest.mark.parametrize("mission, who, n", [
    ("Build an L, the robot places exactly 3 blocks", "robot", 3),
    ("Build an L, the human does precisely 2 blocks", "human", 2),
    ("Build an L, exactly 3 blocks for the robot", "robot", 3),
])
def test_an_exact_count_is_at_most_and_at_least_it(mission, who, n):
    """'exactly' was filler: 'exactly 3' read as 'at most 3', the rest ignored."""
    assert meaning(mission) == ["build the letter L", f"the {who} places at most {n} blocks",
                                f"the {who} places at least {n} blocks"]


@pytest.mark.parametrize("mission", ["Build an L, between 3 and 5 blocks for the robot",
                                     "Build an L; between 3 and 5 blocks for the robot, please"])
def test_a_range_of_blocks_is_no_distance(mission):
    """'between 3 and 5 blocks for the robot' was read as a person and an arm kept 3 cells apart."""
    assert meaning(mission) == ["build the letter L", "the robot places at most 5 blocks",
                                "the robot places at least 3 blocks"]


@pytest.mark.parametrize("mission, span", [("Build an L, exactly 3 blocks", "'exactly 3"),
                                           ("Build an L, the robot places between 3 and 5 blocks", "between 3 and 5")])
def test_an_exact_count_or_a_range_no_rule_reads_is_asked(mission, span):
    assert span in question(mission)


@pytest.mark.parametrize("mission", ["Build a K, with the human placing under a quarter of the blocks",
                                     "Build a K, the human places under a quarter of the blocks",
                                     "Build a K, the human places below a quarter of the blocks"])
def test_under_a_share_is_fewer_than_it(mission):
    assert meaning(mission) == ["build the letter K", "the human places fewer than a quarter of the blocks"]


def test_never_the_parts_after_a_limit_is_a_part_never_placed():
    assert meaning("Build an L; the human places at most 2 blocks and never the corners") == [
        "build the letter L", "the human places at most 2 blocks", "the human never places the corners"]
