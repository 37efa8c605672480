"""Parts of letters as people name them, resolved to selectors for the letter being built.

Some names depend on the letter: the crossbar is the top bar of a T but the middle bar of an H or
an A; "the bar" of a T is its top bar, of an L its foot, and of an E it is a question back (which
of the three?). The letter's strokes are looked up on its 5x7 drawing.
"""

from __future__ import annotations

from functools import lru_cache

from planner_service.domain import glyphs
from planner_service.domain.spec import Selector, SelectorPart
from planner_service.domain.targets import Target, select_cells

from .entities import Part

__all__ = ["Ambiguous", "check_count", "resolve"]

_ROW = {"top": "top_row", "bottom": "bottom_row", "middle": "middle_row"}
_COLUMN = {"left": "left_column", "right": "right_column", "middle": "center_column"}
_SIDE = {"left": "left_column", "right": "right_column", "top": "top_row", "bottom": "bottom_row",
         "middle": "center_column"}
_HALF = {"top": "top_half", "bottom": "bottom_half", "left": "left_half", "right": "right_half"}
_BAR = {"top": "top_bar", "bottom": "bottom_bar", "middle": "middle_bar"}
_CORNER = {"top_left": "top_left_corner", "top_right": "top_right_corner", "bottom_left": "bottom_left_corner",
           "bottom_right": "bottom_right_corner"}


class Ambiguous(Exception):
    """A part name that means two things here; the message is the question back."""


@lru_cache(maxsize=256)
def _has(text: str, kind: str) -> bool:
    """Does the letter (or word) have that part, drawn in the 5x7 font?"""
    try:
        letters = glyphs.letter_cells(text, "5x7", 1)
    except glyphs.GlyphError:
        return True
    cells = tuple(c for letter in letters for c in letter)
    target = Target(cells, tuple(frozenset(x) for x in letters), text)
    return bool(select_cells(Selector(kind=kind), target))


@lru_cache(maxsize=256)
def _pieces_of(text: str, selector_json: str, font: str = "5x7") -> int:
    letters = glyphs.letter_cells(text, font, 1)
    cells = tuple(c for letter in letters for c in letter)
    target = Target(cells, tuple(frozenset(x) for x in letters), text)
    left = set(select_cells(Selector.model_validate_json(selector_json), target))
    pieces = 0
    while left:  # connected runs of cells, side by side
        pieces += 1
        todo = [left.pop()]
        while todo:
            c, r = todo.pop()
            for n in ((c + 1, r), (c - 1, r), (c, r + 1), (c, r - 1)):
                if n in left:
                    left.remove(n)
                    todo.append(n)
    return pieces


_FONTS = ("3x5", "5x7")  # the 5x7 last: its count is the one a question names


def check_count(part: Part, selector: Selector, text: str | None) -> None:
    """'two corners' of an L (which has three), 'one blue corner': a count that picks some of the
    pieces a part names is asked back (which ones?), never read as all of them."""
    if part.count is None or text is None or selector.negate or selector.also:
        return  # "the two corners at the top": the words say which ones
    try:
        drawn = [_pieces_of(text, selector.model_dump_json(), font) for font in _FONTS]
    except glyphs.GlyphError:
        return
    # "the four corners" of an O: square in the 3x5 font, round (none) in the 5x7. A count that is all the
    # pieces in every font that has some is all of them; grounding then picks a font where the part exists.
    some = {n for n in drawn if n}
    if some == {part.count}:
        return
    pieces = drawn[-1] or max(drawn)
    noun = (part.head or "part").replace("_", " ")
    example = f", for example 'the top left {noun}'" if noun == "corner" else ""
    if not pieces:  # none in any drawing; the size picked later may have some
        raise Ambiguous(f"Which {noun}{'s' if part.count != 1 else ''} do you mean? Say which "
                        f"{'one' if part.count == 1 else part.count}{example}.")
    if pieces != part.count:
        raise Ambiguous(f"Which {noun}{'s' if part.count != 1 else ''} do you mean? The {text} has {pieces} "
                        f"{noun if pieces == 1 else noun + 's'}; say which {'one' if part.count == 1 else part.count}"
                        f"{example}.")


def _one_leg(text: str | None) -> str:
    """'a leg', 'the leg': the stem of a letter that stands on one; an H or an A stands on two, so which?"""
    if text is None or len(text) != 1:
        return "stem"
    try:
        legs = _pieces_of(text, _one("vertical_strokes").model_dump_json())
    except glyphs.GlyphError:
        return "stem"
    if legs > 1:
        raise Ambiguous(f"Which leg do you mean? The {text} has {legs} legs; say which one, for example "
                        f"'the left leg'.")
    return "stem"


def _one(kind: str) -> Selector:
    return Selector(kind=kind)


def _union(kinds: list[str]) -> Selector:
    return Selector(kind=kinds[0], also=[SelectorPart(kind=k) for k in kinds[1:]])


def _bar(part: Part, text: str | None) -> Selector:
    if part.pos and part.pos[0] == "middle" and text is not None and len(text) == 1 and not _has(text, "middle_bar") \
            and _same(text, "stem", "center_column"):
        return _one("center_column")  # "the line in the middle" of a T: no bar lies there, its stem does
    if part.pos and part.pos[0] in _BAR:
        return _one(_BAR[part.pos[0]])
    if part.plural:
        return _one("horizontal_strokes")
    if text is None or len(text) != 1:
        return _one("middle_bar")
    bars = [k for k in ("top_bar", "middle_bar", "bottom_bar") if _has(text, k)]
    # a letter's bars: the same run can be its top and its bottom (a T has one bar)
    distinct = []
    for k in bars:
        if not any(_same(text, k, d) for d in distinct):
            distinct.append(k)
    if len(distinct) == 1:
        # a letter's one bar is named where it lies: an H's is its middle bar, an L's its bottom bar
        return _one(_where(text, distinct[0]))
    if not distinct:
        raise Ambiguous(f"The {text} has no bar; which part do you mean?")
    names = ", ".join(k.replace("_", " ") for k in distinct[:-1]) + f" or {distinct[-1].replace('_', ' ')}"
    raise Ambiguous(f"The {text} has {len(distinct)} bars: which one do you mean, the {names}?")


