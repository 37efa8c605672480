"""Times on the wall clock and dates ("by 5pm", "before lunch", "until monday", "done by half past ten", "by end
of day", "before my meeting at 14:00").

The planner has a mission clock, which starts when the plan does, not a wall clock: such a time is never a
deadline it can keep, and never dropped in silence. Said beside a duration ("... by then. Everything has to be
finished within 90 seconds"), the duration is the plan's deadline and the clock time is listed; said alone, it is
asked back, offering a duration instead. After 'at', 'for' or 'around' only a time that can be nothing else
counts ("ready at 14:30", "for 3pm"); an hour with a part of the day is one ("by 3 this afternoon"). A clock time in
a sentence that asks nothing ("Quick one before I leave for the weekend.", "We have visitors at 14:00.") or tells
what happened ("I only got in at 10am") is the story's, left to the context. A day to come said of the building
("Build a 1 on Friday", "the letter C tomorrow morning") is asked back the same way. One pass over the words, before
the context and the goal read them; the words are
the lexicon's (CLOCK_WORDS, CLOCK_PREPS, LOOSE_CLOCK_PREPS, DAY_PARTS).
"""

from __future__ import annotations

import re

from .context import of_a_thing, past
from .lexicon import (
    CLAUSE_BREAKS,
    CLOCK_PREPS,
    CLOCK_WORDS,
    DAY_PARTS,
    FUTURE_DAYS,
    LATER_OPENERS,
    LOOSE_CLOCK_PREPS,
    MONTHS,
    NAME_POSSESSIVES,
    SEGMENT_CUTS,
    STORY_SUBJECTS,
    C,
)
from .unavailable import until_span
from .word import Word

__all__ = ["DATE_QUESTION", "QUESTION", "clock_times", "on_the_clock", "question"]

_AM_PM = re.compile(r"\d{1,2}(?:[:.]\d{2})?(?:am|pm|a\.m|p\.m)")
_DOTTED = re.compile(r"(?:[01]?\d|2[0-3])\.[0-5]\d")  # "by 10.15", "before 9.30": an hour written with a dot
_DAY_ORDINAL = re.compile(r"\d{1,2}(?:st|nd|rd|th)")
_REACH = 6  # how far after 'by', 'before' or 'until' a clock time may be said


def _clock_word(words: list[Word], k: int, strict: bool = False) -> int:
    """How many words at k say a time of day or a date (0: none); `strict`: only a time that can be nothing else
    (an hour on the clock, not 'lunch' or 'the weekend')."""
    w = words[k]
    nxt = words[k + 1] if k + 1 < len(words) else None
    after = words[k + 2] if k + 2 < len(words) else None
    if _AM_PM.fullmatch(w.norm) or w.kind == "hour" or w.norm in CLOCK_WORDS and not strict:
        return 1
    if w.concept is C.NUMBER and _DOTTED.fullmatch(w.norm) and not (nxt is not None and nxt.concept is C.UNIT_TIME):
        return 1  # "by 10.15", "at 9.30" (not "within 2.50 minutes", a duration)
    if w.concept is C.NUMBER and nxt is not None and (nxt.norm in DAY_PARTS or nxt.norm == "this" and after is not None
                                                     and after.norm in DAY_PARTS):
        return 2 if nxt.norm in DAY_PARTS else 3  # "by 3 this afternoon", "by 10 tomorrow"
    if w.concept is C.NUMBER and nxt is not None and nxt.norm in ("pm", "am", "o'clock", "oclock", "p", "a"):
        return 2  # "5 pm", "3 o'clock"
    if w.norm in ("half", "quarter") and nxt is not None and nxt.norm in ("past", "to"):
        return 2  # "half past ten"
    if w.norm == "end" and nxt is not None and nxt.norm == "of":
        return 2  # "end of day"
    return _date(w, nxt, after)


_BARE_END = (C.AND, C.THEN, C.FILLER, C.STOP)


def _bare_hour(words: list[Word], i: int) -> bool:
    """'Build an L before 3', 'by 4 please', 'until 10': a whole number that can be an hour, right after 'by',
    'before' or 'until' and ending its statement, with no unit or noun after it (an hour on the clock, or a
    duration whose unit went unsaid: asked back either way, never dropped). Not a size ('5 by 7', 'scale it by 2')."""
    w, x = words[i], words[i + 1]
    if not (x.concept is C.NUMBER and isinstance(x.value, int) and 1 <= x.value <= 24 and x.kind in ("number", "word")):
        return False
    nxt = words[i + 2] if i + 2 < len(words) else None
    if nxt is not None and not (nxt.is_mark and nxt.norm in ".;!?,\n" or nxt.concept in _BARE_END):
        return False
    before = words[max(0, i - 3):i]
    return w.norm != "by" or not any(y.concept in (C.NUMBER, C.SCALE, C.BIG, C.SMALL) for y in before)


