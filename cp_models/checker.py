"""Independent schedule checker.

It shares no code with the model or the greedy scheduler on purpose: it reads the problem and the
schedule as plain JSON data (dicts, as `tessera plan --json` prints them) and re-derives every rule
from scratch, so a bug in the model cannot hide itself. An empty list means the schedule is valid.

One function per rule. The rules about the assignments themselves come first: when a task is
missing or done by an option it does not have, the timing rules have nothing sound to check.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

__all__ = ["check_schedule"]

Json = dict[str, Any]  # the checker reads problems and schedules as their JSON, not the models

_TOL_MS = 1  # start/end are printed in seconds with millisecond precision


def _ms(seconds: float) -> int:
    return round(float(seconds) * 1000)


def _dump(obj: Any) -> Any:
    return obj.model_dump(mode="json") if hasattr(obj, "model_dump") else obj


def _overlap(a: tuple[int, int], b: tuple[int, int]) -> bool:
    return a[0] < b[1] - _TOL_MS and b[0] < a[1] - _TOL_MS


def _effort_millipoints(option: Mapping[str, Any]) -> int:
    # A problem saved before the field was renamed calls it "effort" (also milli-points).
    return int(option.get("effort_millipoints", option.get("effort", 0)))


class _Facts(NamedTuple):
    """The problem and the schedule, indexed: what every rule reads."""

    problem: Json
    schedule: Json
    by_task: dict[str, Json]
    span: dict[str, tuple[int, int]]
    chosen: dict[str, Json]

    @property
    def agent_kind(self) -> dict[str, str]:
        return {a["id"]: a["kind"] for a in self.problem["agents"]}

    @property
    def sources(self) -> dict[str, Json]:
        return {src["id"]: src for src in self.problem.get("sources", [])}

    def kind_of(self, tid: str) -> str:
        return self.agent_kind[self.by_task[tid]["agent_id"]]


# --- the assignments themselves ----------------------------------------------------------------

def _check_each_task_once(p: Json, s: Json) -> tuple[dict[str, Json], list[str]]:
    errors: list[str] = []
    tasks = {t["id"] for t in p["tasks"]}
    by_task: dict[str, Json] = {}
    for a in s.get("assignments", []):
        if a["task_id"] in by_task:
            errors.append(f"task {a['task_id']} is assigned twice")
        by_task[a["task_id"]] = a
    errors += [f"task {tid} is not assigned" for tid in tasks if tid not in by_task]
    errors += [f"assignment for unknown task {tid}" for tid in by_task if tid not in tasks]
    return by_task, errors


def _check_options(p: Json, by_task: dict[str, Json]) -> tuple[dict[str, Json], list[str]]:
    """Each assignment is one of its task's options (agent and source)."""
    tasks = {t["id"]: t for t in p["tasks"]}
    chosen, errors = {}, []
    for tid, a in by_task.items():
        matching = [
            o for o in tasks[tid]["options"]
            if o["agent_id"] == a["agent_id"] and o.get("source_id") == a.get("source_id")
        ]
        if matching:
            chosen[tid] = min(matching, key=lambda o: o["duration_ms"])
        else:
            errors.append(f"task {tid}: agent {a['agent_id']} with source {a.get('source_id')} is not an option")
    return chosen, errors


def _check_times(f: _Facts) -> list[str]:
    """No task starts before time 0 or lasts less than its option's duration."""
    errors = []
    for tid, (start, end) in f.span.items():
        if start < 0:
            errors.append(f"task {tid} starts before time 0")
        if tid not in f.chosen:
            continue
        needed = f.chosen[tid]["duration_ms"]
        if end - start < needed - _TOL_MS:
            errors.append(f"task {tid} lasts {end - start} ms, needs {needed} ms")
    return errors


def _check_cells(f: _Facts) -> list[str]:
    errors = []
    for t in f.problem["tasks"]:
        if t["id"] not in f.chosen:
            continue
        cell, reported = t.get("cell"), f.by_task[t["id"]].get("cell")
        if cell is not None and list(reported or []) != list(cell):
            errors.append(f"task {t['id']} is reported at cell {reported}, its cell is {cell}")
    return errors


