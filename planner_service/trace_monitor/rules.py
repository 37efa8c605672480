"""The mission's rules and the planner's safety rules as past-time temporal-logic formulas over a
trace, in reelay's syntax (https://doganulus.github.io/reelay/). Each formula must hold at every
step of the trace; the first step at which it is false is the violation.

Atoms, per step (all false but the ones the step makes true; docs/trace_monitor.md has the table):
- `s_T` / `d_T`: task T started / was done now (by anyone); `s_T_A`, `e_T_A`, `d_T_A`: by agent A
  (`e`: ended, done or failed);
- `end`: the mission is over (a last, virtual step);
- numbers: `t`, plan seconds now; `n_G`, the target cells placed so far by the agents of group G.

"Agent A works on task T now" is the past-time formula `(not {e_T_A}) since {s_T_A}`.

This module reads the spec (domain/spec.py) and the judge's own selector reading (selection.py);
it does not import grounding or cp_models, whose reading of the same rules it is here to check.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from itertools import combinations

from planner_service.domain.spec import (
    AssignRule,
    DeadlineRule,
    MaxBlocksRule,
    MinBlocksRule,
    MissionSpec,
    MostRule,
    OrderRule,
    SeparationRule,
    SequenceRule,
    ShareRule,
)

from .selection import select
from .trace import Trace

__all__ = ["RuleMonitor", "compile_rules", "Names"]

Cell = tuple[int, int]
DEFAULT_SEPARATION_CELLS = 1  # the planner's own rule: never on the same or an adjacent cell at once


class Names:
    """Atom names: reelay identifiers, so tasks and agents become T<i> and A<i>."""

    def __init__(self, trace: Trace):
        self.task = {t: f"T{i}" for i, t in enumerate(sorted({x.task_id for x in trace.tasks} | {s.task_id for s in trace.steps}))}
        self.agent = {a: f"A{i}" for i, a in enumerate(sorted(set(trace.agents) | {s.agent_id for s in trace.steps}))}

    def atoms(self) -> list[str]:
        """Every event atom there can be in this trace."""
        out = []
        for t in self.task:
            out += [self.started(t), self.done(t)]
            for a in self.agent:
                out += [self.started(t, a), self.done(t, a), self.ended(t, a)]
        return out

    def started(self, task: str, agent: str | None = None) -> str:
        return f"s_{self.task[task]}" + (f"_{self.agent[agent]}" if agent else "")

    def done(self, task: str, agent: str | None = None) -> str:
        return f"d_{self.task[task]}" + (f"_{self.agent[agent]}" if agent else "")

    def ended(self, task: str, agent: str) -> str:
        return f"e_{self.task[task]}_{self.agent[agent]}"

    def working(self, task: str, agent: str) -> str:
        return f"((not {{{self.ended(task, agent)}}}) since {{{self.started(task, agent)}}})"


@dataclass(frozen=True)
class RuleMonitor:
    """One formula: `kind` is what sort of rule it comes from (order, sequence, assign, limit,
    deadline, separation, stock_zone), `rule` the rule in words, `subject` what this formula is
    about within it (a pair of tasks, a cell), `counters` the numbers it reads {name: agents}."""

    kind: str
    rule: str
    subject: str
    formula: str
    counters: dict[str, frozenset[str]] = field(default_factory=dict)


def _conj(parts: list[str]) -> str:
    return " and ".join(f"({p})" for p in parts) if parts else "true"


def _disj(parts: list[str]) -> str:
    return " or ".join(parts) if parts else "false"


def _cell(c: Cell) -> str:
    return f"[{c[0]}, {c[1]}]"


def compile_rules(trace: Trace) -> list[RuleMonitor]:
    names = Names(trace)
    out = _safety(trace, names)
    if trace.spec is not None:
        out += _mission(trace.spec, trace, names)
    return out


# --- the planner's safety rules ---------------------------------------------------------------


def _works(trace: Trace) -> list[tuple[str, str, Cell, str | None]]:
    """(task, agent, cell, stock) of every attempt the trace saw start."""
    return list(dict.fromkeys((s.task_id, s.agent_id, s.cell, s.stock_id) for s in trace.steps if s.event == "started"))


def _apart(names: Names, x: tuple, y: tuple) -> str:
    return f"not ({names.working(x[0], x[1])} and {names.working(y[0], y[1])})"


def _safety(trace: Trace, names: Names) -> list[RuleMonitor]:
    out: list[RuleMonitor] = []
    works = _works(trace)
    kinds = trace.agents
    separation = next((r for r in reversed(trace.spec.rules) if isinstance(r, SeparationRule)), None) if trace.spec is not None else None
    radius = separation.min_cells if separation else DEFAULT_SEPARATION_CELLS
    words = separation.describe() if separation else "a person and an arm never work on the same or adjacent cells at the same time"
    if {"human", "manipulator"} <= set(kinds.values()):
        for x, y in combinations(works, 2):
            if {kinds.get(x[1]), kinds.get(y[1])} != {"human", "manipulator"}:
                continue
            if max(abs(x[2][0] - y[2][0]), abs(x[2][1] - y[2][1])) <= radius:
                out.append(RuleMonitor("separation", words, f"{x[0]} ({x[1]}) and {y[0]} ({y[1]})", _apart(names, x, y)))
    if len(kinds) > 1:
        for x, y in combinations(works, 2):
            if x[1] != y[1] and x[3] is not None and x[3] == y[3]:
                out.append(
                    RuleMonitor(
                        "stock_zone",
                        "one agent at a time in each stock area",
                        f"{x[0]} ({x[1]}) and {y[0]} ({y[1]}) in stock {x[3]}",
                        _apart(names, x, y),
                    )
                )
    return out


# --- the mission's rules ----------------------------------------------------------------------


def _who(rule, kinds: Mapping[str, str]) -> set[str]:
    return {a for a, k in kinds.items() if (a == rule.agent if rule.agent is not None else k == rule.agent_kind)}


def _places(trace: Trace) -> dict[Cell, str]:
    """The place task of each target cell the plan has work for (a cell already right has none)."""
    return {t.cell: t.task_id for t in trace.tasks if t.kind == "place"}


def _before(names: Names, places: dict[Cell, str], first: set[Cell], then: set[Cell]) -> list[tuple[str, str]]:
    """One (subject, formula) per cell of `then`: it starts only once every cell of `first` is done."""
    first = {c for c in first if c in places}
    need = _conj([f"once{{{names.done(places[c])}}}" for c in sorted(first)])
    return [(f"{_cell(c)} after {len(first)} cell(s)", f"{{{names.started(places[c])}}} -> ({need})") for c in sorted(then) if c in places and first]


def _sequence_groups(rule: SequenceRule, cells: set[Cell], letters: list[set[Cell]]) -> list[set[Cell]]:
    # spec.py's SequenceRule: a cell in several steps is the first one's; a sweep is a group per
    # row (or column) in its direction.
    claimed: set[Cell] = set()
    groups: list[set[Cell]] = []
    for step in rule.steps:
        mine = select(step.selector, cells, letters) - claimed
        claimed |= mine
        if step.sweep is None:
            groups.append(mine)
            continue
        axis = 1 if step.sweep in ("top_to_bottom", "bottom_to_top") else 0
        lines = sorted({c[axis] for c in mine}, reverse=step.sweep in ("bottom_to_top", "right_to_left"))
        groups += [{c for c in mine if c[axis] == k} for k in lines]
    return [g for g in groups if g]


def _assign_cells(spec: MissionSpec, cells: set[Cell], letters: list[set[Cell]], kinds: Mapping[str, str]):
    """Each assign rule with the cells the judge holds it to. Where two 'only' rules for different
    agents claim one cell (a T's junction), the planner decides by how precisely each names it; the
    judge does not second-guess that and checks such a cell against neither."""
    rules = [r for r in spec.rules if isinstance(r, AssignRule)]
    cells_of = {id(r): select(r.selector, cells, letters) for r in rules}
    claims: dict[Cell, set[frozenset[str]]] = {}
    for r in rules:
        if r.mode == "only":
            for c in cells_of[id(r)]:
                claims.setdefault(c, set()).add(frozenset(_who(r, kinds)))
    contested = {c for c, whos in claims.items() if len(whos) > 1}
    return [(r, cells_of[id(r)] - contested if r.mode == "only" else cells_of[id(r)]) for r in rules]


def _one_letter(spec: MissionSpec, cells: set[Cell]) -> list[set[Cell]]:
    """A trace that does not say how its target splits into letters (a stored plan keeps only the
    cells): one glyph is its one letter; for a longer text the letter-wise selectors select nothing,
    so the judge leaves those rules unchecked rather than guess."""
    text = getattr(spec.goal, "text", None)
    return [cells] if text is None or len(text) == 1 else []


def _mission(spec: MissionSpec, trace: Trace, names: Names) -> list[RuleMonitor]:
    cells: set[Cell] = {(c[0], c[1]) for c in trace.target_cells}
    letters: list[set[Cell]] = [{(c[0], c[1]) for c in letter} for letter in trace.letters] or _one_letter(spec, cells)
    places = _places(trace)
    kinds = trace.agents
    out: list[RuleMonitor] = []
    for rule, bound in _assign_cells(spec, cells, letters, kinds):
        who = _who(rule, kinds)
        barred = [a for a in kinds if (a not in who) == (rule.mode == "only")]
        for c in sorted(bound):
            if c in places and barred:
                bad = _disj([f"{{{names.done(places[c], a)}}}" for a in sorted(barred)])
                out.append(RuleMonitor("assign", rule.describe(), f"{_cell(c)} not by {', '.join(sorted(barred))}", f"not ({bad})"))
    for i, rule in enumerate(spec.rules):
        if isinstance(rule, OrderRule):
            first, then = select(rule.first, cells, letters), select(rule.then_selector(), cells, letters)
            for subject, formula in _before(names, places, first - then, then - first):
                out.append(RuleMonitor("order", rule.describe(), subject, formula))
        elif isinstance(rule, SequenceRule):
            groups = _sequence_groups(rule, cells, letters)
            for k, (a, b) in enumerate(zip(groups, groups[1:]), start=1):
                for subject, formula in _before(names, places, a, b):
                    out.append(RuleMonitor("sequence", f"{rule.describe()} (step {k})", subject, formula))
        elif isinstance(rule, MaxBlocksRule | MinBlocksRule | ShareRule | MostRule):
            if isinstance(rule, MostRule):
                group, cap = set(kinds) - _who(rule, kinds), (len(cells) - 1) // 2
            elif isinstance(rule, MinBlocksRule):  # at least N by them: the others at most the rest (rules.rule_cap)
                group, cap = set(kinds) - _who(rule, kinds), len(cells) - rule.min_blocks
            else:
                group = _who(rule, kinds)
                cap = rule.max_blocks if isinstance(rule, MaxBlocksRule) else rule.max_blocks(len(cells))
            if group:
                counter = f"n_G{i}"
                out.append(
                    RuleMonitor(
                        "limit",
                        rule.describe(),
                        f"{', '.join(sorted(group))} place at most {cap}",
                        f"{{{counter} <= {cap}}}",
                        {counter: frozenset(group)},
                    )
                )
        elif isinstance(rule, DeadlineRule):
            for c in sorted(select(rule.selector, cells, letters)):
                if c in places:
                    d = names.done(places[c])
                    out.append(
                        RuleMonitor(
                            "deadline",
                            rule.describe(),
                            f"{_cell(c)} by {rule.within_s:g} s",
                            f"({{{d}}} -> {{t <= {rule.within_s}}}) and ({{end}} -> once{{{d}}})",
                        )
                    )
    return out
