"""Interchangeable agents, and which of their equivalent schedules the model keeps.

Two agents are interchangeable when swapping them throughout turns every schedule into another
valid schedule of the same objective: the same kind (separation rules read kinds), the same
options on every task (source, duration and effort alike), and every named constraint that names
agents (allowed agents, max tasks) names both or neither. Sources, zones, precedences, orders and
deadlines name tasks, never agents, and the balance term is the same whatever the agents are called.

Grounded missions never have such agents: each agent stands at its own place at the table, so its
durations differ from every other's (checked on every planned mission of the corpora). Flexible
job-shop instances do: Brandimarte mk06 has 5 of its 15 machines in classes of identical ones,
mk10 has 4.

The rule the model adds, for a class a1, a2, ... in the problem's order: a(j) does a task only if
a(j-1) does an earlier one (in the problem's task order). Every schedule has an equivalent one
that keeps it: rename the class's agents in the order of their first tasks, idle ones last
(`canonical` does exactly that, so that an incumbent or a hint satisfies the model).
"""

from __future__ import annotations

from collections import defaultdict

from .assemble import Choice
from .problem import AllowedAgents, MaxTasks, Option, SchedulingProblem

__all__ = ["canonical", "interchangeable_agents"]


# An agent's kind, its options per task (source, duration, effort) and the named rules that name it.
_Signature = tuple[str, tuple[tuple[tuple[str, int, int], ...], ...], tuple[bool, ...]]


def _signature(problem: SchedulingProblem, agent_id: str) -> _Signature:
    kind = next(a.kind for a in problem.agents if a.id == agent_id)
    options = tuple(tuple(sorted((o.source_id or "", o.duration_ms, o.effort_millipoints)
                                 for o in t.options if o.agent_id == agent_id)) for t in problem.tasks)
    named = tuple(agent_id in c.agent_ids for c in problem.constraints if isinstance(c, (AllowedAgents, MaxTasks)))
    return kind, options, named


def interchangeable_agents(problem: SchedulingProblem) -> list[list[str]]:
    """The classes of two or more interchangeable agents, each in the problem's agent order."""
    classes: dict[_Signature, list[str]] = defaultdict(list)
    for a in problem.agents:
        classes[_signature(problem, a.id)].append(a.id)
    return [ids for signature, ids in classes.items() if len(ids) > 1 and any(signature[1])]


def canonical(problem: SchedulingProblem, choices: dict[str, Choice],
              classes: list[list[str]] | None = None) -> dict[str, Choice]:
    """The same schedule with each class's agents renamed in the order of their first tasks (idle
    agents last): the one of its equivalent schedules that the model's rule keeps."""
    classes = interchangeable_agents(problem) if classes is None else classes
    if not classes or len(choices) != len(problem.tasks):
        return choices
    order = {t.id: i for i, t in enumerate(problem.tasks)}
    first: dict[str, int] = {}
    for task_id, choice in choices.items():
        agent = choice.option.agent_id
        first[agent] = min(first.get(agent, len(order)), order[task_id])
    rename: dict[str, str] = {}
    for ids in classes:
        by_first = sorted(ids, key=lambda a: (first.get(a, len(order)), ids.index(a)))
        rename.update({old: new for old, new in zip(by_first, ids) if old != new})
    if not rename:
        return choices
    out = {}
    for t in problem.tasks:
        choice = choices[t.id]
        new_agent = rename.get(choice.option.agent_id)
        if new_agent is None:
            out[t.id] = choice
            continue
        option: Option = next(o for o in t.options if o.agent_id == new_agent and o.source_id == choice.option.source_id)
        out[t.id] = Choice(option=option, start_ms=choice.start_ms)
    return out
