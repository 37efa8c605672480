"""The rule table: every rule of the grammar with its documentation and its examples.

`docs/grammar.md` is generated from this table (`python -m planner_service.interpret.grammar.docs`),
and tests/test_docs.py parses every example and checks that it means what the table says it means
(`means`: the spec's meaning in words, the same words `understood` shows).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["CLASSES", "Example", "GrammarRule", "RULES", "clause_rules", "document", "rule"]

# The classes of requests (issue 11); tessera eval reports accuracy per class too.
CLASSES = {
    "goal": "Goals",
    "filler": "Filler and politeness",
    "typos": "Typos",
    "numbers": "Number words",
    "parts": "Parts of letters",
    "order": "Orders",
    "who": "Who does what",
    "limits": "Limits",
    "time": "Deadlines and separation",
    "colour": "Colours",
    "size": "Size and placement",
    "objective": "Objective and team",
    "questions": "Questions back",
    "refusals": "Refusals",
}


@dataclass(frozen=True)
class Example:
    mission: str
    means: tuple[str, ...] = ()      # the meaning in words; empty for a question or a refusal
    asks: str | None = None          # the start of the question back
    refuses: str | None = None       # a piece of the refusal's message
    ignored: tuple[str, ...] | None = None
    read_as: dict[str, str] | None = None


    def problems(self, parse: Callable) -> list[str]:
        """How `parse` (parse_mission) disagrees with what this example documents."""
        from planner_service.errors import MissionError

        try:
            spec = parse(self.mission)
        except MissionError as exc:
            if self.refuses and self.refuses in exc.message:
                return []
            return [f"{self.mission!r}: {exc.kind} error {exc.message[:160]!r}"]
        if self.refuses:
            return [f"{self.mission!r}: expected a refusal with {self.refuses!r}, got {spec.understood()}"]
        if self.asks:
            if spec.goal is None and spec.clarification and spec.clarification.startswith(self.asks):
                return []
            return [f"{self.mission!r}: expected the question {self.asks!r}..., got {spec.clarification or spec.understood()}"]
        problems = []
        if spec.goal is None:
            return [f"{self.mission!r}: expected {list(self.means)}, got the question {spec.clarification!r}"]
        if spec.meaning() != list(self.means):
            problems.append(f"{self.mission!r}: means {spec.meaning()}, documented {list(self.means)}")
        if self.ignored is not None and spec.ignored != list(self.ignored):
            problems.append(f"{self.mission!r}: ignored {spec.ignored}, documented {list(self.ignored)}")
        if self.read_as is not None and spec.read_as != self.read_as:
            problems.append(f"{self.mission!r}: read {spec.read_as}, documented {self.read_as}")
        return problems


@dataclass(frozen=True)
class GrammarRule:
    name: str
    cls: str
    says: str                        # how people say it
    does: str                        # what it means for the plan
    examples: tuple[Example, ...]
    run: Callable | None = field(default=None, compare=False)
    priority: int | None = None      # clause rules run in ascending priority; None: not a clause rule


RULES: list[GrammarRule] = []


def rule(name: str, cls: str, says: str, does: str, *examples: Example, priority: int, needs: tuple = ()):
    """Register a clause rule with its documentation. `priority`: where it runs among the clause rules
    (lowest first; the more specific relation first, so that "the human places at most 2 blocks" is a
    limit before it could be read as an assignment); two rules may not share one. `needs`: word concepts
    and entity types of which a clause must hold at least one for the rule to have anything to read
    (none: always)."""
    if cls not in CLASSES:
        raise ValueError(f"unknown class {cls}")
    taken = [r.name for r in RULES if r.priority == priority]
    if taken:
        raise ValueError(f"rule {name}: priority {priority} is {taken[0]}'s already")

    def register(fn):
        fn.needs = frozenset(needs)
        RULES.append(GrammarRule(name, cls, says, does, tuple(examples), fn, priority))
        return fn

    return register


def clause_rules() -> tuple[Callable, ...]:
    """The clause rules in the order they run."""
    return tuple(r.run for r in sorted((r for r in RULES if r.priority is not None), key=lambda r: r.priority))


def document(name: str, cls: str, says: str, does: str, *examples: Example) -> None:
    """A rule that is not a clause rule (the goal, the typo matcher, questions back): documented
    and tested the same way."""
    RULES.append(GrammarRule(name, cls, says, does, tuple(examples), None))