def _day_number(w: Word | None) -> bool:
    return w is not None and (w.concept is C.NUMBER and isinstance(w.value, int) and 1 <= w.value <= 31
                              or bool(_DAY_ORDINAL.fullmatch(w.norm)))


def _date(w: Word, nxt: Word | None, after: Word | None) -> int:
    """How many words at w say a day of the calendar: '24 December', '24th of December', 'December 24', 'June'."""
    if _day_number(w) and nxt is not None and nxt.norm in MONTHS:
        return 2
    if _day_number(w) and nxt is not None and nxt.norm == "of" and after is not None and after.norm in MONTHS:
        return 3
    if w.norm in MONTHS:
        if _day_number(nxt):
            return 2
        return 1 if w.norm not in ("may", "march", "mar") else 0
    return 0


def on_the_clock(w: Word) -> bool:
    """A word that is an hour on the clock wherever it stands ('14:30', '5pm')."""
    return w.kind == "hour" or bool(_AM_PM.fullmatch(w.norm))


def clock_times(words: list[Word]) -> list[list[Word]]:
    """The spans that set a time on the wall clock ('by 5pm'), their words claimed."""
    spans: list[list[Word]] = []
    for i, w in enumerate(words):
        loose = w.norm in LOOSE_CLOCK_PREPS
        if w.used or w.is_mark or not (w.norm in CLOCK_PREPS or loose):
            continue
        for k in range(i + 1, min(len(words), i + 1 + (_LOOSE_REACH if loose else _REACH))):
            x = words[k]
            length = _clock_word(words, k, strict=loose) or (1 if not loose and k == i + 1 and _bare_hour(words, i)
                                                             else 0)
            if not length and (x.is_mark and x.norm in ".;!?," or x.concept in (C.PART, C.HUMAN, C.ROBOT, C.POS,
                                                                                 C.CORNER_POS) and x.value != "cell"):
                break  # "before the stem", "by the robot", "at the top": no time
            if length:
                end = _end(words, k + length)
                span = words[i:end]
                if _asks(words, span) and not _absence_ends(words, span):
                    for x in span:
                        x.used = True
                    spans.append(span)
                break
    return spans + _days_to_come(words)


def _day_to_come(words: list[Word], i: int) -> int:
    """How many words at i name a day to come ('tomorrow', 'on Friday', 'tomorrow morning', 'this afternoon',
    'next week'; 0: none)."""
    w = words[i]
    nxt = words[i + 1] if i + 1 < len(words) else None
    if w.norm in ("on", "for", "this", "next") and nxt is not None and nxt.norm in FUTURE_DAYS \
            and nxt.norm != "tonight" or w.norm in LATER_OPENERS and nxt is not None and nxt.norm in LATER_OPENERS[w.norm]:
        after = words[i + 2] if i + 2 < len(words) else None
        return 3 if after is not None and after.norm in DAY_PARTS and nxt.norm in FUTURE_DAYS else 2
    if w.norm in ("on", "for", "in") and nxt is not None:
        k = i + 2 if nxt.norm == "the" else i + 1  # "on the 3rd of May"
        at = [words[n] if n < len(words) else None for n in (k, k + 1, k + 2)]
        if at[0] is not None and (date := _date(at[0], at[1], at[2])):
            return k - i + date  # "Build a 1 on 24 December", "an E in June"
    if w.norm in FUTURE_DAYS:
        return 2 if nxt is not None and nxt.norm in DAY_PARTS and nxt.norm not in ("today", "tomorrow") else 1
    return 0


def _absence_ends(words: list[Word], span: list[Word]) -> bool:
    """'The robot is offline until tomorrow', 'the person is away till 3pm': the time is when an agent that cannot
    work comes back (unavailable.py), not a time for the plan."""
    first, last = span[0].pos, span[-1].pos
    while first > 0 and not _cut(words[first - 1]):
        first -= 1
    while last + 1 < len(words) and not _cut(words[last + 1]):
        last += 1
    return span[0] in until_span(words[first:last + 1])


def _days_to_come(words: list[Word]) -> list[list[Word]]:
    """A day to come said in the statement that asks for the building ('Build a 1 on Friday', 'the letter C
    tomorrow morning'): the planner starts the mission when the plan is made, so no date is a time it can keep. In
    a statement of its own ('The arm is being serviced this afternoon, so ...', 'It's my son's birthday on
    Saturday') it is the story's."""
    spans: list[list[Word]] = []
    i = 0
    while i < len(words):
        length = 0 if words[i].used or words[i].is_mark else _day_to_come(words, i)
        if length and _builds(words, i, i + length) and not _absence_ends(words, words[i:i + length]):
            span = words[i:i + length]
            for x in span:
                x.used = True
            spans.append(span)
        i += max(1, length)
    return spans


