"""How it looks and what matters most: colours, size, placement on the grid, and the objective."""

from __future__ import annotations

from planner_service.domain.spec import AssignRule, BlockRule, MaxBlocksRule, MinBlocksRule, MostRule, Selector

from .clauses import LOOK, Clause, is_, is_part_label, parts_at, parts_ending_at, predicate, skip
from .entities import Agent, Colour, Count, GlyphRef, Item, Part, Place
from .lexicon import (
    ANY_OTHER,
    COLOUR_BANS,
    COLOUR_EXCLUDERS,
    COLOURS,
    DISMISSALS,
    EVERYONE_WORDS,
    HELP_LITTLE,
    HELP_OBJECTS,
    HELP_VERBS,
    INDIFFERENT,
    PERMITTED,
    POSTURES,
    TEAM_NOUNS,
    TIME_NOUNS,
    TOGETHER_WORDS,
    WORK_VERBS,
    C,
)
from .reading import Reading
from .table import Example, rule
from .tokens import Word

__all__ = ["anchor", "colour", "colours_left_out", "objective", "size"]

_ANCHOR_WORDS = {"top": "the top", "bottom": "the bottom", "left": "the left", "right": "the right",
                 "top_left": "the top left corner", "top_right": "the top right corner",
                 "bottom_left": "the bottom left corner", "bottom_right": "the bottom right corner"}


def _paint(r: Reading, selector: Selector, colour: Colour, *items: Item | None) -> None:
    rule_ = BlockRule(selector=selector, color=colour.colour)
    r.claim(colour, *items)
    if rule_ not in r.blocks:
        r.blocks.append(rule_)


@rule("colour", "colour", "in red, with blue blocks, using only red blocks, a red T, with blue corners, a red top "
      "bar, the corners in blue, make the stem green",
      "the whole glyph, or the part, is built from blocks of that colour (the more specific wins); two colours "
      "without parts, a colour that could be a part or a place ('red on the left'), a count of parts that "
      "does not say which ('one blue corner'), or a colour after parts an agent was given ('the robot does the top "
      "bar and the stem in red': the stem, or both?) are asked back; a part named after a preposition ('blue on the left "
      "column') is that part; two parts given different colours that share cells ('red corners and a blue bottom "
      "row') are asked back when the plan is made; a colour left out ('don't use red', 'no red blocks', 'anything but "
      "red', 'red is forbidden') agrees with a colour said for the whole glyph ('in blue, not red') and is asked back "
      "otherwise: the spec names the colour blocks are of and never rules one out",
      Example("Build an L in red with blue corners", ("build the letter L", "all blocks in red", "the corners in blue")),
      Example("Build a red T", ("build the letter T", "all blocks in red")),
      Example("Build a T; make the stem green", ("build the letter T", "the stem in green")),
      Example("Build an H. corners: red", ("build the letter H", "the corners in red")),
      Example("Build a 3 in the bottom right corner in blue", ("build the digit 3", "anchored bottom right",
                                                               "all blocks in blue")),
      Example("Build an L using only red blocks", ("build the letter L", "all blocks in red")),
      Example("Build an L in red and blue", asks="Which blocks should be red"),
      Example("Build an H with the corners red and blue", asks="Which blocks should be red and which blue"),
      Example("Build an L with red at the top", asks="Do you mean"),
      Example("Build an H, red on the left", asks="Do you mean the left of the H in red"),
      Example("Build the L with red blocks on the left", asks="Do you mean the left of the L in red"),
      Example("Build an L with one blue corner", asks="Which corner do you mean"),
      Example("Build the letter C, blue on the left column", ("build the letter C", "the left column in blue")),
      Example("make the top bar of the T red", ("build the letter T", "the top bar in red")),
      Example("the foot of the L in blue, the rest red",
              ("build the letter L", "the bottom bar in blue", "everything but the bottom bar in red")),
      Example("Build a T, the robot does the stem in red", ("build the letter T", "the stem in red",
                                                            "the robot places the stem")),
      Example("Build a T, the robot does the top bar and the stem in red", asks="Do you mean only the stem in red"),
      Example("Build an L with blue corners and everything else in red",
              ("build the letter L", "the corners in blue", "everything but the corners in red")),
      Example("build a t blue top bar rest in red", ("build the letter T", "the top bar in blue",
                                                      "everything but the top bar in red")),
      Example("Make an E, red blocks for the top row and blue ones for the bottom row",
              ("build the letter E", "the top row in red", "the bottom row in blue")),
      Example("Build an H, don't use red", asks="I can't rule a colour out ('don't use red')"),
      Example("Build an H in blue, not red", ("build the letter H", "all blocks in blue"),
              read_as={"not red": "no red blocks: all blocks in blue"}),
      priority=120, needs=(Colour,))
