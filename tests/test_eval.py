"""`tessera eval`: the offline adapter scores 100% on the public corpus; the report's figures."""

from __future__ import annotations

import asyncio
import json

import pytest
from conftest import MISSIONS, load_missions

import cp_models as cp
from planner_service.cli import main, world_from_args
from planner_service.domain.glyphs import text_cells
from planner_service.errors import CorpusError, WorldError
from planner_service.evaluation.harness import DEFAULT_CORPUS, EvalReport, evaluate, load_corpus, quantile
from planner_service.evaluation.rules import glyph_problems, select
from planner_service.interpret.llm.testing import ScriptedModel

FAST = ["--time-limit", "2", "--workers", "2", "--seed", "0"]  # word-HI runs to the limit; 2 s is plenty


def test_offline_scores_100_percent_on_the_public_corpus(capsys, tmp_path):
    output = tmp_path / "offline.json"
    code = main(["eval", "--adapter", "offline", *FAST, "--output", str(output), "--fail-under", "100"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert f"accuracy 100.0% ({len(load_missions())}/{len(load_missions())})" in out
    report = EvalReport.model_validate_json(output.read_text())
    assert report.adapter == "offline" and report.corpus == str(DEFAULT_CORPUS) == str(MISSIONS)
    assert [c.id for c in report.cases] == [c["id"] for c in load_missions()]
    assert all(c.passed for c in report.cases) and report.summary.accuracy == 1.0
    assert report.summary.held_out_accuracy == 1.0 and 0 < report.summary.held_out_cases < report.summary.cases
    assert report.summary.repairs == 0  # a deterministic adapter gets no repair rounds
    by_id = {c.id: c for c in report.cases}
    assert by_id["L-default"].in_prompt and not by_id["H"].in_prompt
    assert by_id["empty"].llm_calls == 0 and by_id["too-few-blocks"].error_kind == "invalid"
    assert by_id["vague"].error_kind == "clarification"


def test_the_report_counts_repairs_and_latency_per_case():
    cases = [c for c in load_corpus(MISSIONS) if c.id in ("H", "nonsense")]
    model = ScriptedModel(['{"goal": {"type": "glyph", "text": "H"', json.dumps({"goal": {"type": "glyph", "text": "H"}}),
                           json.dumps({"unsupported": "I can't understand 'Bake a chocolate cake'"})])
    seen = []
    report = asyncio.run(evaluate(cases, model, world_for=world_from_args, parameters=cp.SolveParameters(time_limit_s=5),
                                  after_case=lambda case, result: seen.append((case.id, result.passed))))
    assert seen == [("H", True), ("nonsense", True)]
    h, nonsense = report.cases
    assert (h.llm_calls, h.repairs, len(h.llm_latency_s)) == (2, 1, 2)
    assert (nonsense.llm_calls, nonsense.repairs, nonsense.error_kind) == (1, 0, "not_understood")
    assert report.summary.repairs == 1 and report.summary.cases_repaired == 1 and report.summary.llm_calls == 3


def test_a_case_whose_world_flags_are_wrong_fails_cleanly():
    with pytest.raises(WorldError, match="not `tessera plan` world flags"):
        world_from_args(["--grid", "huge"])


def test_quantiles_interpolate_like_numpy():
    assert quantile([1.0], 0.9) == 1.0
    assert quantile([1, 2, 3, 4], 0.5) == 2.5
    assert quantile([1, 2, 3, 4, 5, 6, 7, 8, 9, 10], 0.9) == pytest.approx(9.1)


def test_a_corpus_that_is_not_one_is_a_corpus_error(tmp_path):
    (tmp_path / "empty.jsonl").write_text("\n")
    with pytest.raises(CorpusError, match="has no cases"):
        load_corpus(tmp_path / "empty.jsonl")
    (tmp_path / "bad.jsonl").write_text("not json\n")
    with pytest.raises(CorpusError, match="line 1 is not a corpus case"):
        load_corpus(tmp_path / "bad.jsonl")


def test_the_report_gives_accuracy_per_class(tmp_path):
    corpus = tmp_path / "classes.jsonl"
    corpus.write_text("\n".join(json.dumps(c) for c in [
        {"id": "a", "class": "typos", "mission": "buidl an L", "expect": {"glyph": "L"}},
        {"id": "b", "class": "typos", "mission": "Bake a cake", "expect": {"glyph": "L"}},
        {"id": "c", "mission": "Build a letter", "expect": {"clarify": True}},
    ]) + "\n")
    cases = load_corpus(corpus)
    assert [c.kind() for c in cases] == ["typos", "typos", "questions"]
    from planner_service.interpret.llm import OfflineModel
    report = asyncio.run(evaluate(cases, OfflineModel(), world_for=world_from_args,
                                  parameters=cp.SolveParameters(time_limit_s=2, workers=2, seed=0)))
    classes = report.summary.classes
    assert (classes["typos"].cases, classes["typos"].passed, classes["typos"].accuracy) == (2, 1, 0.5)
    assert (classes["questions"].cases, classes["questions"].passed) == (1, 1)
    assert [c.cls for c in report.cases] == ["typos", "typos", "questions"]


def test_public_cases_without_a_class_get_one_from_what_they_expect():
    kinds = {c.id: c.kind() for c in load_corpus(MISSIONS)}
    assert (kinds["L-default"], kinds["vague"], kinds["nonsense"], kinds["T-top-first"], kinds["E-human-max"],
            kinds["E-robot"]) == ("goal", "questions", "refusals", "order", "limits", "who")


def test_a_selector_the_judge_does_not_know_fails_that_case_and_names_it(tmp_path):
    corpus = tmp_path / "selectors.jsonl"
    corpus.write_text("\n".join(json.dumps(c) for c in [
        {"id": "bad", "mission": "Build an L", "expect": {"glyph": "L", "kind_for": {"right_column": "human"}}},
        {"id": "good", "mission": "Build an L", "expect": {"glyph": "L"}},
    ]) + "\n")
    from planner_service.interpret.llm import OfflineModel
    report = asyncio.run(evaluate(load_corpus(corpus), OfflineModel(), world_for=world_from_args,
                                  parameters=cp.SolveParameters(time_limit_s=2, workers=2, seed=0)))
    bad, good = report.cases
    assert not bad.passed and good.passed
    assert "'right_column'" in bad.problems[0] and "left_column" in bad.problems[0]
    assert "internal" not in bad.problems[0]


@pytest.mark.parametrize("font", ["3x5", "5x7"])
@pytest.mark.parametrize("scale", [1, 2, 3])
def test_the_judge_leaves_font_and_scale_to_the_planner_but_not_the_shape(font, scale):
    """The corpus README: 'the font and scale are yours; the shape must be the character'."""
    for ch in "LTHEFIUOCX71":
        cells = set(text_cells(ch, font, scale))
        assert glyph_problems(ch, cells) == [], (ch, font, scale)
        wrong = "T" if ch != "T" else "L"
        assert glyph_problems(wrong, cells), (ch, "passed as", wrong, font, scale)
        if scale > 1:  # a square short is no longer drawn at that scale, nor at one cell per square
            assert glyph_problems(ch, cells - {min(cells)}), (ch, font, scale)
    assert glyph_problems("HI", set(text_cells("HI", font, scale))) == []


def test_the_judges_centre_column_is_the_stem_at_any_scale():
    # an odd width has one middle column; a T at scale 2 is 6 wide, its stem the two middle ones
    for scale, columns in ((1, {1}), (2, {2, 3}), (3, {4})):
        cells = set(text_cells("T", "3x5", scale))
        stem = select("center_column", cells)
        assert {c for c, _ in stem} == columns and {r for _, r in stem} == {r for _, r in cells}
