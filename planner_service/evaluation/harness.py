"""`tessera eval`: how good an adapter is at turning missions into plans, scored on a mission corpus.

Each case goes through the same pipeline as `tessera plan --json` (same world flags, same error
JSON, same exit codes) and is then judged by the corpus README's rules, as implemented in
`evaluation/rules.py`. That module re-derives selectors and glyph shapes from the plan's JSON
alone and imports nothing of the planner, so a bug in the planner's own selector code cannot make
its plans look right. The report counts each case's LLM calls, repair rounds, tokens and latency; cases
whose mission is a few-shot example in prompts/ are marked `in_prompt` and scored apart too.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

import cp_models as cp
import prompts
from planner_service.domain.world import World
from planner_service.errors import AdapterError, CorpusError, MissionError, TesseraError
from planner_service.interpret.assisted import AssistedModel
from planner_service.interpret.interpreter import MAX_REPAIRS
from planner_service.interpret.llm.base import ChatModel
from planner_service.interpret.llm.metered import MeteredModel
from planner_service.pipeline import plan_async
from planner_service.shared_data import MISSIONS

from .rules import check_case

__all__ = [
    "DEFAULT_CORPUS",
    "Case",
    "CaseResult",
    "ClassSummary",
    "EvalReport",
    "Quantiles",
    "Summary",
    "evaluate",
    "load_corpus",
    "quantile",
]

DEFAULT_CORPUS = MISSIONS


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Case(_Model):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    id: str
    mission: str
    args: list[str] = []
    expect: dict[str, Any]
    cls: str | None = Field(None, alias="class", description="the kind of request; inferred from expect if absent")

    def kind(self) -> str:
        """The case's class: as given, or read off what it expects."""
        if self.cls:
            return self.cls
        expect = self.expect
        if expect.get("clarify"):
            return "questions"
        if expect.get("feasible") is False:
            return "refusals"
        for key, cls in (("order", "order"), ("max_for_kind", "limits"), ("kind_for", "who"), ("only_kind", "who"),
                         ("uses_agents_at_least", "team")):
            if key in expect:
                return cls
        return "goal"


class CaseResult(_Model):
    id: str
    mission: str
    cls: str = Field("goal", description="the case's class")
    passed: bool
    problems: list[str] = []
    exit_code: int
    error_kind: str | None = None
    error_message: str | None = None
    in_prompt: bool = Field(False, description="the mission is one of the prompt's few-shot examples")
    llm_calls: int = 0
    repairs: int = Field(0, description="model calls after the first")
    input_tokens: int = 0
    output_tokens: int = 0
    llm_latency_s: list[float] = Field([], description="each model call's wall time")
    duration_s: float = 0.0
    read_by: str | None = Field(None, description="the adapter whose reading was planned (of a grammar+model pair, which)")
    notes: list[str] = Field([], description="the plan's notes on how the mission was read")


class Quantiles(_Model):
    median: float
    p90: float
    p95: float = 0.0


class ClassSummary(_Model):
    cases: int
    passed: int
    accuracy: float


class Summary(_Model):
    cases: int
    passed: int
    failed: int
    accuracy: float
    classes: dict[str, ClassSummary] = Field({}, description="accuracy per class of request")
    held_out_cases: int
    held_out_accuracy: float | None = Field(None, description="over cases whose mission is not a few-shot example")
    llm_calls: int
    llm_latency_s: Quantiles | None = Field(None, description="over every model call")
    repairs: int
    cases_repaired: int
    input_tokens: int
    output_tokens: int


class EvalReport(_Model):
    adapter: str
    model: str = ""
    base_url: str = ""
    prompt_version: str
    corpus: str
    started_at: str
    duration_s: float
    solver: dict[str, Any]
    summary: Summary
    cases: list[CaseResult]


def load_corpus(path: Path) -> list[Case]:
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise CorpusError(f"cannot read the corpus {path}: {exc.strerror or exc}") from None
    cases = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            cases.append(Case.model_validate_json(line))
        except ValidationError as exc:
            problem = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'line'}: {e['msg']}" for e in exc.errors()[:3])
            raise CorpusError(f"{path} line {number} is not a corpus case: {problem}") from None
    if not cases:
        raise CorpusError(f"{path} has no cases")
    return cases


def quantile(values: Sequence[float], q: float) -> float:
    """Linear interpolation between closest ranks (numpy's default)."""
    ordered = sorted(values)
    position = (len(ordered) - 1) * q
    low, high = math.floor(position), math.ceil(position)
    return ordered[low] + (ordered[high] - ordered[low]) * (position - low)


