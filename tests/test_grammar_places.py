"""Where the glyph goes on the grid, in every form people write it: an edge, a side, a half, a corner, the
first or last column or row of the grid, with or without 'please' or a comma, before or after the glyph, a
part of the glyph said to lie there, and a place said not to be the glyph's."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from readings import meaning, question

SIDES = {"top": "anchored top", "bottom": "anchored bottom", "left": "anchored left", "right": "anchored right"}
CORNERS = {"top left": "anchored top left", "top right": "anchored top right", "bottom left": "anchored bottom left",
           "bottom right": "anchored bottom right", "lower right": "anchored bottom right",
           "upper left": "anchored top left", "down left": "anchored bottom left"}


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(sorted(SIDES)), st.sampled_from(["edge", "side", "half"]),
       st.sampled_from(["", " of the grid", " of the table"]), st.sampled_from(["", " pls", " please"]),
       st.sampled_from(["{p}. letter L", "{p}, an L", "{p} - L", "Build an L, {p}"]))
def test_a_side_of_the_grid_on_its_own(side, noun, of, filler, phrasing):
    place = f"{side} {noun}{of}{filler}"
    assert meaning(phrasing.format(p=place)) == ["build the letter L", SIDES[side]], phrasing.format(p=place)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(sorted(SIDES)), st.sampled_from(["on the {s} edge", "along the {s} edge", "on the {s} side",
                                                        "along the grid's {s} edge", "in the {s} half of the grid",
                                                        "on {s} side of grid", "on the very {s}"]),
       st.booleans())
def test_a_side_with_a_preposition_before_or_after_the_glyph(side, place, before):
    where = place.format(s=side)
    mission = f"{where}, build a T" if before else f"Build a T {where}"
    assert meaning(mission) == ["build the letter T", SIDES[side]], mission


@pytest.mark.parametrize("corner", sorted(CORNERS))
@pytest.mark.parametrize("phrasing", ["{c} corner pls. letter L", "L in the {c} corner", "In the corner {c} I want a L."])
def test_corners(corner, phrasing):
    assert meaning(phrasing.format(c=corner)) == ["build the letter L", CORNERS[corner]]


@pytest.mark.parametrize("ordinal, line, means", [("first", "column", "anchored left"), ("last", "column", "anchored right"),
                                                  ("first", "row", "anchored top"), ("last", "row", "anchored bottom")])
def test_the_first_or_last_column_or_row_of_the_grid_is_its_side(ordinal, line, means):
    assert meaning(f"Build an H in the very {ordinal} {line} of the grid") == ["build the letter H", means]


@pytest.mark.parametrize("mission, means", [
    ("E please, with its stem in the very first column of the grid", ["build the letter E", "anchored left"]),
    ("the T's bar should lie on the top row of the grid", ["build the letter T", "anchored top"]),
    ("build an L with its foot along the grid's bottom edge", ["build the letter L", "anchored bottom"]),
])
def test_a_part_of_the_glyph_said_to_lie_at_a_place_of_the_grid(mission, means):
    assert meaning(mission) == means


def test_the_top_row_of_the_letter_is_still_a_part():
    assert meaning("Build a T, the robot places the top row") == ["build the letter T", "the robot places the top row"]


def test_a_place_said_not_to_be_the_glyphs():
    assert meaning("Please make the letter E on left side from the grid, not in middle.") == [
        "build the letter E", "anchored left"]
    assert question("Build an L, not in the middle").startswith("Where should the L go? 'not in the middle'")
