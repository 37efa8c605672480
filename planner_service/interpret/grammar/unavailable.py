"""An agent that cannot work today, in the words people use for a machine or a person: "the arm is broken
today", "arm offline", "the robot is down for maintenance", "the gripper on the arm snapped this morning",
"our human operator just went home sick", "the person is on holiday this week", "Sam (the person who works
next to the arm) is off sick".

Read with the context (context.py), before the goal and the rules: such a statement is no story to drop but a
rule, the other kind places every block (an agent named by its id never does). The words that say it are the
lexicon's (UNAVAILABLE, UNAVAILABLE_AFTER_BE, UNAVAILABLE_PHRASES); one pass over the segment.
"""

from __future__ import annotations

from .lexicon import NOT_TODAY, STATE_VERBS, UNAVAILABLE, UNAVAILABLE_AFTER_BE, UNAVAILABLE_PHRASES, C
from .word import Word

__all__ = ["unavailable"]

_LONGEST = max(len(p) for p in UNAVAILABLE_PHRASES)
_ASKS = (C.BUILD, C.SPELL, C.KEEP, C.GIVE, C.LIMIT, C.WITHOUT)


def _agent(words: list[Word], i: int) -> bool:
    w = words[i]
    if w.concept not in (C.HUMAN, C.ROBOT) or w.value == "by_hand":
        return False
    prev = words[i - 1] if i > 0 else None
    return not (w.norm in ("hand", "hands") and prev is not None and (prev.norm in ("its", "their", "his", "her")
                                                                         or prev.norm.endswith("'s")))


def _says_unavailable(words: list[Word], k: int) -> int:
    """How many words at k say that someone cannot work (0: none)."""
    for length in range(min(_LONGEST, len(words) - k), 0, -1):
        if tuple(w.norm for w in words[k:k + length]) in UNAVAILABLE_PHRASES:
            return length
    w = words[k]
    if w.norm in UNAVAILABLE:
        return 1
    before = words[k - 1] if k > 0 else None
    return 1 if w.norm in UNAVAILABLE_AFTER_BE and before is not None and before.norm in STATE_VERBS else 0


def _name(words: list[Word]) -> int | None:
    """'Tom is off today': a name opening the statement, where its agent would be (who is Tom? asked back)."""
    k = 0
    while k < len(words) and words[k].concept in (C.AND, C.STOP, C.FILLER) and not words[k].text[:1].isupper():
        k += 1
    w = words[k] if k < len(words) else None
    if w is not None and w.concept is C.UNKNOWN and w.text[:1].isupper() and not w.upper and w.read_as is None \
            and not w.is_letter and k + 1 < len(words) and words[k + 1].norm in STATE_VERBS:
        return k
    return None


def unavailable(segment: list[Word]) -> Word | None:
    """The agent a segment says cannot work today (its first agent, the subject), or None; a name where the agent
    would be ('Tom is off today': no agent of the mission, asked back) is returned as it is."""
    words = [w for w in segment if not w.is_mark]
    first = next((i for i in range(len(words)) if _agent(words, i)), None)
    if first is None:
        first = _name(words)
    if first is None or any(w.norm in NOT_TODAY or w.concept in _ASKS and not w.used for w in words):
        return None
    if any(w.concept is C.LET and k + 1 < len(words) and (words[k + 1].concept in (C.DET, C.HUMAN, C.ROBOT, C.PRON))
           and not (w.norm in ("has", "have", "had") and k > 0 and _agent(words, k - 1))  # "the human has a sprain"
           for k, w in enumerate(words)):
        return None  # "let the robot rest": a request (but "the person we have at the table" says who)
    if any(_says_unavailable(words, k) for k in range(first + 1, len(words))):
        return words[first]
    return None
