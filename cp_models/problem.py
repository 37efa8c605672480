"""The scheduling problem: plain data that any front end can produce and `tessera solve` re-solves.

A problem is a set of tasks. Each task is done exactly once, by one of its *options*: an agent, the
source its material comes from (a group of interchangeable blocks, or none), a fixed duration and an
effort cost. Hard structure (one option per task, one task at a time per agent, source capacity,
precedences, a source's `available_after` task) always holds. Everything a mission asks for on top
of that is a *named constraint* with an id and a sentence, so that an infeasible mission can be
explained in words.

Times are integer milliseconds; effort is integer milli-points of ergonomic strain (`effort_millipoints`;
the Schedule reports the total in points).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import AliasChoices, BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "SCHEMA_VERSION",
    "Agent",
    "AllowedAgents",
    "Constraint",
    "Deadline",
    "ExclusiveZones",
    "MaxTasks",
    "Objective",
    "Option",
    "Order",
    "Precedence",
    "SchedulingProblem",
    "Separation",
    "Source",
    "Task",
    "exclusive_zone_sets",
]

SCHEMA_VERSION = "1"
# CP-SAT's model is integer, 64 bits: a duration, an effort or a weight past these would overflow the
# objective's sum (or be rounded to nothing) instead of being refused with words. Far above any mission:
# a task of 11.6 days, a deadline of 31 years; only the weights' ratios matter.
MAX_DURATION_MS = 10**9
MAX_DEADLINE_MS = 10**12
MAX_EFFORT_MILLIPOINTS = 10**9
MAX_WEIGHT = 1e6


class _Data(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Agent(_Data):
    id: str = Field(min_length=1)
    kind: str = Field(min_length=1, description="human | manipulator | machine")


class Source(_Data):
    """Interchangeable blocks in one place: any of them serves any task that draws from the source."""

    id: str = Field(min_length=1)
    zone: str | None = Field(None, description="area the source lies in, for exclusive-zone rules")
    block_ids: list[str] = Field(min_length=1, description="nearest first: assigned in start order")
    available_after: str | None = Field(
        None, description="a task id: no block of this source may be taken before that task has ended (a block "
                          "cleared off a wrong cell back to a stock is placed again only after its clear)")


class Option(_Data):
    agent_id: str
    source_id: str | None = None
    duration_ms: int = Field(ge=0, le=MAX_DURATION_MS)
    # Integer for CP-SAT. Problems saved before the rename call it "effort" (same unit), still read.
    # The plugin flags every AliasChoices; the field's own name is the first choice, so it is set by name too.
    effort_millipoints: int = Field(  # type: ignore[pydantic-alias]
        default=0, ge=0, le=MAX_EFFORT_MILLIPOINTS, validation_alias=AliasChoices("effort_millipoints", "effort"),
        description="ergonomic strain, milli-points (1000 = one point of the objective's effort term)",
    )


class Task(_Data):
    id: str = Field(min_length=1)
    cell: tuple[int, int] | None = Field(None, description="[col, row] the task works on, if any")
    label: str | None = None
    options: list[Option] = Field(min_length=1)


class Precedence(_Data):
    before: str
    after: str


class _Named(_Data):
    id: str = Field(min_length=1)
    description: str = Field(min_length=1, description="the rule in words, used in explanations")


class AllowedAgents(_Named):
    """The tasks may only be done by these agents."""

    kind: Literal["allowed_agents"] = "allowed_agents"
    task_ids: list[str]
    agent_ids: list[str]


class MaxTasks(_Named):
    """These agents together do at most `max_tasks` tasks (of `task_ids`, when given: "the person
    places at most 2 blocks" counts placements, not the clears that take stray blocks away)."""

    kind: Literal["max_tasks"] = "max_tasks"
    agent_ids: list[str]
    max_tasks: int = Field(ge=0)
    task_ids: list[str] | None = Field(None, description="only these tasks count (None: every task)")

    def counts(self, task_id: str) -> bool:
        return self.task_ids is None or task_id in self.task_ids


class Order(_Named):
    """Every task in `first` minus `then` ends before any task in `then` minus `first` starts."""

    kind: Literal["order"] = "order"
    first: list[str]
    then: list[str]

    def strict_sets(self) -> tuple[set[str], set[str]]:
        """(first minus then, then minus first): the tasks the rule really orders."""
        first, then = set(self.first), set(self.then)
        return first - then, then - first


class Deadline(_Named):
    kind: Literal["deadline"] = "deadline"
    task_ids: list[str]
    deadline_ms: int = Field(ge=0, le=MAX_DEADLINE_MS)


class ExclusiveZones(_Named):
    """Tasks whose sources lie in the same zone never overlap in time (one agent at a time there)."""

    kind: Literal["exclusive_zones"] = "exclusive_zones"
    zones: list[str] | None = Field(None, description="None means every zone")


class Separation(_Named):
    """The two tasks of each pair never overlap in time when one is done by an agent of kind
    `kinds[0]` and the other by an agent of kind `kinds[1]` (for example neighbouring cells)."""

    kind: Literal["separation"] = "separation"
    kinds: tuple[str, str] = ("human", "manipulator")
    pairs: list[tuple[str, str]]


Constraint = Annotated[
    AllowedAgents | MaxTasks | Order | Deadline | ExclusiveZones | Separation,
    Field(discriminator="kind"),
]


class Objective(_Data):
    """objective = time_weight * makespan_s + effort_weight * effort_points + balance_weight * imbalance_s,
    where imbalance is the busiest agent's working time minus the least busy one's."""

    time_weight: float = Field(1.0, ge=0, le=MAX_WEIGHT)
    effort_weight: float = Field(0.0, ge=0, le=MAX_WEIGHT)
    balance_weight: float = Field(0.0, ge=0, le=MAX_WEIGHT)


class SchedulingProblem(_Data):
    schema_version: str = SCHEMA_VERSION
    name: str = "problem"
    agents: list[Agent] = Field(min_length=1)
    sources: list[Source] = []
    tasks: list[Task]
    precedences: list[Precedence] = []
    constraints: list[Constraint] = []
    objective: Objective = Objective()
    notes: list[str] = Field([], description="how the problem was simplified, if it was")

    @model_validator(mode="after")
    def _references_resolve(self) -> SchedulingProblem:
        errors: list[str] = []
        agents = _unique("agent", [a.id for a in self.agents], errors)
        sources = _unique("source", [s.id for s in self.sources], errors)
        tasks = _unique("task", [t.id for t in self.tasks], errors)
        _unique("block", [b for s in self.sources for b in s.block_ids], errors)
        for task in self.tasks:
            pairs = [(o.agent_id, o.source_id) for o in task.options]
            if len(set(pairs)) != len(pairs):
                errors.append(f"task {task.id}: two options with the same agent and source")
            for option in task.options:
                if option.agent_id not in agents:
                    errors.append(f"task {task.id}: unknown agent {option.agent_id!r}")
                if option.source_id is not None and option.source_id not in sources:
                    errors.append(f"task {task.id}: unknown source {option.source_id!r}")
        errors += _waits_resolve(self, tasks)
        for p in self.precedences:
            for ref in (p.before, p.after):
                if ref not in tasks:
                    errors.append(f"precedence: unknown task {ref!r}")
        for c in self.constraints:
            refs: list[str] = []
            agent_refs: list[str] = []
            if isinstance(c, AllowedAgents):
                refs, agent_refs = c.task_ids, c.agent_ids
            elif isinstance(c, MaxTasks):
                refs, agent_refs = c.task_ids or [], c.agent_ids
            elif isinstance(c, Order):
                refs = c.first + c.then
            elif isinstance(c, Deadline):
                refs = c.task_ids
            elif isinstance(c, Separation):
                refs = [t for pair in c.pairs for t in pair]
            errors += [f"constraint {c.id}: unknown task {r!r}" for r in refs if r not in tasks]
            errors += [f"constraint {c.id}: unknown agent {r!r}" for r in agent_refs if r not in agents]
        _unique("constraint", [c.id for c in self.constraints], errors)
        if errors:
            raise ValueError("; ".join(errors[:10]))
        return self

    def task(self, task_id: str) -> Task:
        return next(t for t in self.tasks if t.id == task_id)

    def source_waits(self) -> dict[str, str]:
        """Source id -> the task its blocks wait for, for the sources that have one."""
        return {s.id: s.available_after for s in self.sources if s.available_after is not None}


def exclusive_zone_sets(problem: SchedulingProblem) -> set[str] | None:
    """The zones under an exclusive-zones rule: None means every zone, an empty set none."""
    zones: set[str] = set()
    for c in problem.constraints:
        if isinstance(c, ExclusiveZones):
            if c.zones is None:
                return None
            zones |= set(c.zones)
    return zones



def _waits_resolve(problem: SchedulingProblem, tasks: set[str]) -> list[str]:
    """A source waits for a task of this problem, and not for one that draws from the source itself
    (that option would wait for its own end)."""
    errors = []
    draws = {(t.id, o.source_id) for t in problem.tasks for o in t.options if o.source_id is not None}
    for s in problem.sources:
        if s.available_after is None:
            continue
        if s.available_after not in tasks:
            errors.append(f"source {s.id}: available_after names unknown task {s.available_after!r}")
        elif (s.available_after, s.id) in draws:
            errors.append(f"source {s.id}: available_after task {s.available_after!r} draws from the source itself")
    return errors


def _unique(what: str, ids: list[str], errors: list[str]) -> set[str]:
    seen: set[str] = set()
    for i in ids:
        if i in seen:
            errors.append(f"duplicate {what} id {i!r}")
        seen.add(i)
    return seen
