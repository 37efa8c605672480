"""Issue 23's numbers: what the interpreter reads is checked as strictly as the API checks a spec.

The offline grammar read "scale 1e308" and "scale NaN" as words it could ignore, and planned at
the default scale, while "scale -0" got the range: now every one of them is a number, checked
against its range, and an invalid mission says the range with the mission's own words. An LLM's
answer (a real adapter's JSON, which json.loads reads NaN and Infinity in) with a weight of 1e308
or Infinity failed the solver with an OverflowError: now the spec refuses it, the repair loop feeds
that back, and the user gets an invalid mission, never an internal error."""

from __future__ import annotations

import asyncio
import json

import pytest

import cp_models as cp
from planner_service.domain.world import default_world
from planner_service.errors import InvalidMission, MissionError
from planner_service.interpret.grammar import parse_mission
from planner_service.interpret.llm.testing import ScriptedModel
from planner_service.pipeline import plan_async

WORLD = default_world()
PARAMETERS = cp.SolveParameters(time_limit_s=2, workers=1, seed=0)


@pytest.mark.parametrize(("said", "shown"), [("1e308", "1e308"), ("NaN", "NaN"), ("nan", "nan"), ("inf", "inf"),
                                             ("infinity", "infinity"), ("-0", "-0"), ("0", "0"), ("1e1", "1e1"),
                                             ("99999999999999999999999999999999999", "9999")])
def test_a_scale_out_of_range_is_invalid_and_says_so_in_the_missions_words(said, shown):
    with pytest.raises(InvalidMission) as refused:
        parse_mission(f"Build the letter L at scale {said}")
    assert refused.value.message.startswith("a scale must be from 1 to 8; the mission says '"), refused.value.message
    assert shown in refused.value.message


def test_numbers_in_scientific_notation_are_numbers():
    assert parse_mission("Build the letter L at scale 1e0").goal.scale == 1
    assert parse_mission("Build the letter L in 1e1 minutes").rules[0].within_s == 600.0
    for said in ("1e308", "NaN", "Infinity"):
        with pytest.raises(InvalidMission, match="a deadline must be more than 0 s and at most 86400 s"):
            parse_mission(f"Build the letter L within {said} seconds")
        with pytest.raises(InvalidMission, match="a number of blocks must be from 0 to 4096"):
            parse_mission(f"Build the letter L, the robot places at most {said} blocks")


def _spec_with(path: tuple[str, str], value) -> str:
    spec = parse_mission("Build the letter L within the grid").model_dump(mode="json")
    spec[path[0]][path[1]] = value
    return json.dumps(spec)  # NaN and Infinity as JSON's common extension, as an LLM server may send them


@pytest.mark.parametrize(("path", "value", "problem"), [
    (("objective", "time"), float("inf"), "finite number"),
    (("objective", "time"), 1e308, "less than or equal to 100"),
    (("objective", "effort"), 1e30, "less than or equal to 100"),
    (("objective", "balance"), float("nan"), "finite number"),
    (("goal", "scale"), 1e308, "scale"),
    (("goal", "scale"), float("nan"), "finite number"),
])
def test_an_llm_answer_with_a_number_out_of_range_is_an_invalid_mission_never_an_internal_error(path, value, problem):
    answer = _spec_with(path, value)
    with pytest.raises(MissionError) as refused:
        asyncio.run(plan_async("Build the letter L", WORLD, model=ScriptedModel([answer] * 3), parameters=PARAMETERS,
                               max_repairs=1))
    assert refused.value.kind == "invalid"
    assert problem in refused.value.message and ".".join(path[-1:]) in refused.value.message, refused.value.message

