"""Fitting the prompt to a small context (prompt_fit.py) and the grammar a local decoder gets
(decoding_schema.py), without a model: token counts here are a stand-in (characters / 4); the real
tokenizer's figures are checked in test_local_llm.py and measured in bench/results/local_llm.md."""

from __future__ import annotations

import asyncio
import json

import jsonschema_rs
import pytest

import prompts
from planner_service.domain.spec import MissionSpec
from planner_service.domain.world import default_world
from planner_service.interpret.llm.base import Message
from planner_service.interpret.llm.decoding_schema import MAX_ITEMS, MAX_STRING, decoding_schema
from planner_service.interpret.prompt_fit import ContextTooSmall, fit, similarity
from planner_service.interpret.prompting import SCHEMA_LEFT_OUT, mission_messages, repair_message, schema_text, spec_schema


async def chars(messages) -> int:
    return sum(len(m.content) // 4 + 5 for m in messages)


def fitted(messages, context: int, answer: int = 512):
    return asyncio.run(fit(messages, chars, context, answer))


def whole(mission: str = "Build the letter E; the human places at most 2 blocks") -> list[Message]:
    return mission_messages(mission, default_world())


def test_a_conversation_that_fits_is_left_as_it_is():
    messages = whole()
    result = fitted(messages, 100_000)
    assert result.messages == messages and result.describe() == "whole prompt"
    assert result.prompt_tokens == asyncio.run(chars(messages))


def test_the_schema_leaves_first_then_the_examples_least_like_the_mission():
    messages = whole()
    without_schema = messages[0].content.replace(schema_text(), SCHEMA_LEFT_OUT)
    all_examples = asyncio.run(chars([Message("system", without_schema), *messages[1:]]))
    result = fitted(messages, all_examples + 512)  # just room for the prose, all examples and the answer
    assert result.schema_dropped and result.examples_dropped == 0
    assert SCHEMA_LEFT_OUT in result.messages[0].content and schema_text() not in result.messages[0].content
    tight = fitted(messages, all_examples + 512 - 60)
    assert tight.schema_dropped and tight.examples_dropped >= 1
    kept = [m.content for m in tight.messages if m.role == "user"]
    # The example most like the mission (E, the human, at most 2 blocks) stays; the mission stays last.
    assert kept[-1] == messages[-1].content and tight.prompt_tokens <= all_examples - 60
    likeness = [similarity(messages[-1].content, k) for k in kept[:-1]]
    assert likeness == sorted(likeness), "the kept examples go in order of likeness, the most like the mission last"
    assert kept[-2] == "MISSION: Build the letter E; the human places at most 2 blocks"


def test_earlier_repair_rounds_leave_last_and_too_small_a_context_says_so():
    messages = whole()
    long_answer = json.dumps({"goal": {"type": "glyph", "text": "E"}, "ignored": ["x" * 2000]})
    rounds = [*messages, Message("assistant", long_answer), repair_message(["ignored.0: too long"]),
              Message("assistant", long_answer), repair_message(["ignored.0: still too long"])]
    without_schema = Message("system", messages[0].content.replace(schema_text(), SCHEMA_LEFT_OUT))
    last_round = asyncio.run(chars([without_schema, messages[-1], *rounds[-2:]]))  # no examples, one round
    result = fitted(rounds, last_round + 512 + 10)
    assert result.examples_kept == 0 and result.rounds_dropped == 1
    assert result.messages[-1].content == rounds[-1].content and result.messages[-2].content == long_answer
    with pytest.raises(ContextTooSmall, match="give the model a larger context"):
        fitted(messages, 600)


def test_similarity_counts_the_words_missions_share_beyond_the_common_ones():
    assert similarity("MISSION: Build the letter L", "MISSION: Build the letter T") == 0.0
    assert similarity("build an L using only the robot", "Build the letter E using only the robot") > 0.5


def test_the_decoding_schema_admits_the_few_shot_answers_and_tags_are_required():
    schema = decoding_schema(spec_schema())
    validator = jsonschema_rs.validator_for(schema)
    for example in prompts.examples():
        answer = example["spec"]
        assert validator.is_valid(answer), (example["id"], list(validator.iter_errors(answer))[:2])
    assert not validator.is_valid({"schema_version": "1", "goal": {"text": "L"}}), "a goal's type must be written"
    assert not validator.is_valid({"schema_version": "1", "goal": {"type": "glyph", "text": "L"},
                                   "rules": [{"type": "assign", "selector": {"kind": "row", "index": 13897456}}]})
    assert not validator.is_valid({"schema_version": "1", "clarification": "?" * (MAX_STRING + 1)})
    assert not validator.is_valid({"schema_version": "1", "goal": {"type": "glyph", "text": "L"},
                                   "ignored": ["a"] * (MAX_ITEMS + 1)})
    # Whatever it admits, pydantic still decides: a valid decoding is a MissionSpec or a validation error.
    MissionSpec.model_validate({"schema_version": "1", "goal": {"type": "glyph", "text": "L"}})


def test_a_rule_names_its_agent_by_id_or_by_kind_never_both_nor_neither():
    validator = jsonschema_rs.validator_for(decoding_schema(spec_schema()))

    def rule(**who):
        return {"goal": {"type": "glyph", "text": "E"}, "rules": [{"type": "max_blocks", "max_blocks": 2, **who}]}

    assert validator.is_valid(rule(agent_kind="human")) and validator.is_valid(rule(agent="h1"))
    assert not validator.is_valid(rule(agent="h1", agent_kind="human"))
    assert not validator.is_valid(rule())
    assert not validator.is_valid(rule(agent_kind=None))
