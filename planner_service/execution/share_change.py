"""What a re-allocation changed, in words: who lost and who gained how many of the tasks left, and
the makespan before and after ("h1 places no more blocks after the one in hand; r1 takes 6 more
(all 6 left); makespan 28.1 → 46.1 s").

A share is counted on the tasks a repair may still move (not started, not finished), per agent and
kind, from the plan state before the repair and after it; a task in an agent's hands stays that
agent's and is said so. Plain data in, a sentence out: the repair's detail and the chat's reply
both say it.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from planner_service.domain.status import TaskKind, TaskStatus

from .tasks import OPEN, TaskRecord

__all__ = ["Shares", "describe_change"]

_NOUNS = {TaskKind.PLACE: ("places", "block", "blocks"), TaskKind.CLEAR: ("clears", "block", "blocks")}


@dataclass(frozen=True)
class Shares:
    """Each agent's tasks left (not started) by kind, and the agents with a task in hand."""

    left: Counter[tuple[str, TaskKind]]
    in_hand: frozenset[str]

    @classmethod
    def of(cls, records: list[TaskRecord]) -> Shares:
        left = Counter((r.agent_id, r.kind) for r in records if r.status in OPEN and r.agent_id)
        return cls(left, frozenset(r.agent_id for r in records if r.status == TaskStatus.STARTED))

    def count(self, agent: str, kind: TaskKind) -> int:
        return self.left[(agent, kind)]

    def total(self, kind: TaskKind) -> int:
        return sum(n for (_, k), n in self.left.items() if k == kind)

    def agents(self) -> set[str]:
        return {a for a, _ in self.left}


def _one_kind(agent: str, kind: TaskKind, before: Shares, after: Shares) -> str | None:
    verb, one, many = _NOUNS[kind]
    was, now = before.count(agent, kind), after.count(agent, kind)
    if was == now:
        return None
    if now == 0:
        held = " after the one in hand" if agent in after.in_hand else ""
        return f"{agent} {verb} no more {many}{held}"
    if now < was:
        return f"{agent} {verb} {now} {one if now == 1 else many} (was {was})"
    total = after.total(kind)
    whole = f"all {total} left" if now == total else f"{now} in all"
    gained = now - was
    takes = f"{gained} more" if was else f"{gained}"
    return f"{agent} takes {takes} ({whole})" if kind == TaskKind.PLACE else \
        f"{agent} takes {takes} clear{'s' if gained > 1 else ''} ({whole})"


def describe_change(before: Shares, after: Shares, makespan_before_s: float, makespan_after_s: float) -> str:
    """The agents who lost work first, then those who gained it, then the makespan."""
    agents = sorted(before.agents() | after.agents())
    lost, gained = [], []
    for kind in (TaskKind.PLACE, TaskKind.CLEAR):
        for agent in agents:
            words = _one_kind(agent, kind, before, after)
            if words is not None:
                (gained if after.count(agent, kind) > before.count(agent, kind) else lost).append(words)
    if lost or gained:
        shares = "; ".join(lost + gained)
    else:
        shares = "nobody's share of the tasks left changed" if before.left else "no task was left to re-allocate"
    return f"{shares}; makespan {makespan_before_s:.1f} → {makespan_after_s:.1f} s"
