"""A share of the blocks ('no more than half of the blocks for the person'): read as a share rule by
the grammar, in every form a limit takes, and counted by grounding on the glyph it picked, so the
plan (re-checked by the independent checker and the corpus rules) holds it whatever the glyph's size."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner_service.cli import main
from planner_service.domain.spec import MissionSpec, MostRule, ShareRule
from planner_service.evaluation.rules import check_case
from planner_service.interpret.grammar import parse_mission
from tests.readings import question

SOLVER = ["--time-limit", "3", "--workers", "2", "--seed", "0"]
SHARES = {"half": 1 / 2, "a third": 1 / 3, "two thirds": 2 / 3, "a quarter": 1 / 4, "one quarter": 1 / 4,
          "three quarters": 3 / 4, "40%": 0.4, "25 percent": 0.25}
AT_MOST = ["at most", "no more than", "not more than", "max", "a maximum of"]
FEWER = ["fewer than", "less than"]
AGENTS = {"the robot": "manipulator", "the arm": "manipulator", "the person": "human", "the human": "human"}
OTHER = {"manipulator": "human", "human": "manipulator"}
GLYPHS = ["L", "T", "H", "E", "F", "U"]


def share_rules(mission: str) -> list[ShareRule | MostRule]:
    spec = parse_mission(mission)
    assert spec.goal is not None, f"{mission!r} asked back: {spec.clarification}"
    return [r for r in spec.rules if isinstance(r, (ShareRule, MostRule))]


def forms(agent: str, bound: str, share: str) -> list[str]:
    return [f"{agent} places {bound} {share} of the blocks", f"{bound} {share} of the blocks for {agent}",
            f"{agent} should do {bound} {share} of the work", f"with {agent} placing {bound} {share} of them"]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(GLYPHS), st.sampled_from(sorted(AGENTS)), st.sampled_from(AT_MOST + FEWER),
       st.sampled_from(sorted(SHARES)), st.integers(0, 3), st.sampled_from(["; ", ", ", ". "]))
def test_a_share_of_the_blocks_is_a_share_rule_in_every_form_of_a_limit(glyph, agent, bound, share, form, sep):
    mission = f"Build the letter {glyph}{sep}{forms(agent, bound, share)[form]}"
    rules = share_rules(mission)
    fewer, kind = bound in FEWER, AGENTS[agent]
    if fewer and SHARES[share] == 0.5:
        assert rules == [MostRule(agent_kind=OTHER[kind], source=rules[0].source)], mission  # exact with two kinds
    else:
        assert len(rules) == 1 and isinstance(rules[0], ShareRule), mission
        assert rules[0].agent_kind == kind and math.isclose(rules[0].max_share, SHARES[share]), mission
        assert rules[0].strict == fewer, mission


@settings(max_examples=30, deadline=None)
@given(st.sampled_from(sorted(AGENTS)), st.sampled_from(sorted(SHARES)), st.sampled_from(["at least", "more than"]))
def test_at_least_or_more_than_a_share_is_the_other_kinds_share_of_the_rest(agent, share, bound):
    rules = share_rules(f"Build an H; {agent} places {bound} {share} of the blocks")
    kind = AGENTS[agent]
    if bound == "more than" and SHARES[share] == 0.5:
        assert [type(r) for r in rules] == [MostRule] and rules[0].agent_kind == kind
    else:
        assert len(rules) == 1 and rules[0].agent_kind == OTHER[kind]
        assert math.isclose(rules[0].max_share, 1 - SHARES[share]) and rules[0].strict == (bound == "more than")


def test_a_share_said_of_two_agents_holds_for_each_and_limit_to_a_share_is_one():
    rules = share_rules("Build an H, the robot and the human may each place at most half of the blocks")
    assert sorted(r.agent_kind for r in rules) == ["human", "manipulator"]
    assert all(isinstance(r, ShareRule) and r.max_share == 0.5 for r in rules)
    rules = share_rules("Build a T and limit the arm to a third of the blocks")
    assert rules == [ShareRule(agent_kind="manipulator", max_share=1 / 3, source=rules[0].source)]


def test_a_count_stays_a_count_and_a_share_that_is_no_share_is_asked_back():
    spec = parse_mission("Build a T; the person places at most 2 blocks")
    assert spec.meaning()[-1] == "the human places at most 2 blocks"
    assert "not a share I can plan" in question("Build a T; the person places at most 150% of the blocks")


@given(st.integers(1, 200), st.sampled_from(sorted(SHARES.values())), st.booleans())
def test_a_share_comes_to_the_most_blocks_within_it(n, share, strict):
    rule = ShareRule(agent_kind="human", max_share=share, strict=strict)
    k = rule.max_blocks(n)
    exact = share * n
    if strict:  # the most blocks below the share (none when the share is under one block)
        assert (k < exact - 1e-9 or k == 0) and k + 1 >= exact - 1e-9
    else:
        assert k <= exact + 1e-9 < k + 1


def test_share_rules_round_trip_through_json_the_way_an_llm_writes_them():
    text = ('{"goal": {"type": "glyph", "text": "L"}, "rules": [{"type": "share", "agent_kind": "human", '
            '"max_share": 0.5}]}')
    spec = MissionSpec.model_validate_json(text)
    assert spec.rules == [ShareRule(agent_kind="human", max_share=0.5)]
    assert MissionSpec.model_validate(json.loads(spec.model_dump_json())) == spec
    with pytest.raises(ValueError):
        MissionSpec.model_validate({"goal": {"type": "glyph", "text": "L"},
                                    "rules": [{"type": "share", "agent_kind": "human", "max_share": 1.5}]})


@pytest.mark.parametrize("mission,args,kind,cells,blocks", [
    ("Build an L; the person places no more than half of the blocks", [], "human", 11, 5),
    ("Build the letter L; the person places no more than half of the blocks", ["--blocks", "8"], "human", 7, 3),
    ("Build a T, limit the arm to a third of the blocks", [], "manipulator", 11, 3),
    ("Build an E; the human does fewer than a quarter of the work", [], "human", 11, 2),
])
def test_the_plan_counts_the_share_on_the_glyph_it_picked(capsys, mission, args, kind, cells, blocks):
    code = main(["plan", mission, *args, *SOLVER, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out
    assert len(out["target_cells"]) == cells
    assert not check_case({"max_for_kind": {kind: blocks}}, code, out)
    limits = [c for c in out["problem"]["constraints"] if f"({blocks} of {cells})" in c["description"]]
    assert len(limits) == 1 and limits[0]["max_tasks"] == blocks, out["problem"]["constraints"]


def test_a_share_no_plan_can_keep_is_refused_with_the_count(capsys):
    code = main(["plan", "Build an H, the robot and the human each place at most half of the blocks", *SOLVER, "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code != 0 and out["error"]["kind"] == "infeasible"
    assert "(5 of 11)" in out["error"]["message"] and "at most 10" in out["error"]["message"]
