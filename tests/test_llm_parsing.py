"""Reading models' answers (fences, prose, think tags, nulls) and the strict schema they are asked for."""

from __future__ import annotations

import json

import pytest

import prompts
from planner_service.domain.spec import MissionSpec
from planner_service.interpret.llm.answers import AnswerError, drop_nulls, extract_json
from planner_service.interpret.llm.strict_schema import strict_schema
from planner_service.interpret.prompting import spec_schema

SPEC = {"goal": {"type": "glyph", "text": "L"}}
TEXT = json.dumps(SPEC)


@pytest.mark.parametrize("answer", [
    TEXT,
    f"```json\n{TEXT}\n```",
    f"```\n{TEXT}\n```",
    f"Here you go:\n\n```JSON\n{TEXT}\n```\nAnything else?",
    f"The spec is {TEXT}. Hope it helps.",
    f"<think>The user wants an L {{maybe}}.</think>\n{TEXT}",
    json.dumps(TEXT),  # a JSON string holding the object
    f"```json\n{TEXT}",  # a fence that never closes
])
def test_answers_that_hold_the_object(answer):
    assert extract_json(answer) == SPEC


@pytest.mark.parametrize("answer,problem", [
    ("", "the answer is empty"),
    ("I'd build an L.", "holds no JSON object; it begins \"I'd build an L.\""),
    ('{"goal": {"type": "glyph", "text": "L"}', "not valid JSON: Expecting ',' delimiter at line 1 column 40"),
    ("[1, 2]", "JSON but not an object: it is list '[1, 2]'"),
])
def test_answers_that_do_not(answer, problem):
    with pytest.raises(AnswerError) as error:
        extract_json(answer)
    assert problem in str(error.value)


def test_nulls_mean_not_given():
    assert drop_nulls({"a": None, "b": {"c": None, "d": [1, None, {"e": None}]}}) == {"b": {"d": [1, None, {}]}}


def _walk(node, path="$"):
    if isinstance(node, dict):
        yield path, node
        for key, value in node.items():
            yield from _walk(value, f"{path}.{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _walk(value, f"{path}[{i}]")


def test_the_strict_schema_follows_strict_modes_rules():
    schema = strict_schema(spec_schema())
    assert schema["type"] == "object"
    for path, node in _walk(schema):
        if path.endswith(".properties"):
            continue  # property names, not schema keywords
        assert not {"oneOf", "discriminator", "default", "prefixItems", "const", "title", "minLength",
                    "maxLength", "propertyNames"} & set(node), path
        if node.get("type") == "object":
            assert node["additionalProperties"] is False, path
            assert node["required"] == list(node["properties"]), path
        if "$ref" in node:
            assert set(node) == {"$ref"}, path
    assert spec_schema() == prompts.schema()  # the input is left untouched


def test_tags_stay_required_and_optional_fields_become_nullable():
    defs = strict_schema(spec_schema())["$defs"]
    assert defs["GlyphGoal"]["properties"]["type"] == {"type": "string", "enum": ["glyph"]}
    assert {"type": "null"} in defs["GlyphGoal"]["properties"]["scale"]["anyOf"]
    assert {"type": "null"} in defs["GlyphGoal"]["properties"]["font"]["anyOf"]
    assert defs["GlyphGoal"]["properties"]["text"]["description"].endswith("(minLength 1; maxLength 16)")
    team = strict_schema(spec_schema())["properties"]["team"]["anyOf"][0]
    assert set(team["properties"]) == {"human", "manipulator"}


def _fill(schema: dict, node: dict, value):
    """`value` (a spec as JSON) with every property the strict schema lists, nulls for the missing ones:
    what a model held to the strict schema writes."""
    defs = schema["$defs"]
    if "$ref" in node:
        return _fill(schema, defs[node["$ref"].split("/")[-1]], value)
    if "anyOf" in node:
        if value is None:
            return None
        options = [o for o in node["anyOf"] if o != {"type": "null"}]
        for option in options:
            target = defs[option["$ref"].split("/")[-1]] if "$ref" in option else option
            tag = target.get("properties", {}).get("type", {}).get("enum")
            if not tag or (isinstance(value, dict) and value.get("type") in tag):
                return _fill(schema, option, value)
        return value
    if node.get("type") == "object" and isinstance(value, dict):
        return {k: _fill(schema, p, value.get(k)) for k, p in node["properties"].items()}
    if node.get("type") == "array" and isinstance(value, list):
        return [_fill(schema, node["items"], v) for v in value]
    return value


@pytest.mark.parametrize("example", prompts.examples(), ids=[e["id"] for e in prompts.examples()])
def test_a_strict_answer_validates_to_the_same_spec(example):
    schema = strict_schema(spec_schema())
    # Strict mode has no open objects: `read_as` (how the grammar read a span; no rule) is not said in it.
    spec = MissionSpec.model_validate(example["spec"]).model_copy(update={"read_as": {}})
    strict_answer = _fill(schema, schema, spec.model_dump(mode="json"))
    assert set(strict_answer) == set(schema["properties"])
    assert MissionSpec.model_validate(drop_nulls(strict_answer)) == spec
