"""The infeasibility round: a spec that cannot be planned goes back to the model once, with the
explanation, so a misreading can be corrected; a model that stands by its spec makes the mission
infeasible, and a deterministic adapter is never asked again."""

from __future__ import annotations

import asyncio
import json

import pytest

import cp_models as cp
from planner_service.domain.world import default_world
from planner_service.errors import InfeasibleMission
from planner_service.interpret.interpreter import interpret
from planner_service.interpret.llm import OfflineModel
from planner_service.interpret.llm.testing import FunctionModel, ScriptedModel
from planner_service.pipeline import plan_async

FAST = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
CORNERS = {"type": "assign", "selector": {"kind": "corners"}, "agent_kind": "human", "mode": "only"}
AT_MOST_2 = {"type": "max_blocks", "agent_kind": "human", "max_blocks": 2}
E = {"type": "glyph", "text": "E"}
MISREAD = json.dumps({"goal": E, "rules": [CORNERS, AT_MOST_2]})  # the mission never said "at most 2"
CORRECT = json.dumps({"goal": E, "rules": [CORNERS]})


def plan(mission, model, world=None):
    return asyncio.run(plan_async(mission, world or default_world(), model=model, parameters=FAST))


def test_cp_sat_infeasibility_goes_back_to_the_model_once_and_a_correction_plans():
    model = ScriptedModel([MISREAD, CORRECT])
    result = plan("Build the letter E; the human places the corner blocks", model)
    assert len(model.calls) == 2 and result.interpretation.infeasibility_rounds == 1
    feedback = model.calls[1][-1].content
    assert "no plan can satisfy it" in feedback and "'the human places at most 2 blocks'" in feedback
    assert "- the human places the corners" in feedback
    assert model.calls[1][-2].content == MISREAD  # the model sees its own answer before the feedback
    assert [r.type for r in result.interpretation.spec.rules] == ["assign"]


def test_a_model_that_stands_by_its_spec_makes_the_mission_infeasible():
    model = FunctionModel(lambda messages: MISREAD)
    with pytest.raises(InfeasibleMission) as error:
        plan("Build the letter E; the human places the corner blocks and the human places at most 2 blocks", model)
    # Grounding sees it before CP-SAT does, and says why in cells: the corners are the human's alone.
    assert "4 cells of the letter E can be placed only by the human h1, who may place at most 2" in error.value.message
    assert error.value.details["conflicts"] == ["the human places the corners", "the human places at most 2 blocks"]


def test_the_same_spec_reformatted_is_standing_by_too():
    model = ScriptedModel([MISREAD, json.dumps(json.loads(MISREAD), indent=2)])
    with pytest.raises(InfeasibleMission):
        plan("Build the letter E; the human places the corners and at most 2 blocks", model)
    assert len(model.calls) == 2


def test_an_unusable_revision_keeps_the_first_verdict():
    model = ScriptedModel([MISREAD, "sorry", "still sorry", "no", "nope"])
    with pytest.raises(InfeasibleMission, match="can be placed only by the human h1, who may place at most 2"):
        plan("Build the letter E; the human places the corner blocks", model)


def test_the_offline_adapter_is_asked_once_for_an_infeasible_mission():
    calls = []

    class CountingOffline(OfflineModel):
        async def complete(self, messages, *, response_schema=None):
            calls.append(messages)
            return await super().complete(messages, response_schema=response_schema)

    with pytest.raises(InfeasibleMission):
        plan("Build the letter E; the human places the corner blocks and the human places at most 2 blocks",
             CountingOffline())
    assert len(calls) == 1


def test_grounding_infeasibility_gets_the_same_single_round():
    robot_only = json.dumps({"goal": {"type": "glyph", "text": "L", "anchor": "bottom"},
                             "rules": [{"type": "assign", "selector": {"kind": "all"}, "agent_kind": "manipulator"}]})
    model = ScriptedModel([robot_only, robot_only])
    with pytest.raises(InfeasibleMission, match="cannot reach row 7"):
        asyncio.run(interpret("Build the letter L at the bottom using only the robot", default_world(), model))
    assert len(model.calls) == 2 and "What conflicts:" in model.calls[1][-1].content


def test_after_a_grounding_round_cp_sat_infeasibility_is_final():
    # First answer fails grounding; the corrected one grounds but CP-SAT finds it infeasible: no second round.
    unreachable = json.dumps({"goal": {"type": "glyph", "text": "E", "anchor": "bottom"},
                              "rules": [{"type": "assign", "selector": {"kind": "all"}, "agent_kind": "manipulator"}]})
    model = ScriptedModel([unreachable, MISREAD, CORRECT])
    with pytest.raises(InfeasibleMission, match="at most 2 blocks"):
        plan("Build the letter E; the human places the corner blocks", model)
    assert len(model.calls) == 2
