"""`tessera`: the command line. Parsing and presentation only; the work happens in the pipeline.

`parsers` holds every command's flags, help and examples (with `flags`, the ones they share); one
module per command (`plan`, `interpret`, `solve`, `evaluate` for eval, `demo`, `worker`, `serve`,
`stop_workers` for stop-workers, `agents`, `db`, `world`, `router`, `protocol`) has `run(args, console) -> exit code` and is
imported only when its command runs, so that `--help` and a bad flag answer at once; `options`
builds what the flags say (world, solver parameters, LLM settings), `session` the LLM adapter of
one command, `output` the exit codes and the JSON printer.

Exit codes: 0 done; 2 the mission or input cannot be planned (the message says why); 1 a bug.
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import traceback
from typing import TYPE_CHECKING, Any, cast

from .commands import COMMAND_HELP, DESCRIPTION, PLAN_EXAMPLES
from .output import EXIT_BUG, EXIT_CANNOT, emit_json

if TYPE_CHECKING:
    from pydantic import ValidationError
    from rich.console import Console

    from planner_service.settings import Settings

__all__ = ["build_parser", "main", "world_from_args"]


def __getattr__(name: str):
    if name == "world_from_args":  # the worlds of the corpus's `args` (tessera eval, bench)
        from .options import world_from_args

        return world_from_args
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _top_parser() -> tuple[argparse.ArgumentParser, argparse._SubParsersAction]:
    parser = argparse.ArgumentParser(prog="tessera", description=DESCRIPTION, epilog=PLAN_EXAMPLES,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    return parser, parser.add_subparsers(dest="command", required=True, metavar="COMMAND")


def build_parser(settings: Settings) -> argparse.ArgumentParser:
    from .parsers import COMMANDS

    parser, sub = _top_parser()
    for command in COMMANDS:
        command(sub, settings)
    return parser


def _overview_parser() -> argparse.ArgumentParser:
    """The list of commands alone, the same as build_parser's top level, without any command's flags."""
    parser, sub = _top_parser()
    for name, help in COMMAND_HELP.items():
        sub.add_parser(name, help=help)
    return parser


def _names_no_command(argv: list[str]) -> bool:
    """`tessera`, `tessera --help`: no word that is not a flag, so no command to build the flags of."""
    return all(arg.startswith("-") for arg in argv)


def _settings_error(exc: ValidationError, argv: list[str]) -> int:
    """A TESSERA_* variable that does not parse: say which, without a traceback."""
    from planner_service.settings import Settings
    from planner_service.store_location import masked

    prefix = "TESSERA_LLM_" if exc.title == "LLMSettings" else "TESSERA_"

    def name(loc: tuple) -> str:
        joined = "_".join(str(p) for p in loc).upper()
        if not joined.startswith("TESSERA_"):
            return prefix + joined
        # A field with environment names of its own (TESSERA_DB, or TESSERA_DB_PATH): the one that is set.
        given = {k.upper() for k in os.environ}
        for field in Settings.model_fields.values():
            choices = getattr(field.validation_alias, "choices", [])
            if joined in choices:
                return next((c for c in choices if isinstance(c, str) and c in given), joined)
        return joined

    def value(given: object) -> str:  # a database URL's password is never printed
        return repr(masked(given) if isinstance(given, str) and "://" in given else given)

    message = "bad environment setting: " + "; ".join(
        f"{name(e['loc'])}={value(e.get('input'))}: {e['msg']}" for e in exc.errors()[:3])
    if "--json" in argv:
        emit_json({"error": {"kind": "invalid", "message": message}})
    else:
        print(message, file=sys.stderr)
    return EXIT_CANNOT


def _json_usage_errors(parser: argparse.ArgumentParser) -> None:
    """With --json, a usage error is the contract's JSON error too, not just text on stderr."""

    def error(message: str):
        emit_json({"error": {"kind": "usage", "message": message}})
        raise SystemExit(EXIT_CANNOT)

    parser.error = error  # type: ignore[method-assign]
    for action in parser._subparsers._group_actions if parser._subparsers else []:
        for sub in getattr(action, "choices", {}).values():
            sub.error = error  # type: ignore[method-assign]


# The extra (pyproject.toml) that brings each optional module: a planner-only install has none.
EXTRA_OF = {"mujoco": "sim", "PIL": "sim", "rerun": "record", "fastapi": "service", "uvicorn": "service",
            "sse_starlette": "service", "pebble": "service", "fastapi_offline": "service", "psycopg": "postgres"}


def _missing_extra(exc: BaseException) -> str | None:
    """'this needs the sim extra ...' for an optional module that is not installed, else None."""
    if not isinstance(exc, ModuleNotFoundError) or exc.name is None:
        return None
    extra = EXTRA_OF.get(exc.name.split(".")[0])
    if extra is None:
        return None
    return (f"this command needs the '{extra}' extra ({exc.name} is not installed): "
            f"pip install 'tessera[{extra}]' (or 'tessera[all]'; `make setup` installs everything)")


