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

__all__ = ["load_problem", "run"]


def load_problem(path: Path) -> cp.SchedulingProblem:
    data = read_json(path, "problem file")
    if isinstance(data, dict) and "problem" in data and "tasks" not in data:
        data = data["problem"]
    try:
        return cp.SchedulingProblem.model_validate(data)
    except ValidationError as exc:
        raise WorldError(f"{path} is not a valid SchedulingProblem: {invalid_fields(exc, 'problem')}") from None


def run(args: argparse.Namespace, console: Console) -> int:
    if bool(args.problem) == bool(args.fjsp):
        raise WorldError("give either PROBLEM.json or --fjsp FILE")
    the_parameters = parameters(args)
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
