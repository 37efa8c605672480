"""Time and distance: deadlines ("within 30 seconds", "finish in under a minute") and the safety
distance between people and arms ("keep the person at least 2 cells from the robot")."""

from __future__ import annotations

from planner_service.domain.spec import DeadlineRule, Selector, SeparationRule

from .clauses import LOOK, Clause, is_, parts_ending_at, words_of
from .entities import Agent, Count, Duration, Item, Part
from .lexicon import BLOCK_NOUNS, EARLY_BOUNDS, LEAST_BEFORE, LENGTH_UNITS, C
from .reading import Reading
from .table import Example, rule
from .tokens import Word

__all__ = ["deadline", "least_time_question", "separation"]

_DEADLINE_WORDS = (C.WITHIN, C.LIMIT, C.FEWER, C.BY, C.BEFORE)
_SKIP_BACK = (C.DET, C.FILLER, C.STOP, C.ALL, C.BE, C.MODAL, C.PASSIVE, C.DO, C.END, C.BUILD, C.PRON)


def _is_deadline_word(item: Item) -> bool:
    # "inside one minute", "inside of 90 seconds": 'inside' before a time says 'within'
    return is_(item, *_DEADLINE_WORDS) or (is_(item, C.PREP) and item.norm in ("in", "inside")) or \
        (isinstance(item, Word) and item.norm in ("deadline", "time limit of", "time limit") and not item.used)


@rule("deadline", "time", "within 30 seconds, in under 2 minutes, finish within a minute, everything must be done "
      "within 45 s, a deadline of 90 seconds, the stem within 20 seconds, one and a half minutes, a minute and a "
      "half, half a minute, an hour and a quarter, three quarters of a minute",
      "every block (or those of the part) is placed by then; a number without a unit is asked back, and so is a least "
      "time ('in at least 30 seconds', '30 seconds or more', 'minimum 30 seconds', and an upper bound said not to hold: 'not "
      "under 30 seconds', 'no faster than a minute'; the plan finishes by a deadline, never takes longer)",
      Example("Build an L within 2 minutes", ("build the letter L", "everything done within 120 s")),
      Example("Build an L; everything must be done within 30 seconds", ("build the letter L", "everything done within 30 s")),
      Example("Build an L and finish within a minute", ("build the letter L", "everything done within 60 s")),
      Example("Build a T; the stem must be done within 20 s", ("build the letter T", "the stem done within 20 s")),
      Example("Build the O within one and a half minutes", ("build the letter O", "everything done within 90 s")),
      Example("Build an H within an hour and a quarter", ("build the letter H", "everything done within 4500 s")),
      Example("Build a T within three quarters of a minute", ("build the letter T", "everything done within 45 s")),
      Example("Build a T, all done inside one minute", ("build the letter T", "everything done within 60 s")),
      Example("Build an L within 30", asks="Within 30 what"),
      Example("Build an H in at least 30 seconds", asks="'in at least 30 seconds' asks the build to take at least"),
      Example("Build an H, not faster than 30 seconds", asks="'not faster than 30 seconds' asks the build to take at least"),
      Example("T, 90 seconds tops", ("build the letter T", "everything done within 90 s")),
      Example("7 / 90s / both agents", ("build the digit 7", "everything done within 90 s", "balance the work")),
      priority=50, needs=(Duration, Count))
