"""The world: the table grid, the blocks in their stock areas, and the agents with what they can do.

Table frame: x to the right and y away from the person standing at the front, in metres, with the
grid centred on the origin. Cells are [col, row]: col 0 on the left, row 0 at the top, i.e. the
row farthest from the front, so the grid reads like a page from the front of the table.

`default_world()` builds the lab scenario (8x8 grid, 12 blocks, one person at the front and one arm
at the back) and regenerates a consistent layout for other sizes and team counts.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, model_validator

from planner_service.errors import WorldError

__all__ = [
    "Agent",
    "AgentKind",
    "ArmKinematics",
    "Block",
    "Cell",
    "EffortModel",
    "Grid",
    "HumanTiming",
    "Preferences",
    "StockArea",
    "TherbligStats",
    "World",
    "default_world",
    "load_world",
]

Cell = tuple[int, int]
Point = tuple[float, float]
AgentKind = Literal["human", "manipulator"]
PICK_AND_PLACE = "pick_place"


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Grid(_Model):
    cols: int = Field(ge=1, le=64)
    rows: int = Field(ge=1, le=64)
    cell_pitch_m: float = Field(0.08, gt=0)
    origin_m: Point = Field((0.0, 0.0), description="table position of the grid's centre")

    def contains(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.cols and 0 <= cell[1] < self.rows

    def cell_center_m(self, cell: Cell) -> Point:
        col, row = cell
        x = self.origin_m[0] + (col - (self.cols - 1) / 2) * self.cell_pitch_m
        y = self.origin_m[1] + ((self.rows - 1) / 2 - row) * self.cell_pitch_m
        return (x, y)

    def cell_at(self, point: Point, tolerance_m: float | None = None) -> Cell | None:
        """The inverse of cell_center_m: the cell whose centre is within `tolerance_m` (default a
        quarter pitch) of the point, or None."""
        col = round((point[0] - self.origin_m[0]) / self.cell_pitch_m + (self.cols - 1) / 2)
        row = round((self.rows - 1) / 2 - (point[1] - self.origin_m[1]) / self.cell_pitch_m)
        if not self.contains((col, row)):
            return None
        tolerance = self.cell_pitch_m / 4 if tolerance_m is None else tolerance_m
        return (col, row) if math.dist(point, self.cell_center_m((col, row))) <= tolerance + 1e-12 else None

    @property
    def size_m(self) -> Point:
        return (self.cols * self.cell_pitch_m, self.rows * self.cell_pitch_m)


# Ids that become chunks of Zenoh keys (agents/protocol.py's ID_PATTERN and BLOCK_ID_PATTERN; a
# test holds them equal): no '/', no wildcard; a block's has no '-', which its task ids use.
STOCK_ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
BLOCK_ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_]{0,63}$"


class StockArea(_Model):
    id: str = Field(pattern=STOCK_ID_PATTERN)
    side: AgentKind = Field(description="whose side of the table it is on")
    center_m: Point
    size_m: Point


class Block(_Model):
    id: str = Field(pattern=BLOCK_ID_PATTERN)
    color: str = "red"
    stock: str = Field(description="id of the stock area it starts in")
    position_m: Point
    size_m: float = Field(0.04, gt=0)
    mass_kg: float = Field(0.05, gt=0)


class TherbligStats(_Model):
    """A human's time for one therblig, normally distributed."""

    mean_s: float = Field(ge=0)
    sigma_s: float = Field(ge=0)


class HumanTiming(_Model):
    """Transport therbligs take `base + distance / hand speed`, with a spread proportional to the
    mean; grasp and release have their own mean and sigma. A plan books the chance-constrained
    duration mean + sigma * Phi^-1(p_min), so the person finishes in time with probability p_min."""

    hand_speed_m_s: float = Field(0.8, gt=0)
    transport_base: TherbligStats = TherbligStats(mean_s=0.35, sigma_s=0.1)
    transport_sigma_fraction: float = Field(0.15, ge=0)
    grasp: TherbligStats = TherbligStats(mean_s=0.8, sigma_s=0.25)
    release: TherbligStats = TherbligStats(mean_s=0.5, sigma_s=0.15)
    p_min: float = Field(0.9, gt=0, lt=1)


