"""Every case of the public mission corpus, through the CLI's JSON, checked by the corpus rules;
and other phrasings of the same requests, which must give the same kind of plan."""

from __future__ import annotations

import json

import pytest
from conftest import load_missions

from planner_service.cli import main
from planner_service.evaluation.rules import check_case

CASES = load_missions()
# Enough for every corpus case on 2 cores; figures for longer limits are in bench/.
SOLVER = ["--time-limit", "5", "--workers", "2", "--seed", "0"]
# The other phrasings are checked for the kind of plan they give, not its makespan: 2 s plans each of
# them (the HI runs to its limit), as in tests/test_eval.py.
PHRASING_SOLVER = ["--time-limit", "2", "--workers", "2", "--seed", "0"]


def run_plan(capsys, mission: str, args: list[str], solver: list[str] = SOLVER) -> tuple[int, dict]:
    code = main(["plan", mission, *args, *solver, "--json"])
    out = capsys.readouterr().out
    return code, json.loads(out)


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_public_mission(capsys, case):
    code, output = run_plan(capsys, case["mission"], case.get("args", []))
    problems = check_case(case["expect"], code, output)
    assert not problems, f"{case['mission']!r}: {problems}"
    if code == 0:
        assert output["adapter"] == "offline"
        assert output["prompt_version"]


PARAPHRASES = [
    ("please make an L on the grid", [], {"glyph": "L"}),
    ("I'd like a capital L", [], {"glyph": "L"}),
    ("Assemble the letter T", [], {"glyph": "T"}),
    ("draw a T in the centre of the grid", [], {"glyph": "T"}),
    ("Can you put together an H for me?", [], {"glyph": "H"}),
    ("Build the letter E with the robot only", [], {"glyph": "E", "only_kind": "manipulator"}),
    ("make an E without the human", [], {"glyph": "E", "only_kind": "manipulator"}),
    ("Build an F by hand, only the person places blocks", [], {"glyph": "F", "only_kind": "human"}),
    ("Build an F without the robot", [], {"glyph": "F", "only_kind": "human"}),
    ("Build the number seven", [], {"glyph": "7"}),
    ("Make the digit 1", [], {"glyph": "1"}),
    ("spell hi", ["--grid", "12x8", "--blocks", "30"], {"glyph": "HI"}),
    ("Write the word HI", ["--grid", "12x8", "--blocks", "30"], {"glyph": "HI"}),
    ("Build an L and let the human do the corners", [], {"glyph": "L", "kind_for": {"corners": "human"}}),
    ("Build an L. The corners should be placed by the person.", [], {"glyph": "L", "kind_for": {"corners": "human"}}),
    ("Build an L, vertical stroke first", [], {"glyph": "L", "order": [["left_column", "bottom_row"]]}),
    ("Build an L; begin with the stem", [], {"glyph": "L", "order": [["left_column", "bottom_row"]]}),
    ("Make a T and do the top bar first", [], {"glyph": "T", "order": [["top_row", "center_column"]]}),
    ("Build a T; the stem after the top bar", [], {"glyph": "T", "order": [["top_row", "center_column"]]}),
    ("Build an L, the human must not touch the top row", [], {"glyph": "L", "kind_for": {"top_row": "manipulator"}}),
    ("Build an L but don't let the human place the top", [], {"glyph": "L", "kind_for": {"top_row": "manipulator"}}),
    ("Build an E; at most 2 blocks for the human", [], {"glyph": "E", "max_for_kind": {"human": 2}}),
    ("Build an E, the person places no more than two blocks", [], {"glyph": "E", "max_for_kind": {"human": 2}}),
    ("Build a C quickly", [], {"glyph": "C"}),
    ("would you build X please", [], {"glyph": "X"}),
    ("Build a U", ["--robots", "2", "--humans", "1", "--blocks", "20"], {"glyph": "U", "uses_agents_at_least": 2}),
    ("Build the letter I", ["--grid", "5x5", "--blocks", "9"], {"glyph": "I"}),
    ("Make an M", ["--blocks", "4"], {"feasible": False}),
    ("Write HELLO", ["--grid", "6x6"], {"feasible": False}),
    ("Only the robot builds an L", ["--robots", "0"], {"feasible": False}),
    ("Fly to the moon", [], {"feasible": False}),
    ("make me a sandwich", [], {"feasible": False}),
    ("Make something cool", [], {"clarify": True}),
    ("Build a letter", [], {"clarify": True}),
    ("build", [], {"clarify": True}),
]


@pytest.mark.parametrize("mission,args,expect", PARAPHRASES, ids=[p[0] for p in PARAPHRASES])
def test_other_phrasings(capsys, mission, args, expect):
    code, output = run_plan(capsys, mission, args, PHRASING_SOLVER)
    problems = check_case(expect, code, output)
    assert not problems, f"{mission!r}: {problems}"
