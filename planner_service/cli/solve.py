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
from planner_service.settings import Settings

from .options import EXIT_CANNOT, EXIT_OK, add_command, add_solver_flags, emit_json, parameters

__all__ = ["EXAMPLES", "add_parser", "is_fjsp_file", "load_problem", "run"]

EXAMPLES = """examples:
  tessera plan "Build the letter L" --json > plan.json && tessera solve plan.json
  tessera solve problem.json --time-limit 30 --json
  tessera solve problem.json --time-limit 10 --fast        # not reproducible: CP-SAT's parallel portfolio
  tessera solve --fjsp planner_service/data/shared/benchmarks/fjsp/brandimarte/mk01.fjs --time-limit 10 --workers 2
"""


def add_parser(sub, settings: Settings) -> None:
    p = add_command(sub, "solve", help="schedule a saved SchedulingProblem or an FJSP instance",
                    description="Solve PROBLEM.json (a SchedulingProblem, or a plan JSON with one inside) "
                                   "or a flexible job-shop file.",
                    examples=EXAMPLES)
    p.add_argument("problem", nargs="?", metavar="PROBLEM.json",
                   help="problem file (a .fjs file, or a file that reads as one, is solved as with --fjsp)")
    p.add_argument("--fjsp", metavar="FILE", help="a Brandimarte-format .fjs instance instead")
    add_solver_flags(p, settings)
    p.add_argument("--json", action="store_true", help="print {\"schedule\": ...} as JSON")
    p.set_defaults(run=run)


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
    the_parameters = parameters(args)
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
            data = {k: data[k] for k in ("status", "makespan_s", "bound", "gap", "solve_time_s", "parameters")}
            data["assignments"] = cp.fjsp_assignments(schedule)
        emit_json({"schedule": data})
    else:
        # An FJSP file's times are in its own units, not seconds.
        console.print(schedule_view(problem, schedule, unit="time units" if args.fjsp else "s"))
    return EXIT_OK if schedule.has_solution else EXIT_CANNOT