async def _run(case: Case, world: World, model: ChatModel, parameters: cp.SolveParameters, max_repairs: int
               ) -> tuple[int, dict[str, Any]]:
    """What `tessera plan --json` would exit with and print."""
    try:
        result = await plan_async(case.mission, world, model=model, parameters=parameters, max_repairs=max_repairs)
    except (MissionError, AdapterError) as exc:
        return 2, exc.to_json()
    except TesseraError as exc:
        return 2, {"error": {"kind": "invalid", "message": str(exc)}}
    except Exception as exc:  # a bug: the CLI would exit 1; the harness records it and goes on
        return 1, {"error": {"kind": "internal", "message": f"internal error ({type(exc).__name__}: {exc})"}}
    return 0, json.loads(json.dumps(result.to_json()))


async def evaluate(
    cases: Sequence[Case],
    model: ChatModel,
    *,
    world_for: Callable[[list[str]], World],
    parameters: cp.SolveParameters,
    max_repairs: int = MAX_REPAIRS,
    corpus: str = "",
    model_name: str = "",
    base_url: str = "",
    after_case: Callable[[Case, CaseResult], None] | None = None,
) -> EvalReport:
    """Run every case; `after_case` sees each result as it comes (progress, per-case cassettes)."""
    examples = prompts.examples()
    in_prompt_ids = {e.get("id") for e in examples}
    in_prompt_missions = {e["mission"].strip().lower() for e in examples}
    # Of a grammar+model pair, the model's calls are the ones worth timing (the grammar answers in ms).
    if isinstance(model, AssistedModel):
        metered = MeteredModel(model.helper)
        runner: ChatModel = replace(model, helper=metered)
    else:
        metered = MeteredModel(model)
        runner = metered
    started_at = datetime.now(UTC).isoformat(timespec="seconds")
    started = time.perf_counter()
    results = []
    for case in cases:
        case_started = time.perf_counter()
        try:
            world = world_for(case.args)
        except TesseraError as exc:
            code, output = 2, {"error": {"kind": "invalid", "message": str(exc)}}
        else:
            code, output = await _run(case, world, runner, parameters, max_repairs)
        calls = metered.take()
        problems = check_case(case.expect, code, output)
        error = output.get("error") if isinstance(output.get("error"), dict) else {}
        result = CaseResult(
            id=case.id,
            mission=case.mission,
            cls=case.kind(),
            passed=not problems,
            problems=problems,
            exit_code=code,
            error_kind=error.get("kind"),
            error_message=error.get("message"),
            in_prompt=case.id in in_prompt_ids or case.mission.strip().lower() in in_prompt_missions,
            llm_calls=len(calls),
            repairs=max(0, len(calls) - 1),
            input_tokens=sum(c.input_tokens for c in calls),
            output_tokens=sum(c.output_tokens for c in calls),
            llm_latency_s=[round(c.latency_s, 4) for c in calls],
            duration_s=round(time.perf_counter() - case_started, 3),
            read_by=output.get("adapter"),
            notes=output.get("notes") or [],
        )
        results.append(result)
        if after_case is not None:
            after_case(case, result)
    return EvalReport(
        adapter=model.name,
        model=model_name,
        base_url=base_url,
        prompt_version=prompts.PROMPT_VERSION,
        corpus=corpus,
        started_at=started_at,
        duration_s=round(time.perf_counter() - started, 3),
        solver=parameters.model_dump(mode="json"),
        summary=_summary(results),
        cases=results,
    )


def _summary(results: list[CaseResult]) -> Summary:
    passed = sum(r.passed for r in results)
    held_out = [r for r in results if not r.in_prompt]
    latencies = [s for r in results for s in r.llm_latency_s]
    classes: dict[str, list[CaseResult]] = {}
    for r in results:
        classes.setdefault(r.cls, []).append(r)
    return Summary(
        cases=len(results),
        passed=passed,
        failed=len(results) - passed,
        accuracy=round(passed / len(results), 4) if results else 0.0,
        classes={c: ClassSummary(cases=len(rs), passed=sum(r.passed for r in rs),
                                 accuracy=round(sum(r.passed for r in rs) / len(rs), 4))
                 for c, rs in sorted(classes.items())},
        held_out_cases=len(held_out),
        held_out_accuracy=round(sum(r.passed for r in held_out) / len(held_out), 4) if held_out else None,
        llm_calls=len(latencies),
        llm_latency_s=Quantiles(median=round(quantile(latencies, 0.5), 4), p90=round(quantile(latencies, 0.9), 4),
                                p95=round(quantile(latencies, 0.95), 4))
        if latencies else None,
        repairs=sum(r.repairs for r in results),
        cases_repaired=sum(r.repairs > 0 for r in results),
        input_tokens=sum(r.input_tokens for r in results),
        output_tokens=sum(r.output_tokens for r in results),
    )
