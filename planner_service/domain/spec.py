"""MissionSpec: what the interpreter produces, and the only thing an LLM is asked to write.

It stays symbolic and checkable: the goal is a text in a font or a list of cells, and rules pick
their cells with selectors ("the top row", "the corners", "the stem") that deterministic code
resolves. The JSON schema of this model is what LLM adapters are shown (prompts/).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "SPEC_VERSION",
    "Anchor",
    "AssignRule",
    "BlockRule",
    "CellsGoal",
    "DeadlineRule",
    "GlyphGoal",
    "Goal",
    "MaxBlocksRule",
    "MinBlocksRule",
    "MissionSpec",
    "MostRule",
    "ObjectiveWeights",
    "OrderRule",
    "Rule",
    "Selector",
    "SelectorKind",
    "SelectorPart",
    "SeparationRule",
    "SequenceRule",
    "SequenceStep",
    "ShareRule",
    "Sweep",
]

SPEC_VERSION: Literal["1"] = "1"

Cell = tuple[int, int]
AgentKind = Literal["human", "manipulator"]
Anchor = Literal["center", "top", "bottom", "left", "right", "top_left", "top_right", "bottom_left", "bottom_right"]
SelectorKind = Literal[
    "all",
    "top_row",
    "bottom_row",
    "middle_row",
    "left_column",
    "right_column",
    "center_column",
    "corners",
    "vertical_strokes",
    "horizontal_strokes",
    "stem",
    "top_bar",
    "middle_bar",
    "bottom_bar",
    "top_left_corner",
    "top_right_corner",
    "bottom_left_corner",
    "bottom_right_corner",
    "top_half",
    "bottom_half",
    "left_half",
    "right_half",
    "row",
    "column",
    "cells",
    "letter",
]
Sweep = Literal["top_to_bottom", "bottom_to_top", "left_to_right", "right_to_left"]
MAX_BLOCKS = 4096  # the cells of the largest grid (64 x 64)
MAX_DEADLINE_S = 86_400.0  # a day
MAX_INDEX = 63
MAX_MISSION_CHARS = 2000  # a mission is a sentence or two; a longer text is refused before it is read
MAX_WEIGHT = 100.0  # an objective weight; the grammar gives at most 3


class _Spec(BaseModel):
    # No NaN or infinity anywhere in a spec, whoever wrote it (the grammar, an LLM's JSON, which
    # json.loads reads NaN and Infinity in): "input should be a finite number", fed back to the LLM.
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


_NAMES = {
    "all": "all blocks",
    "top_row": "the top row",
    "bottom_row": "the bottom row",
    "middle_row": "the middle row",
    "left_column": "the left column",
    "right_column": "the right column",
    "center_column": "the centre column",
    "corners": "the corners",
    "vertical_strokes": "the vertical strokes",
    "horizontal_strokes": "the horizontal strokes",
    "stem": "the stem",
    "top_bar": "the top bar",
    "middle_bar": "the middle bar",
    "bottom_bar": "the bottom bar",
    "top_left_corner": "the top left corner",
    "top_right_corner": "the top right corner",
    "bottom_left_corner": "the bottom left corner",
    "bottom_right_corner": "the bottom right corner",
    "top_half": "the top half",
    "bottom_half": "the bottom half",
    "left_half": "the left half",
    "right_half": "the right half",
}


class SelectorPart(_Spec):
    """One named set of target cells. Rows, columns, corners, halves and strokes are taken relative
    to the bounding box of the target cells; `row` and `column` are absolute grid indices; `letter`
    is the n-th character (0-based) of the text."""

    kind: SelectorKind = "all"
    index: int | None = Field(None, ge=0, le=MAX_INDEX, description="for row, column and letter")
    cells: list[Cell] | None = Field(None, description="for cells: explicit [col, row] pairs")

    @model_validator(mode="after")
    def _parameters_fit(self) -> SelectorPart:
        needs_index = self.kind in ("row", "column", "letter")
        if needs_index and self.index is None:
            raise ValueError(f"selector '{self.kind}' needs an index")
        if not needs_index and self.index is not None:
            raise ValueError(f"selector '{self.kind}' takes no index")
        if (self.kind == "cells") != (self.cells is not None):
            raise ValueError("selector 'cells' needs cells, and only it takes them")
        if self.kind == "cells" and not self.cells:
            raise ValueError("selector 'cells' needs at least one cell")
        return self

    def name(self) -> str:
        if self.kind == "row":
            return f"row {self.index}"
        if self.kind == "column":
            return f"column {self.index}"
        if self.kind == "letter":
            return f"letter {(self.index or 0) + 1}"
        if self.kind == "cells":
            return "cells " + ", ".join(f"[{c}, {r}]" for c, r in self.cells or [])
        return _NAMES[self.kind]


class Selector(SelectorPart):
    """Which target cells a rule is about: one part, joined by the parts in `also`, or everything
    but those with `negate`."""

    also: list[SelectorPart] = Field([], description="more parts: the union of all of them")
    negate: bool = Field(False, description="every target cell except the selected ones")

    def parts(self) -> list[SelectorPart]:
        return [SelectorPart(kind=self.kind, index=self.index, cells=self.cells), *self.also]

    def describe(self) -> str:
        names = [p.name() for p in self.parts()]
        joined = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
        if self.negate:
            return "everything but " + joined
        return joined


ALL = Selector()


class GlyphGoal(_Spec):
    type: Literal["glyph"] = "glyph"
    text: str = Field(min_length=1, max_length=16, description="letters A-Z, digits, short words")
    font: Literal["auto", "3x5", "5x7"] = "auto"
    scale: int | None = Field(None, ge=1, le=8, description="None: the largest that fits")
    height_cells: int | None = Field(None, ge=1, le=64, description="wanted glyph height in cells")
    size: Literal["largest", "smallest"] = "largest"
    anchor: Anchor | None = Field(None, description="None: centred, shifted if reach requires")
    offset: Cell | None = Field(None, description="explicit [col, row] of the top-left corner")

    def describe(self) -> list[str]:
        text = self.text
        what = f"the {'digit' if text.isdigit() and len(text) == 1 else 'letter'} {text}" if len(text) == 1 \
            else (f"the number {text}" if text.isdigit() else f"the word {text}")
        out = [f"build {what}"]
        if self.height_cells:
            out.append(f"{self.height_cells} cells tall")
        elif self.scale:
            out.append(f"at scale {self.scale}")
        elif self.size == "smallest":
            out.append("as small as fits")
        if self.font != "auto":
            out.append(f"in the {self.font} font")
        if self.offset is not None:
            out.append(f"top-left corner at [{self.offset[0]}, {self.offset[1]}]")
        elif self.anchor is not None:
            out.append("centred" if self.anchor == "center" else f"anchored {self.anchor.replace('_', ' ')}")
        return out


class CellsGoal(_Spec):
    type: Literal["cells"] = "cells"
    cells: list[Cell] = Field(min_length=1)


Goal = Annotated[GlyphGoal | CellsGoal, Field(discriminator="type")]


class BlockRule(_Spec):
    selector: Selector = ALL
    color: str = Field(min_length=1)

    def describe(self) -> str:
        return f"{self.selector.describe()} in {self.color}"


class _Rule(_Spec):
    source: str | None = Field(None, description="the mission's own words for this rule")


class _WhoRule(_Rule):
    agent: str | None = Field(None, description="an agent id, or")
    agent_kind: AgentKind | None = Field(None, description="a kind of agent")

    @model_validator(mode="after")
    def _one_who(self) -> _WhoRule:
        if (self.agent is None) == (self.agent_kind is None):
            raise ValueError("give exactly one of agent and agent_kind")
        return self

    def who(self) -> str:
        if self.agent is not None:
            return self.agent
        return "the robot" if self.agent_kind == "manipulator" else "the human"


class AssignRule(_WhoRule):
    """mode 'only': the selected cells are placed by that agent or kind only; 'never': never by it."""

    type: Literal["assign"] = "assign"
    selector: Selector = ALL
    mode: Literal["only", "never"] = "only"

    def describe(self) -> str:
        whole = self.selector.kind == "all" and not self.selector.also and not self.selector.negate
        if self.mode == "only":
            if whole:
                return f"only {self.who()} places blocks"
            return f"{self.who()} places {self.selector.describe()}"
        if whole:
            return f"{self.who()} places no blocks"
        if self.selector.negate:
            return f"{self.who()} places nothing but {self.selector.model_copy(update={'negate': False}).describe()}"
        return f"{self.who()} never places {self.selector.describe()}"


class OrderRule(_Rule):
    """Every cell of `first` minus `then` is placed before any cell of `then` minus `first`; a cell
    both share goes with the side whose part runs through it (an H's legs, not its crossbar).
    Without `then`, everything else comes after `first`."""

    type: Literal["order"] = "order"
    first: Selector
    then: Selector | None = Field(None, description="None: every other cell")

    def then_selector(self) -> Selector:
        return self.then or self.first.model_copy(update={"negate": not self.first.negate})

    def describe(self) -> str:
        if self.then is None:
            return f"{self.first.describe()} first"
        if self.first.negate and self.then == self.first.model_copy(update={"negate": False}):
            return f"{self.then.describe()} last"
        return f"{self.first.describe()} before {self.then.describe()}"


class SequenceStep(_Spec):
    selector: Selector = ALL
    sweep: Sweep | None = Field(None, description="the step's cells row by row or column by column, in this direction")

    def describe(self) -> str:
        what = "everything" if self.selector == ALL else self.selector.describe()
        return f"{what} {self.sweep.replace('_', ' ')}" if self.sweep else what


class SequenceRule(_Rule):
    """Steps placed one after the other. A cell that belongs to several steps belongs to the first
    of them, so parts that share cells (an E's stem and its bars) make an order, not a cycle. A step
    with a sweep is itself a sequence of rows (or columns)."""

    type: Literal["sequence"] = "sequence"
    steps: list[SequenceStep] = Field(min_length=1)

    @model_validator(mode="after")
    def _is_an_order(self) -> SequenceRule:
        if len(self.steps) == 1 and self.steps[0].sweep is None:
            raise ValueError("a sequence needs two steps, or one step with a sweep")
        return self

    def describe(self) -> str:
        return "in order: " + ", then ".join(s.describe() for s in self.steps)


class MaxBlocksRule(_WhoRule):
    type: Literal["max_blocks"] = "max_blocks"
    max_blocks: int = Field(ge=0, le=MAX_BLOCKS)

    def describe(self) -> str:
        return f"{self.who()} places at most {self.max_blocks} block{'s' if self.max_blocks != 1 else ''}"


class MinBlocksRule(_WhoRule):
    """That agent or kind places at least N blocks ("the robot and the human should each place at least 3"). Every
    block is placed by someone, so grounding says it as a cap on the others: at most the glyph's blocks less N."""

    type: Literal["min_blocks"] = "min_blocks"
    min_blocks: int = Field(ge=1, le=MAX_BLOCKS)

    def describe(self) -> str:
        return f"{self.who()} places at least {self.min_blocks} block{'s' if self.min_blocks != 1 else ''}"


class MostRule(_WhoRule):
    """That agent or kind places more than half of the blocks."""

    type: Literal["most"] = "most"

    def describe(self) -> str:
        return f"{self.who()} places most of the blocks"


_SHARE_WORDS = {1 / 2: "half", 1 / 3: "a third", 2 / 3: "two thirds", 1 / 4: "a quarter", 3 / 4: "three quarters"}


class ShareRule(_WhoRule):
    """That agent or kind places at most a share of the blocks ('no more than half of the blocks').
    How many blocks that is depends on the glyph's size, which grounding picks after the
    interpreter, so the count is worked out there: at most half of a T's 11 blocks is 5. `strict`
    is 'fewer than': fewer than a third of 12 blocks is 3."""

    type: Literal["share"] = "share"
    max_share: float = Field(gt=0, lt=1, description="a fraction of the target's blocks, 0.5 for half")
    strict: bool = Field(False, description="fewer than the share, not at most it")

    def max_blocks(self, n_blocks: int) -> int:
        # The tolerance keeps a third of 12 at 4 despite 1/3 * 12 = 3.9999999999999996.
        limit = self.max_share * n_blocks
        return max(math.ceil(limit - 1e-9) - 1, 0) if self.strict else math.floor(limit + 1e-9)

    def describe(self) -> str:
        share = next((w for s, w in _SHARE_WORDS.items() if abs(s - self.max_share) < 1e-6), None)
        share = share or f"{self.max_share * 100:g}%"
        return f"{self.who()} places {'fewer than' if self.strict else 'at most'} {share} of the blocks"


class DeadlineRule(_Rule):
    type: Literal["deadline"] = "deadline"
    within_s: float = Field(gt=0, le=MAX_DEADLINE_S)
    selector: Selector = ALL

    def describe(self) -> str:
        what = "everything" if self.selector.kind == "all" else self.selector.describe()
        return f"{what} done within {self.within_s:g} s"


class SeparationRule(_Rule):
    """A person and an arm never work within `min_cells` cells of each other at the same time."""

    type: Literal["separation"] = "separation"
    min_cells: int = Field(ge=1, le=16)

    def describe(self) -> str:
        return f"a person and an arm never work within {self.min_cells} cell{'s' if self.min_cells != 1 else ''} of each other"


Rule = Annotated[
    AssignRule | OrderRule | SequenceRule | MaxBlocksRule | MinBlocksRule | ShareRule | MostRule | DeadlineRule
    | SeparationRule,
    Field(discriminator="type"),
]


class ObjectiveWeights(_Spec):
    """objective = time * makespan_s + effort * human effort points + balance * workload spread_s"""

    # Bounded: the solver's objective is integer (weight x 1000 x milliseconds), and 1e308 overflows it.
    time: float = Field(1.0, ge=0, le=MAX_WEIGHT)
    effort: float = Field(0.5, ge=0, le=MAX_WEIGHT)
    balance: float = Field(0.0, ge=0, le=MAX_WEIGHT)

    def describe(self) -> list[str]:
        out = []
        if self.effort == 0 and self.balance == 0 and self.time > 0:
            out.append("as fast as possible")
        if self.effort > 0.5:
            out.append(f"spare the human (effort weighs {self.effort:g})")
        if self.balance > 0:
            out.append("balance the work")
        return out


class MissionSpec(_Spec):
    schema_version: Literal["1"] = SPEC_VERSION
    goal: Goal | None = None
    blocks: list[BlockRule] = []
    rules: list[Rule] = []
    objective: ObjectiveWeights = ObjectiveWeights()
    team: dict[AgentKind, Annotated[int, Field(ge=0, le=64)]] | None = Field(None, description="agent counts the mission asks for")
    clarification: str | None = Field(None, description="a question back, when the mission is too vague")
    unsupported: str | None = Field(None, description="what cannot be done, in words, when the mission asks for it")
    ignored: list[str] = Field([], description="words of the mission that carry no meaning for the plan")
    read_as: dict[str, str] = Field({}, description="misspelt words and the words they were read as")

    @model_validator(mode="after")
    def _goal_or_answer(self) -> MissionSpec:
        if self.goal is None and not self.clarification and not self.unsupported:
            raise ValueError("a mission spec needs a goal, a clarification question or an unsupported message")
        return self

    def meaning(self) -> list[str]:
        """What the spec asks for, in words: the goal, its size and place, colours, rules, objective, team."""
        out: list[str] = []
        if isinstance(self.goal, GlyphGoal):
            out += self.goal.describe()
        elif self.goal is not None:
            out.append(f"place blocks at {len(self.goal.cells)} given cells")
        out += [b.describe() for b in self.blocks]
        out += [r.describe() for r in self.rules]
        out += self.objective.describe()
        if self.team:
            words = {"human": ("person", "people"), "manipulator": ("arm", "arms")}
            team = " and ".join(f"{n} {words[k][0] if n == 1 else words[k][1]}" for k, n in sorted(self.team.items()))
            out.append(f"with {team}")
        return out

    def reading_notes(self) -> list[str]:
        """How the words were read beyond their meaning: the typos and corrections read as other
        words, then the words ignored ("read 'robto' as 'robot'", "ignored 'please'")."""
        out = []
        if self.read_as:
            out.append("read " + ", ".join(f"'{typo}' as '{word}'" for typo, word in self.read_as.items()))
        if self.ignored:
            out.append("ignored " + ", ".join(f"'{w}'" for w in self.ignored))
        return out

    def understood(self) -> list[str]:
        """The meaning, then the reading notes: what `tessera plan --json`, the chat and the CLI's
        "Understood" lines all show."""
        return self.meaning() + self.reading_notes()