def deadline(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Duration) and not item.used:
            j = i - 1
            while j >= max(0, i - 3) and is_(items[j], C.DET, C.FILLER, C.STOP, C.ATLEAST, C.BE, C.OF) \
                    and not _is_deadline_word(items[j]):
                j -= 1
            after = items[i + 1] if i + 1 < len(items) else None
            least = _least_time(items, max(j, 0), i)
            flipped = _negated_bound(items, j)
            if flipped:
                # "not under 30 seconds", "no faster than a minute": an upper bound said not to hold, a least time
                said = [*flipped, *items[j + 1:i], item]
                r.ask(least_time_question(r.source(*said), item))
                r.claim(*said)
                continue
            if least:
                # "in at least 30 seconds", "30 seconds or more": a least time, which no deadline says
                said = [*(items[j:i] if j >= 0 and _is_deadline_word(items[j]) else []), *least, item]
                r.ask(least_time_question(r.source(*said), item))
                r.claim(*said)
                continue
            if (j < 0 or not _is_deadline_word(items[j])) and _alone(items, item):
                # "7 / 90s / both agents", "H. 2 minutes.": a time said as a fragment of its own is the time limit
                if r.number(item.seconds, "deadline", r.source(item), whole=False):
                    r.add(DeadlineRule(within_s=round(item.seconds, 3), selector=Selector()), item)
                continue
            if (j < 0 or not _is_deadline_word(items[j])) and _limit_after(item, after):
                # "C, 2 min max", "90 seconds tops": a limit word after the time says 'within' it
                if r.number(item.seconds, "deadline", r.source(item), whole=False):
                    r.add(DeadlineRule(within_s=round(item.seconds, 3), selector=Selector()), item, after)
                continue
            if j < 0 or not _is_deadline_word(items[j]) or _social_time(items, j, item):
                continue
            verb = []  # "it must not take longer than", "finish in"
            k = j - 1
            while k >= max(0, j - 4) and is_(items[k], C.DO, C.END, C.NEG, C.MODAL):
                verb.append(items[k])
                k -= 1
            if not r.number(item.seconds, "deadline", r.source(item), whole=False):
                item.claim()
                continue
            parts, scope_words = _scope(items, j)
            selector = r.selector(parts) if parts else Selector()
            if selector is None:
                continue
            r.add(DeadlineRule(within_s=round(item.seconds, 3), selector=selector), *parts, *scope_words, *verb,
                  *items[j:i], item)
        elif isinstance(item, Count) and item.noun is None and not item.used and i > 0 \
                and (is_(items[i - 1], C.WITHIN) or is_(items[i - 1], C.PREP) and items[i - 1].norm == "inside"):
            n = r.source(item)
            r.ask(f"Within {n} what: seconds or minutes? For example 'within {n} seconds'.")
            r.claim(items[i - 1], item)


_LEAST_AFTER = ("minimum", "min", "at least", "or more", "or longer", "or so more")


def _least_time(items: list[Item], j: int, i: int) -> list[Item]:
    """The words that make the time at i a least time ('in at least 30 seconds', 'no less than a minute', '30 seconds
    or more', '45 s minimum'): a least bound before it, after its deadline word at j, or right after it; none when
    the time is an upper bound."""
    before = [x for x in items[j:i] if (is_(x, C.ATLEAST) or isinstance(x, Word) and x.norm in LEAST_BEFORE) and not x.used]
    after = items[i + 1] if i + 1 < len(items) else None
    if isinstance(after, Word) and not after.used and (is_(after, C.ATLEAST) or after.norm in _LEAST_AFTER):
        before.append(after)
    return before


def _negated_bound(items: list[Item], j: int) -> list[Item]:
    """The words 'not under', 'no faster than', 'must not be done in less than' before a time (the bound at j): an
    upper bound (lexicon EARLY_BOUNDS) with a 'not' before it says the build takes at least that long; none when the
    bound is not one of those ('must not take longer than 30 seconds' is a deadline)."""
    if j < 0 or not isinstance(items[j], Word) or items[j].used:
        return []
    bound = items[j]
    if bound.norm not in EARLY_BOUNDS and bound.text.lower() not in EARLY_BOUNDS:
        return []
    k = j - 1
    while k >= max(0, j - 3) and is_(items[k], C.BE, C.MODAL, C.PASSIVE, C.DO, C.DET, C.END):
        k -= 1
    if k < 0 or not is_(items[k], C.NEG) or items[k].used:
        return []
    return list(items[k:j + 1])


def least_time_question(said: str, duration: Duration) -> str:
    """The question a least time gets: the planner keeps deadlines (every block placed by then), never a least time."""
    n = duration.seconds
    shown = f"{int(n)} seconds" if n == int(n) else f"{n:g} seconds"
    return (f"'{said}' asks the build to take at least that long, and I plan to finish by a deadline, never to take "
            f"longer. Did you mean within {shown} ('within {shown}'), or no time limit (leave it out)?")


