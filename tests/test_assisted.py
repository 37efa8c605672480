"""The grammar first, a model when it asks back or refuses (interpret/assisted.py), with a scripted
model in the model's place: whose reading is planned, what the notes say, and that the grammar's
words stand when the model cannot read the mission either. The real model's figures for the pair
are in bench/results/local_llm.md."""

from __future__ import annotations

import asyncio
import json

import pytest

import cp_models as cp
from planner_service.domain.world import default_world
from planner_service.errors import AdapterConnectionError, ClarificationNeeded, NotUnderstood
from planner_service.interpret.assisted import AssistedModel
from planner_service.interpret.llm import OfflineModel
from planner_service.interpret.llm.testing import FunctionModel, ScriptedModel
from planner_service.pipeline import plan_async

FAST = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
H = json.dumps({"goal": {"type": "glyph", "text": "H"}})


def plan(mission: str, helper, *, cross_check: bool = False):
    return asyncio.run(plan_async(mission, default_world(), model=AssistedModel(OfflineModel(), helper, cross_check),
                                  parameters=FAST))


def test_what_the_grammar_reads_is_planned_without_asking_the_model():
    helper = ScriptedModel([])
    result = plan("Build the letter L within the grid", helper)
    assert result.interpretation.adapter == "offline" and result.to_json()["notes"] == []
    assert helper.calls == []


def test_when_the_grammar_asks_back_the_models_reading_is_planned_and_the_notes_say_so():
    result = plan("Build something nice", ScriptedModel([H]))
    data = result.to_json()
    assert data["adapter"] == "scripted" and result.target.text == "H"
    assert data["notes"] == ["the grammar asked back (What should I build? I can build a letter (A-Z), a digit (0-9) "
                             "or a short word, for example 'Build the letter L' or 'Spell HI'.); the scripted model's "
                             "reading is used"]


def test_the_models_reading_is_checked_and_repaired_like_any_adapters():
    helper = ScriptedModel(['{"goal": {"type": "glyph", "text": "M"}}', H])  # M needs 13 blocks: 12 here
    result = plan("Bake a cake shaped like a house", helper)
    assert result.target.text == "H" and len(helper.calls) == 2
    assert "the letter M needs at least 13 blocks; the world has 12" in helper.calls[1][-1].content
    assert result.to_json()["notes"][0].startswith("the grammar could not read it (")


@pytest.mark.parametrize("answer", ['{"clarification": "What do you mean?"}', "not json"])
def test_when_the_model_cannot_read_it_either_the_grammars_words_stand(answer):
    with pytest.raises(ClarificationNeeded, match="What should I build"):
        plan("Build something nice", FunctionModel(lambda messages: answer))


def test_a_model_server_that_fails_leaves_the_grammars_refusal():
    class Down:
        name = "local"

        async def complete(self, messages, *, response_schema=None):
            raise AdapterConnectionError("cannot reach the local llama.cpp server")

    with pytest.raises(NotUnderstood, match="I can't understand"):
        plan("Bake a chocolate cake", Down())


def test_a_cross_check_keeps_the_grammars_reading_and_notes_a_different_one():
    result = plan("Build the letter L within the grid", ScriptedModel([json.dumps(
        {"goal": {"type": "glyph", "text": "L"}, "rules": [{"type": "assign", "agent_kind": "manipulator", "mode": "only"}]})]),
        cross_check=True)
    assert result.interpretation.adapter == "offline"
    [note] = result.to_json()["notes"]
    assert note.startswith("the scripted model read it otherwise (also ") and note.endswith("the grammar's reading is used")
    same = plan("Build the letter L within the grid", ScriptedModel(['{"goal": {"type": "glyph", "text": "L"}}']),
                cross_check=True)
    assert same.to_json()["notes"] == []
