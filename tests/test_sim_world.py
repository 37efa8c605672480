"""The sim's plain-data layout: grid geometry and validation. Also home of the two test layouts
(the default 8x8 lab table and a 12x8 table with 30 blocks), which the other test_sim_* modules
import; they are built here, not taken from the planner, so the sim tests stand alone."""

from __future__ import annotations

import subprocess
import sys

import pytest

from sim.errors import SimError, SimWorldError, UnknownObjectError
from sim.world import AgentSpec, BlockSpec, SimWorld, StockSpec

DEFAULT_BLOCKS = (
    ("b01", "red", -0.38, 0.10), ("b02", "red", 0.38, -0.10), ("b03", "blue", -0.38, 0.04),
    ("b04", "blue", 0.38, -0.04), ("b05", "red", -0.38, -0.02), ("b06", "red", 0.38, 0.02),
    ("b07", "blue", -0.44, 0.10), ("b08", "blue", 0.44, -0.10), ("b09", "red", -0.44, 0.04),
    ("b10", "red", 0.44, -0.04), ("b11", "blue", -0.44, -0.02), ("b12", "blue", 0.44, 0.02),
)


def default_layout() -> SimWorld:
    """The lab table: 8x8 at 8 cm, arm r1 behind the top row, person h1 in front of the bottom row."""
    return SimWorld(
        cols=8, rows=8, cell_pitch_m=0.08, origin_m=(0.0, 0.0),
        blocks=tuple(BlockSpec(i, c, (x, y)) for i, c, x, y in DEFAULT_BLOCKS),
        stocks=(StockSpec("stock_r1", (-0.41, 0.04), (0.12, 0.18)), StockSpec("stock_h1", (0.41, -0.04), (0.12, 0.18))),
        agents=(AgentSpec("r1", "manipulator", (0.0, 0.47), (0.0, 0.42), 0.731),
                AgentSpec("h1", "human", (0.0, -0.52), (0.0, -0.44), 0.781)),
    )


def wide_layout() -> SimWorld:
    """12x8 with 30 blocks, alternating between the arm's stock (left) and the person's (right)."""
    slots = [(x, y) for y in (0.13, 0.07, 0.01, -0.05) for x in (0.54, 0.60, 0.66, 0.72)]
    blocks = []
    for i in range(30):
        sx, sy = slots[i // 2]
        position = (-sx, sy) if i % 2 == 0 else (sx, -sy)
        blocks.append(BlockSpec(f"b{i + 1:02d}", "red" if (i // 2) % 2 == 0 else "blue", position))
    return SimWorld(
        cols=12, rows=8, cell_pitch_m=0.08, origin_m=(0.0, 0.0), blocks=tuple(blocks),
        stocks=(StockSpec("stock_r1", (-0.63, 0.04), (0.24, 0.24)), StockSpec("stock_h1", (0.63, -0.04), (0.24, 0.24))),
        agents=(AgentSpec("r1", "manipulator", (0.0, 0.47), (0.0, 0.42), 0.859),
                AgentSpec("h1", "human", (0.0, -0.52), (0.0, -0.44), 0.887)),
    )


def test_cell_centres_put_row_0_at_the_far_side_and_col_0_on_the_left():
    layout = default_layout()
    assert layout.cell_center_m((0, 0)) == pytest.approx((-0.28, 0.28))
    assert layout.cell_center_m((7, 7)) == pytest.approx((0.28, -0.28))
    assert layout.cell_center_m((1, 0)) == pytest.approx((-0.20, 0.28))
    shifted = SimWorld(3, 2, 0.1, (1.0, 2.0), (), (), ())
    assert shifted.cell_center_m((0, 0)) == pytest.approx((0.9, 2.05))
    assert shifted.cell_center_m((2, 1)) == pytest.approx((1.1, 1.95))


def test_cell_of_inverts_cell_center_within_the_tolerance():
    layout = default_layout()
    for cell in [(c, r) for c in range(8) for r in range(8)]:
        x, y = layout.cell_center_m(cell)
        assert layout.cell_of((x, y)) == cell
        assert layout.cell_of((x + 0.019, y - 0.0)) == cell       # default tolerance: pitch / 4 = 2 cm
        assert layout.cell_of((x + 0.021, y)) is None
        assert layout.cell_of((x + 0.012, y), tolerance_m=0.01) is None
    assert layout.cell_of((-0.38, 0.10)) is None                   # a stock slot is beside the grid
    assert layout.cell_of((0.36, 0.0)) is None


def test_layout_validation_raises_layout_errors():
    block = BlockSpec("b1", "red", (0.0, 0.0))
    with pytest.raises(SimWorldError, match="duplicate block ids: b1"):
        SimWorld(2, 2, 0.08, (0, 0), (block, block), (), ())
    with pytest.raises(SimWorldError, match="kind"):
        AgentSpec("x", "robot", (0, 0), (0, 0), 1.0)
    with pytest.raises(SimWorldError, match="outside"):
        default_layout().cell_center_m((8, 0))
    with pytest.raises(UnknownObjectError, match="no agent 'r9'"):
        default_layout().agent("r9")
    assert issubclass(SimWorldError, SimError) and issubclass(UnknownObjectError, SimError)
    # lists are accepted and stored as tuples (the dataclasses stay hashable)
    layout = SimWorld(2, 2, 0.08, [0, 0], [block], [], [])
    assert layout.origin_m == (0.0, 0.0) and isinstance(layout.blocks, tuple)
    hash(layout)


def test_the_sim_package_imports_no_network_planner_or_agent_code():
    code = (
        "import sys, sim, sim.arm, sim.hand, sim.scene, sim.world;"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
        "('zenoh', 'planner_service', 'agents', 'cp_models', 'httpx', 'fastapi', 'rerun', 'pydantic'));"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
    assert out.stderr.strip() == ""