def _report(exc: BaseException, as_json: bool, console: Console) -> int:
    """Every way a command can end badly, as the contract's words (or JSON) and exit code."""
    from rich.markup import escape

    from cp_models.errors import FjspFormatError
    from planner_service.errors import AdapterError, MissionError, TesseraError

    if (missing := _missing_extra(exc)) is not None:
        if as_json:
            emit_json({"error": {"kind": "invalid", "message": missing}})
        else:
            print(missing, file=sys.stderr)
        return EXIT_CANNOT
    if isinstance(exc, FjspFormatError):
        if as_json:
            emit_json({"error": {"kind": "invalid", "message": str(exc)}})
        else:
            console.print(f"[bold]Cannot solve:[/bold] {escape(str(exc))}")
        return EXIT_CANNOT
    if isinstance(exc, (MissionError, AdapterError)):
        if as_json:
            emit_json(exc.to_json())
        else:
            label = "Question" if exc.kind == "clarification" else "Cannot plan"
            console.print(f"[bold]{label}:[/bold] {escape(exc.message)}")
            if isinstance(exc, MissionError) and exc.suggestions:
                from planner_service.render import suggestions_view

                console.print("[bold]Suggestions:[/bold]")
                console.print(suggestions_view(exc.suggestions))
        return EXIT_CANNOT
    if isinstance(exc, TesseraError):
        if as_json:
            emit_json({"error": {"kind": "invalid", "message": str(exc)}})
        else:
            console.print(f"[bold]Cannot plan:[/bold] {escape(str(exc))}")
        return EXIT_CANNOT
    # A bug: say so plainly, keep the traceback for those who ask.
    if os.environ.get("TESSERA_DEBUG"):
        traceback.print_exception(exc)
    message = f"internal error ({type(exc).__name__}: {exc}); set TESSERA_DEBUG=1 for details"
    if as_json:
        emit_json({"error": {"kind": "internal", "message": message}})
    else:
        print(message, file=sys.stderr)
    return EXIT_BUG


def _console() -> Console:
    from rich.console import Console

    # Piped output gets a fixed, roomy width instead of the 80 columns rich assumes.
    return Console(highlight=False, width=None if sys.stdout.isatty() else 110)


class _ConsoleOnFirstUse:
    """Stands for the command's console; the first attribute read makes it (`_console`)."""

    def __init__(self) -> None:
        self._made: Console | None = None

    def __getattr__(self, name: str) -> Any:
        if self._made is None:
            self._made = _console()
        return getattr(self._made, name)


def main(argv: list[str] | None = None) -> int:
    if argv is not None:  # called in-process (tests, bench): the garbage collector is the caller's business
        return _main(list(argv), own_process=False)
    # A process of its own (the `tessera` script, `python -m planner_service.cli`). Start-up makes
    # some 60,000 objects that live until the exit (modules, classes, pydantic's schemas), and the
    # cyclic garbage collector kept walking them: about 0.05 s of collections while the modules
    # load, and 0.15-0.2 s at the exit, where Python's finalization collects the whole heap several
    # times over (`tessera plan --json`, bench/startup.py). So no collection during start-up, what
    # it made is frozen (never walked again) before the command runs, and the heap left at the
    # exit is frozen too: the exit handlers still run and objects are still freed as their counts
    # drop; only reference cycles still standing at the exit are left to the operating system.
    gc.disable()
    try:
        return _main(sys.argv[1:], own_process=True)
    finally:
        gc.freeze()


def _main(argv_list: list[str], own_process: bool) -> int:
    # Nothing here multiplies matrices big enough for BLAS threads, and OpenBLAS starting one per core
    # when numpy loads (OR-Tools' cp_model imports it) cost 60-80 ms of every plan's start. A value
    # the user set stands; spawned workers inherit it (their MuJoCo math is small too).
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    if _names_no_command(argv_list):
        overview = _overview_parser()
        if "--json" in argv_list:
            _json_usage_errors(overview)
        overview.parse_args(argv_list)  # prints the help, or says a command is needed: either way it exits
    from pydantic import ValidationError

    from planner_service.settings import Settings

    try:
        settings = Settings()
    except ValidationError as exc:
        return _settings_error(exc, argv_list)
    parser = build_parser(settings)
    if "--json" in argv_list:
        _json_usage_errors(parser)
    args = parser.parse_args(argv_list)
    # Only now, with the flags read, the presentation and the command itself. With --json the
    # command prints its JSON with emit_json and the console at most for a note, so rich (20 ms of
    # `tessera plan --json`'s start) is imported only if that note comes.
    as_json = getattr(args, "json", False)
    console = cast("Console", _ConsoleOnFirstUse()) if as_json else _console()
    try:
        # __import__ (not importlib.import_module) so that `python -X importtime` lists the command.
        command = __import__(f"{__name__}.{args.command_module}", fromlist=["run"])
        if own_process:
            gc.freeze()  # start-up is over (see main)
            gc.enable()
        return command.run(args, console)
    except KeyboardInterrupt:
        return 130
    except Exception as exc:
        return _report(exc, as_json, console)
