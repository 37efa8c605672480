"""Understanding, end to end: what was understood in `tessera plan --json` and in the chat reply,
numbers out of range as clean errors, the glyph size from the blocks the rules allow, physical
explanations of a block shortfall, and plans for orders and assignments over parts that share cells
(every schedule re-checked by the independent checker and the corpus rules)."""

from __future__ import annotations

import json
from datetime import timedelta

import pytest
from fastapi.testclient import TestClient
from hypothesis import given, settings
from hypothesis import strategies as st

import cp_models as cp
from agents.bus import InMemoryBus
from planner_service.cli import main
from planner_service.domain.spec import MissionSpec
from planner_service.domain.world import default_world
from planner_service.errors import MissionError
from planner_service.evaluation.rules import check_case, select
from planner_service.interpret.conversation import classify, merge_followup
from planner_service.pipeline import plan as plan_mission
from planner_service.service.app import create_app
from planner_service.settings import Settings

SOLVER = ["--time-limit", "3", "--workers", "2", "--seed", "0"]
HOSTILE = [
    ("Build the letter E; the human places at most 10000000000000000000000000 blocks", "from 0 to 4096"),
    ("Build the letter L within 100000000000000000000 seconds", "at most 86400 s"),
    ("Build the letter L within 0 seconds", "more than 0 s"),
    ("Build the letter L within -5 seconds", "more than 0 s"),
    ("Build the letter L with 1000 robots", "at most 64 agents"),
    ("Spell ABCDEFGHIJKLMNOPQRST", "at most 16 characters"),
]


def plan(capsys, mission: str, *args: str) -> tuple[int, dict]:
    code = main(["plan", mission, *args, *SOLVER, "--json"])
    return code, json.loads(capsys.readouterr().out)


def test_the_plan_says_what_was_understood_and_what_was_ignored(capsys):
    code, out = plan(capsys, "Hey, please build the letter L within the grid; the human places the corners, thanks")
    assert code == 0
    assert out["understood"] == ["build the letter L", "the human places the corners",
                                 "read 'within the grid' as 'on the grid, where the glyph always is'",
                                 "ignored 'Hey', 'please', 'thanks'"]
    assert out["spec"]["ignored"] == ["Hey", "please", "thanks"]  # 'within the grid' is understood (issue 20)
    assert not check_case({"glyph": "L", "kind_for": {"corners": "human"}}, code, out)


@pytest.mark.parametrize("mission,says", HOSTILE)
def test_numbers_out_of_range_are_invalid_missions_with_exit_2(capsys, mission, says):
    code, out = plan(capsys, mission)
    assert code == 2 and out["error"]["kind"] == "invalid" and says in out["error"]["message"]


def test_the_chat_reply_says_what_was_understood_and_hostile_numbers_get_a_clear_answer(tmp_path):
    settings = Settings(db_path=tmp_path / "tessera.db", time_limit_s=3)
    with TestClient(create_app(settings, bus=InMemoryBus(InMemoryBus.Hub()), world=default_world())) as client:
        r = client.post("/v1/chat", json={"message": "Please build an L and let the robot do the stem"})
        assert r.status_code == 200
        assert "I understood: build the letter L; the robot places the stem; ignored 'Please'." in r.json()["reply"]
        for mission, says in HOSTILE:
            r = client.post("/v1/chat", json={"message": mission})
            assert r.status_code == 200 and r.json()["error"]["kind"] == "invalid", r.text
            assert says in r.json()["reply"]


def test_the_glyph_size_comes_from_the_blocks_the_rules_allow(capsys):
    world = ["--grid", "12x8", "--blocks", "30"]
    code, free = plan(capsys, "Spell HI", *world)
    assert code == 0 and free["target"]["font"] == "5x7"
    code, robot = plan(capsys, "Spell HI using only the robot", *world)
    assert code == 0 and robot["target"]["font"] == "3x5"  # the blocks within the arm's reach allow no more
    assert not check_case({"glyph": "HI", "only_kind": "manipulator"}, code, robot)
    code, red = plan(capsys, "Build the letter L using only red blocks", "--blocks", "14")
    assert code == 0 and len(red["target_cells"]) == 7
    assert not check_case({"glyph": "L", "colour_for": {"left_column": "red", "bottom_row": "red"}}, code, red)


def test_a_block_shortfall_is_explained_physically(capsys):
    code, out = plan(capsys, "Spell HI using only the robot", "--grid", "12x8", "--blocks", "20")
    assert code == 2 and out["error"]["kind"] == "infeasible"
    assert out["error"]["message"] == \
        "'only the robot places blocks': the arm reaches only 16 blocks; the word HI needs 20"
    code, out = plan(capsys, "Build the letter L in red")
    assert code == 2 and out["error"]["message"] == "the plan needs 7 red blocks; the world has 6"