def _alone(items: list[Item], duration: Duration) -> bool:
    """A time with its number and nothing else in its clause but marks ("/ 90s /"): a label, not a story."""
    numbered = any(w.concept is C.NUMBER for w in duration.words)
    return numbered and all(x is duration or isinstance(x, Word) and (x.is_mark or x.concept is C.STOP)
                            for x in items)


def _limit_after(duration: Duration, after: Item | None) -> bool:
    """A time with its number, then 'max', 'maximum', 'tops' or 'at most' ("2 min max")."""
    numbered = any(w.concept is C.NUMBER for w in duration.words)
    return numbered and isinstance(after, Word) and not after.used and after.concept is C.LIMIT \
        and after.norm in ("max", "maximum", "tops", "at most", "most")


def _social_time(items: list[Item], j: int, duration: Duration) -> bool:
    """'whenever you get a sec', 'if you have a minute': a time said with an article and no number,
    after 'when', 'whenever' or 'if', is a politeness, not a deadline."""
    numbered = any(isinstance(w, Word) and w.kind == "number" or w.concept is C.NUMBER for w in duration.words)
    before = items[j - 1] if j > 0 else None
    return not numbered and isinstance(before, Word) and (before.concept is C.ONCE or before.norm in ("if", "when"))


def _scope(items: list[Item], j: int) -> tuple[list[Part], list[Item]]:
    """'the stem must be done within': the part a deadline is about (none: everything)."""
    k = j - 1
    words: list[Item] = []
    while k >= max(0, j - LOOK) and isinstance(items[k], Word) and items[k].concept in _SKIP_BACK:
        words.append(items[k])
        k -= 1
    if k >= 0 and isinstance(items[k], Part) and not items[k].used and items[k].all:
        return [], [items[k], *(w for w in words if isinstance(w, Word) and w.concept in (C.BE, C.MODAL, C.PASSIVE,
                                                                                          C.END))]
    if k >= 0 and isinstance(items[k], Part) and not items[k].used and not items[k].all:
        return parts_ending_at(items, k), [w for w in words if not w.used]
    return [], [w for w in words if isinstance(w, Word) and w.concept in (C.ALL, C.BE, C.MODAL, C.PASSIVE, C.END)]


@rule("separation", "time", "keep the person at least 2 cells from the robot, keep 2 cells between the human and "
      "the robot, the human and the robot stay 3 cells apart, a safety distance of 2 cells",
      "a person and an arm never work within N cells of each other at the same time (by default: adjacent cells)",
      Example("Build an L; keep 2 cells between the human and the robot",
              ("build the letter L", "a person and an arm never work within 2 cells of each other")),
      Example("Build an L and keep the person at least 2 cells from the robot at all times",
              ("build the letter L", "a person and an arm never work within 2 cells of each other")),
      Example("Build an H; the human and the robot stay 3 cells apart",
              ("build the letter H", "a person and an arm never work within 3 cells of each other")),
      Example("Build an H with a safety distance of 2 cells",
              ("build the letter H", "a person and an arm never work within 2 cells of each other")),
      priority=40, needs=(Count, Agent, C.APART, C.BETWEEN))
def separation(clause: Clause, r: Reading) -> None:
    items = clause.items
    agents = [x for x in items if isinstance(x, Agent) and not x.used]
    kinds = {a.kind for a in agents}
    marker = [x for k, x in enumerate(items) if is_(x, C.APART, C.BETWEEN) or (
        isinstance(x, Word) and x.norm == "each" and not x.used and k + 1 < len(items)
        and isinstance(items[k + 1], Word) and items[k + 1].norm == "other")]  # "each other", not "each place"
    # "don't let the human get within 2 cells of the robot"
    marker += [x for i, x in enumerate(items[:-1]) if is_(x, C.WITHIN) and isinstance(items[i + 1], Count)
               and items[i + 1].noun == "cells"]
    counts = [x for x in items if isinstance(x, Count) and not x.used and x.noun in ("cells", "blocks", None)]
    away = [x for x in items if is_(x, C.AWAY, C.FROM)]
    agent_object = _agent_after_from(items)
    apart_pair = any(is_(x, C.PRON) and x.norm == "them" for x in items) and any(is_(x, C.APART) for x in items)
    if not agents and (spaced := _between_blocks(items)) is not None:
        _blocks_apart(clause, r, spaced)
        return
    if not counts and not (agent_object and len(kinds) == 2) and not apart_pair:
        return
    if _a_range_of_blocks(items):
        return  # "between 3 and 5 blocks for the robot": how many it places, no distance (who.py reads it)
    if not (marker or (agent_object and len(kinds) >= 1)):
        return
    if counts:
        count = counts[0]
        if not r.number(count.value, "separation", r.source(count)):
            count.claim()
            return
        cells = int(count.value)
    else:
        cells = 2  # "keep the person away from the robot": a gap of two cells
    keep = [x for x in items if is_(x, C.KEEP, C.ATLEAST) or (is_(x, C.PRON) and x.norm == "them")]
    others = [x for x in items if isinstance(x, Word) and not x.used and x.concept in (C.AND, C.MODAL, C.BE, C.NEG,
                                                                                       C.LET, C.OF)
              and x.norm != "," or (isinstance(x, Word) and not x.used and x.norm in ("get", "come", "go"))]
    r.add(SeparationRule(min_cells=cells), *agents, *marker, *counts[:1], *away, *keep, *others)