def colour(clause: Clause, r: Reading) -> None:
    items = clause.items
    _leave_out(items, r)
    colours = [x for x in items if isinstance(x, Colour) and not x.used]
    named = [x for x in items if isinstance(x, Part) and not _bare(x)]
    if len(colours) >= 2 and not named:
        first, second = colours[0].colour, colours[1].colour
        r.ask(f"Which blocks should be {first} and which {second}? For example 'in {first} with {second} corners'.")
        r.claim(*colours)
        return
    for i, item in enumerate(items):
        if not isinstance(item, Colour) or item.used:
            continue
        after = skip(items, i + 1, C.FILLER, limit=2)
        nxt = items[after] if after < len(items) else None
        prev = items[i - 1] if i > 0 else None
        if isinstance(nxt, Part) and nxt.head == "cell" and len(nxt.pos) == 1 and nxt.pos[0] in _ANCHOR_WORDS \
                and not (nxt.corner or nxt.cells or nxt.orient) and (prev is None or is_(prev, C.WITH, C.AND)):
            nxt = Place(nxt.words, anchor=nxt.pos[0])  # "with red blocks on the left": a part or a place, the same
        if isinstance(nxt, Place) and nxt.anchor in _ANCHOR_WORDS and (prev is None or is_(prev, C.WITH, C.AND)):
            # "with red at the top", "red on the left": a part of the glyph, or the glyph placed there?
            where = _ANCHOR_WORDS[nxt.anchor]
            r.ask(f"Do you mean {where} of the {r.goal_text or 'glyph'} in {item.colour}, or all of it in "
                  f"{item.colour}, placed at {where} of the grid?")
            r.claim(item, nxt, prev)
            continue
        if isinstance(nxt, Part) and _bare(nxt) and after + 2 < len(items) and is_(items[after + 1], C.FOR) \
                and isinstance(items[after + 2], Part):
            # "red blocks for the stem"
            parts, _ = parts_at(items, after + 2)
            selector = r.selector(parts)
            if selector is not None:
                _paint(r, selector, item, nxt, items[after + 1], *parts, *_lead(items, i))
            continue
        on = skip(items, after + 1, C.DET, limit=2)
        if (is_(nxt, C.PREP) or is_(nxt, C.FOR)) and on < len(items) and isinstance(items[on], Part) \
                and not items[on].used and not _bare(items[on]):
            # "blue on the left column", "red for the stem", "green along the bottom row": a part named after
            parts, _ = parts_at(items, on)
            selector = r.selector(parts)
            if selector is not None:
                _paint(r, selector, item, *items[i + 1:on], *parts, *_lead(items, i))
            continue
        if isinstance(nxt, Part) and not nxt.used and not _bare(nxt):
            parts = _before_rest(parts_at(items, after)[0])
            selector = r.selector(parts)
            if selector is not None:
                _paint(r, selector, item, *items[i + 1:after], *parts, items[i - 1] if i > 0 and is_(items[i - 1],
                                                                                                    C.WITH) else None)
            continue
        if i > 1 and is_(items[i - 1], C.AND) and isinstance(items[i - 2], Colour) and items[i - 2].used \
                and items[i - 2].colour != item.colour:
            # "the corners red and blue": two colours on one part, split how?
            first = items[i - 2].colour
            r.ask(f"Which blocks should be {first} and which {item.colour}? For example 'the top corners {first} "
                  f"and the bottom corners {item.colour}'.")
            r.claim(item, items[i - 1])
            continue
        back = i - 1
        while back >= 0 and is_(items[back], C.BE, C.MODAL, C.FILLER, C.DET) and i - back <= 3:
            back -= 1
        if back == i - 1 and is_part_label(items, back, Colour):
            back -= 1  # "corners: red", "stem = blue": the part labelled with its colour (never all of it in red)
        prep = None
        if back >= 0 and is_(items[back], C.PREP) and items[back].norm == "in":
            prep = items[back]
            back -= 1
            while back >= 0 and is_(items[back], C.BE, C.MODAL) and i - back <= 5:
                back -= 1
        if back >= 0 and isinstance(items[back], Part) and not items[back].all and not _bare(items[back]):
            parts = _from_rest(parts_ending_at(items, back, reuse=True))
            if len(parts) > 1 and parts[-1].used:
                # "the robot does the top bar and the stem in red": the stem in red, or both?
                r.ask(f"Do you mean only {r.source(parts[-1])} in {item.colour}, or {r.source(*parts)} in "
                      f"{item.colour}? For example '{r.source(parts[-1])} in {item.colour}'.")
                r.claim(item, prep)
                continue
            selector = r.selector(parts)
            if selector is not None:
                _paint(r, selector, item, prep, *parts, *items[back + 1:i], *_tail(items, i + 1))
                continue
        _paint(r, Selector(), item, prep, *_lead(items, i), *_tail(items, i + 1))


_BEFORE_LEFT_OUT = (C.DET, C.USE, C.PREP, C.WITH, C.PRON, C.BUILD, C.BE, C.MODAL)  # "don't use the red", "not in red"


def _leave_out(items: list[Item], r: Reading) -> None:
    """'don't use red', 'no red blocks', 'avoid the red ones', 'anything but red', 'red is forbidden': a colour said
    to be left out is no colour to paint with. Its words are claimed and kept (Reading.left_out) for
    colours_left_out, which agrees with a colour said for the whole glyph or asks back."""
    for i, item in enumerate(items):
        if not isinstance(item, Colour) or item.used:
            continue
        before = _excluder_before(items, i)
        end = i + 1
        if end < len(items) and isinstance(items[end], Part) and not items[end].used:
            end += 1  # "no red blocks", "avoid the red ones", "no red corners"
        after = _ban_after(items, end) if before is None else []
        if before is None and not after:
            continue
        span = [*(before or []), *items[i:end], *after]
        part = items[i + 1] if end > i + 1 else None
        what = f"the {r.goal_text or 'glyph'}"
        if isinstance(part, Part) and not _bare(part):
            what = r.source(part) if r.source(part).lower().startswith(("the ", "its ")) else f"the {r.source(part)}"
        left = [item]
        while before is not None and end + 1 < len(items) and (is_(items[end], C.OR, C.AND) or _said(items[end]) == "nor") \
                and isinstance(items[end + 1], Colour) and not items[end + 1].used:
            left.append(items[end + 1])  # "no red or blue", "neither red nor blue": each of them left out
            span += items[end:end + 2]
            end += 2
        r.claim(*span)
        for colour_ in left:
            r.left_out.append((colour_.colour, r.source(*span), what))


def _excluder_before(items: list[Item], i: int) -> list[Item] | None:
    """The words before the colour at i that leave it out ('not', 'no', 'without', 'except', 'avoid', 'anything
    but', 'other than', 'zero'), with the words between; None when none does."""
    k = i - 1
    while k >= 0 and i - k <= 4:
        x, said = items[k], _said(items[k])
        if said is None:
            return None
        prev = _said(items[k - 1]) if k > 0 else None
        found = None
        if prev is not None and f"{prev} {said}" in COLOUR_EXCLUDERS:
            found = k - 1  # "other than red", "instead of red", "leave out red"
        elif is_(x, C.NEG, C.WITHOUT) or said in COLOUR_EXCLUDERS:
            found = k
        elif said == "but" and prev in ANY_OTHER:
            found = k - 1  # "anything but red", "everything but red"
        if found is not None:
            while found > 0 and _said(items[found - 1]) in ANY_OTHER:
                found -= 1  # "any colour but red", "everything except red"
            return list(items[found:i])
        if is_(x, *_BEFORE_LEFT_OUT) or said in ANY_OTHER:
            k -= 1
            continue
        return None
    return None


def _said(item: Item) -> str | None:
    """What an item before a colour says, for _excluder_before: a free word's own, 'zero' for a count of none ("zero
    red blocks"), the word of a part of one word ("everything"); None for anything else (it stops the search)."""
    if isinstance(item, Word):
        return None if item.used or item.is_mark else item.norm
    if isinstance(item, Count) and not item.used and item.value == 0 and item.noun is None:
        return "zero"
    if isinstance(item, Part) and not item.used and len(item.words) == 1 and item.words[0].norm in ANY_OTHER:
        return item.words[0].norm
    return None


def _ban_after(items: list[Item], j: int) -> list[Item]:
    """'red is forbidden', 'red not allowed', 'red is out': the words after a colour that leave it out."""
    k = j
    while k < len(items) and is_(items[k], C.BE):
        k += 1
    x = items[k] if k < len(items) else None
    nxt = items[k + 1] if k + 1 < len(items) else None
    if isinstance(x, Word) and not x.used and x.norm in COLOUR_BANS:
        return list(items[j:k + 1])
    if is_(x, C.NEG) and isinstance(nxt, Word) and not nxt.used and nxt.norm in PERMITTED:
        return list(items[j:k + 2])
    return []


