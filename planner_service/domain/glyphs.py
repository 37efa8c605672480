"""Bitmap fonts that turn a text into the grid cells that must receive a block.

A mission ("build HI on the table") needs to know, before any person or arm
moves, exactly which grid cells get a block, how big the result is and how
many blocks it costs.  This module is the single source of truth for that
mapping, so the planner, the cost model and the tests all agree on what a
letter looks like.

Coordinates are ``(col, row)`` with ``(0, 0)`` in the top-left corner, i.e.
the grid reads like a page, not like a maths plot.  Every filled pixel costs
one block, so the glyphs use classic 1-cell-thick strokes: the 5x7 font
follows the HD44780 LCD shapes, the 3x5 font is the usual tiny pixel font.

Two deliberate deviations from the LCD ROM: ``0`` is mirror-symmetric (no
slash) and is told apart from ``O`` by being narrower and rounder, because
planners and tests rely on symmetric digits/letters having an exact centre
column.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from planner_service.errors import TesseraError

__all__ = [
    "GlyphError",
    "UnknownCharacterError",
    "Font",
    "FONTS",
    "SUPPORTED_CHARACTERS",
    "glyph_bitmap",
    "text_cells",
    "letter_cells",
    "text_size",
    "block_count",
    "render",
]

FILLED = "#"
EMPTY = "."
# Width of a word space in (unscaled) columns; it scales with the glyphs so a
# scaled-up word still looks like words rather than one long run of letters.
SPACE_WIDTH = 3

# Canonical order for SUPPORTED_CHARACTERS and error messages.
_ORDER = "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-+!?."


class GlyphError(TesseraError, ValueError):
    """Base class for every error raised by this module."""


class UnknownCharacterError(GlyphError):
    """Raised when a text contains characters the chosen font cannot draw."""

    chars: tuple[str, ...]

    def __init__(self, chars: Iterable[str], font: str | None = None) -> None:
        # Deduplicate but keep first-seen order so the message mirrors the input.
        self.chars = tuple(dict.fromkeys(chars))
        self.font = font
        known = FONTS[font].glyphs if font is not None and font in FONTS else SUPPORTED_CHARACTERS
        listed = ", ".join(repr(c) for c in self.chars)
        noun = "glyph" if len(self.chars) == 1 else "glyphs"
        where = f" in font {font!r}" if font is not None else ""
        super().__init__(
            f"no {noun} for {listed}{where}; supported: {_describe(known)}"
        )

    def __reduce__(self) -> tuple[type[GlyphError], tuple[tuple[str, ...], str | None]]:  # not __init__(message)
        return (type(self), (self.chars, self.font))


def _describe(chars: Iterable[str]) -> str:
    """Human summary such as 'A–Z, 0–9, - + ! ? .' for error messages."""
    present = set(chars)
    parts: list[str] = []
    rest = [c for c in _ORDER if c in present] + sorted(present - set(_ORDER))
    for run, label in (("ABCDEFGHIJKLMNOPQRSTUVWXYZ", "A–Z"), ("0123456789", "0–9")):
        if set(run) <= present:
            parts.append(label)
            rest = [c for c in rest if c not in run]
    if rest:
        parts.append(" ".join(rest))
    return ", ".join(parts) + " (lowercase a–z is drawn as uppercase)"


@dataclass(frozen=True)
class Font:
    """A fixed-height bitmap font; glyph rows use '#' (block) and '.' (empty)."""

    name: str
    height: int
    # Excluded from the hash because mapping proxies are unhashable; equality
    # still compares glyphs, and equal fonts always have equal name/height.
    glyphs: Mapping[str, tuple[str, ...]] = field(hash=False)

    def __post_init__(self) -> None:
        # The glyph tables are typed by hand; fail at import rather than
        # letting a ragged row silently shift every later letter.
        if self.height < 1:
            raise GlyphError(f"font {self.name!r}: height must be >= 1")
        for char, rows in self.glyphs.items():
            problem = _glyph_problem(char, rows, self.height)
            if problem:
                raise GlyphError(f"font {self.name!r}, glyph {char!r}: {problem}")
        frozen = {c: tuple(rows) for c, rows in self.glyphs.items()}
        object.__setattr__(self, "glyphs", MappingProxyType(frozen))


def _glyph_problem(char: str, rows: tuple[str, ...], height: int) -> str | None:
    if len(char) != 1 or char == " " or char != char.upper():
        return "key must be one non-space, non-lowercase character"
    if len(rows) != height:
        return f"has {len(rows)} rows, expected {height}"
    widths = {len(r) for r in rows}
    if len(widths) != 1 or 0 in widths:
        return "rows must be non-empty and all the same width"
    if any(set(r) - {FILLED, EMPTY} for r in rows):
        return "rows may only contain '#' and '.'"
    if all(r[0] == EMPTY for r in rows) or all(r[-1] == EMPTY for r in rows):
        return "has an empty leading or trailing column (width must be tight)"
    return None


# fmt: off
_GLYPHS_5X7: dict[str, tuple[str, ...]] = {
    "A": (".###.", "#...#", "#...#", "#...#", "#####", "#...#", "#...#"),
    "B": ("####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."),
    "C": (".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."),
    "D": ("###..", "#..#.", "#...#", "#...#", "#...#", "#..#.", "###.."),
    "E": ("#####", "#....", "#....", "####.", "#....", "#....", "#####"),
    "F": ("#####", "#....", "#....", "####.", "#....", "#....", "#...."),
    "G": (".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"),
    "H": ("#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"),
    "I": ("###", ".#.", ".#.", ".#.", ".#.", ".#.", "###"),
    "J": ("..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."),
    "K": ("#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"),
    "L": ("#....", "#....", "#....", "#....", "#....", "#....", "#####"),
    "M": ("#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"),
    "N": ("#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"),
    "O": (".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."),
    "P": ("####.", "#...#", "#...#", "####.", "#....", "#....", "#...."),
    "Q": (".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"),
    "R": ("####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"),
    "S": (".####", "#....", "#....", ".###.", "....#", "....#", "####."),
    "T": ("#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."),
    "U": ("#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."),
    "V": ("#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."),
    "W": ("#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."),
    "X": ("#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"),
    "Y": ("#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."),
    "Z": ("#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"),
    # Narrow oval instead of the ROM's slashed zero: symmetric, yet unlike O.
    "0": (".#.", "#.#", "#.#", "#.#", "#.#", "#.#", ".#."),
    "1": (".#.", "##.", ".#.", ".#.", ".#.", ".#.", "###"),
    "2": (".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"),
    "3": ("#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."),
    "4": ("...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."),
    "5": ("#####", "#....", "####.", "....#", "....#", "#...#", ".###."),
    "6": ("..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."),
    "7": ("#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."),
    "8": (".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."),
    "9": (".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."),
    "-": (".....", ".....", ".....", "#####", ".....", ".....", "....."),
    "+": (".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."),
    "!": ("#", "#", "#", "#", "#", ".", "#"),
    "?": (".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."),
    # One block instead of the ROM's 2x2 dot: blocks cost, and strokes are 1 thick.
    ".": (".", ".", ".", ".", ".", ".", "#"),
}

# 3 columns everywhere except M, N and W, which are illegible that narrow.
_GLYPHS_3X5: dict[str, tuple[str, ...]] = {
    "A": (".#.", "#.#", "###", "#.#", "#.#"),
    "B": ("##.", "#.#", "##.", "#.#", "##."),
    "C": ("###", "#..", "#..", "#..", "###"),
    "D": ("##.", "#.#", "#.#", "#.#", "##."),
    "E": ("###", "#..", "###", "#..", "###"),
    "F": ("###", "#..", "###", "#..", "#.."),
    # Rounded so it cannot be mistaken for the boxy 6.
    "G": (".##", "#..", "#.#", "#.#", ".##"),
    "H": ("#.#", "#.#", "###", "#.#", "#.#"),
    "I": ("###", ".#.", ".#.", ".#.", "###"),
    "J": ("..#", "..#", "..#", "#.#", ".#."),
    "K": ("#.#", "#.#", "##.", "#.#", "#.#"),
    "L": ("#..", "#..", "#..", "#..", "###"),
    "M": ("#...#", "##.##", "#.#.#", "#...#", "#...#"),
    "N": ("#..#", "##.#", "#.##", "#..#", "#..#"),
    "O": ("###", "#.#", "#.#", "#.#", "###"),
    "P": ("##.", "#.#", "##.", "#..", "#.."),
    "Q": (".#.", "#.#", "#.#", "##.", ".##"),
    "R": ("##.", "#.#", "##.", "#.#", "#.#"),
    # Rounded so it cannot be mistaken for the boxy 5.
    "S": (".##", "#..", ".#.", "..#", "##."),
    "T": ("###", ".#.", ".#.", ".#.", ".#."),
    "U": ("#.#", "#.#", "#.#", "#.#", "###"),
    "V": ("#.#", "#.#", "#.#", "#.#", ".#."),
    "W": ("#...#", "#...#", "#.#.#", "#.#.#", ".#.#."),
    "X": ("#.#", "#.#", ".#.", "#.#", "#.#"),
    "Y": ("#.#", "#.#", ".#.", ".#.", ".#."),
    "Z": ("###", "..#", ".#.", "#..", "###"),
    # Rounded oval so it differs from the boxy O (same rule as in 5x7).
    "0": (".#.", "#.#", "#.#", "#.#", ".#."),
    "1": (".#.", "##.", ".#.", ".#.", "###"),
    "2": ("###", "..#", "###", "#..", "###"),
    "3": ("###", "..#", ".##", "..#", "###"),
    "4": ("#.#", "#.#", "###", "..#", "..#"),
    "5": ("###", "#..", "###", "..#", "###"),
    "6": ("###", "#..", "###", "#.#", "###"),
    "7": ("###", "..#", "..#", "..#", "..#"),
    "8": ("###", "#.#", "###", "#.#", "###"),
    "9": ("###", "#.#", "###", "..#", "###"),
    "-": ("...", "...", "###", "...", "..."),
    "+": ("...", ".#.", "###", ".#.", "..."),
    "!": ("#", "#", "#", ".", "#"),
    "?": ("##.", "..#", ".#.", "...", ".#."),
    ".": (".", ".", ".", ".", "#"),
}
# fmt: on

FONTS: Mapping[str, Font] = MappingProxyType(
    {
        "3x5": Font(name="3x5", height=5, glyphs=_GLYPHS_3X5),
        "5x7": Font(name="5x7", height=7, glyphs=_GLYPHS_5X7),
    }
)

# Only characters every font can draw, so a text valid here works in any font.
SUPPORTED_CHARACTERS: str = "".join(
    c for c in _ORDER if all(c in f.glyphs for f in FONTS.values())
)


def _font(font: str) -> Font:
    try:
        return FONTS[font]
    except (KeyError, TypeError):
        raise GlyphError(
            f"unknown font {font!r}; available: {', '.join(FONTS)}"
        ) from None


def _canonical(char: str) -> str:
    # Only ASCII is upper-cased: str.upper() would turn e.g. dotless 'ı' into
    # 'I' or 'ß' into 'SS', silently drawing something the user did not type.
    return char.upper() if char.isascii() else char


def _check_scale(scale: int) -> None:
    if isinstance(scale, bool) or not isinstance(scale, int) or scale < 1:
        raise GlyphError(f"scale must be an integer >= 1, got {scale!r}")


def _check_gap(letter_gap: int) -> None:
    if isinstance(letter_gap, bool) or not isinstance(letter_gap, int) or letter_gap < 0:
        raise GlyphError(f"letter_gap must be an integer >= 0, got {letter_gap!r}")


def _prepare(text: str, font: Font) -> str:
    """Validated, upper-cased text with leading/trailing spaces removed."""
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, got {type(text).__name__}")
    if not text.strip():
        raise GlyphError("text is empty or blank; nothing to build")
    # Outer spaces would only move the bounding box, which is normalised away.
    chars = _canonical_text(text.strip(" "))
    unknown = [c for c in chars if c != " " and c not in font.glyphs]
    if unknown:
        raise UnknownCharacterError(unknown, font.name)
    return chars


def _canonical_text(text: str) -> str:
    return "".join(_canonical(c) for c in text)


def _layout(
    text: str, font: str, scale: int, letter_gap: int
) -> tuple[list[tuple[int, tuple[str, ...]]], int]:
    """Left column of every drawn glyph (in scaled cells) and the total width."""
    f = _font(font)
    _check_scale(scale)
    _check_gap(letter_gap)
    chars = _prepare(text, f)
    placed: list[tuple[int, tuple[str, ...]]] = []
    x = 0
    for i, char in enumerate(chars):
        if i:
            # The gap is a physical one-cell separation between builds, so it
            # deliberately does not grow with scale.
            x += letter_gap
        if char == " ":
            x += SPACE_WIDTH * scale
            continue
        bitmap = f.glyphs[char]
        placed.append((x, bitmap))
        x += len(bitmap[0]) * scale
    return placed, x


def glyph_bitmap(char: str, font: str = "5x7") -> tuple[str, ...]:
    """Rows (top to bottom) of one character's glyph; lowercase a–z maps to A–Z.

    A space has no bitmap (it is only a gap inside ``text_cells``) and raises
    ``UnknownCharacterError`` like any other character the font lacks.
    """
    f = _font(font)
    if not isinstance(char, str) or len(char) != 1:
        raise GlyphError(f"expected a single character, got {char!r}")
    key = _canonical(char)
    if key not in f.glyphs:
        raise UnknownCharacterError([char], f.name)
    return f.glyphs[key]


def text_cells(
    text: str, font: str = "5x7", scale: int = 1, letter_gap: int = 1
) -> list[tuple[int, int]]:
    """Cells of `text`, relative to the top-left of its bounding box.

    For non-empty output min col == 0 and min row == 0; cells are sorted by
    (row, col) and are all distinct.  Lowercase a–z is drawn as uppercase.

    * ``scale`` k replaces every pixel by a k x k square of cells (k >= 1).
    * Consecutive characters are separated by ``letter_gap`` empty columns;
      the gap is NOT scaled.
    * A space is an empty character ``3 * scale`` columns wide and gets the
      usual ``letter_gap`` on both sides, so at scale 1 with gap 1 "A B" has
      5 empty columns between the letters.  Several spaces add up; leading and
      trailing spaces are ignored.
    * Because the output is relative to the bounding box, a text made only of
      low glyphs (e.g. "-" or ".") starts at row 0; use ``font height * scale``
      if you need the full line height.

    Raises ``UnknownCharacterError`` (listing every unknown character) for
    characters the font lacks, and ``GlyphError`` for scale < 1, a negative
    letter_gap, an unknown font name, or empty/blank text.
    """
    cells = [cell for letter in letter_cells(text, font, scale, letter_gap) for cell in letter]
    cells.sort(key=lambda cell: (cell[1], cell[0]))
    return cells


def letter_cells(
    text: str, font: str = "5x7", scale: int = 1, letter_gap: int = 1
) -> list[list[tuple[int, int]]]:
    """The cells of ``text_cells`` grouped by drawn character (spaces draw none), in text order.

    Rules such as "the first letter" or "the stem of the H" need to know which cells belong to
    which character.
    """
    placed, _ = _layout(text, font, scale, letter_gap)
    letters: list[list[tuple[int, int]]] = []
    for left, bitmap in placed:
        cells: list[tuple[int, int]] = []
        for r, row in enumerate(bitmap):
            for c, pixel in enumerate(row):
                if pixel != FILLED:
                    continue
                x0, y0 = left + c * scale, r * scale
                cells.extend(
                    (x0 + dx, y0 + dy) for dy in range(scale) for dx in range(scale)
                )
        letters.append(cells)
    top = min(row for letter in letters for _, row in letter)
    return [
        sorted(((col, row - top) for col, row in letter), key=lambda cell: (cell[1], cell[0]))
        for letter in letters
    ]


def text_size(
    text: str, font: str = "5x7", scale: int = 1, letter_gap: int = 1
) -> tuple[int, int]:
    """(cols, rows) of the bounding box of ``text_cells`` with the same arguments."""
    placed, width = _layout(text, font, scale, letter_gap)
    # Computed from the layout rather than the cells so it stays cheap for
    # big scales (and so tests can cross-check it against text_cells).
    filled_rows = [
        r for _, bitmap in placed for r, row in enumerate(bitmap) if FILLED in row
    ]
    return width, (max(filled_rows) - min(filled_rows) + 1) * scale


def block_count(text: str, font: str = "5x7", scale: int = 1) -> int:
    """Number of blocks (filled cells) needed to build ``text``."""
    placed, _ = _layout(text, font, scale, 0)
    pixels = sum(row.count(FILLED) for _, bitmap in placed for row in bitmap)
    return pixels * scale * scale


def render(
    cells: Iterable[tuple[int, int]], cols: int | None = None, rows: int | None = None
) -> str:
    """ASCII art of ``cells`` ('#' filled, '.' empty), rows top to bottom.

    ``cols``/``rows`` default to just enough to show every cell; giving them
    pads the picture, and a cell outside them raises ``GlyphError`` rather
    than being silently cropped.  Lines are joined by '\\n' without a trailing
    newline; no cells and no explicit size gives "".
    """
    points = [(int(c), int(r)) for c, r in cells]
    if any(c < 0 or r < 0 for c, r in points):
        raise GlyphError("cells must have non-negative coordinates")
    width = cols if cols is not None else max((c for c, _ in points), default=-1) + 1
    height = rows if rows is not None else max((r for _, r in points), default=-1) + 1
    if width < 0 or height < 0:
        raise GlyphError("cols and rows must be >= 0")
    outside = [(c, r) for c, r in points if c >= width or r >= height]
    if outside:
        raise GlyphError(f"cell {outside[0]} lies outside a {width}x{height} grid")
    grid = [[EMPTY] * width for _ in range(height)]
    for c, r in points:
        grid[r][c] = FILLED
    return "\n".join("".join(line) for line in grid)