@lru_cache(maxsize=256)
def _where(text: str, kind: str) -> str:
    """The name of a letter's only bar by the row it lies on: top, bottom or middle bar."""
    letters = glyphs.letter_cells(text, "5x7", 1)
    cells = tuple(c for letter in letters for c in letter)
    target = Target(cells, tuple(frozenset(x) for x in letters), text)
    bar = select_cells(Selector(kind=kind), target)
    for row, name in (("top_row", "top_bar"), ("bottom_row", "bottom_bar")):
        if bar and bar <= select_cells(Selector(kind=row), target):
            return name
    return "middle_bar"


@lru_cache(maxsize=256)
def _same(text: str, a: str, b: str) -> bool:
    letters = glyphs.letter_cells(text, "5x7", 1)
    cells = tuple(c for letter in letters for c in letter)
    target = Target(cells, tuple(frozenset(x) for x in letters), text)
    return select_cells(Selector(kind=a), target) == select_cells(Selector(kind=b), target)


def _letter(part: Part, text: str | None) -> Selector:
    if text is None or len(text) == 1:
        return Selector()
    if part.letter is not None:
        where = [i for i, ch in enumerate(text) if ch == part.letter]
        if len(where) > 1:
            raise Ambiguous(f"{text} has {len(where)} {part.letter}s: which one do you mean, the first or the "
                            f"{'second' if len(where) == 2 else 'last'}?")
        return Selector(kind="letter", index=where[0])
    index = len(text) - 1 if part.ordinal == -1 else part.ordinal
    if index is None or not 0 <= index < len(text):
        raise Ambiguous(f"{text} has {len(text)} letters; which one do you mean?")
    return Selector(kind="letter", index=index)


def resolve(part: Part, text: str | None) -> Selector | None:
    """The selector a part names in the letter (or word) `text`; None if it names none."""
    if part.all and not (part.head or part.pos or part.orient or part.corner):
        return Selector()
    if part.cells:
        return Selector(kind="cells", cells=list(part.cells))
    if part.letter is not None or part.of_letter:
        return _letter(part, text)
    head, pos = part.head, part.pos
    if head in ("row", "column") and part.index is not None:
        return Selector(kind=head, index=part.index)
    if part.corner:
        return _one(_CORNER[part.corner])
    if head == "corner":
        if pos and pos[0] in ("top", "bottom") and part.plural:
            return _union([f"{pos[0]}_left_corner", f"{pos[0]}_right_corner"])
        if pos and pos[0] in ("left", "right") and part.plural:
            return _union([f"top_{pos[0]}_corner", f"bottom_{pos[0]}_corner"])
        return _one("corners")
    if head in ("stem", "leg") and pos and pos[0] in ("left", "right"):
        return _one(_COLUMN[pos[0]])  # the left leg of an H
    if head == "stem":
        return _one("stem")
    if head == "leg":
        return _one("vertical_strokes" if part.plural else _one_leg(text))
    if head == "foot":
        return _one("bottom_bar" if text is None or _has(text, "bottom_bar") else "bottom_row")
    if head == "crossbar" and pos and pos[0] in _BAR:
        return _bar(part, text)  # "the top crossbar" of an F: the bar its place names
    if head == "crossbar" or part.cross:
        if text is not None and len(text) == 1 and not _has(text, "middle_bar"):
            return _one("top_bar")
        return _one("middle_bar")
    if head == "arm":
        if pos and pos[0] in _BAR:
            return _one(_BAR[pos[0]])
        return _one("horizontal_strokes")
    if head == "vertical_bar" or part.orient == "vertical":
        return _one("vertical_strokes")
    if head == "horizontal_bar" or part.orient == "horizontal":
        return _one("horizontal_strokes")
    if head == "bar":
        return _bar(part, text)
    if head == "row":
        if pos and pos[0] in _ROW:
            return _one(_ROW[pos[0]])
        return None
    if head == "column":
        if pos and pos[0] in _COLUMN:
            return _one(_COLUMN[pos[0]])
        return None
    if head == "half" and pos and pos[0] in _HALF:
        return _one(_HALF[pos[0]])
    if head == "side":
        if pos and pos[0] in _SIDE:
            return _one(_SIDE[pos[0]])
        if part.plural:
            return _union(["left_column", "right_column"])
        return None
    if pos:
        if len(pos) > 1 and {pos[0], pos[1]} <= {"top", "bottom", "left", "right"} and pos[0] != pos[1]:
            vertical = pos[0] if pos[0] in ("top", "bottom") else pos[1]
            horizontal = pos[1] if vertical == pos[0] else pos[0]
            if vertical in ("top", "bottom") and horizontal in ("left", "right"):
                return _one(f"{vertical}_{horizontal}_corner")
        if len(pos) > 1 and pos[1] != pos[0]:
            # "the top middle cell": a cell between two parts, which no selector names ('middle' was dropped)
            raise Ambiguous(f"Which cells do you mean by '{' '.join(pos)}'? I name the parts of a glyph one way at a "
                            f"time: for example 'the {pos[0]} row' or 'the {pos[1]} column'.")
        return _one(_SIDE[pos[0]])
    if head in ("cell", "part", None) and (part.all or head is not None):
        return Selector()
    return None
