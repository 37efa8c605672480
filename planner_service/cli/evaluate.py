"""`tessera eval`: score an adapter on a mission corpus."""

from __future__ import annotations

import argparse
import sys
from datetime import datetime
from pathlib import Path

from rich.console import Console, Group
from rich.markup import escape
from rich.table import Table

from planner_service.errors import WorldError
from planner_service.evaluation.harness import EvalReport, evaluate, load_corpus

from .options import parameters, world_from_args
from .output import EXIT_CANNOT, EXIT_OK, emit_json
from .session import AdapterSession

__all__ = ["report_view", "run"]


def run(args: argparse.Namespace, console: Console) -> int:
    cases = load_corpus(args.corpus)
    if args.case:
        unknown = sorted(set(args.case) - {c.id for c in cases})
        if unknown:
            raise WorldError(f"no case {', '.join(unknown)} in {args.corpus}")
        cases = [c for c in cases if c.id in set(args.case)]
    session = AdapterSession(args)

    def after_case(case, result) -> None:
        session.save(f"{case.id}.json", case.mission)
        if not args.json:
            mark = "[green]pass[/green]" if result.passed else "[red]FAIL[/red]"
            console.print(f"{mark} {case.id}" + (f"  [dim]{'; '.join(result.problems)[:150]}[/dim]" if result.problems else ""))

    report = session.run(lambda model: evaluate(
        cases, model, world_for=world_from_args, parameters=parameters(args), max_repairs=session.llm.max_repairs,
        corpus=str(args.corpus), model_name=getattr(session.model, "model", "") or "", base_url=session.base_url,
        after_case=after_case,
    ))
    unplayed = session.model.unplayed() if hasattr(session.model, "unplayed") else []
    if unplayed:
        print(f"warning: {len(unplayed)} cassette entries were never asked for, e.g. {unplayed[0]}", file=sys.stderr)
    output = args.output or Path("eval-results") / f"{report.adapter}-{datetime.now():%Y%m%d-%H%M%S}.json"
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(report.model_dump_json(indent=2) + "\n")
    except OSError as exc:
        raise WorldError(f"cannot write {output}: {exc.strerror or exc}") from None
    if args.json:
        emit_json(report.model_dump(mode="json"))
    else:
        console.print(report_view(report))
        console.print(f"[dim]results written to {output}[/dim]")
    if args.fail_under is not None and report.summary.accuracy * 100 < args.fail_under:
        return EXIT_CANNOT
    return EXIT_OK


def report_view(report: EvalReport) -> Group:
    table = Table(title=f"tessera eval: {report.adapter}" + (f" {report.model}" if report.model else ""),
                  title_justify="left")
    for column, justify in (("case", "left"), ("result", "left"), ("calls", "right"), ("LLM s", "right"),
                            ("tokens in/out", "right"), ("why", "left")):
        table.add_column(column, justify=justify)
    for r in report.cases:
        table.add_row(
            r.id + (" *" if r.in_prompt else ""),
            "[green]pass[/green]" if r.passed else "[red]FAIL[/red]",
            str(r.llm_calls),
            f"{sum(r.llm_latency_s):.2f}",
            f"{r.input_tokens}/{r.output_tokens}",
            escape("; ".join(r.problems))[:120],
        )
    s = report.summary
    lines = [
        f"accuracy {s.accuracy:.1%} ({s.passed}/{s.cases})"
        + (f"; held out (not marked *, not a prompt example) {s.held_out_accuracy:.1%} of {s.held_out_cases}"
           if s.held_out_accuracy is not None else ""),
        f"LLM calls {s.llm_calls}; latency median {s.llm_latency_s.median:.3f} s, p90 {s.llm_latency_s.p90:.3f} s, "
        f"p95 {s.llm_latency_s.p95:.3f} s"
        if s.llm_latency_s else "LLM calls 0",
        "per class: " + ", ".join(f"{c} {v.accuracy:.0%} ({v.passed}/{v.cases})" for c, v in s.classes.items()),
        f"repair rounds {s.repairs} (in {s.cases_repaired} cases); tokens {s.input_tokens} in, {s.output_tokens} out",
        f"[dim]prompts {report.prompt_version}; corpus {report.corpus}; {report.duration_s:.1f} s[/dim]",
    ]
    return Group(table, *lines)
