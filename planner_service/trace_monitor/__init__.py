"""The mission's rules, checked on what really happened: a second judge, after the planner.

The planner turns a MissionSpec into constraints (grounding, cp_models) and trusts its schedule
to keep them. This package reads the same spec, and the trace of what the agents reported, and
checks every rule again with past-time temporal-logic monitors (reelay). It imports nothing of
grounding or cp_models: a bug in the planner's reading of a rule cannot make its own trace look
right (docs/trace_monitor.md).

Modules: `trace` (what happened, as JSON-able data), `selection` (which cells a selector names,
read again), `rules` (spec -> formulas), `judge` (formulas x trace -> violations).
"""

from .judge import Verdict, Violation, judge
from .rules import RuleMonitor, compile_rules
from .trace import Trace, TraceStep, TraceTask, trace_from_run

__all__ = ["RuleMonitor", "Trace", "TraceStep", "TraceTask", "Verdict", "Violation", "compile_rules", "judge", "trace_from_run"]
