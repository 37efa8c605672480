"""Flexible job-shop (.fjs, Brandimarte format) import, so the scheduling core can be measured
against published best solutions.

Jobs become precedence chains of tasks, machines become agents of kind "machine", and one time
unit of the file becomes one second.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import FjspFormatError
from .problem import Agent, Option, Precedence, SchedulingProblem, Task
from .schedule import Schedule

__all__ = ["FjspInstance", "fjsp_assignments", "parse_fjsp", "read_fjsp", "to_problem"]

UNIT_MS = 1000


@dataclass(frozen=True)
class FjspInstance:
    name: str
    machines: int
    # jobs[j][o] = ((machine, duration), ...) with 0-based machines
    jobs: tuple[tuple[tuple[tuple[int, int], ...], ...], ...]

    @property
    def operations(self) -> int:
        return sum(len(j) for j in self.jobs)


def parse_fjsp(text: str, name: str = "fjsp") -> FjspInstance:
    lines = [ln.split() for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise FjspFormatError(f"{name}: empty file")
    try:
        n_jobs, n_machines = int(lines[0][0]), int(lines[0][1])
    except (IndexError, ValueError):
        raise FjspFormatError(f"{name}: line 1 must start with '<jobs> <machines>'") from None
    if len(lines) - 1 < n_jobs:
        raise FjspFormatError(f"{name}: header says {n_jobs} jobs, the file has {len(lines) - 1} job lines")
    jobs = []
    for j, tokens in enumerate(lines[1 : n_jobs + 1]):
        where = f"{name}: job {j + 1}"
        try:
            values = [int(v) for v in tokens]
        except ValueError:
            raise FjspFormatError(f"{where}: non-integer token") from None
        pos, ops = 1, []
        for o in range(values[0] if values else 0):
            if pos >= len(values):
                raise FjspFormatError(f"{where}: operation {o + 1} is missing")
            k = values[pos]
            pairs = values[pos + 1 : pos + 1 + 2 * k]
            if k < 1 or len(pairs) != 2 * k:
                raise FjspFormatError(f"{where}: operation {o + 1} has a bad machine list")
            alternatives = tuple((pairs[i] - 1, pairs[i + 1]) for i in range(0, 2 * k, 2))
            for m, d in alternatives:
                if not 0 <= m < n_machines or d <= 0:
                    raise FjspFormatError(f"{where}: operation {o + 1} has machine {m + 1} or duration {d} out of range")
            ops.append(alternatives)
            pos += 1 + 2 * k
        if not values or pos != len(values):
            raise FjspFormatError(f"{where}: token count does not add up")
        jobs.append(tuple(ops))
    return FjspInstance(name=name, machines=n_machines, jobs=tuple(jobs))


def read_fjsp(path: str | Path) -> FjspInstance:
    path = Path(path)
    return parse_fjsp(path.read_text(), name=path.stem)


def _task_id(j: int, o: int) -> str:
    return f"j{j}o{o}"


def to_problem(instance: FjspInstance) -> SchedulingProblem:
    tasks, precedences = [], []
    for j, ops in enumerate(instance.jobs):
        for o, alternatives in enumerate(ops):
            tasks.append(
                Task(
                    id=_task_id(j, o),
                    options=[Option(agent_id=f"m{m}", duration_ms=d * UNIT_MS) for m, d in alternatives],
                )
            )
            if o:
                precedences.append(Precedence(before=_task_id(j, o - 1), after=_task_id(j, o)))
    return SchedulingProblem(
        name=instance.name,
        agents=[Agent(id=f"m{m}", kind="machine") for m in range(instance.machines)],
        tasks=tasks,
        precedences=precedences,
    )


_ID = re.compile(r"j(\d+)o(\d+)")


def fjsp_assignments(schedule: Schedule) -> list[dict[str, Any]]:
    """The contract's FJSP rows: 0-based job, op and machine, times in the file's units."""
    rows = []
    for a in schedule.assignments:
        match = _ID.fullmatch(a.task_id)
        if match is None:
            raise ValueError(f"task {a.task_id!r} is not an FJSP operation (jJoO)")
        j, o = map(int, match.groups())
        rows.append({"job": j, "op": o, "machine": int(a.agent_id[1:]), "start_s": a.start_s, "end_s": a.end_s})
    return sorted(rows, key=lambda r: (r["job"], r["op"]))
