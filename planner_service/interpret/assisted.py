"""Two interpreters that help each other: the grammar reads first, a language model helps.

- When the grammar asks back or cannot read the mission, the model is asked; its spec is validated,
  repaired and grounded like any adapter's, and used if it grounds. If the model cannot read it
  either (or its server fails), the grammar's question or refusal stands, in the grammar's words.
- With `cross_check`, the model also reads the missions the grammar understood; the grammar's
  reading is kept, and when the model's differs, the plan's notes say how.

`interpret` (interpreter.py) runs this for an AssistedModel; the plan records which of the two
read the mission (`adapter`) and why (`notes`). Whether it is worth it is measured, not assumed:
bench/local_llm.py, bench/results/local_llm.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from planner_service.domain.spec import MissionSpec

from .llm.base import ChatModel, Completion, Message

__all__ = ["AssistedModel", "disagreement"]


@dataclass
class AssistedModel:
    primary: ChatModel  # the grammar (offline adapter)
    helper: ChatModel  # a language model
    cross_check: bool = False

    @property
    def name(self) -> str:
        return f"{self.primary.name}+{self.helper.name}"

    @property
    def deterministic(self) -> bool:
        return getattr(self.primary, "deterministic", False)

    @property
    def model(self) -> str:
        return getattr(self.helper, "model", "") or ""

    async def complete(self, messages: Sequence[Message], *, response_schema: dict[str, Any] | None = None) -> Completion:
        """As the primary: a caller that does not know this pair gets the grammar alone."""
        return await self.primary.complete(messages, response_schema=response_schema)

    async def aclose(self) -> None:
        for model in (self.primary, self.helper):
            close = getattr(model, "aclose", None)
            if close is not None:
                await close()


def disagreement(kept: MissionSpec, other: MissionSpec, other_name: str) -> str | None:
    """A note when two readings of one mission mean different things, else None."""
    mine, theirs = kept.meaning(), other.meaning()
    if mine == theirs:
        return None
    extra = [m for m in theirs if m not in mine]
    missing = [m for m in mine if m not in theirs]
    parts = []
    if extra:
        parts.append("also " + "; ".join(extra))
    if missing:
        parts.append("not " + "; ".join(missing))
    return f"the {other_name} model read it otherwise ({', '.join(parts)}); the grammar's reading is used"