def colours_left_out(r: Reading) -> None:
    """A colour left out agrees with another colour said for the whole glyph ('in blue, not red': said as read);
    said of blocks given that colour elsewhere, or alone, it is asked back, quoting it: the spec names the colour
    blocks are of, and never rules one out, so the plan would be a guess at which other colour is meant."""
    for colour_, said, what in r.left_out:
        # ("any colour but red": the goal's reader took 'colour' for a verb it could not follow; it is read here)
        r.problems = [p for p in r.problems if not (p.startswith("I can't understand '") and p[20:-1] in said)]
        painted = [b for b in r.blocks if b.color == colour_]
        whole = next((b for b in r.blocks if b.selector == Selector() and b.color != colour_), None)
        if painted:
            r.ask(f"'{said}' leaves {colour_} out, but I read {painted[0].describe()}: which do you mean? Say the "
                  f"colour each part should be, for example 'in {_another(r)}'.")
        elif whole is not None:
            r.said_as[said] = f"no {colour_} blocks: {whole.describe()}"
        else:
            r.ask(f"I can't rule a colour out ('{said}'): I build with the colour you name. Which colour should "
                  f"{what} be, for example 'in {_another(r)}'?")
        return


def _another(r: Reading) -> str:
    """A colour to offer: one no words left out."""
    out = {c for c, _, _ in r.left_out}
    return next(c for c in ("blue", "red", *COLOURS) if c not in out)


def _before_rest(parts: list[Part]) -> list[Part]:
    """'blue corners and everything else in red': the rest is never coloured with the parts it is the rest of."""
    k = next((k for k, p in enumerate(parts) if p.rest), len(parts))
    return parts[:k] or parts[:1]


def _from_rest(parts: list[Part]) -> list[Part]:
    """'... and everything else in red': the colour after a rest is the rest's alone."""
    k = next((k for k in range(len(parts) - 1, -1, -1) if parts[k].rest), 0)
    return parts[k:]


def _bare(part: Part) -> bool:
    """'blocks', 'the cells', 'blue ones (for the bottom row)': a part that names no part."""
    ones = part.head == "part" and all(w.norm in ("one", "ones") or w.concept is C.DET for w in part.words)
    return (part.head in ("cell", None) or ones) and not (part.pos or part.orient or part.corner or part.cells or part.rest
                                                or part.letter or part.of_letter)


def _lead(items: list[Item], i: int) -> list[Item]:
    """'with', 'using only', 'out of', 'in', 'all', 'make it' before a whole-glyph colour."""
    out: list[Item] = []
    j = i - 1
    while j >= 0 and i - j <= 3 and (is_(items[j], C.WITH, C.USE, C.ONLY, C.ALL, C.FROM, C.AWAY, C.DET, C.PREP, C.OF,
                                             C.PRON, C.BUILD, C.BE)
                                     or (isinstance(items[j], Word) and items[j].norm in ("only",))):
        out.append(items[j])
        j -= 1
    return out


def _tail(items: list[Item], i: int) -> list[Item]:
    out: list[Item] = []
    j = i
    while j < len(items) and j < i + 3 and (isinstance(items[j], Part) and (items[j].head == "cell" and not items[j].pos
                                                                            or _bare(items[j]))
                                            and not any(w.concept is C.NUMBER for w in items[j].words)
                                            or is_(items[j], C.ONLY)):  # ("11 red blocks": the count is totals.py's)
        out.append(items[j])
        j += 1
    return out


def _negated_size(items: list[Item], i: int) -> list[Item]:
    """'not too', 'not', 'nothing too' before a size word at i (its words; [] if not negated)."""
    k = i - 1
    while k >= 0 and isinstance(items[k], Word) and items[k].norm in ("too", "very", "overly", "so", "that") \
            and i - k <= 2:
        k -= 1
    if k >= 0 and is_(items[k], C.NEG) and items[k].norm in ("not", "nothing", "never"):  # ("no big deal")
        return items[k:i]
    return []


@rule("size", "size", "big, large, as big as possible, small, tiny, 10 cells tall, 7 blocks high, scale 2, "
      "double size, in the 3x5 font",
      "without any: the largest glyph (font 3x5 or 5x7, scale 1-8) that fits the grid and the blocks the "
      "rules allow",
      Example("Build a small T", ("build the letter T", "as small as fits")),
      Example("make a teeny tiny T", ("build the letter T", "as small as fits")),
      Example("Build an L 10 cells tall", ("build the letter L", "10 cells tall")),
      Example("Build a T at scale 2", ("build the letter T", "at scale 2")),
      Example("Build a T in the 3x5 font", ("build the letter T", "in the 3x5 font")),
      Example("Build an L as big as possible", ("build the letter L",)),
      priority=130, needs=(C.SMALL, C.BIG, C.TALL, C.FONT, C.SCALE, C.TIMES, Count))
def size(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Word) and not item.used:
            nxt = items[i + 1] if i + 1 < len(items) else None
            if item.concept in (C.SMALL, C.BIG) and any(isinstance(x, Word) and x.concept in (C.EFFORT, C.FAST, C.TIRED,
                                                                                        C.BALANCE)
                                                        for x in (nxt, *items[max(0, i - 3):i])):
                continue  # "minimal effort", "big hurry", "keep its share small": not the glyph's size
            negated = _negated_size(items, i)
            if item.concept in (C.SMALL, C.BIG) and negated:
                # "not too big", "not huge", "not too small": a size between, which no word of ours says
                said = r.source(*negated, item)
                r.ask(f"How big should the {r.goal_text or 'glyph'} be ('{said}')? I build the largest that fits "
                      "unless told: say 'small' for the smallest, or a font or height ('in the 3x5 font', '7 cells "
                      "tall').")
                r.claim(*negated, item)
                continue
            if item.concept is C.SMALL:
                r.size["size"] = "smallest"
                r.claim(item, *_size_tail(items, i + 1))
            elif item.concept is C.BIG or (item.concept is C.TALL and item.norm == "tall"):
                r.size["size"] = "largest"
                r.claim(item, *_size_tail(items, i + 1))
            elif item.concept is C.FONT and isinstance(item.value, str):
                r.size["font"] = item.value
                tail = [x for x in items[i + 1:i + 2] if isinstance(x, Word) and x.concept is C.FONT]
                lead = [x for x in items[max(0, i - 2):i] if is_(x, C.PREP, C.DET, C.WITH, C.USE)]
                r.claim(item, *tail, *lead)
            elif item.concept is C.SCALE and i + 1 < len(items):
                j = skip(items, i + 1, C.OF, C.FILLER, limit=2)
                n = items[j] if j < len(items) else None
                if isinstance(n, Count) and r.number(n.value, "scale", r.source(n)):
                    r.size["scale"] = int(n.value)
                    r.claim(item, *items[i + 1:j], n, *[x for x in items[max(0, i - 1):i] if is_(x, C.PREP)])
            elif item.concept is C.TIMES:
                r.size["scale"] = int(item.value)
                r.claim(item, *[x for x in items[i + 1:i + 4] if isinstance(x, Word) and (x.concept in (
                    C.SCALE, C.BIG, C.DET, C.STOP) or x.norm == "size")])
            elif item.concept is C.TALL and item.norm == "height":
                j = skip(items, i + 1, C.OF, C.FILLER, limit=2)
                if j < len(items) and isinstance(items[j], Count):
                    _height(r, items[j], item, *items[i + 1:j])
        elif isinstance(item, Count) and not item.used and item.noun in ("blocks", "cells", None) and i + 1 < len(items) \
                and is_(items[i + 1], C.TALL) and items[i + 1].norm in ("tall", "high", "height"):
            _height(r, item, items[i + 1])
        elif isinstance(item, Count) and not item.used and item.noun is None and (said := _times_the_size(items, i)):
            # "three times the size", "four times as big": the scale, as 'twice as big' is
            if r.number(item.value, "scale", r.source(item)):
                r.size["scale"] = int(item.value)
            r.claim(item, *said)