def _check_blocks(f: _Facts) -> list[str]:
    """Each block comes from the task's source and serves one task only."""
    errors: list[str] = []
    used: dict[Any, str] = {}  # a block id, or None for an assignment that names none
    sources = f.sources
    for tid, a in f.by_task.items():
        if a.get("source_id") is None or tid not in f.chosen:
            continue
        block = a.get("block_id")
        if block not in sources[a["source_id"]]["block_ids"]:
            errors.append(f"task {tid}: block {block} is not in source {a['source_id']}")
        elif block in used:
            errors.append(f"block {block} is used by both {used[block]} and {tid}")
        else:
            used[block] = tid
    return errors


# --- timing rules --------------------------------------------------------------------------------

def _check_one_task_at_a_time(f: _Facts) -> list[str]:
    per_agent: dict[str, list[str]] = defaultdict(list)
    for tid, a in f.by_task.items():
        per_agent[a["agent_id"]].append(tid)
    errors = []
    for agent, tids in per_agent.items():
        tids.sort(key=lambda t: f.span[t])
        for x, y in zip(tids, tids[1:]):
            if _overlap(f.span[x], f.span[y]):
                errors.append(f"agent {agent} does {x} and {y} at the same time")
    return errors


def _check_precedences(f: _Facts) -> list[str]:
    return [
        f"{prec['before']} must end before {prec['after']} starts"
        for prec in f.problem.get("precedences", [])
        if f.span[prec["before"]][1] > f.span[prec["after"]][0] + _TOL_MS
    ]


def _check_source_waits(f: _Facts) -> list[str]:
    """A block of a source that is available only after a task (a block cleared back to a stock)
    is taken no earlier than that task's end."""
    errors = []
    sources = f.sources
    for tid, a in f.by_task.items():
        source = sources.get(a.get("source_id") or "")
        if source is None or source.get("available_after") is None:
            continue
        after = source["available_after"]
        if after not in f.span:
            errors.append(f"source {source['id']} is available after {after}, which is not a task of the schedule")
        elif f.span[after][1] > f.span[tid][0] + _TOL_MS:
            errors.append(f"task {tid} takes a block of source {source['id']} at {f.span[tid][0]} ms, "
                          f"before {after} ends at {f.span[after][1]} ms")
    return errors


# --- named constraints: one function per kind ------------------------------------------------------

def _check_allowed_agents(c: Json, f: _Facts, name: str) -> list[str]:
    allowed = set(c["agent_ids"])
    return [f"{name}: task {tid} is done by {f.by_task[tid]['agent_id']}"
            for tid in c["task_ids"] if f.by_task[tid]["agent_id"] not in allowed]


def _check_max_tasks(c: Json, f: _Facts, name: str) -> list[str]:
    counted = None if c.get("task_ids") is None else set(c["task_ids"])
    count = sum(1 for tid, a in f.by_task.items() if a["agent_id"] in set(c["agent_ids"])
                and (counted is None or tid in counted))
    return [f"{name}: {count} tasks, at most {c['max_tasks']} allowed"] if count > c["max_tasks"] else []


def _check_order(c: Json, f: _Facts, name: str) -> list[str]:
    first = set(c["first"]) - set(c["then"])
    then = set(c["then"]) - set(c["first"])
    if not (first and then):
        return []
    last_end = max(f.span[t][1] for t in first)
    first_start = min(f.span[t][0] for t in then)
    if last_end > first_start + _TOL_MS:
        return [f"{name}: a 'first' task ends at {last_end} ms after a 'then' task starts at {first_start} ms"]
    return []


def _check_deadline(c: Json, f: _Facts, name: str) -> list[str]:
    return [f"{name}: task {tid} ends at {f.span[tid][1]} ms"
            for tid in c["task_ids"] if f.span[tid][1] > c["deadline_ms"] + _TOL_MS]


