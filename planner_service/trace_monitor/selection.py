"""Which target cells a selector names, read again from the spec's own definitions (spec.py and
../shared/missions/README.md: rows, columns, corners and halves relative to the target's bounding
box; `row`/`column` absolute; `letter` the n-th character).

The bounding-box selectors are re-derived here. The glyph-structure ones (strokes, stem, bars)
depend on the glyph's drawing, which only the domain's glyph code knows: for those the judge asks
domain/targets.py, the meaning of the words, not grounding's reading of rules into constraints.
"""

from __future__ import annotations

from planner_service.domain.spec import Selector, SelectorPart

__all__ = ["GLYPH_PARTS", "select"]

Cell = tuple[int, int]
GLYPH_PARTS = frozenset({"vertical_strokes", "horizontal_strokes", "stem", "top_bar", "middle_bar", "bottom_bar"})


def select(selector: Selector, cells: set[Cell], letters: list[set[Cell]]) -> set[Cell]:
    chosen: set[Cell] = set()
    for part in selector.parts():
        chosen |= _part(part, cells, letters)
    return cells - chosen if selector.negate else chosen


def _middle(lo: int, hi: int) -> set[int]:
    return {(lo + hi) // 2, (lo + hi + 1) // 2}  # an even span has two middles, both count


def _part(part: SelectorPart, cells: set[Cell], letters: list[set[Cell]]) -> set[Cell]:
    if not cells:
        return set()
    kind = part.kind
    if kind in GLYPH_PARTS:
        return _glyph_part(part, cells, letters)
    if kind == "all":
        return set(cells)
    if kind == "cells":
        return {(c, r) for c, r in part.cells or []} & cells
    if kind == "row":
        return {x for x in cells if x[1] == part.index}
    if kind == "column":
        return {x for x in cells if x[0] == part.index}
    if kind == "letter":
        i = part.index or 0
        return set(letters[i]) if i < len(letters) else set()
    c0, c1 = min(c for c, _ in cells), max(c for c, _ in cells)
    r0, r1 = min(r for _, r in cells), max(r for _, r in cells)
    corner = {"top_left_corner": (c0, r0), "top_right_corner": (c1, r0), "bottom_left_corner": (c0, r1), "bottom_right_corner": (c1, r1)}
    tests = {
        "top_row": lambda x: x[1] == r0,
        "bottom_row": lambda x: x[1] == r1,
        "left_column": lambda x: x[0] == c0,
        "right_column": lambda x: x[0] == c1,
        "center_column": lambda x: x[0] in _middle(c0, c1),
        "middle_row": lambda x: x[1] in _middle(r0, r1),
        "corners": lambda x: x in corner.values(),
        # An odd span leaves a middle line that is in neither half.
        "top_half": lambda x: x[1] < r0 + (r1 - r0 + 1) // 2,
        "bottom_half": lambda x: x[1] > r1 - (r1 - r0 + 1) // 2,
        "left_half": lambda x: x[0] < c0 + (c1 - c0 + 1) // 2,
        "right_half": lambda x: x[0] > c1 - (c1 - c0 + 1) // 2,
    }
    if kind in corner:
        return cells & {corner[kind]}
    return {x for x in cells if tests[kind](x)}


def _glyph_part(part: SelectorPart, cells: set[Cell], letters: list[set[Cell]]) -> set[Cell]:
    from planner_service.domain.targets import Target, select_cells

    if not letters:
        return set()  # how the text splits into letters is unknown: nothing is claimed
    target = Target(cells=tuple(sorted(cells)), letters=tuple(frozenset(x) for x in letters))
    return select_cells(Selector(kind=part.kind), target)