def _times_the_size(items: list[Item], i: int) -> list[Item]:
    """The words after a count at i that make it a factor of the size ('times the size', 'times as big', 'times
    bigger'); [] when none."""
    said = items[i + 1:i + 4]
    if not said or not is_(said[0], C.UNKNOWN, C.FILLER) or said[0].norm != "times":
        return []
    nxt = said[1] if len(said) > 1 else None
    if is_(nxt, C.BIG, C.TALL):
        return said[:2]  # "three times bigger"
    if is_(nxt, C.STOP, C.DET) and nxt.norm in ("as", "the") and len(said) > 2 and (
            is_(said[2], C.BIG, C.TALL, C.SCALE) or isinstance(said[2], Word) and said[2].norm in ("size", "height")):
        return said[:3]  # "three times as big", "four times the size"
    return []


def _height(r: Reading, count: Count, *items: Item) -> None:
    if r.number(count.value, "height", r.source(count)):
        r.size["height_cells"] = int(count.value)
    r.claim(count, *items)


def _size_tail(items: list[Item], i: int) -> list[Item]:
    """'size', 'version'; after the glyph, what says the most there is room for: 'the biggest T you can do',
    'largest L possible', 'the tallest C you can make'."""
    out = [x for x in items[i:i + 2] if isinstance(x, Word) and not x.used and x.norm in ("size", "version", "one")]
    j = i + len(out)
    while j < min(len(items), i + 3) and isinstance(items[j], Word) and items[j].used and not items[j].is_mark:
        j += 1  # the glyph itself
    if j == i + len(out):
        return out
    if is_(items[j] if j < len(items) else None, C.FILLER) and items[j].norm == "possible":
        return [*out, items[j]]
    you = items[j:j + 3]
    if len(you) == 3 and is_(you[0], C.PRON) and you[0].norm == "you" and is_(you[1], C.MODAL) \
            and is_(you[2], C.DO, C.BUILD, C.SPELL):
        return [*out, *you]
    return out


@rule("anchor", "size", "in the middle, in the top left corner, at the bottom right, on the left, at the top, at "
      "cell [2, 1], with its top left corner at (2, 1), against the right edge, ', top left' said on its own, "
      "intensified: at the very top, on the far left, all the way at the bottom, right at the top; a lone side word as a "
      "list item or a place label's value ('7 / centre / ...', 'where: bottom'), or a line of a form ('glyph: T' and "
      "'anchor: bottom right' on lines of their own); 'up' and 'down' as the names of places ('in the down of the "
      "grid', 'the corner left of down'); a learner's order ('in the part of the right', 'in the corner at the bottom "
      "at left'); an idiom ('up top'), centred on the other axis ('up top, centred left to right'); a verb that takes "
      "a place of the grid ('using the leftmost columns of the grid'); 'centre' as a verb "
      "('Centre a K on the board'); a place avoided ('anywhere but in a corner', 'not in the top left')",
      "the glyph is placed there exactly; without a placement it is centred, and moved to the nearest position "
      "where every cell can be placed under the rules; 'in the corner' is asked back (which one?); a place avoided alone "
      "leaves the glyph centred, said so, unless the centre is what is avoided (then asked back)",
      Example("Build the letter T in the middle of the grid", ("build the letter T", "centred")),
      Example("Build a small T in the top left corner", ("build the letter T", "as small as fits", "anchored top left")),
      Example("Build an L on the left", ("build the letter L", "anchored left")),
      Example("Build a T at cell [2, 1]", ("build the letter T", "top-left corner at [2, 1]")),
      Example("Build an L in the corner", asks="Which corner"),
      Example("Build a T with the robot on the left", asks="Do you mean the robot places the left of the T"),
      Example("Build the letter H in blue, top left", ("build the letter H", "anchored top left", "all blocks in blue")),
      Example("Build an L flush against the right edge", ("build the letter L", "anchored right"), ignored=("flush",)),
      Example("Build an L touching the top edge of the grid", ("build the letter L", "anchored top")),
      Example("Build a T at the very top of the grid", ("build the letter T", "anchored top")),
      Example("Build an L on the far left", ("build the letter L", "anchored left")),
      Example("Please center a T", ("build the letter T", "centred"), ignored=("Please",)),
      Example("Build an E anywhere except in the top left corner", ("build the letter E", "centred")),
      Example("letter: H; where: bottom", ("build the letter H", "anchored bottom")),
      Example("F / left / robot only", ("build the letter F", "anchored left", "only the robot places blocks")),
      Example("glyph: T\nanchor: bottom right", ("build the letter T", "anchored bottom right"), ignored=("anchor",)),
      Example("Build the letter L in the corner left of down", ("build the letter L", "anchored bottom left")),
      Example("Put a Y up top, centred left to right.", ("build the letter Y", "anchored top")),
      Example("Make the number 3 in the part of the right", ("build the digit 3", "anchored right")),
      Example("Build an R using the leftmost columns of the grid", ("build the letter R", "anchored left")),
      Example("I'd like the number 2 tucked into the top left corner", ("build the digit 2", "anchored top left"),
              ignored=("tucked",)),
      priority=140, needs=(Place,))
def anchor(clause: Clause, r: Reading) -> None:
    for i, item in enumerate(clause.items):
        if isinstance(item, Place) and not item.used:
            if i > 0 and is_(clause.items[i - 1], C.NEG) and (item.anchor is not None or item.vague == "corner"):
                # "not in the middle": where it should not go; said beside a place, it says nothing more
                r.avoided.append((item.anchor or "corner", r.source(clause.items[i - 1], item)))
                r.claim(clause.items[i - 1], item)
                continue
            if item.grid:
                r.claim(*_placed_part(clause.items, i))  # "with its stem in the first column of the grid"
            if item.vague == "corner":
                r.ask("Which corner: top left, top right, bottom left or bottom right?")
            elif item.vague == "side":
                r.ask("Which side: left, right, top or bottom?")
            elif item.anchor in _ANCHOR_WORDS and i >= 2 and isinstance(clause.items[i - 1], Agent) \
                    and not clause.items[i - 1].used and is_(clause.items[i - 2], C.WITH):
                # "with the robot on the left": the robot's side of the glyph, or the glyph's place on the grid?
                where, glyph = _ANCHOR_WORDS[item.anchor], r.goal_text or "glyph"
                who = "the robot" if clause.items[i - 1].kind == "manipulator" else "the human"
                r.ask(f"Do you mean {who} places {where} of the {glyph}, or the {glyph} placed at {where} of the grid?")
                r.claim(clause.items[i - 1])
            elif item.axis is not None and r.size.get("anchor") in (
                    ("top", "bottom") if item.axis == "horizontal" else ("left", "right")):
                pass  # "up top, centred left to right": the side said already centres it the other way
            elif item.offset is not None:
                c, row = item.offset
                if all(r.number(v, "cell", f"[{c}, {row}]") for v in (c, row)):
                    r.size["offset"] = item.offset
                r.claim(*_offset_lead(clause.items, i))
            else:
                r.size["anchor"] = item.anchor
            r.claim(item)


