"""`tessera solve PROBLEM.json | --fjsp FILE`: schedule a bare SchedulingProblem."""

from __future__ import annotations

import argparse
from pathlib import Path

from pydantic import ValidationError
from rich.console import Console

import cp_models as cp
from planner_service.domain.files import invalid_fields, read_json
from planner_service.errors import WorldError
from planner_service.render import schedule_view

from .options import parameters
from .output import EXIT_CANNOT, EXIT_OK, emit_json

__all__ = ["is_fjsp_file", "load_problem", "run"]


def load_problem(path: Path) -> cp.SchedulingProblem:
    data = read_json(path, "problem file", hint="; a flexible job-shop (.fjs) file goes with --fjsp FILE")
    if isinstance(data, dict) and "problem" in data and "tasks" not in data:
        data = data["problem"]
    try:
        return cp.SchedulingProblem.model_validate(data)
    except ValidationError as exc:
        raise WorldError(f"{path} is not a valid SchedulingProblem: {invalid_fields(exc, 'problem')}") from None


def is_fjsp_file(path: Path) -> bool:
    """A flexible job-shop file given where a PROBLEM.json goes: by its `.fjs` name, or by text that
    is not JSON but reads as one (Brandimarte's files are plain numbers)."""
    if path.suffix.lower() == ".fjs":
        return True
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError):
        return False
    if text.lstrip().startswith(("{", "[")):
        return False
    try:
        cp.parse_fjsp(text, name=path.stem)
    except cp.FjspFormatError:
        return False
    return True


def run(args: argparse.Namespace, console: Console) -> int:
    if bool(args.problem) == bool(args.fjsp):
        raise WorldError("give either PROBLEM.json or --fjsp FILE")
    the_parameters = parameters(args, from_launch=True)
    if args.problem and is_fjsp_file(Path(args.problem)):
        args.fjsp, args.problem = args.problem, None  # the format is known: no need to say --fjsp
    if args.fjsp:
        try:
            problem = cp.to_problem(cp.read_fjsp(args.fjsp))
        except OSError as exc:
            raise WorldError(f"cannot read {args.fjsp}: {exc.strerror or exc}") from None
    else:
        problem = load_problem(Path(args.problem))
    schedule = cp.solve(problem, the_parameters)
    if args.json:
        data = schedule.model_dump(mode="json")
        if args.fjsp:
            data = {k: data[k] for k in ("status", "makespan_s", "bound", "gap", "solve_time_s", "reproducible", "stopped_by",
                                         "parameters")}
            data["assignments"] = cp.fjsp_assignments(schedule)
        emit_json({"schedule": data})
    else:
        # An FJSP file's times are in its own units, not seconds.
        console.print(schedule_view(problem, schedule, unit="time units" if args.fjsp else "s"))
    return EXIT_OK if schedule.has_solution else EXIT_CANNOT