class ArmKinematics(_Model):
    """Trapezoidal moves between approach poses above the table, plus vertical approaches."""

    max_speed_m_s: float = Field(0.8, gt=0)
    accel_m_s2: float = Field(2.0, gt=0)
    loaded_speed_factor: float = Field(0.75, gt=0, le=1)
    approach_height_m: float = Field(0.08, ge=0)
    vertical_speed_m_s: float = Field(0.25, gt=0)
    grasp_s: float = Field(0.5, ge=0)
    release_s: float = Field(0.3, ge=0)


class EffortModel(_Model):
    """Ergonomic strain per task, in points: a base, plus hand travel, plus a penalty for reaching
    beyond the comfortable radius. Robots carry none."""

    per_task: float = Field(1.0, ge=0)
    per_m: float = Field(1.0, ge=0)
    comfortable_reach_m: float = Field(0.5, gt=0)
    overreach_per_m: float = Field(8.0, ge=0)


class Preferences(_Model):
    """What an agent asks for; the planner treats these as rules."""

    max_tasks: int | None = Field(None, ge=0)
    avoid_cells: list[Cell] = []


class Agent(_Model):
    id: str = Field(min_length=1, pattern=r"^[A-Za-z][A-Za-z0-9_-]*$")
    kind: AgentKind
    name: str = ""
    skills: list[str] = [PICK_AND_PLACE]
    base_m: Point = Field(description="where it stands or is mounted")
    home_m: Point = Field(description="where its hand rests between tasks")
    reach_m: float = Field(gt=0, description="radius from base_m it can work within")
    payload_kg: float = Field(gt=0)
    kinematics: ArmKinematics | None = None
    timing: HumanTiming | None = None
    effort: EffortModel | None = None
    preferences: Preferences = Preferences()
    # A person's learned duration model (domain/duration_model.py's DurationModel), set from a store
    # by World.with_duration_models: never part of the world's file, schema or wire form.
    _duration_model: Any = PrivateAttr(None)

    @property
    def duration_model(self) -> Any:
        """The learned DurationModel that books this person's tasks, or None: the world's model."""
        return self._duration_model

    @model_validator(mode="after")
    def _models_match_kind(self) -> Agent:
        if self.kind == "manipulator" and self.kinematics is None:
            self.kinematics = ArmKinematics()
        if self.kind == "human":
            self.timing = self.timing or HumanTiming()
            self.effort = self.effort or EffortModel()
        return self

    def reaches(self, point: Point) -> bool:
        return math.dist(self.base_m, point) <= self.reach_m + 1e-9