def _builds(words: list[Word], start: int, end: int) -> bool:
    """Does the statement around words[start:end] (to the marks, 'so', 'but' around it; a day that opens it, to
    the next) ask for the building?"""
    first, last = start, end - 1
    while first > 0 and not _cut(words[first - 1]):
        first -= 1
    while last + 1 < len(words) and not _cut(words[last + 1]):
        last += 1
    if first == start and last + 2 < len(words) and words[last + 1].norm == ",":
        last += 1  # "Tomorrow, build an L": the day opens the statement it is said of
        while last + 1 < len(words) and not _cut(words[last + 1]):
            last += 1
    around = words[first:last + 1]
    if past(around) or _owned(words, first, start):
        return False
    return any(x.concept in (C.BUILD, C.SPELL) and not _told(words, x.pos) or x.is_letter and x.upper
               and x.norm not in "ai" or x.concept is C.WANT
               and any(y.is_letter and y.upper or y.concept in (C.LETTER, C.DIGIT) or y.concept is C.NUMBER
                       and words[y.pos - 1].norm in ("a", "an", "the") for y in words[x.pos + 1:x.pos + 4])
               for x in around)  # ("I need an L tomorrow"; "we want to go easy on it this afternoon" tells)


def _owned(words: list[Word], first: int, start: int) -> bool:
    """'my class demo tomorrow', 'my daughter's birthday on Saturday': the day of someone's event, the story's."""
    for k in range(start - 1, max(first - 1, start - 5), -1):
        w = words[k]
        if w.norm in NAME_POSSESSIVES or w.norm.endswith("'s") and k < start - 1:
            return True
        if w.is_mark or w.concept not in (C.UNKNOWN, C.FILLER, C.ORDINAL, C.NUMBER):
            return False
    return False


def _cut(w: Word) -> bool:
    return w.is_mark and w.norm in ".;!?,:\n" or w.norm in SEGMENT_CUTS or w.norm in CLAUSE_BREAKS


_LOOSE_REACH = 3  # "at about 3pm", "around 14:30"
_ASKING = (C.BUILD, C.SPELL, C.WANT, C.DO, C.PASSIVE, C.LET, C.MODAL, C.HUMAN, C.ROBOT, C.LETTER, C.DIGIT, C.WORD,
           C.END)


def _asks(words: list[Word], span: list[Word]) -> bool:
    """Does the sentence around the span ask for something (a verb of building or doing, an agent, the glyph)? A
    sentence that asks nothing tells ("Quick one before I leave for the weekend", "We have visitors at 14:00")."""
    first, last = span[0].pos, span[-1].pos
    while first > 0 and not (words[first - 1].is_mark and words[first - 1].norm in ".;!?\n"):
        first -= 1
    while last + 1 < len(words) and not (words[last + 1].is_mark and words[last + 1].norm in ".;!?\n"):
        last += 1
    inside = {x.pos for x in span}
    if of_a_thing(words, span[0].pos):
        return False  # "the fire drill is at 11:00", "the train, which left at 8:15": a thing's time, the story's
    if past(words[first:last + 1]):
        return False  # "I only got in at 10am": what happened, no time for the plan
    return any(x.pos not in inside and (x.concept in _ASKING and not _told(words, x.pos)
                                        or x.upper and x.is_letter and x.norm not in "ai")
               for x in words[first:last + 1])


def _told(words: list[Word], k: int) -> bool:
    """A verb said of the writer or the people around ('we have visitors', 'I leave'): it tells, it asks nothing."""
    prev = words[k - 1] if k > 0 else None
    return words[k].concept in (C.LET, C.DO, C.GIVE) and prev is not None and (prev.norm in STORY_SUBJECTS
                                                                               or prev.concept is C.ME)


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


def question(span: list[Word], said: str) -> str:
    """The question back for a time on the clock ('by 5pm', 'by tomorrow'), or for a day to come said with no 'by'
    ('on Friday', 'tomorrow morning')."""
    if span[0].norm not in CLOCK_PREPS and not any(w.concept is C.NUMBER or on_the_clock(w) for w in span):
        return DATE_QUESTION.format(said=said)
    return QUESTION.format(said=said)


DATE_QUESTION = ("'{said}' is a day or a time to come, and I plan on the mission's own clock, which starts when the plan "
                 "does: the building starts as soon as you run the plan. How long may it take? Say a duration "
                 "instead, for example 'within 10 minutes', and run the plan when you want it built.")
QUESTION = ("'{said}' is a time on the clock, and I plan on the mission's own clock, which starts when the plan "
            "does. How long may the building take? Say a duration instead, for example 'within 10 minutes'.")