ON_GRID = "on the grid, where the glyph always is"
_BLOCKS_BEFORE = ("blocks", "block", "bricks", "cubes", "pieces", "tiles", "out of blocks", "with blocks",
                  "with the blocks", "using blocks", "using the blocks")


@rule("on-grid", "size", "within the grid, on the table, inside the board, somewhere on the grid",
      "the glyph is always built on the grid: understood, and said so (read as on the grid), with no rule; said of the "
      "blocks ('out of blocks on the table') it is where they are, ignored and listed",
      Example("Build the letter L within the grid", ("build the letter L",), ignored=(),
              read_as={"within the grid": ON_GRID}),
      Example("Build a T somewhere on the board", ("build the letter T",), ignored=(),
              read_as={"somewhere on the board": ON_GRID}),
      Example("Please build an H out of blocks on the table, thanks", ("build the letter H",),
              ignored=("Please", "out of blocks on the table", "thanks")),
      priority=145, needs=(C.FILLER,))
def on_grid(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if is_(item, C.FILLER) and item.value == "on_grid":
            before = next((x for x in reversed(items[:i]) if not (isinstance(x, Word) and x.is_mark)), None)
            if isinstance(before, Word) and before.norm in _BLOCKS_BEFORE \
                    or isinstance(before, Part) and before.head == "cell":
                continue  # "out of blocks on the table": where the blocks are
            r.claim(item)
            r.said_as[item.text] = ON_GRID


def _placed_part(items: list[Item], i: int) -> list[Item]:
    """A part of the glyph said to lie at a place of the grid ("with its stem in the first column of the grid",
    "the T's bar should lie on the top row of the grid", "its foot along the bottom edge"): the glyph goes
    there, and the part's words are the place's."""
    k, verbs = i - 1, []
    while k >= 0 and k >= i - 4 and isinstance(items[k], Word) and not items[k].used and (
            items[k].concept in (C.BE, C.MODAL) or items[k].norm in POSTURES):
        verbs.append(items[k])
        k -= 1
    if k < 0 or not isinstance(items[k], Part) or items[k].used or items[k].all or items[k].rest:
        return []
    before = items[k - 1] if k > 0 else None
    owned = any(w.norm in ("its", "the") for w in items[k].words[:1]) or is_(before, C.WITH) \
        or isinstance(before, GlyphRef) or isinstance(before, Word) and before.norm == "'s"  # "the T's bar"
    return [items[k], *verbs, *([before] if isinstance(before, Word) and before.norm == "'s" else [])] if owned else []


def _offset_lead(items: list[Item], i: int) -> list[Item]:
    """'starting at', 'with its top left corner at': the words before an offset."""
    out: list[Item] = []
    j = i - 1
    while j >= 0 and i - j <= 4:
        x = items[j]
        if is_(x, C.BEGIN, C.WITH, C.DET) or (isinstance(x, Part) and x.corner == "top_left"):
            out.append(x)
            j -= 1
            continue
        break
    return out


@rule("objective", "objective", "as fast as possible, quickly, asap, be fast about it, minimise the time, "
      "optimise for speed, minimise the makespan; spare the human, I'm tired, "
      "minimise the effort; balance the work, share the work evenly; the robot and the person should both take "
      "part, working together; neither the robot nor the human takes part, nobody joins in",
      "time only (no effort or balance term); effort weighs 3 instead of 0.5; the workload spread counts too (and is "
      "how 'both take part' is met: the spec has no rule for a least share); 'the human shouldn't take part' is "
      "the other kind alone, and nobody taking part leaves no one to place a block (refused when planned); speed said "
      "not to matter ('not fast', 'don't hurry', 'speed doesn't matter') keeps the default objective, said so",
      Example("Build the letter C as fast as possible", ("build the letter C", "as fast as possible")),
      Example("Build an H, speed doesn't matter", ("build the letter H",), read_as={
          "speed doesn't matter": "no need to hurry: the default balance of time and the person's effort"}),
      Example("Build the letter A and minimise the time it takes", ("build the letter A", "as fast as possible")),
      Example("Build a C and optimize for speed", ("build the letter C", "as fast as possible")),
      Example("Build an L and spare the human", ("build the letter L", "spare the human (effort weighs 3)")),
      Example("Build an L, I'm tired", ("build the letter L", "spare the human (effort weighs 3)")),
      Example("Build an L, balance the work evenly", ("build the letter L", "balance the work")),
      Example("Build an L; neither the robot nor the human takes part",
              ("build the letter L", "the human places at most 0 blocks", "the robot places at most 0 blocks")),
      Example("Build an O, the robot and the person should both take part", ("build the letter O", "balance the work")),
      priority=150, needs=(C.FAST, C.SPARE, C.TIRED, C.EFFORT, C.BALANCE, C.OPTIMISE, C.JOIN, C.USE))
def objective(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if not isinstance(item, Word) or item.used:
            continue
        if item.concept is C.FAST and (said := _speed_negated(items, i)):
            # "not fast", "don't hurry", "speed doesn't matter": no aim of speed, the default objective, said so
            r.claim(*said)
            r.said_as[r.source(*said)] = "no need to hurry: the default balance of time and the person's effort"
        elif item.concept is C.FAST:
            r.objective.update(time=1.0, effort=0.0, balance=0.0)
            r.claim(item, *_optimise_before(items, i),
                    *[x for x in items[i + 1:i + 3] if isinstance(x, Word) and x.norm in ("about", "it")])
            r.claim(*_kept_low(items, i))
        elif item.concept is C.OPTIMISE:
            j = skip(items, i + 1, C.DET, C.FOR, C.STOP, C.PREP, limit=3)
            target = items[j] if j < len(items) else None
            if isinstance(target, Word) and not target.used and target.norm in TIME_NOUNS:
                # "minimise the time it takes", "optimise for total time"
                r.objective.update(time=1.0, effort=0.0, balance=0.0)
                r.claim(item, *items[i + 1:j], target, *_time_tail(items, j + 1))
        elif item.concept in (C.SPARE, C.TIRED, C.EFFORT):
            r.objective["effort"] = 3.0
            r.claim(item, *_effort_words(items, i))
        elif item.concept is C.BALANCE and not is_(items[i + 1] if i + 1 < len(items) else None, C.SMALL, C.BIG):
            r.objective["balance"] = 1.0  # (but "keep its share small" is no even split: left ignored)
            r.claim(item, *_effort_words(items, i))
        elif item.concept is C.JOIN or (item.concept is C.USE and item.norm == "involved"):
            _everyone_takes_part(r, items, i)


@rule("together", "objective", "the robot and the person build the U together; could the arm and the human both "
      "make an H; as a team; split the blocks evenly between the person and the robot",
      "two kinds of agent named as the subject of building, together: both take part (the workload-balance term, "
      "as 'both take part')",
      Example("I'd like the robot and the person to build the letter U together", ("build the letter U",
                                                                                   "balance the work")),
      Example("Could the arm and the human build an H as a team?", ("build the letter H", "balance the work")),
      Example("Build an O and split the blocks evenly between the robot and the human",
              ("build the letter O", "balance the work")),
      priority=30, needs=(Agent, C.ALL, C.FILLER, Count))
def together(clause: Clause, r: Reading) -> None:
    items = clause.items
    _with_both(r, items)
    _all_of_them(r, items)
    word = [x for x in items if isinstance(x, Word) and not x.used and x.norm in TOGETHER_WORDS]
    for k, x in enumerate(items[:-2]):  # "as a team"
        if is_(x, C.STOP) and x.norm == "as" and is_(items[k + 1], C.DET) and isinstance(items[k + 2], Word) \
                and items[k + 2].concept is C.TEAM and not items[k + 2].used:
            word += items[k:k + 3]
    split = any(isinstance(x, Word) and not x.used and x.concept is C.BALANCE for x in items)
    if not (word or split) or any(is_(x, C.NEG, C.WITHOUT) for x in items):
        return
    for k in range(len(items) - 2):
        a, joint, b = items[k:k + 3]
        if not (isinstance(a, Agent) and isinstance(b, Agent) and is_(joint, C.AND) and not a.used and not b.used
                and a.kind and b.kind and a.kind != b.kind and a.id is None and b.id is None):
            continue
        if split and k > 0 and is_(items[k - 1], C.BETWEEN):
            # "split the blocks evenly between the person and the robot": both, balanced
            r.objective["balance"] = 1.0
            r.claim(items[k - 1], a, joint, b, *[x for x in items[:k - 1] if is_(x, C.BALANCE, C.DET)
                                                  or isinstance(x, Part) and x.head == "cell"])
            return
        verb = next((x for x in items[k + 3:k + 3 + LOOK] if isinstance(x, Word)
                     and (x.concept in (C.BUILD, C.SPELL, C.JOIN, C.BALANCE) or x.norm.split(" ")[0] in WORK_VERBS)),
                    None)  # (both *place* at most 2: a limit; "both must work on it": they take part)
        if verb is None:
            # "U 🙂 robot + human, both", "robot and human together": a fragment, the two kinds and the word alone
            tail = [x for x in items[k + 3:k + 5] if isinstance(x, Word)
                    and (x.norm in TOGETHER_WORDS and not x.used or x.is_mark and x.norm == ",")]
            if tail and tail[-1].norm in TOGETHER_WORDS and (k + 3 + len(tail) >= len(items)
                                                             or is_(items[k + 3 + len(tail)], C.STOP)):
                r.objective["balance"] = 1.0
                r.claim(a, joint, b, *tail)
            return
        if verb.concept is C.BALANCE:  # "the robot and the human should split the blocks as evenly as they can"
            word = [verb]
        r.objective["balance"] = 1.0
        worked = [verb] if verb.norm.split(" ")[0] in WORK_VERBS else []
        r.claim(a, joint, b, *word, *worked, *[x for x in items[k + 3:k + 5] if is_(x, C.PREP, C.MODAL) and x.norm != ","])
        return


@rule("helps", "objective", "one agent said to help or take part: 'the human helps a little', 'human is help him "
      "little', 'the person should help the robot', 'the arm takes part too', 'the human can pitch in'",
      "that agent places at least one block; 'a little', 'a bit' say the other kind places most of them ('the human "
      "doesn't help' is the other kind alone, read with the agents out of the work)",
      Example("Robot makes the letter I and the human helps a little, maximum two blocks",
              ("build the letter I", "the human places at least 1 block", "the robot places most of the blocks",
               "the human places at most 2 blocks")),
      Example("Build an E; the person should help the robot", ("build the letter E", "the human places at least 1 block")),
      priority=35, needs=(C.HELP, C.JOIN))
def helps(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, x in enumerate(items):
        if not (isinstance(x, Word) and not x.used and (x.concept in (C.HELP, C.JOIN) or x.norm in HELP_VERBS)):
            continue
        k = i - 1
        while k >= 0 and i - k <= 2 and is_(items[k], C.BE, C.MODAL):
            k -= 1  # "human is help", "the person should help"
        agent = items[k] if k >= 0 else None
        if not (isinstance(agent, Agent) and not agent.used and agent.kind and not agent.me and not agent.only):
            continue
        if k > 1 and is_(items[k - 1], C.AND) and isinstance(items[k - 2], Agent) \
                or any(is_(y, C.NEG, C.WITHOUT) for y in items[max(0, k - 2):i + 3]):
            continue  # ("the robot and the human take part": both, the objective's; "doesn't help": the other alone)
        tail: list[Item] = []
        little: list[Item] = []
        for y in items[i + 1:i + 5]:
            if isinstance(y, Agent) and not tail and not little or isinstance(y, Word) and y.norm in HELP_OBJECTS:
                tail.append(y)  # "helps him", "helps the robot", "helps out"
            elif isinstance(y, Word) and (y.norm in HELP_LITTLE or y.concept is C.DET and y.norm == "a"):
                little.append(y)  # "a little", "a bit"
            else:
                break
        little = little if any(y.norm != "a" for y in little) else []
        r.add(MinBlocksRule(**agent.who(), min_blocks=1), agent, *items[k + 1:i], x, *tail)
        r.helpers.append(agent.kind)
        if little and agent.id is None:
            other = "manipulator" if agent.kind == "human" else "human"
            r.add(MostRule(agent_kind=other), *little, source=r.source(agent, x, *little))
        return


_FLOOR_AFTER = ("min", "minimum", "at least", "or more", "at minimum", "at the least")


def _floor_of_agents(items: list[Item], k: int, j: int) -> list[Item] | None:
    """The words that make the count of agents at k (its noun ending at j) a least number: 'at least two agents',
    'min 2 agents', '2 agents min', 'two agents or more' (None: it is not one)."""
    before = items[k - 1] if k > 0 else None
    after = items[j] if j < len(items) else None
    if is_(before, C.ATLEAST) or isinstance(before, Word) and not before.used and before.norm in ("min", "minimum"):
        return [before]
    if isinstance(after, Word) and not after.used and after.norm in _FLOOR_AFTER:
        return [after]
    return None


def _all_of_them(r: Reading, items: list[Item]) -> None:
    """'let both of them work on it', 'everyone should help', 'the two of them build it': every agent takes part
    (the workload-balance term, as 'both take part'), said without naming a kind."""
    for k, x in enumerate(items):
        two = isinstance(x, Count) and x.value == 2 and not x.used and _team_noun(items, k + 1)  # "two agents"
        counted = _all_counted(items, k)  # "all three of them", "all three agents"
        if not (isinstance(x, Word) and not x.used and x.norm in EVERYONE_WORDS or two or counted):
            continue
        j = k + 1
        phrase = isinstance(x, Word) and x.norm == "all of them"
        if phrase:
            pass  # (one phrase in the lexicon: "all of them work on it")
        elif counted:
            j = k + counted
        elif j + 1 < len(items) and is_(items[j], C.OF) and is_(items[j + 1], C.PRON) \
                and items[j + 1].norm in ("them", "you", "us"):
            j += 2
        elif is_(items[j] if j < len(items) else None, C.OF) and (n := skip(items, j + 1, C.DET, limit=1)) < len(items) \
                and isinstance(items[n], Count) and items[n].value == 2 and _team_noun(items, n + 1):
            j = n + 2  # "both of the two agents"
        elif j + 2 < len(items) and is_(items[j], C.PREP) and items[j].norm in ("on", "in", "of") \
                and is_(items[j + 1], C.DET) and isinstance(items[j + 2], Word) and items[j + 2].norm == "team":
            j += 3  # "everyone on the team"
        elif (n := skip(items, j, C.DET, limit=1)) < len(items) and isinstance(items[n], Word) \
                and items[n].norm in TEAM_NOUNS:
            j = n + 1  # "both agents", "all the agents" (said of the team, not of a kind)
        elif isinstance(x, Word) and x.norm in ("both", "all") and not _after_them(items, k):
            continue  # "both corners", "all blocks": no agents (but "let them both build it", "you all help")
        floor = _floor_of_agents(items, k, j) if isinstance(x, Count) else None
        if floor is not None:  # "2 agents min", "at least two agents", "min 2 agents": both take part
            r.objective["balance"] = 1.0
            r.claim(*floor, *items[k:j])
            return
        alone = j == len(items) or isinstance(items[j], Word) and (items[j].is_mark or items[j].concept is C.FILLER)
        b = k - 1 if k > 0 and is_(items[k - 1], C.DET) else k  # ("with the two agents")
        lead = items[b - 1:k] if b > 0 and is_(items[b - 1], C.WITH, C.USE) else []
        said = j > k + 1 or phrase
        company = said and alone and (bool(lead) or k == 0 and isinstance(x, Word) and x.norm != "all")
        if company:  # "Build an O with both agents", "using the two agents", "7 / 90s / both agents": the team takes part
            r.objective["balance"] = 1.0
            r.claim(*lead, *items[k:j])
            return
        pred = predicate(items, j, (C.DO, C.BUILD, C.JOIN, C.HELP, C.USE))
        m = skip(items, j, C.MODAL, C.BE, limit=2)
        if pred.verb is None and said and m < len(items) and isinstance(items[m], Word) \
                and items[m].norm in WORK_VERBS:
            # "both agents work", "both of you must work": 'work' said as the verb it is here
            pred = predicate(items, j)
            pred.end, pred.verb, pred.words = m + 1, items[m], [*items[j:m + 1]]
        rest = items[pred.end:]
        if pred.verb is None or pred.neg or any(not (isinstance(y, (GlyphRef, Count)) or isinstance(y, Word) and (
                y.used or y.is_mark or y.concept in (C.FILLER, C.STOP, C.PRON, C.PREP))
                or isinstance(y, Part) and y.head == "cell" and not y.named_beyond_cells) for y in rest[:3]):
            continue
        r.objective["balance"] = 1.0
        b = k - 1 if _after_them(items, k) else k
        lead = [items[b - 1]] if b > 0 and is_(items[b - 1], C.LET) else []
        lead += items[b:k]
        r.claim(*lead, *items[k:pred.end], *[y for y in rest[:3] if isinstance(y, Word) and (
            y.concept is C.PRON or y.concept is C.PREP and y.norm == "on" or y.concept is C.FILLER)
            or isinstance(y, Part) and y.head == "cell"])
        return


def _after_them(items: list[Item], k: int) -> bool:
    """'them both', 'you all': the quantifier after the pronoun for the agents."""
    return k > 0 and (is_(items[k - 1], C.PRON) and items[k - 1].norm in ("them", "you", "us")
                      or is_(items[k - 1], C.FILLER) and items[k - 1].norm.endswith(" you"))  # ("can you all help")


def _all_counted(items: list[Item], k: int) -> int:
    """'all three of them', 'all three agents': 'all' and a count of the team after it, as 'everyone' (how many items
    say it; 0: none)."""
    x = items[k]
    nxt = items[k + 1] if k + 1 < len(items) else None
    if not (isinstance(x, Part) and [w.norm for w in x.words] == ["all"] and not x.used and isinstance(nxt, Count)
            and nxt.value >= 2 and not nxt.used):
        return 0
    said = [w.norm for w in nxt.words]
    if len(said) == 3 and said[1] == "of" and said[2] in ("them", "you", "us"):
        return 2
    return 3 if nxt.noun is None and _team_noun(items, k + 2) else 0


def _team_noun(items: list[Item], k: int) -> bool:
    return k < len(items) and isinstance(items[k], Word) and items[k].norm in TEAM_NOUNS


def _with_both(r: Reading, items: list[Item]) -> None:
    """'Build an X with the robot and the human', 'with both the arm and the person': two kinds of agent named
    as the goal's company, with nothing more said of them, both take part (the workload-balance term)."""
    for k in range(1, len(items) - 2):
        a, joint, b = items[k:k + 3]
        both = [items[k - 1]] if k > 1 and is_(items[k - 1], C.ALL) and items[k - 1].norm == "both" else []
        if not (is_(items[k - 1 - len(both)], C.WITH, C.USE) and isinstance(a, Agent) and is_(joint, C.AND) and isinstance(b, Agent)
                and not a.used and not b.used and a.kind and b.kind and a.kind != b.kind):
            continue
        after = items[k + 3] if k + 3 < len(items) else None
        working = _working(items, k + 3)
        if after is None or isinstance(after, Word) and (after.is_mark or after.concept in (C.FILLER, C.STOP)) \
                or working:
            # "using both the person and the robot", "with both the person and the robot placing blocks"
            r.objective["balance"] = 1.0
            r.claim(items[k - 1 - len(both)], *both, a, joint, b, *working)
        return


def _working(items: list[Item], k: int) -> list[Item]:
    """'placing blocks', 'working on it', 'helping', 'building the O': a verb of the work in -ing after the agents
    named as the goal's company, with nothing more said of what each does; the words, or [] when other words follow
    (a part, a count: "with the robot placing the corners" is an assignment)."""
    verb = items[k] if k < len(items) else None
    if not (isinstance(verb, Word) and not verb.used and verb.norm.split(" ")[0].endswith("ing")
            and (verb.concept in (C.DO, C.BUILD, C.HELP, C.JOIN, C.USE) or verb.norm.split(" ")[0] in WORK_VERBS)):
        return []
    said = [verb]
    for x in items[k + 1:k + 4]:
        if isinstance(x, Word) and (x.is_mark or x.concept in (C.FILLER, C.STOP)):
            break
        if isinstance(x, Part) and x.head == "cell" and not x.named_beyond_cells or isinstance(x, GlyphRef) \
                or isinstance(x, Word) and (x.concept in (C.PRON, C.DET, C.PREP) and x.norm in ("it", "on", "the", "them")
                                            or x.used):
            said.append(x)
            continue
        return []  # "placing the corners", "placing at most 3": who does what, another rule
    return [x for x in said if not (isinstance(x, Word) and x.used)]


def _everyone_takes_part(r: Reading, items: list[Item], i: int) -> None:
    """'the robot and the person should both take part', 'everyone pitches in': a share of the work for
    each kind of agent, which the workload-balance term of the objective gives (the spec has no rule
    for a least share). A negated one ("the human shouldn't take part") is not this."""
    want = next((k for k in range(i - 1, max(-1, i - LOOK), -1) if is_(items[k], C.WANT)), None)
    if want is not None and want + 1 < i and not isinstance(items[want + 1], Agent) \
            and not (is_(items[want + 1], C.PREP) and items[want + 1].norm == "to"):
        return  # "I don't want the kitchen involved": what is wanted out is no agent ("I don't want to be": me)
    agents = [x for x in items if isinstance(x, Agent) and not x.used]
    near = items[max(0, i - LOOK):i + 3]
    neg = [x for x in near if is_(x, C.NEG)]
    if neg and len(agents) == 1 and agents[0].kind and agents[0].id is None:
        # "the human shouldn't take part": the other kind does everything
        other = "manipulator" if agents[0].kind == "human" else "human"
        r.add(AssignRule(agent_kind=other, selector=Selector(), mode="only"), agents[0], *neg, items[i],
              *[x for x in near if is_(x, C.MODAL, C.BE)])
        return
    nobody = [x for x in neg if x.norm in ("nobody", "no one", "no-one", "noone", "neither", "nor")]
    kinds = {a.kind for a in agents if a.kind and a.id is None} if agents else {"human", "manipulator"}
    if nobody and (len(kinds) > 1 or not agents):
        # "neither the robot nor the human takes part", "nobody joins in": no agent places a block
        for kind in sorted(kinds):
            r.add(MaxBlocksRule(agent_kind=kind, max_blocks=0), *agents, *neg, items[i],
                  *[x for x in near if is_(x, C.MODAL, C.BE, C.DET)])
        return
    if neg or any(is_(x, C.WITHOUT) for x in near):
        return
    everyone = [x for x in near if isinstance(x, Word) and not x.used and x.norm in ("both", "everyone", "everybody",
                                                                                     "all", "together", "each")]
    if len({a.kind for a in agents}) < 2 and not everyone:
        return
    r.objective["balance"] = 1.0
    r.claim(items[i], *agents, *everyone,
            *[x for x in near if is_(x, C.AND, C.MODAL, C.BE, C.DET) and not (isinstance(x, Word) and x.is_mark)])


def _speed_negated(items: list[Item], i: int) -> list[Item]:
    """The words of a 'not' that takes back the speed word at i ("not fast", "don't hurry", "no need to be quick",
    "speed doesn't matter", "I don't care about speed"): a 'not' within a few words before it, or after it with
    what says it does not count ('doesn't matter'), only words of lexicon INDIFFERENT between; none when the
    speed word is no aim ('no faster than 30 seconds' is a least time, amounts.py)."""
    if i + 1 < len(items) and isinstance(items[i + 1], Word) and items[i + 1].norm == "than":
        return []
    between = (C.DET, C.BE, C.MODAL, C.DO, C.PRON, C.STOP, C.FILLER)

    def quiet(x: Item) -> bool:
        return isinstance(x, Word) and not x.used and (x.concept in between or x.norm in INDIFFERENT) \
            and x.norm not in DISMISSALS

    def dismisses(x: Item) -> bool:
        return isinstance(x, Word) and not x.used and x.norm in DISMISSALS

    k = i - 1
    while k >= max(0, i - 5) and quiet(items[k]) and not is_(items[k], C.NEG):
        k -= 1
    if k >= 0 and (is_(items[k], C.NEG) and not items[k].used or dismisses(items[k])):
        return list(items[k:i + 1])
    k = i + 1
    while k < min(len(items), i + 3) and quiet(items[k]) and not is_(items[k], C.NEG):
        k += 1
    if k < len(items) and dismisses(items[k]):
        return list(items[i:k + 1])
    if k < len(items) and is_(items[k], C.NEG) and not items[k].used and k + 1 < len(items) \
            and isinstance(items[k + 1], Word) and items[k + 1].norm in INDIFFERENT:
        return list(items[i:k + 2])
    return []


def _optimise_before(items: list[Item], i: int) -> list[Item]:
    """'optimise for speed', 'prioritise speed', 'speed is the priority': the verb that says it matters."""
    out = [x for x in items[max(0, i - 3):i] if is_(x, C.OPTIMISE, C.FOR, C.DET) or (is_(x, C.PREP) and x.norm == "on")]
    if not any(is_(x, C.OPTIMISE) for x in out):
        out = []
    after = [x for x in items[i + 1:i + 4] if is_(x, C.OPTIMISE, C.BE, C.DET)]
    if any(is_(x, C.OPTIMISE) for x in after):
        out += after  # "speed is the priority"
    return out


def _kept_low(items: list[Item], i: int) -> list[Item]:
    """'keep the makespan minimal', 'the makespan should be as short as possible'."""
    before = [x for x in items[max(0, i - 2):i] if is_(x, C.KEEP, C.DET)]
    after: list[Item] = []
    for x in items[i + 1:i + 4]:
        if is_(x, C.BE, C.MODAL, C.SMALL) or (isinstance(x, Word) and x.norm in ("low", "minimal", "minimum")):
            after.append(x)
            continue
        break
    low = any(isinstance(x, Word) and (x.concept is C.SMALL or x.norm in ("low", "minimal", "minimum")) for x in after)
    return [*before, *after] if low else []


def _time_tail(items: list[Item], i: int) -> list[Item]:
    """'... the total build time it takes': the words that only say which time."""
    out: list[Item] = []
    for x in items[i:i + 4]:
        if isinstance(x, Word) and not x.used and (x.norm in TIME_NOUNS or x.norm in (
                "it", "takes", "take", "taken", "needed", "required", "spent", "of", "the")):
            out.append(x)
            continue
        break
    return out


def _effort_words(items: list[Item], i: int) -> list[Item]:
    """'spare the human', 'minimise the human's effort', 'share the work between them'."""
    out: list[Item] = []
    for x in items[max(0, i - 2):i + 5]:
        if isinstance(x, Word) and not x.used and (x.concept in (C.EFFORT, C.BALANCE, C.TIRED) or x.norm in (
                "work", "workload", "load", "blocks", "tasks", "minimise", "minimize", "reduce", "between", "among",
                "them", "everyone", "evenly", "equally", "fairly", "my", "the", "human's", "person's", "their",
                "least", "minimal", "minimum", "lowest", "less", "little", "low")):
            out.append(x)
        elif x.__class__.__name__ == "Agent" and not x.used and getattr(x, "kind", None) == "human":
            out.append(x)
        elif isinstance(x, (Count, GlyphRef)):
            continue
    return out