class World(_Model):
    name: str = "lab"
    grid: Grid
    stocks: list[StockArea]
    blocks: list[Block]
    agents: list[Agent]
    replan_threshold: float | None = Field(None, ge=0, description="this world's threshold for re-allocating "
                                           "while executing (see Settings.replan_threshold); None: the setting's")

    @model_validator(mode="after")
    def _consistent(self) -> World:
        problems = []
        for what, ids in (
            ("agent", [a.id for a in self.agents]),
            ("block", [b.id for b in self.blocks]),
            ("stock", [s.id for s in self.stocks]),
        ):
            dupes = sorted({i for i in ids if ids.count(i) > 1})
            if dupes:
                problems.append(f"duplicate {what} ids: {', '.join(dupes)}")
        stocks = {s.id for s in self.stocks}
        for b in self.blocks:
            if b.stock not in stocks:
                problems.append(f"block {b.id} is in unknown stock {b.stock!r}")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def agent(self, agent_id: str) -> Agent | None:
        return next((a for a in self.agents if a.id == agent_id), None)

    def with_duration_models(self, models: Mapping[str, Any]) -> World:
        """A copy whose people book their tasks with these learned models (agent id -> the
        DurationModel); people without one, and arms, keep the world's model."""
        out = self.model_copy(deep=True)
        for agent in out.agents:
            model = models.get(agent.id)
            if agent.kind == "human" and model is not None:
                agent._duration_model = model
        return out

    def duration_models(self) -> dict[str, Any]:
        """The learned models its people book with, by agent id."""
        return {a.id: a.duration_model for a in self.agents if a.duration_model is not None}

    def agents_of(self, kind: str) -> list[Agent]:
        return [a for a in self.agents if a.kind == kind]

    def cells(self) -> list[Cell]:
        return [(c, r) for r in range(self.grid.rows) for c in range(self.grid.cols)]

    def describe(self) -> str:
        humans, arms = len(self.agents_of("human")), len(self.agents_of("manipulator"))
        return (
            f"{self.grid.cols}x{self.grid.rows} grid, {len(self.blocks)} blocks, "
            f"{_count(humans, 'person', 'people')} and {_count(arms, 'arm', 'arms')}"
        )


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def load_world(path: str | Path) -> World:
    """A world from a YAML or JSON file; any problem is a WorldError naming the file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise WorldError(f"cannot read world file {path}: {exc.strerror or exc}") from None
    import yaml  # only for a world file: every plan imports this module (10 ms of its start)

    try:
        data = json.loads(text) if path.suffix.lower() == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise WorldError(f"world file {path} is not valid {path.suffix.lstrip('.').upper() or 'YAML'}: {exc}") from None
    try:
        return World.model_validate(data)
    except ValidationError as exc:
        details = "; ".join(
            f"{'.'.join(str(p) for p in e['loc']) or 'world'}: {e['msg']}" for e in exc.errors()[:5]
        )
        raise WorldError(f"world file {path} is invalid: {details}") from None


# --- the generated lab layout ---------------------------------------------------------------------

COLORS = ("red", "blue")
_SLOT_PITCH_M = 0.06
_STOCK_MARGIN_M = 0.06   # from the grid's side edge to the stock's nearest slot column
_ARM_SETBACK_M = 0.15    # arm base behind the grid's back edge
_HUMAN_SETBACK_M = 0.20  # shoulder in front of the grid's front edge


def _reach(grid: Grid, base: Point, far_row: int) -> float:
    """Most cells but not all: the row farthest from the agent stays just out of reach."""
    nearest_far = min(math.dist(base, grid.cell_center_m((c, far_row))) for c in range(grid.cols))
    return nearest_far - grid.cell_pitch_m / 4


def default_world(cols: int = 8, rows: int = 8, blocks: int = 12, humans: int = 1, robots: int = 1) -> World:
    """The lab scenario, regenerated consistently for any grid size, block count and team.

    Arms stand behind the top row and people in front of the bottom row, spread evenly; the row
    farthest from an agent is out of its reach, so the top row is the arms' and the bottom row the
    people's. Every agent has its own stock area beside the grid, arms' on the left and people's on
    the right, near the middle rows so that each can also reach the other side's stock. Blocks are
    shared out round-robin between the stocks and alternate red and blue within each.
    """
    if cols < 1 or rows < 1 or cols > 64 or rows > 64:
        raise WorldError("the grid must have between 1 and 64 columns and rows")
    if blocks < 0 or humans < 0 or robots < 0:
        raise WorldError("block and agent counts cannot be negative")
    if humans + robots == 0:
        raise WorldError("the world needs at least one person or arm")
    grid = Grid(cols=cols, rows=rows)
    width, depth = grid.size_m
    back, front, left, right = depth / 2, -depth / 2, -width / 2, width / 2

    team: list[tuple[str, AgentKind, Point]] = []
    for i in range(robots):
        team.append((f"r{i + 1}", "manipulator", (round(left + width * (i + 1) / (robots + 1), 4), back + _ARM_SETBACK_M)))
    for i in range(humans):
        team.append((f"h{i + 1}", "human", (round(left + width * (i + 1) / (humans + 1), 4), front - _HUMAN_SETBACK_M)))

    # One stock per agent, beside the grid on the agent's side, stacked around the middle rows
    # with arms' stocks above people's: each reaches its own and, mostly, the others'.
    capacity = max(1, math.ceil(blocks / len(team)))
    stock_cols = 2 if capacity <= 6 else 3 if capacity <= 12 else 4
    stock_rows = math.ceil(capacity / stock_cols)
    height = stock_rows * _SLOT_PITCH_M
    by_side: dict[str, list[tuple[str, AgentKind]]] = {"left": [], "right": []}
    for agent_id, kind, base in team:
        side = "left" if base[0] < 0 or (base[0] == 0 and kind == "manipulator") else "right"
        by_side[side].append((agent_id, kind))
    stocks: list[StockArea] = []
    slots: dict[str, list[Point]] = {}
    for side, owners in by_side.items():
        owners.sort(key=lambda o: (o[1] != "manipulator", o[0]))
        kinds = {kind for _, kind in owners}
        shift = 0.0 if len(kinds) != 1 else grid.cell_pitch_m / 2 * (1 if kinds == {"manipulator"} else -1)
        stack_top = shift + (len(owners) * height + (len(owners) - 1) * _SLOT_PITCH_M) / 2
        for k, (agent_id, kind) in enumerate(owners):
            y0 = stack_top - k * (height + _SLOT_PITCH_M) - _SLOT_PITCH_M / 2
            x_near = left - _STOCK_MARGIN_M if side == "left" else right + _STOCK_MARGIN_M
            step = -_SLOT_PITCH_M if side == "left" else _SLOT_PITCH_M
            positions = [
                (round(x_near + c * step, 4), round(y0 - r * _SLOT_PITCH_M, 4))
                for c in range(stock_cols)
                for r in range(stock_rows)
            ]
            xs, ys = [p[0] for p in positions], [p[1] for p in positions]
            stock_id = f"stock_{agent_id}"
            stocks.append(
                StockArea(
                    id=stock_id, side=kind,
                    center_m=(round((min(xs) + max(xs)) / 2, 4), round((min(ys) + max(ys)) / 2, 4)),
                    size_m=(round(max(xs) - min(xs) + _SLOT_PITCH_M, 4), round(max(ys) - min(ys) + _SLOT_PITCH_M, 4)),
                )
            )
            # Nearest to the grid first: blocks are handed out in this order.
            slots[stock_id] = positions
    stocks.sort(key=lambda st: [a for a, _, _ in team].index(st.id.removeprefix("stock_")))

    block_list = []
    filled = {s.id: 0 for s in stocks}
    for i in range(blocks):
        stock = stocks[i % len(stocks)]
        position = slots[stock.id][filled[stock.id]]
        filled[stock.id] += 1
        block_list.append(
            Block(id=f"b{i + 1:02d}", color=COLORS[(i // len(stocks)) % len(COLORS)], stock=stock.id, position_m=position)
        )

    agents = []
    for agent_id, kind, base in team:
        far_row = rows - 1 if kind == "manipulator" else 0
        own = [b.position_m for b in block_list if b.stock == f"stock_{agent_id}"]
        # An agent always reaches its own stock.
        reach = max([_reach(grid, base, far_row)] + [math.dist(base, p) + 0.005 for p in own])
        toward_table = -0.05 if kind == "manipulator" else 0.08
        arm = kind == "manipulator"
        agents.append(Agent(id=agent_id, kind=kind, name=f"{'arm' if arm else 'person'} {agent_id[1:]}",
                            payload_kg=3.0 if arm else 5.0, base_m=base,
                            home_m=(base[0], round(base[1] + toward_table, 4)), reach_m=round(reach, 4)))

    return World(name="lab", grid=grid, stocks=stocks, blocks=block_list, agents=agents)