def _check_exclusive_zones(c: Json, f: _Facts, name: str) -> list[str]:
    wanted = None if c.get("zones") is None else set(c["zones"])
    sources = f.sources
    in_zone: dict[str, list[str]] = defaultdict(list)
    for tid, a in f.by_task.items():
        if a.get("source_id") is None:
            continue
        zone = sources[a["source_id"]].get("zone")
        if zone is not None and (wanted is None or zone in wanted):
            in_zone[zone].append(tid)
    errors = []
    for zone, tids in in_zone.items():
        # Sorted by start, a task can only overlap one that starts before the latest end so far.
        tids.sort(key=lambda t: f.span[t])
        for i, x in enumerate(tids):
            for y in tids[i + 1:]:
                if f.span[y][0] >= f.span[x][1] - _TOL_MS:
                    break
                if _overlap(f.span[x], f.span[y]):
                    errors.append(f"{name}: {x} and {y} use zone {zone} at the same time")
    return errors


def _check_separation(c: Json, f: _Facts, name: str) -> list[str]:
    k0, k1 = c["kinds"]
    errors = []
    for x, y in c["pairs"]:
        kinds = {f.kind_of(x), f.kind_of(y)}
        mixed = kinds == {k0, k1} if k0 != k1 else kinds == {k0}
        if mixed and _overlap(f.span[x], f.span[y]):
            errors.append(f"{name}: {x} and {y} overlap, done by a {f.kind_of(x)} and a {f.kind_of(y)}")
    return errors


_NAMED_RULES: dict[str, Callable[[Json, _Facts, str], list[str]]] = {
    "allowed_agents": _check_allowed_agents,
    "max_tasks": _check_max_tasks,
    "order": _check_order,
    "deadline": _check_deadline,
    "exclusive_zones": _check_exclusive_zones,
    "separation": _check_separation,
}


def _check_named_constraints(f: _Facts) -> list[str]:
    errors = []
    for c in f.problem.get("constraints", []):
        rule = _NAMED_RULES.get(c["kind"])
        if rule is None:
            errors.append(f"unknown constraint kind {c['kind']!r}")
        else:
            errors += rule(c, f, f"'{c['description']}'")
    return errors


# --- the reported figures ------------------------------------------------------------------------

def _check_makespan(f: _Facts) -> list[str]:
    makespan = max((end for _, end in f.span.values()), default=0)
    if abs(_ms(f.schedule.get("makespan_s", 0.0)) - makespan) > _TOL_MS:
        return [f"reported makespan {f.schedule.get('makespan_s')} s, the tasks end at {makespan / 1000} s"]
    return []


def _check_objective(f: _Facts) -> list[str]:
    """objective = time weight * makespan s + effort weight * effort points + balance weight * spread s."""
    weights = f.problem.get("objective", {})
    makespan_ms = max((end for _, end in f.span.values()), default=0)
    effort_points = sum(_effort_millipoints(o) for o in f.chosen.values()) / 1000
    busy: dict[str, int] = defaultdict(int)
    for o in f.chosen.values():
        busy[o["agent_id"]] += o["duration_ms"]
    loads = [busy[a] for a in f.agent_kind]
    imbalance_s = (max(loads) - min(loads)) / 1000 if loads else 0.0
    objective = (
        weights.get("time_weight", 1.0) * makespan_ms / 1000
        + weights.get("effort_weight", 0.0) * effort_points
        + weights.get("balance_weight", 0.0) * imbalance_s
    )
    reported = float(f.schedule.get("objective", 0.0))
    if abs(reported - objective) > 1e-3 * max(1.0, abs(objective)):
        return [f"reported objective {reported}, the schedule's objective is {objective:.6f}"]
    return []


def check_schedule(problem: Mapping[str, Any] | Any, schedule: Mapping[str, Any] | Any) -> list[str]:
    """Every violated rule, in words. Also checks the reported makespan and objective."""
    p, s = _dump(problem), _dump(schedule)
    by_task, errors = _check_each_task_once(p, s)
    if errors:
        return errors
    chosen, errors = _check_options(p, by_task)
    span = {tid: (_ms(a["start_s"]), _ms(a["end_s"])) for tid, a in by_task.items()}
    facts = _Facts(problem=p, schedule=s, by_task=by_task, span=span, chosen=chosen)
    # Only the options that exist have durations, cells and blocks to check.
    errors += _check_times(facts) + _check_cells(facts) + _check_blocks(facts)
    if errors:
        return errors
    for rule in (_check_one_task_at_a_time, _check_precedences, _check_source_waits, _check_named_constraints,
                 _check_makespan, _check_objective):
        errors += rule(facts)
    return errors
