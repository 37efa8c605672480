"""cp_models: pure scheduling functions. SchedulingProblem -> Schedule with CP-SAT, the greedy
baseline, the independent checker, infeasibility explanation and the FJSP importer.
No HTTP, no LLM, no Zenoh, no printing.

The names below are loaded on first use (PEP 562), so that `import cp_models` costs nothing until a
name is read: the data models (problem, schedule) need pydantic only, while the solver, the
greedy scheduler and the explanation import OR-Tools (about half a second). `tessera --help`
never pays for it.
"""

from __future__ import annotations

# Each public name and the module of this package that defines it.
_WHERE = {
    "check_schedule": "checker",
    "CpModelsError": "errors", "FjspFormatError": "errors", "ScheduleInvalidError": "errors",
    "explain_infeasibility": "explain",
    "FjspInstance": "fjsp", "fjsp_assignments": "fjsp", "parse_fjsp": "fjsp", "read_fjsp": "fjsp",
    "to_problem": "fjsp",
    "greedy_choices": "greedy", "greedy_schedule": "greedy",
    **dict.fromkeys(("Agent", "AllowedAgents", "Constraint", "Deadline", "ExclusiveZones", "MaxTasks", "Objective",
                     "Option", "Order", "Precedence", "SchedulingProblem", "Separation", "Source", "Task"), "problem"),
    **dict.fromkeys(("Assignment", "Conflict", "Schedule", "SolveParameters", "SolveStatus", "StopReason"),
                    "schedule"),
    "solve": "solver",
    "warm_start_choices": "warm_start",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> object:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    # __import__, not importlib.import_module: `python -X importtime` lists only the former.
    value = getattr(__import__(f"{__name__}.{module}", fromlist=[name]), name)
    globals()[name] = value  # read once: later reads are plain module attributes
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
