"""From a goal to target cells on the grid, and from selectors to the cells they pick.

Glyph size: unless the mission fixes it, the largest font and scale whose text fits both the grid
and the block supply. Placement: the anchor the mission names, exactly; with no anchor, centred,
or the nearest position to the centre at which every cell can be placed under the mission's rules
(the caller says which positions work).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from planner_service.errors import InvalidMission

from . import glyphs
from .spec import CellsGoal, GlyphGoal, Goal, Selector, SelectorPart
from .world import Cell, World

__all__ = ["Target", "glyph_name", "place_goal", "select_cells"]


@dataclass(frozen=True)
class Target:
    cells: tuple[Cell, ...]
    letters: tuple[frozenset[Cell], ...]
    text: str | None = None
    font: str | None = None
    scale: int | None = None
    offset: Cell = (0, 0)
    size: tuple[int, int] = (0, 0)
    placement: str = ""

    def describe(self) -> str:
        n = len(self.cells)
        if self.text is None:
            return f"{n} given cell{'s' if n != 1 else ''}"
        what = glyph_name(self.text)
        c0, r0 = self.offset
        cols, rows = self.size
        return (
            f"{what} in the {self.font} font at scale {self.scale} ({cols}x{rows} cells, {n} blocks), "
            f"cols {c0}-{c0 + cols - 1}, rows {r0}-{r0 + rows - 1}, {self.placement}"
        )


def glyph_name(text: str) -> str:
    """"the letter L", "the digit 4", "the word HI": what a message calls this text."""
    if len(text) == 1:
        return f"the {'digit' if text.isdigit() else 'letter' if text.isalpha() else 'sign'} {text}"
    return f"the word {text}" if " " not in text else f"the text '{text}'"


def _candidates(goal: GlyphGoal) -> list[tuple[str, int]]:
    fonts = ["3x5", "5x7"] if goal.font == "auto" else [goal.font]
    scales = [goal.scale] if goal.scale else list(range(1, 9))
    options = [(f, s) for f in fonts for s in scales]
    if goal.height_cells:
        options = [(f, s) for f, s in options if glyphs.FONTS[f].height * s == goal.height_cells]
    options.sort(key=lambda fs: (glyphs.FONTS[fs[0]].height * fs[1], fs[0]), reverse=goal.size == "largest")
    return options


def _anchor_offset(anchor: str, free_cols: int, free_rows: int) -> Cell:
    col = {"left": 0, "right": free_cols}.get(anchor.split("_")[-1], free_cols // 2)
    row = {"top": 0, "bottom": free_rows}.get(anchor.split("_")[0], free_rows // 2)
    return col, row


def place_goal(goal: Goal, world: World, acceptable: Callable[[Target], bool] | None = None) -> Target:
    """The target, or InvalidMission saying why it cannot be drawn on this world."""
    grid = world.grid
    if isinstance(goal, CellsGoal):
        outside = [c for c in goal.cells if not grid.contains((c[0], c[1]))]
        if outside:
            raise InvalidMission(
                f"cell {_cell(outside[0])} is outside the {grid.cols}x{grid.rows} grid "
                f"(cols 0-{grid.cols - 1}, rows 0-{grid.rows - 1})"
            )
        cells = tuple(sorted({(c[0], c[1]) for c in goal.cells}, key=lambda c: (c[1], c[0])))
        _enough_blocks(len(cells), "these cells", world)
        return Target(cells=cells, letters=(frozenset(cells),), placement="as given")

    text = goal.text.strip().upper()
    try:
        candidates = _candidates(goal)
        sizes = {fs: glyphs.text_size(text, *fs) for fs in candidates}
        counts = {fs: glyphs.block_count(text, *fs) for fs in candidates}
    except glyphs.UnknownCharacterError as exc:
        raise InvalidMission(f"I can't draw {', '.join(repr(c) for c in exc.chars)}; I can draw A-Z, 0-9 and - + ! ? .") from None
    if not candidates:
        raise InvalidMission(f"no font draws {glyph_name(text)} {goal.height_cells} cells tall; heights 5, 7, 10, 14, ... are possible")
    fitting = [fs for fs in candidates if sizes[fs][0] <= grid.cols and sizes[fs][1] <= grid.rows]
    if not fitting:
        smallest = min(candidates, key=lambda fs: sizes[fs][0] * sizes[fs][1])
        cols, rows = sizes[smallest]
        raise InvalidMission(
            f"{glyph_name(text)} is too big for the {grid.cols}x{grid.rows} grid: even the smallest "
            f"({smallest[0]} font, scale {smallest[1]}) needs {cols}x{rows} cells"
        )
    enough = [fs for fs in fitting if counts[fs] <= len(world.blocks)]
    if not enough:
        fewest = min(fitting, key=lambda fs: counts[fs])
        _enough_blocks(counts[fewest], glyph_name(text), world, smallest=True)

    chosen: Target | None = None
    for font, scale in enough:
        letters = glyphs.letter_cells(text, font, scale)
        cols, rows = sizes[font, scale]
        free_cols, free_rows = grid.cols - cols, grid.rows - rows
        if goal.offset is not None:
            offsets = [(goal.offset[0], goal.offset[1])]
            how = f"top-left at {_cell(goal.offset)}"
        elif goal.anchor is not None:
            offsets = [_anchor_offset(goal.anchor, free_cols, free_rows)]
            how = f"anchored {goal.anchor.replace('_', ' ')}"
        else:
            centre = _anchor_offset("center", free_cols, free_rows)
            offsets = sorted(
                ((c, r) for c in range(free_cols + 1) for r in range(free_rows + 1)),
                key=lambda o: (abs(o[0] - centre[0]) + abs(o[1] - centre[1]), abs(o[1] - centre[1]), o),
            )
            how = "centred"
        for offset in offsets:
            moved = tuple(frozenset((c + offset[0], r + offset[1]) for c, r in letter) for letter in letters)
            cells = tuple(sorted((cell for letter in moved for cell in letter), key=lambda c: (c[1], c[0])))
            placement = how
            if how == "centred" and offset != offsets[0]:
                placement = "moved off centre so that every cell can be reached"
            target = Target(cells, moved, text, font, scale, offset, (cols, rows), placement)
            if goal.offset is not None:
                outside = [c for c in cells if not grid.contains(c)]
                if outside:
                    raise InvalidMission(
                        f"placed at {_cell(goal.offset)}, {glyph_name(text)} runs off the "
                        f"{grid.cols}x{grid.rows} grid at cell {_cell(outside[0])}"
                    )
            chosen = chosen or target
            if acceptable is None or acceptable(target):
                return target
    # Nothing satisfies every rule: return the preferred one and let validation say why.
    assert chosen is not None
    return chosen


def _enough_blocks(needed: int, what: str, world: World, smallest: bool = False) -> None:
    have = len(world.blocks)
    if needed > have:
        qualifier = "at least " if smallest else ""
        raise InvalidMission(f"{what} needs {qualifier}{needed} blocks; the world has {have}")


def _cell(cell: Iterable[int]) -> str:
    c, r = cell
    return f"[{c}, {r}]"


# --- selectors ------------------------------------------------------------------------------------

def _runs(cells: frozenset[Cell], axis: int, min_length: int) -> set[Cell]:
    """Cells lying on a straight run of at least min_length cells along axis (0: horizontal)."""
    out: set[Cell] = set()
    step = (1, 0) if axis == 0 else (0, 1)
    for cell in cells:
        prev = (cell[0] - step[0], cell[1] - step[1])
        if prev in cells:
            continue
        run = [cell]
        while (run[-1][0] + step[0], run[-1][1] + step[1]) in cells:
            run.append((run[-1][0] + step[0], run[-1][1] + step[1]))
        if len(run) >= min_length:
            out.update(run)
    return out


def _bars(letter: frozenset[Cell]) -> list[set[Cell]]:
    """Horizontal runs of a letter, top to bottom, each at least as long as the letter is narrow."""
    width = max(c for c, _ in letter) - min(c for c, _ in letter) + 1
    runs = _runs(letter, 0, min(3, width))
    rows = sorted({r for _, r in runs})
    return [{cell for cell in runs if cell[1] == row} for row in rows]


def _letter_select(kind: str, letter: frozenset[Cell]) -> set[Cell]:
    height = max(r for _, r in letter) - min(r for _, r in letter) + 1
    if kind == "vertical_strokes":
        return _runs(letter, 1, min(3, height))
    if kind == "horizontal_strokes":
        return set().union(*_bars(letter)) if _bars(letter) else set()
    if kind == "stem":
        verticals = _runs(letter, 1, min(3, height))
        columns: dict[int, set[Cell]] = {}
        for cell in verticals:
            columns.setdefault(cell[0], set()).add(cell)
        if not columns:
            return set()
        longest = max(len(v) for v in columns.values())
        # For a symmetric letter (T) prefer the centre column, else the leftmost (L, F, P).
        cols = sorted(c for c, v in columns.items() if len(v) == longest)
        middle = (min(c for c, _ in letter) + max(c for c, _ in letter)) / 2
        col = min(cols, key=lambda c: (abs(c - middle) > 0.5, c))
        return columns[col]
    bars = _bars(letter)
    if not bars:
        return set()
    if kind == "top_bar":
        return bars[0]
    if kind == "bottom_bar":
        return bars[-1]
    # middle_bar: every bar between the top and bottom ones (E's arm, H's crossbar, A's bar)
    inner = bars[1:-1] if len(bars) > 2 else [b for b in bars if min(r for _, r in b) not in (min(r for _, r in letter), max(r for _, r in letter))]
    return set().union(*inner) if inner else set()


def select_cells(selector: Selector, target: Target) -> set[Cell]:
    chosen: set[Cell] = set()
    for part in selector.parts():
        chosen |= _select(part, target)
    return set(target.cells) - chosen if selector.negate else chosen


_CORNERS = {"top_left_corner": (0, 0), "top_right_corner": (1, 0), "bottom_left_corner": (0, 1),
            "bottom_right_corner": (1, 1)}


def _select(selector: SelectorPart, target: Target) -> set[Cell]:
    cells = set(target.cells)
    if not cells:
        return set()
    kind = selector.kind
    if kind == "all":
        return cells
    if kind == "cells":
        return {(c[0], c[1]) for c in selector.cells or []} & cells
    if kind == "row":
        return {c for c in cells if c[1] == selector.index}
    if kind == "column":
        return {c for c in cells if c[0] == selector.index}
    if kind == "letter":
        index = selector.index or 0  # a letter selector always has its index (validated)
        return set(target.letters[index]) if index < len(target.letters) else set()
    c0, c1 = min(c for c, _ in cells), max(c for c, _ in cells)
    r0, r1 = min(r for _, r in cells), max(r for _, r in cells)
    if kind == "top_row":
        return {c for c in cells if c[1] == r0}
    if kind == "bottom_row":
        return {c for c in cells if c[1] == r1}
    if kind == "left_column":
        return {c for c in cells if c[0] == c0}
    if kind == "right_column":
        return {c for c in cells if c[0] == c1}
    if kind == "center_column":
        # An even width has two middle columns; both are the centre.
        mids = {(c0 + c1) // 2, (c0 + c1 + 1) // 2}
        return {c for c in cells if c[0] in mids}
    if kind == "middle_row":
        mids = {(r0 + r1) // 2, (r0 + r1 + 1) // 2}
        return {c for c in cells if c[1] in mids}
    if kind == "corners":
        return cells & {(c0, r0), (c1, r0), (c0, r1), (c1, r1)}
    if kind in _CORNERS:
        right, bottom = _CORNERS[kind]
        return cells & {(c1 if right else c0, r1 if bottom else r0)}
    if kind in ("top_half", "bottom_half"):
        # An odd height leaves a middle row, in neither half.
        half = (r1 - r0 + 1) // 2
        return {c for c in cells if (c[1] < r0 + half if kind == "top_half" else c[1] > r1 - half)}
    if kind in ("left_half", "right_half"):
        half = (c1 - c0 + 1) // 2
        return {c for c in cells if (c[0] < c0 + half if kind == "left_half" else c[0] > c1 - half)}
    out: set[Cell] = set()
    for letter in target.letters:
        out |= _letter_select(kind, letter)
    return out
