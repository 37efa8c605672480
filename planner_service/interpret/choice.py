"""The answer to an offer: which of the numbered suggestions a refusal offered a chat message takes.

"yes", "ok", "sure" take the first; "the second", "do the second one", "number 2", "option 3", "2"
take that one; "the last one" the last; "the smaller one" the one whose plan places the fewest
blocks, "the bigger one" the most, "the faster one" the one whose plan ends first. "no", "no
thanks", "neither" decline. Anything else is not an answer to the offer (None): the message is read
as a mission, as it would be with no offer pending.

Read word by word against closed lists, like the chat's commands (conversation.classify): a long
message is never an answer (more than `MAX_WORDS` words), and nothing here can backtrack.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

__all__ = ["Choice", "MAX_WORDS", "Offer", "read_choice"]

MAX_WORDS = 8
_YES = {"yes", "yeah", "yep", "yup", "sure", "ok", "okay", "alright", "fine", "great", "perfect", "good"}
_NO = {"no", "nope", "neither", "none"}
_FILLER = {
    "please",
    "pls",
    "thanks",
    "thank",
    "you",
    "then",
    "let's",
    "lets",
    "do",
    "take",
    "use",
    "try",
    "plan",
    "go",
    "with",
    "for",
    "i'll",
    "ill",
    "i",
    "want",
    "would",
    "like",
    "prefer",
    "choose",
    "pick",
    "build",
    "that",
    "it",
    "sounds",
    "one",
    "suggestion",
    "option",
    "number",
    "the",
    "a",
    "#",
    "and",
    "of",
    "them",
}
_ORDINALS = {"first": 0, "1st": 0, "second": 1, "2nd": 1, "third": 2, "3rd": 2, "1": 0, "2": 1, "3": 2, "one": 0, "two": 1, "three": 2}
_LAST = {"last", "latter"}
_COMPARATIVES = {
    "smaller": ("blocks", min),
    "smallest": ("blocks", min),
    "bigger": ("blocks", max),
    "biggest": ("blocks", max),
    "larger": ("blocks", max),
    "largest": ("blocks", max),
    "faster": ("makespan_s", min),
    "fastest": ("makespan_s", min),
    "quicker": ("makespan_s", min),
    "quickest": ("makespan_s", min),
    "shorter": ("makespan_s", min),
}


class Offer(Protocol):
    """What the answer may compare: the suggested plan's blocks and makespan."""

    blocks: int | None
    makespan_s: float | None


@dataclass(frozen=True)
class Choice:
    """`index` of the offer taken (0-based); None with `declined`, or with `question`, the words that
    ask which one (an ordinal past the last, 'the smaller one' between equals)."""

    index: int | None = None
    declined: bool = False
    question: str | None = None


def _words(message: str) -> list[str]:
    words = [w.strip(".!?,;:'\"()") for w in message.lower().replace("#", " # ").split()]
    return [w for w in words if w]


def _ordinal(n: int) -> str:
    return ("the first", "the second", "the third")[n] if n < 3 else f"number {n + 1}"


def read_choice(message: str, offers: Sequence[Offer]) -> Choice | None:
    """Which offer `message` takes, or None when it is not an answer to the offer."""
    words = _words(message)
    if not words or len(words) > MAX_WORDS or not offers:
        return None
    said_no = [w for w in words if w in _NO]
    if said_no:
        return Choice(declined=True) if all(w in _NO | _FILLER | {"thanks"} for w in words) else None
    picks: list[Choice] = []
    for k, word in enumerate(words):
        if word in _LAST:
            picks.append(Choice(len(offers) - 1))
        elif word in _COMPARATIVES:
            field, best = _COMPARATIVES[word]
            values = [getattr(o, field) for o in offers]
            if any(v is None for v in values):
                return None
            target = best(values)
            winners = [i for i, v in enumerate(values) if v == target]
            if len(winners) > 1:
                picks.append(
                    Choice(
                        question=f"{_ordinal(winners[0]).capitalize()} and {_ordinal(winners[1])} are "
                        f"the same there: say which, for example '{_ordinal(winners[0])}'."
                    )
                )
            else:
                picks.append(Choice(winners[0]))
        elif word in _ORDINALS and not (word == "one" and k > 0):  # "the second one": 'one' is the noun
            picks.append(Choice(_ORDINALS[word]))
        elif word in _YES or word in _FILLER:
            continue
        else:
            return None  # a word that says something else: a mission, not an answer
    if len(picks) > 1:
        return None  # "the first and the second": not one answer
    if not picks:
        return Choice(0) if any(w in _YES for w in words) or words in (["do", "that"], ["that", "one"]) else None
    pick = picks[0]
    if pick.index is not None and pick.index >= len(offers):
        n = len(offers)
        which = "one suggestion: say 'yes' to take it" if n == 1 else f"{n} suggestions: say {', '.join(repr(_ordinal(i)) for i in range(n))}"
        return Choice(question=f"I offered {which}.")
    return pick
