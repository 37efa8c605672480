"""Times on the wall clock and dates ("by 5pm", "before lunch", "until monday", "done by half past ten", "by end
of day", "before my meeting at 14:00").

The planner has a mission clock, which starts when the plan does, not a wall clock: such a time is never a
deadline it can keep, and never dropped in silence. Said beside a duration ("... by then. Everything has to be
finished within 90 seconds"), the duration is the plan's deadline and the clock time is listed; said alone, it is
asked back, offering a duration instead. One pass over the words, before the context and the goal read them;
the words are the lexicon's (CLOCK_WORDS, CLOCK_PREPS).
"""

from __future__ import annotations

import re

from .lexicon import CLOCK_PREPS, CLOCK_WORDS, C
from .word import Word

__all__ = ["QUESTION", "clock_times"]

_AM_PM = re.compile(r"\d{1,2}(?:[:.]\d{2})?(?:am|pm|a\.m|p\.m)")
_REACH = 6  # how far after 'by', 'before' or 'until' a clock time may be said


def _clock_word(words: list[Word], k: int) -> int:
    """How many words at k say a time of day or a date (0: none)."""
    w = words[k]
    nxt = words[k + 1] if k + 1 < len(words) else None
    after = words[k + 2] if k + 2 < len(words) else None
    if w.norm in CLOCK_WORDS or _AM_PM.fullmatch(w.norm):
        return 1
    if w.concept is C.NUMBER and nxt is not None and nxt.norm in ("pm", "am", "o'clock", "oclock", "p", "a"):
        return 2  # "5 pm", "3 o'clock"
    if w.concept is C.NUMBER and nxt is not None and nxt.is_mark and nxt.norm == ":" and after is not None \
            and after.concept is C.NUMBER and w.end == nxt.start and nxt.end == after.start:
        return 3  # "14:00"
    if w.norm in ("half", "quarter") and nxt is not None and nxt.norm in ("past", "to"):
        return 2  # "half past ten"
    if w.norm == "end" and nxt is not None and nxt.norm == "of":
        return 2  # "end of day"
    return 0


def clock_times(words: list[Word]) -> list[list[Word]]:
    """The spans that set a time on the wall clock ('by 5pm'), their words claimed."""
    spans: list[list[Word]] = []
    for i, w in enumerate(words):
        if w.used or w.is_mark or w.norm not in CLOCK_PREPS:
            continue
        for k in range(i + 1, min(len(words), i + 1 + _REACH)):
            x = words[k]
            length = _clock_word(words, k)
            if not length and (x.is_mark and x.norm in ".;!?," or x.concept in (C.PART, C.HUMAN, C.ROBOT)
                               and x.value != "cell"):
                break  # "before the stem", "by the robot": no time
            if length:
                end = _end(words, k + length)
                span = words[i:end]
                for x in span:
                    x.used = True
                spans.append(span)
                break
    return spans


def _end(words: list[Word], end: int) -> int:
    """The end of a clock time that goes on: "half past ten", "four thirty pm", "end of (the) day", "my meeting at
    14:00", "the visitors come at noon"."""
    while end < len(words) and (words[end].concept is C.NUMBER or words[end].norm in ("pm", "am", "day", "business",
                                                                                       "the", "o'clock")):
        end += 1  # "half past ten", "four thirty pm", "end of the day"
    for k in range(end, min(len(words), end + 3)):  # "my meeting at 14:00", "the visitors come at noon"
        if words[k].is_mark or words[k].used or words[k].concept not in (C.UNKNOWN, C.FILLER, C.PREP):
            break
        if words[k].norm == "at" and k + 1 < len(words) and _clock_word(words, k + 1):
            return _end(words, k + 1 + _clock_word(words, k + 1))
    return end


QUESTION = ("'{said}' is a time on the clock, and I plan on the mission's own clock, which starts when the plan "
            "does. How long may the building take? Say a duration instead, for example 'within 10 minutes'.")