def _respects_sequence(out: dict, groups: list[set]) -> bool:
    by_cell = {tuple(a["cell"]): a for a in out["schedule"]["assignments"]}
    return all(max(by_cell[c]["end_s"] for c in a) <= min(by_cell[c]["start_s"] for c in b) + 1e-6
               for a, b in zip(groups, groups[1:]))


def test_orders_over_parts_that_share_cells_are_an_order_between_the_parts(capsys):
    code, out = plan(capsys, "Build an E: first the stem, then the bars from top to bottom", "--blocks", "20")
    assert code == 0, out
    assert out["understood"][1] == "in order: the stem, then the horizontal strokes top to bottom"
    cells = {tuple(c) for c in out["target_cells"]}
    stem = select("left_column", cells)
    rows = sorted({r for _, r in cells - stem})
    assert _respects_sequence(out, [stem] + [{c for c in cells - stem if c[1] == r} for r in rows])
    assert cp.check_schedule(out["problem"], out["schedule"]) == []
    code, chained = plan(capsys, "Build an E; the stem before the top bar; the top bar before the middle bar; "
                                 "the middle bar before the bottom bar", "--blocks", "20")
    assert code == 0 and chained["understood"][1].startswith("in order: the stem, then the top bar")


def test_parts_given_to_two_agents_share_their_cells_with_the_first(capsys):
    code, out = plan(capsys, "Build an L; the robot places the vertical part and the human the horizontal part")
    assert code == 0, out
    cells = {tuple(c) for c in out["target_cells"]}
    kinds = {a["id"]: a["kind"] for a in out["world"]["agents"]}
    by_cell = {tuple(a["cell"]): kinds[a["agent_id"]] for a in out["schedule"]["assignments"]}
    stem, foot = select("left_column", cells), select("bottom_row", cells)
    assert {by_cell[c] for c in stem} == {"manipulator"} and {by_cell[c] for c in foot - stem} == {"human"}


def test_most_of_the_work_deadlines_and_separation_reach_the_schedule(capsys):
    code, out = plan(capsys, "Build an H; the robot does most of the work")
    assert code == 0
    robot = sum(a["agent_id"] == "r1" for a in out["schedule"]["assignments"])
    assert robot > len(out["target_cells"]) / 2
    code, out = plan(capsys, "Build an L and finish within a minute")
    assert code == 0 and not check_case({"glyph": "L", "deadline_s": 60}, code, out)
    code, out = plan(capsys, "Build an L; keep 2 cells between the human and the robot")
    separation = next(c for c in out["problem"]["constraints"] if c["kind"] == "separation")
    assert separation["description"] == "a person and an arm never work within 2 cells of each other"
    assert cp.check_schedule(out["problem"], out["schedule"]) == []


@pytest.mark.parametrize("message,intent", [("go", "execute"), ("Please go!", "execute"), ("ok, let's go", "execute"),
                                            ("status?", "status"), ("how is it going", "status"),
                                            ("never mind", "cancel"), ("stop it now", "cancel"),
                                            ("go and build an L", "mission"), ("Build an L", "mission")])
def test_chat_commands_are_read_word_by_word(message, intent):
    assert classify(message) == intent


@settings(max_examples=60, deadline=timedelta(seconds=1))
@given(st.lists(st.sampled_from([" ", "  ", "\t", "now", "please", "make it", "bigger", "a", "T", "x", "."]),
                max_size=4000).map("".join))
def test_any_follow_up_is_answered_within_a_second(message):
    try:
        intent = classify(message)
        spec = merge_followup(MissionSpec(goal={"type": "glyph", "text": "L"}), message, ("3x5", 1))
    except MissionError as exc:
        assert exc.kind in ("not_understood", "invalid", "clarification")
    else:
        assert intent in ("execute", "status", "cancel", "mission") and spec.goal is not None


def test_an_arm_that_reaches_only_its_own_stock_is_said_so():
    world = default_world(cols=12, rows=8, blocks=34)
    arm = world.agent("r1")
    # only the blocks of the arm's own stock, and those of the person's it cannot reach
    world = world.model_copy(update={"blocks": [b for b in world.blocks
                                                if b.stock == "stock_r1" or not arm.reaches(b.position_m)]})
    with pytest.raises(MissionError) as err:
        plan_mission("Spell HI using only the robot", world, parameters=cp.SolveParameters(time_limit_s=2, workers=2,
                                                                                           seed=0))
    assert err.value.kind == "infeasible"
    assert err.value.message == ("'only the robot places blocks': the arm reaches only the 17 blocks of its stock; "
                                 "the word HI needs 20")
