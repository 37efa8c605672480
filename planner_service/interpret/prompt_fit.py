"""Fitting a conversation into a small model's context window.

The full prompt (prompts/system.md with the MissionSpec schema, every few-shot example, the mission)
is about 6,000 tokens in SmolLM2's tokenizer (bench/results/local_llm.md); a model run with a 2,048-token
context cannot even read it, and a server answers such a request with an error, not a shorter answer.
`fit` makes the conversation fit `context_tokens - answer_tokens`, in this order, stopping as soon as
it does:

1. the schema leaves the system prompt: the server's constrained decoder holds the answer to it
   anyway (json_schema response format), so the prose and the examples are worth more tokens;
2. few-shot examples leave, the least like the mission first (shared words), so the ones kept show
   the rules the mission speaks of; the kept ones go in order of likeness, the most like it last;
3. earlier repair rounds leave (an answer and its repair request), keeping the latest.

What is left is the system prompt, the mission and the last round: if that does not fit, the
mission cannot be asked of this model, and `ContextTooSmall` says by how much.
"""

from __future__ import annotations

import re
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass

from planner_service.errors import AdapterConfigError

from .llm.base import Message
from .prompting import SCHEMA_LEFT_OUT, schema_text

__all__ = ["ContextTooSmall", "Fitted", "fit", "similarity"]

_WORD = re.compile(r"[a-z0-9]+")
# Words every mission has: they say nothing about which example is like it.
_COMMON = frozenset("a an and the of to in on at for with by build letter make please i it is be mission".split())


class ContextTooSmall(AdapterConfigError):
    """Even the system prompt and the mission alone do not fit the model's context."""


@dataclass(frozen=True)
class Fitted:
    messages: list[Message]
    prompt_tokens: int
    schema_dropped: bool = False
    examples_kept: int = 0
    examples_dropped: int = 0
    rounds_dropped: int = 0

    def describe(self) -> str:
        parts = []
        if self.schema_dropped:
            parts.append("schema left out of the prompt")
        if self.examples_dropped:
            parts.append(f"{self.examples_dropped} of {self.examples_kept + self.examples_dropped} examples left out")
        if self.rounds_dropped:
            parts.append(f"{self.rounds_dropped} earlier repair rounds left out")
        return ", ".join(parts) or "whole prompt"


def _words(text: str) -> set[str]:
    return set(_WORD.findall(text.lower())) - _COMMON


def similarity(mission: str, example: str) -> float:
    """How alike two missions are: the share of their words they have in common (Jaccard)."""
    a, b = _words(mission), _words(example)
    return len(a & b) / len(a | b) if a | b else 0.0


def _split(messages: Sequence[Message]) -> tuple[Message | None, list[tuple[Message, Message]], list[Message]]:
    """(system, few-shot pairs, the rest: the mission and any later rounds)."""
    rest = list(messages)
    system = rest.pop(0) if rest and rest[0].role == "system" else None
    # The mission is the last user turn that states one; the pairs before it are the examples.
    stated = [i for i, m in enumerate(rest) if m.role == "user" and m.content.startswith("MISSION:")]
    if not stated:
        return system, [], rest
    first = stated[-1]
    head, tail = rest[:first], rest[first:]
    pairs = [(head[i], head[i + 1]) for i in range(0, len(head) - 1, 2)
             if head[i].role == "user" and head[i + 1].role == "assistant"]
    if 2 * len(pairs) != len(head):  # not a few-shot prefix after all: leave it whole
        return system, [], rest
    return system, pairs, tail


def _join(system: Message | None, pairs: Sequence[tuple[Message, Message]], tail: Sequence[Message]) -> list[Message]:
    out = [system] if system is not None else []
    for user, assistant in pairs:
        out += [user, assistant]
    return out + list(tail)


async def fit(messages: Sequence[Message], count: Callable[[Sequence[Message]], Awaitable[int]], context_tokens: int,
              answer_tokens: int) -> Fitted:
    """`messages` made to fit `context_tokens - answer_tokens`; `count` is the prompt's tokens as the
    model's chat template makes them."""
    limit = context_tokens - answer_tokens
    system, pairs, tail = _split(messages)
    total_examples = len(pairs)
    tokens = await count(_join(system, pairs, tail))
    if tokens <= limit:
        return Fitted(_join(system, pairs, tail), tokens, examples_kept=total_examples)
    schema_dropped = False
    if system is not None and schema_text() in system.content:
        system = Message("system", system.content.replace(schema_text(), SCHEMA_LEFT_OUT))
        schema_dropped = True
        tokens = await count(_join(system, pairs, tail))
    mission = next((m.content for m in tail if m.role == "user"), "")
    # The least like the mission leave first; on a tie, the later example (the file puts the plainest first).
    order = sorted(range(len(pairs)), key=lambda i: (similarity(mission, pairs[i][0].content), -i))
    kept = set(range(len(pairs)))
    for i in order:
        if tokens <= limit:
            break
        kept.discard(i)
        tokens = await count(_join(system, [pairs[j] for j in sorted(kept)], tail))
    # Selected, they go the most like the mission last, nearest to it: a small model copies the example
    # it read last (in the file's order, "Build the letter E using only the robot" was answered with the
    # rule of "... the human places at most 2 blocks", the example after it).
    pairs = [pairs[j] for j in (sorted(kept, key=order.index) if len(kept) < len(pairs) else sorted(kept))]
    rounds_dropped = 0
    # tail = [mission, answer, repair, answer, repair, ...]: drop the oldest (answer, repair) pairs.
    while tokens > limit and len(tail) > 3:
        tail = [tail[0], *tail[3:]]
        rounds_dropped += 1
        tokens = await count(_join(system, pairs, tail))
    if tokens > limit:
        raise ContextTooSmall(
            f"the prompt needs {tokens} tokens even without the schema and the examples, and the model's "
            f"context holds {context_tokens} with {answer_tokens} kept for the answer; give the model a larger "
            "context (TESSERA_LLM_CONTEXT_TOKENS) or a shorter mission")
    return Fitted(_join(system, pairs, tail), tokens, schema_dropped, len(pairs), total_examples - len(pairs),
                  rounds_dropped)
