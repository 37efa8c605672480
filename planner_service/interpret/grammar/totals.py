"""How many blocks the whole glyph takes ("an E with 11 blocks", "fifty blocks", "using 18 blocks in total").

The font draws each glyph with a fixed number of blocks at each size, so a count said of the whole build either
names a size (the count the glyph takes in one font and scale: read as that size, and said so) or cannot be
built: then it is asked back, quoting the count and saying how many blocks the glyph takes, never planned past.
A count beside an agent is that agent's (who.py), and is no total.
"""

from __future__ import annotations

from planner_service.domain.glyphs import block_count

from .clauses import Clause, is_, words_of
from .entities import Agent, Colour, Count, Item, Part
from .lexicon import BLOCK_NOUNS, TOTAL_WORDS, C
from .reading import Reading
from .table import Example, rule
from .tokens import Word

__all__ = ["total"]

_FONTS = ("3x5", "5x7")
_SCALES = range(1, 9)
_LEAD = (C.WITH, C.USE, C.FROM, C.OF, C.PREP, C.DET, C.BUILD, C.BY)  # "with", "using", "out of", "made from"


@rule(
    "total",
    "size",
    "an E with 11 blocks, fifty blocks, using 18 blocks in total, out of 7 blocks",
    "a count of blocks for the whole glyph, no agent named: the size whose block count it is (font and scale), said "
    "so; a count the glyph takes at no size is asked back with the counts it does take",
    Example("Build an E with 11 blocks", ("build the letter E", "in the 3x5 font"), read_as={"with 11 blocks": "the E in the 3x5 font (11 blocks)"}),
    Example("Build an E, fifty blocks", asks="The E takes 11 blocks in the 3x5 font or 18 in the 5x7 font"),
    Example("Build an L using 3 blocks", asks="The L takes 7 blocks in the 3x5 font or 11 in the 5x7 font"),
    priority=135,
    needs=(Count, Part),
)
def total(clause: Clause, r: Reading) -> None:
    items = clause.items
    if r.goal_text is None or any(isinstance(x, Agent) or is_(x, C.LIMIT, C.FEWER, C.ATLEAST, C.MOST) for x in items):
        return  # ("maximum two blocks", "no more than 3 blocks": a limit, whose agent the meaning gate asks for)
    for i, item in enumerate(items):
        value = _blocks_counted(item)
        if value is None:
            continue
        span = [*_lead(items, i), item, *_tail(items, i + 1)]
        said = r.source(*span)
        n = int(value)
        painted = _colour_inside(items, item)
        if painted is not None and value < block_count(r.goal_text, _FONTS[0], 1):  # (fewer than any size takes)
            # "use 3 blue blocks": a count of one colour, not the glyph's size; which blocks is the writer's to say
            r.claim(*span, painted)
            r.ask(f"Which {value:g} blocks should be {painted.colour} ('{r.source(*span, painted)}')? I colour parts of "
                  f"the {r.goal_text}: for example 'the corners in {painted.colour}' or 'the top row in "
                  f"{painted.colour}', or all of it ('in {painted.colour}').")
            continue
        goal = r.goal_text
        sizes = [(font, scale) for scale in _SCALES for font in _FONTS if block_count(goal, font, scale) == n]
        r.claim(*span)
        sized = {"font", "scale", "height_cells"} & set(r.size)
        if value == n and sizes and not sized:
            font, scale = sizes[0]
            r.size["font"] = font
            if scale > 1:
                r.size["scale"] = scale
            at = f" at scale {scale}" if scale > 1 else ""
            r.said_as[said] = f"the {goal} in the {font} font{at} ({n} blocks)"
            continue
        small, large = (block_count(goal, font, 1) for font in _FONTS)
        if value == n and sizes:
            r.ask(
                f"'{said}' is the size of the {goal} in the {sizes[0][0]} font, and the mission says another size: "
                f"which do you mean? The {goal} takes {small} blocks in the 3x5 font or {large} in the 5x7 font."
            )
            continue
        r.ask(
            f"The {goal} takes {small} blocks in the 3x5 font or {large} in the 5x7 font (more when scaled up), "
            f"not {value:g} ('{said}'). Did you mean a size ('small', 'in the 5x7 font'), or a limit for one "
            f"agent ('the robot places at most {value:g} blocks')? Say it in other words, or leave it out."
        )


def _colour_inside(items: list[Item], counted: Item) -> Colour | None:
    """The colour said between a count and its blocks ('3 blue blocks'), or None."""
    words = words_of(counted)
    first, last = words[0].pos, words[-1].pos
    return next((x for x in items if isinstance(x, Colour) and first < words_of(x)[0].pos < last), None)


def _blocks_counted(item: Item) -> float | None:
    """The number of a count of blocks ('11 blocks', 'fifty bricks', 'the 12 blocks'), or None."""
    if isinstance(item, Count) and not item.used and item.noun == "blocks" and any(w.norm in BLOCK_NOUNS for w in item.words):
        return item.value
    if isinstance(item, Part) and not item.used and item.head == "cell" and item.words and item.words[-1].norm in BLOCK_NOUNS:
        numbers = [w for w in item.words[:-1] if w.concept is C.NUMBER]
        if len(numbers) == 1 and all(w.concept in (C.DET, C.NUMBER, C.ALL) for w in item.words[:-1]):
            return float(numbers[0].value)
    return None


def _lead(items: list[Item], i: int) -> list[Item]:
    """'with', 'using exactly', 'out of', 'made from' before the count."""
    out: list[Item] = []
    j = i - 1
    while j >= 0 and i - j <= 3 and (is_(items[j], *_LEAD) or isinstance(items[j], Word) and not items[j].used and items[j].norm in TOTAL_WORDS):
        out.insert(0, items[j])
        j -= 1
    return out


def _tail(items: list[Item], i: int) -> list[Item]:
    """'in total', 'altogether', 'exactly' after the count."""
    out: list[Item] = []
    j = i
    while (
        j < len(items)
        and j < i + 2
        and isinstance(items[j], Word)
        and not items[j].used
        and (
            items[j].norm in TOTAL_WORDS
            or items[j].norm == "in"
            and j + 1 < len(items)
            and isinstance(items[j + 1], Word)
            and items[j + 1].norm in TOTAL_WORDS
        )
    ):
        out.append(items[j])
        j += 1
    return out
