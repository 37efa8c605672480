"""The prompts: the live world, the schema, the selectors and rules in the system prompt; few-shot
examples that are the offline interpreter's answers on the corpus; a version hash over all of it."""

from __future__ import annotations

import json
import typing
from importlib import resources

from conftest import MISSIONS

import prompts
from planner_service.domain.spec import MissionSpec, Rule, SelectorKind
from planner_service.domain.world import default_world
from planner_service.interpret.llm.fewshot import build_examples
from planner_service.interpret.prompting import mission_messages, world_summary


def system_prompt(world) -> str:
    return mission_messages("Build an X", world)[0].content


def test_the_system_prompt_describes_the_live_world():
    world = default_world(cols=12, rows=8, blocks=30, humans=2, robots=1)
    text = system_prompt(world)
    assert "12 columns (0-11) x 8 rows (0-7)" in text and "Blocks: 30 (15 blue, 15 red)" in text
    for agent in world.agents:
        assert f"Agent {agent.id} ({agent.name})" in text
    assert "Agent h2 (person 2): human; skills pick_place; lifts up to 5 kg; reaches rows 4-7 fully; " \
           "row 1 only in cols 4-11;" in text
    assert "Agent r1 (arm 1): manipulator; skills pick_place; lifts up to 3 kg; reaches rows 0-6 fully; " \
           "cannot reach row 7." in system_prompt(default_world())
    assert "{world}" not in text and "{schema}" not in text


def test_a_world_without_arms_says_so():
    assert "There are no arms" in world_summary(default_world(robots=0))


def test_the_system_prompt_gives_the_schema_the_selectors_and_the_rules():
    text = system_prompt(default_world())
    schema_text = text.split("The MissionSpec JSON schema:\n")[1].split("\n\nAnswer with")[0]
    schema = json.loads(schema_text)
    assert set(schema["$defs"]) == set(prompts.schema()["$defs"]) and "title" not in schema
    for kind in typing.get_args(SelectorKind):
        assert kind in text.split("The world:")[0], kind
    rule_types = [typing.get_args(m.model_fields["type"].annotation)[0] for m in typing.get_args(typing.get_args(Rule)[0])]
    assert {"share", "min_blocks"} <= set(rule_types) and len(rule_types) == 9
    for rule in rule_types:
        assert f"- {rule}:" in text, f"the system prompt does not explain the {rule} rule"
    assert "Glyphs by name, not hand-drawn cells" in text


def test_few_shot_examples_are_the_offline_interpreters_answers_on_the_corpus():
    built = build_examples(MISSIONS)
    committed = prompts.examples()
    assert [e["id"] for e in committed] == [e["id"] for e in built]
    for ours, fresh in zip(committed, built):
        assert ours["mission"] == fresh["mission"]
        assert MissionSpec.model_validate(ours["spec"]) == MissionSpec.model_validate(fresh["spec"]), \
            "run: .venv/bin/python -m planner_service.interpret.llm.fewshot"


def test_the_prompt_version_covers_every_prompt_file():
    files = {f.name for f in resources.files("prompts").iterdir() if f.name.endswith((".md", ".json"))}
    assert files == set(prompts.FILES)