def _a_range_of_blocks(items: list[Item]) -> bool:
    """'between 3 and 5 blocks': 'between', a count, 'and', a count of blocks."""
    for i, x in enumerate(items[:-3]):
        if is_(x, C.BETWEEN) and isinstance(items[i + 1], Count) and is_(items[i + 2], C.AND) \
                and isinstance(items[i + 3], Count) and items[i + 3].noun == "blocks":
            return True
    return False


def _between_blocks(items: list[Item]) -> int | None:
    """'a one-cell gap between every two blocks', 'space between the bricks', 'the blocks 2 cells apart': the
    distance said is between the glyph's own blocks, not between a person and an arm (None: it is not). A length
    in a unit the grid is not measured in ('2 cm between the blocks') is asked as such (meaning.py)."""
    if any(isinstance(x, Word) and x.norm in LENGTH_UNITS for x in items):
        return None
    for i, x in enumerate(items):
        if is_(x, C.BETWEEN, C.APART):
            near = items[i + 1:i + 1 + LOOK] if is_(x, C.BETWEEN) else items[max(0, i - LOOK):i]
            if any(isinstance(y, Count) and y.noun == "blocks" and any(w.norm in BLOCK_NOUNS for w in y.words)
                   or isinstance(y, Word) and BLOCK_NOUNS & set(y.norm.split())  # "with the blocks"
                   or isinstance(y, Part) and _only_blocks(y) for y in near):
                return i
    return None


def _only_blocks(part: Part) -> bool:
    """'every two blocks', 'the cubes': the blocks themselves, no part of the glyph ('the top blocks')."""
    return any(w.norm in BLOCK_NOUNS for w in part.words) and all(
        w.norm in BLOCK_NOUNS or w.concept in (C.DET, C.ALL, C.NUMBER, C.UNIT_CELL) for w in part.words)


def _blocks_apart(clause: Clause, r: Reading, at: int) -> None:
    """The glyph is drawn in the font's cells, each block beside the next: space between its blocks is a shape the
    planner cannot draw, so it is asked back, quoting the span, never planned past."""
    items = clause.items
    start = at
    while start > 0 and not (isinstance(items[start - 1], Word) and items[start - 1].is_mark):
        start -= 1
    span = [x for x in items[start:] if not (isinstance(x, Word) and x.is_mark) and not all(w.used for w in words_of(x))]
    said = r.source(*span)
    r.claim(*span)
    r.ask(f"I can't leave space between the blocks ('{said}'): I draw the glyph in its font, each block in the cell "
          "beside the next. Did you mean a bigger glyph ('twice as big'), or a distance between the person and the "
          "robot ('keep 2 cells between the human and the robot')? Say it in other words, or leave it out.")


def _agent_after_from(items: list[Item]) -> bool:
    for i, item in enumerate(items[:-1]):
        if is_(item, C.FROM, C.AWAY):
            j = i + 1
            while j < len(items) and is_(items[j], C.FROM, C.DET):
                j += 1
            if j < len(items) and isinstance(items[j], Agent):
                return True
    return False
