"""Entities: runs of words that name one thing, recognised left to right with bounded look-ahead.

  Agent     the human, the robot arm, r1, me (in "let me do the corners")
  Part      the top bar, the corner blocks, the top of the T, row 3, the O (of OK), the rest
  Count     3, three blocks, two robots (a count is never a digit to build)
  Duration  30 seconds, a minute, 2 min
  Place     in the top left corner, on the left, at cell [2, 1], centred
  Colour    red, blue
  GlyphRef  the goal itself where it is named again: "of the L", "the letter"

The goal was found before (goal.py); its words are left out here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .lexicon import (
    CENTRED_AXES,
    EDGE_ADJECTIVES,
    EDGE_VERBS,
    EVERY_ONE_WORDS,
    INTENSIFIERS,
    LENGTHS,
    OWN_POSSESSIVES,
    PLACE_LABELS,
    PLACE_PREPOSITIONS,
    PLACE_VERBS,
    QUANTIFIERS,
    SURFACES,
    UNIT_LETTERS,
    WHOSE,
    WORK_VERBS,
    C,
)
from .tokens import Word

__all__ = ["Agent", "Colour", "Count", "Duration", "GlyphRef", "Item", "Part", "Place", "chunk"]

WINDOW = 8  # how far an entity may reach ahead: no entity is longer


@dataclass(eq=False, slots=True)
class _Entity:
    words: list[Word]

    @property
    def used(self) -> bool:
        return all(w.used for w in self.words)

    def claim(self) -> None:
        for w in self.words:
            w.used = True

    @property
    def start(self) -> int:
        return self.words[0].start

    @property
    def end(self) -> int:
        return self.words[-1].end


@dataclass(eq=False, slots=True)
class Agent(_Entity):
    kind: str | None = None      # human | manipulator
    id: str | None = None
    only: bool = False           # "only the robot", "the robot alone"
    by_hand: bool = False
    me: bool = False             # "I", "me": only as the subject of a rule

    def who(self) -> dict:
        return {"agent": self.id} if self.id else {"agent_kind": self.kind}


@dataclass(eq=False, slots=True)
class Part(_Entity):
    pos: list[str] = field(default_factory=list)   # top, bottom, left, right, middle
    corner: str | None = None                      # top_left ...
    orient: str | None = None                      # vertical | horizontal
    head: str | None = None                        # bar, stem, row, corner, cell ...
    plural: bool = False
    cross: bool = False
    rest: bool = False
    all: bool = False
    index: int | None = None                       # row 3, column 2
    cells: list[tuple[int, int]] = field(default_factory=list)
    ordinal: int | None = None                     # the first letter
    letter: str | None = None                      # the O (a letter of the word)
    of_letter: bool = False                        # "the first letter"
    count: int | None = None                       # "two corners", "one blue corner": how many of them

    @property
    def named_beyond_cells(self) -> bool:
        return bool(self.pos or self.corner or self.orient or self.cross or self.rest or self.cells or self.letter
                    or self.of_letter)

    @property
    def named(self) -> bool:
        """Does the phrase name a part (not only 'the' or 'all')?"""
        return bool(self.pos or self.corner or self.orient or self.cross or self.rest or self.head or self.cells
                    or self.letter or self.of_letter)


@dataclass(eq=False, slots=True)
class Count(_Entity):
    value: float = 0
    noun: str | None = None      # blocks | human | manipulator | cells | None


@dataclass(eq=False, slots=True)
class Duration(_Entity):
    seconds: float = 0


@dataclass(eq=False, slots=True)
class Place(_Entity):
    anchor: str | None = None
    offset: tuple[int, int] | None = None
    vague: str | None = None     # "the corner", "the side": which one?
    grid: bool = False           # "of the grid", "the grid's": a place on the grid, never a side of the glyph
    axis: str | None = None      # "centred left to right": centred on that axis only


@dataclass(eq=False, slots=True)
class Colour(_Entity):
    colour: str = ""


@dataclass(eq=False, slots=True)
class GlyphRef(_Entity):
    pass


Item = Word | Agent | Part | Count | Duration | Place | Colour | GlyphRef

_PLACE_NOUNS = {"corner", "side", "part", "half"}
_GLYPH_NOUNS = (C.LETTER, C.DIGIT, C.WORD, C.SHAPE)
_COUNT_NOUNS = {"cell": "blocks", "part": "blocks"}


def _free(words: list[Word], i: int) -> bool:
    return i < len(words) and not words[i].used


def _is(words: list[Word], i: int, *concepts: C) -> bool:
    return _free(words, i) and words[i].concept in concepts


def _glyph_tail(words: list[Word], i: int, goal_text: str | None) -> int:
    """Length of "of the L" / "of the letter" / "of it" at i (0 if none)."""
    if not _is(words, i, C.OF):
        return 0
    j = i + 1
    if j < len(words) and words[j].concept is C.DET and not words[j].is_mark:
        j += 1  # free, or the goal's own article ("the top bar of the T": the goal took "the T")
    if j < len(words):
        w = words[j]
        if w.used and goal_text and w.norm.upper() in (goal_text, goal_text[:1]):
            return j - i + 1  # "of the L": the goal's own word
        if _free(words, j) and (w.concept in _GLYPH_NOUNS or w.norm in ("it", "shape", "glyph")):
            k = j + 1
            if goal_text and k < len(words) and words[k].used and words[k].norm.upper() == goal_text:
                k += 1
            return k - i
        if _free(words, j) and goal_text and w.norm.upper() == goal_text:
            return j - i + 1
    return 0


def _letter_i(words: list[Word], i: int, goal_text: str | None) -> bool:
    """'Spell HI, H in red, I in blue': the capital I is the word's letter, not the writer, when what follows is no
    verb of theirs (a colour, a preposition, a mark, the end)."""
    w = words[i]
    if w.text != "I" or not goal_text or len(goal_text) < 2 or "I" not in goal_text:
        return False
    nxt = words[i + 1] if i + 1 < len(words) else None
    before = words[i - 1] if i > 0 else None
    return nxt is None or nxt.is_mark or nxt.concept in (C.COLOUR, C.PREP, C.BY, C.FOR, C.WITH) \
        or before is not None and before.concept is C.DET


def _agent(words: list[Word], i: int) -> tuple[Agent, int] | None:
    w = words[i]
    if w.concept is C.HUMAN and w.value == "by_hand":
        return Agent([w], kind="human", by_hand=True, only=True), i + 1
    if w.concept not in (C.HUMAN, C.ROBOT, C.ME) or w.used:
        return None
    if w.norm in ("hand", "hands") and i > 0 and words[i - 1].norm in OWN_POSSESSIVES:
        w.concept = words[i - 1].concept = C.FILLER  # "the robot keeps its hands off": its own, not a person
        return None
    if w.norm in ("worker", "workers") and i > 0 and words[i - 1].norm in QUANTIFIERS:
        return None  # "no worker places more than 5", "each worker": any agent, a person or an arm
    kind = "human" if w.concept in (C.HUMAN, C.ME) else "manipulator"
    agent_id = w.value if isinstance(w.value, str) else None
    span = [w]
    j = i + 1
    # "robot r1", "the human h1"; "the robot arm"
    while _free(words, j) and words[j].concept in (C.HUMAN, C.ROBOT) and j < i + 3:
        if isinstance(words[j].value, str):
            agent_id = words[j].value
        span.append(words[j])
        j += 1
    return Agent(span, kind=kind, id=agent_id, me=w.concept is C.ME), j


def _team_arms(words: list[Word], i: int) -> bool:
    """'with the two arms and the two people', 'using the 3 arms and a person': arms counted beside people after
    'with' or 'using' are the team's robots, not the letter's arms."""
    k = i - 1
    if not (k >= 0 and words[k].concept is C.NUMBER and words[k].kind != "cell"):
        return False
    k -= 1
    if k >= 0 and words[k].concept is C.DET:
        k -= 1
    if not (k >= 0 and words[k].concept in (C.WITH, C.USE)):
        return False
    j = i + 1
    if not (j < len(words) and words[j].concept is C.AND and not words[j].is_mark):
        return False
    j += 1
    while j < len(words) and j < i + 4 and (words[j].concept in (C.DET, C.NUMBER) and words[j].kind != "cell"):
        j += 1
    return j < len(words) and words[j].concept is C.HUMAN


def _arms_do(words: list[Word], i: int) -> bool:
    """'the two arms build a U', 'the two arms should share the work': arms counted, then a verb of building or
    sharing the work (not 'the three arms should be red', the E's): the team's arms, the subject."""
    k = i + 1
    if k < len(words) and words[k].concept is C.MODAL:
        k += 1
    return i > 1 and words[i].norm == "arms" and words[i - 1].concept is C.NUMBER and words[i - 1].kind != "cell" \
        and k < len(words) and (words[k].concept in (C.BUILD, C.BALANCE, C.JOIN) or words[k].norm in ("share", "split"))


def _part_arm(words: list[Word], i: int) -> bool:
    """Is 'arm' at i a part of the letter ("the arms of the E", "the top arm"), not the robot?"""
    if _team_arms(words, i) or _arms_do(words, i):
        return False
    prev = words[i - 1] if i > 0 else None
    nxt = words[i + 1] if i + 1 < len(words) else None
    if nxt is not None and nxt.concept is C.OF:
        return True
    if prev is not None and prev.concept in (C.POS, C.ORIENT, C.NUMBER, C.ORDINAL, C.ALL, C.CROSS):
        return True
    # the object of a verb: "the human does the arms", "before the arms"
    before = words[i - 2] if i > 1 and prev is not None and prev.concept is C.DET else prev
    if before is not None and before.concept in (C.AWAY, C.FROM) and words[i].norm == "arm":
        return False  # "away from the arm": the robot
    return before is not None and before.concept in (C.DO, C.PASSIVE, C.GIVE, C.AWAY, C.FROM, C.BEFORE, C.AFTER,
                                                     C.THEN, C.FIRST, C.BEGIN)


def _part_word(part: Part, words: list[Word], j: int, n: int, goal_text: str | None) -> int:
    """Add the word at j to the part phrase being read; how many words it took (0: the part ends)."""
    w = words[j]
    c = w.concept
    nxt = words[j + 1] if j + 1 < n and not words[j + 1].used else None
    if c is C.DET and w.norm == "any" and nxt is not None and nxt.concept is C.OF and not part.named \
            and any(x.concept is C.NEG for x in words[max(0, j - 6):j]):
        return 2  # "must not place any of the top row": none of it (not negated, 'any of' is a choice, not read)
    if c is C.DET and not part.named:
        return 1
    if c is C.ALL and not part.named:
        part.all = part.all or w.norm not in ("each", "every", "both")
        part.plural = part.plural or w.norm == "both"
        return 1
    if c is C.NUMBER and w.kind != "cell" and not part.named and isinstance(w.value, int) and nxt is not None \
            and (nxt.concept in (C.POS, C.ORIENT, C.PART, C.CROSS) or nxt.norm in ("arm", "arms")):
        part.plural = True  # "the three bars": a count inside a part, never a digit
        part.count = w.value
        return 1
    if c in (C.ORDINAL, C.FIRST, C.LAST) and (c is C.ORDINAL or w.norm in ("first", "last")):
        if nxt is None or nxt.concept not in (C.LETTER, C.DIGIT, C.PART, C.POS, C.ORIENT):
            return 0
        part.ordinal = -1 if c is C.LAST else (0 if c is C.FIRST else w.value)
        return 1
    if c in (C.TALL, C.SMALL, C.BIG, C.UNKNOWN) and w.norm in LENGTHS and not part.named and nxt is not None \
            and nxt.concept is C.PART and nxt.value not in ("cell", "half"):
        # "the tall part", "the long part", "the short bar": every glyph is taller than wide, so its long strokes
        # are the upright ones, not the glyph's size
        part.orient = LENGTHS[w.norm]
        return 1
    if c is C.REST and part.head is not None:
        return 0  # "blue top bar rest in red": the rest after a part's noun is a part of its own
    if c in (C.POS, C.CORNER_POS, C.ORIENT, C.CROSS, C.REST) or (w.norm == "other" and nxt is not None
                                                               and nxt.concept is C.PART):
        if c is C.POS:
            part.pos.append(w.value)
        elif c is C.CORNER_POS:
            part.corner = w.value
        elif c is C.ORIENT:
            part.orient = w.value
        part.cross = part.cross or c is C.CROSS
        part.rest = part.rest or c is C.REST or w.norm == "other"
        return 1
    if c is C.NUMBER and w.norm in ("one", "ones") and part.named and part.head is None:
        part.head = "part"  # "the horizontal one"
        return 1
    if c in (C.PART, C.UNIT_CELL) or (c is C.ROBOT and w.norm in ("arm", "arms") and _part_arm(words, j)):
        head = "arm" if c is C.ROBOT else (w.value if c is C.PART else "cell")
        if part.head in (None, "cell", "part") or head not in ("cell", "part"):
            part.head = head  # "the corner blocks": the corner names it, the blocks do not
        part.plural = part.plural or w.norm in ("halves", "feet") or (
            w.norm.endswith("s") and w.norm not in ("cross", "base"))
        if head in ("row", "column") and nxt is not None and nxt.kind == "number" and isinstance(nxt.value, int):
            part.index = nxt.value  # "row 3"
            return 2
        return 1
    if c in (C.LETTER, C.DIGIT) and part.ordinal is not None:
        part.of_letter = True  # "the first letter"
        return 1
    if w.kind == "cell":
        part.cells.append(w.value)
        return 1
    if c is C.AND and part.cells and nxt is not None and nxt.kind == "cell":
        return 1  # "cells (1, 2) and (1, 3)"
    if w.is_letter and goal_text and w.norm.upper() in goal_text and not part.named:
        if len(goal_text) == 1:
            part.all = True  # "the robot places the L": the glyph named again
        else:
            part.letter = w.norm.upper()  # "the O" of OK
        return 1
    return 0


def _everyone(words: list[Word], i: int) -> bool:
    """'all of them work on it', 'all of you should help': the agents, each taking part, not every part of the
    glyph (a verb of doing or a modal follows; 'place all of them' has the parts after its verb)."""
    norms = [w.norm for w in words[i:i + 3]]
    before = words[i - 1].norm if i > 0 else ""
    if norms[:1] in (["all"], ["both"]) and (before in ("you", "them", "us") or before.endswith(" you")) \
            and i + 1 < len(words):
        after = words[i + 1]  # "you all help", "can you both work on it": the agents addressed, each taking part
        return after.concept in (C.MODAL, C.DO, C.BUILD, C.HELP, C.JOIN) or after.norm.split(" ")[0] in WORK_VERBS
    if norms[:1] == ["all of them"]:
        end = i + 1  # (one phrase in the lexicon)
    elif norms[:2] == ["all", "of"] and len(norms) == 3 and norms[2] in ("them", "you", "us"):
        end = i + 3
    else:
        return False
    if end >= len(words):
        return False
    after = words[end]
    return after.concept in (C.MODAL, C.DO, C.BUILD, C.HELP, C.JOIN) or after.norm.split(" ")[0] in WORK_VERBS


_LINE_NOUNS = ("bar", "row", "column", "stem", "side")  # what a place or a way said after it describes


def _said_after(words: list[Word], j: int, part: Part) -> int:
    """How many words at j say where or which way the part lies, said after its noun as some languages do: 'the
    line vertical', 'the bar horizontal' (a way), 'the line of the bottom', 'the row of the top' (a place, 'of the'
    and a side that is not the start of another part nor of the grid's place); 0: none."""
    if part.head not in _LINE_NOUNS or part.pos or part.orient or part.corner or part.cross:
        return 0
    if _is(words, j, C.ORIENT) and not _is(words, j + 1, C.PART):
        part.orient = words[j].value  # "the line vertical"
        return 1
    if not (_is(words, j, C.OF) and _is(words, j + 1, C.DET) and _is(words, j + 2, C.POS)):
        return 0
    k = j + 3
    if _is(words, k, C.PART) or _is(words, k, C.POS) or _of_surface(words, k) or _is(words, k, C.OF):
        return 0  # "the bar of the top row", "the line of the top of the grid": another part, a place on the grid
    part.pos.append(words[j + 2].value)  # "the line of the bottom": the bottom line
    return 3


def _part(words: list[Word], i: int, goal_text: str | None) -> tuple[Part, int] | None:
    """A part phrase at i: [det|all|count|ordinal]* [pos|orient|cross|rest]* [noun [index]]* [of the L]."""
    if _everyone(words, i):
        return None
    part = Part([])
    j, n = i, min(len(words), i + WINDOW)
    while j < n and not words[j].used and part.letter is None and not (part.all and part.words
                                                                       and part.words[-1].is_letter):
        took = _part_word(part, words, j, n, goal_text)
        if not took:
            break
        part.words += words[j:j + took]
        j += took
    if not (part.named or part.all):
        return None
    while part.words and part.words[-1].concept is C.DET:
        part.words.pop()
        j -= 1
    after = _said_after(words, j, part)
    if after:  # "the line vertical", "the line of the bottom": the place or the way said after the noun
        part.words += words[j:j + after]
        j += after
    if part.words and _one_of(part, part.words[0]):
        part.count = 1  # "a corner": one of them, which?
    tail = _glyph_tail(words, j, goal_text)
    part.words += words[j:j + tail]
    return part, j + tail


def _place_anchor(words: list[Word], j: int) -> tuple[str | None, str | None, int]:
    """(anchor, vague, next index) after 'in the': "top left", "bottom", "middle"; "corner" alone is vague."""
    if _is(words, j, C.CORNER_POS):
        return words[j].value, None, j + 1
    if _is(words, j, C.POS):
        first = words[j].value
        if _is(words, j + 1, C.POS) and words[j + 1].value != first:
            pair = {first, words[j + 1].value}
            vertical = next((p for p in pair if p in ("top", "bottom")), None)
            horizontal = next((p for p in pair if p in ("left", "right")), None)
            if vertical and horizontal:
                return f"{vertical}_{horizontal}", None, j + 2
            return ("center" if "middle" in pair else None), None, j + 2
        return ("center" if first == "middle" else first), None, j + 1
    if _is(words, j, C.PART) and words[j].value in ("part", "side", "half") and not words[j].norm.endswith("s") \
            and _is(words, j + 1, C.OF):
        k = j + 2 + (1 if _is(words, j + 2, C.DET) else 0)
        if _is(words, k, C.POS) and words[k].value != "middle" and not _is(words, k + 1, C.PART):
            return words[k].value, None, k + 1  # "in the part of the right", "on the side of the left"
    if _is(words, j, C.PART) and words[j].value in ("corner", "side") and not words[j].norm.endswith("s"):
        k = j + 1 + (1 if _is(words, j + 1, C.PREP, C.OF) else 0)
        k += 1 if _is(words, k, C.DET) else 0
        if words[j].value == "corner" and _is(words, k, C.CORNER_POS):
            return words[k].value, None, k + 1  # "in the corner down left", "the corner at the bottom right"
        if words[j].value == "corner" and _is(words, k, C.POS):
            m = k + 1 + (1 if _is(words, k + 1, C.PREP, C.OF, C.AND) or words[k + 1:k + 2] and words[k + 1].norm
                         == "," else 0)
            m += 1 if _is(words, m, C.DET) else 0
            pair = {words[k].value, words[m].value} if _is(words, m, C.POS) else set()
            vertical = next((p for p in pair if p in ("top", "bottom")), None)
            horizontal = next((p for p in pair if p in ("left", "right")), None)
            if vertical and horizontal:
                return f"{vertical}_{horizontal}", None, m + 1  # "in the corner at the bottom at left"
        return None, words[j].value, j  # "in the corner": which one? ("on the corners" are a part)
    if _is(words, j, C.FIRST, C.LAST, C.ORDINAL) and _is(words, j + 1, C.PART) \
            and words[j + 1].value in ("column", "row") and _of_surface(words, j + 2):
        last = words[j].concept is C.LAST or words[j].value == -1
        if words[j].concept is C.ORDINAL and words[j].value not in (0, -1):
            return None, None, j  # "the third column of the grid": a cell offset, not a side
        side = {("column", False): "left", ("column", True): "right", ("row", False): "top",
                ("row", True): "bottom"}[(words[j + 1].value, last)]
        return side, None, j + 1  # "the very first column of the grid": its left side
    return None, None, j


def _of_surface(words: list[Word], j: int) -> bool:
    """'of the grid', 'from the table', 'on the board' at j."""
    if not _is(words, j, C.OF, C.FROM, C.PREP):
        return False
    k = j + 1 + (1 if _is(words, j + 1, C.DET) else 0)
    return _free(words, k) and words[k].norm in SURFACES


_PLACE_AFTER = frozenset({",", ";", ":", "-", "(", ".", "!", "?", "\n"})  # marks a place said alone may follow


def _place(words: list[Word], i: int, goal_text: str | None, verb: bool = False) -> tuple[Place, int] | None:
    """in the top left (corner) [of the grid] | on the left | at cell [2, 1] | centred."""
    w = words[i]
    if w.concept is C.CENTRED:
        j = i + 1 + (1 if _is(words, i + 1, C.OF) else 0)
        j += 1 if _is(words, j, C.DET) else 0
        end = j + 1 if _free(words, j) and words[j].norm in SURFACES else i + 1
        for n in (3, 1) if end == i + 1 else ():
            said = " ".join(x.norm for x in words[end:end + n])
            if all(_free(words, k) for k in range(end, end + n)) and said in CENTRED_AXES:
                return Place(words[i:end + n], anchor="center", axis=CENTRED_AXES[said]), end + n
        return Place(words[i:end], anchor="center"), end
    after_glyph = i > 0 and words[i - 1].used and (words[i - 1].is_letter and words[i - 1].upper
                                                   or words[i - 1].said is not None
                                                   or words[i - 1].kind == "number")  # "H top left", "7 top edge"
    if w.concept in (C.CORNER_POS, C.POS) and (i == 0 or (words[i - 1].is_mark and words[i - 1].norm in _PLACE_AFTER)
                                               or after_glyph):
        found = _bare_place(words, i)
        if found is not None or w.concept is C.CORNER_POS:
            return found
    if _edge_verb(words, i):
        return _edge_place(words, i)
    if w.norm in PLACE_VERBS and not verb:
        found = _place(words, i, goal_text, verb=True)
        return found if found is not None and found[0].grid else None  # ("using the left bar": a part)
    if w.norm not in PLACE_PREPOSITIONS and w.norm not in ("starting", "from") and not verb:
        return None
    j = i + 1
    if _free(words, j) and words[j].kind == "word" and words[j].norm in ("cell", "position", "cells", "coordinates"):
        j += 1
    if _free(words, j) and words[j].kind == "cell":
        return Place(words[i:j + 1], offset=words[j].value), j + 1
    if w.norm in ("starting", "from"):
        return None
    j += 1 if _is(words, j, C.DET) else 0
    grid = _free(words, j) and words[j].norm.removesuffix("'s") in SURFACES and words[j].norm.endswith("'s")
    j += 1 if grid else 0  # "along the grid's bottom edge"
    k = j
    while k < j + 2 and _free(words, k) and words[k].norm in INTENSIFIERS and (
            _is(words, k + 1, C.POS, C.CORNER_POS, C.FIRST, C.LAST, C.ORDINAL)
            or _free(words, k + 1) and words[k + 1].norm in INTENSIFIERS):
        k += 1  # "at the very top", "on the far left", "in the very far top left": exactly there
    anchor, vague, j = _place_anchor(words, k)
    if anchor is None and vague is None:
        return None
    edge = _is(words, j, C.PART) and words[j].value in ("row", "column") and _of_surface(words, j + 1)
    if _is(words, j, C.PART) and words[j].value not in _PLACE_NOUNS | {"cell"} and not edge:
        return None  # "in the top row", "on the left bar": a part of the letter ("the top row of the grid" is not)
    if _is(words, j, C.PART) and words[j].value in _PLACE_NOUNS | {"cell"} | {"row", "column"}:
        if words[j].value == "corner" and anchor in ("top", "bottom", "left", "right"):
            anchor, vague = None, "corner"  # "in the top corner": left or right?
        j += 1
    if _is(words, j, C.OF, C.FROM):
        k = j + 1 + (1 if _is(words, j + 1, C.DET) else 0)
        if _free(words, k) and words[k].norm in SURFACES:
            j, grid = k + 1, True
        elif _glyph_tail(words, j, goal_text):
            return None  # "at the top of the L" is a part of the letter
    return Place(words[i:j], anchor=anchor, vague=vague, grid=grid), j


# "touching the top edge", "flush with the bottom edge", "lined up with the left side": the glyph
# against that side of the grid; said with a verb, only an edge, side or border named makes it a place
# ("don't let the robot touch the top" is about the letter's top)


def _edge_verb(words: list[Word], i: int) -> bool:
    w = words[i]
    if w.norm in EDGE_VERBS:
        return True
    return w.norm == "with" and i > 0 and words[i - 1].norm in EDGE_ADJECTIVES | {"up"}


def _edge_place(words: list[Word], i: int) -> tuple[Place, int] | None:
    j = i + 1 + (1 if _is(words, i + 1, C.DET) else 0)
    anchor, _, j = _place_anchor(words, j)
    if anchor is None or not (_is(words, j, C.PART) and words[j].value in ("side", "corner")):
        return None
    j += 1
    if _is(words, j, C.OF):
        k = j + 1 + (1 if _is(words, j + 1, C.DET) else 0)
        if _free(words, k) and words[k].norm in SURFACES:
            j = k + 1
    return Place(words[i:j], anchor=anchor, grid=True), j  # an edge is the grid's


def _bare_place(words: list[Word], i: int) -> tuple[Place, int] | None:
    """'Build an H in blue, top left', 'top half of the grid', 'where: bottom edge': a corner or a side of the grid
    said on its own, as the whole statement."""
    j = i + 1
    anchor = words[i].value
    if words[i].concept is C.POS:
        if not (_is(words, j, C.PART) and words[j].value in ("side", "half") or _listed_place(words, i)):
            return None  # "top, then bottom": parts
        anchor = "center" if anchor == "middle" else anchor
    if _is(words, j, C.PART) and words[j].value in ("corner", "side", "half"):
        j += 1
    if _is(words, j, C.OF, C.FROM) and _is(words, j + 2 if _is(words, j + 1, C.DET) else j + 1, C.FILLER):
        k = j + 2 if _is(words, j + 1, C.DET) else j + 1
        j = k + 1 if words[k].norm in SURFACES else j
    end = j
    while end < len(words) and end < j + 2 and _is(words, end, C.FILLER) and words[end].norm not in SURFACES:
        end += 1  # "top left corner pls."
    if end < len(words) and not (words[end].is_mark and words[end].norm in ".;!?,)\n-"):
        return None  # "top left corner first": a part
    return Place(words[i:j], anchor=anchor, grid=True), j


def _the_glyph_word(w: Word) -> bool:
    """The glyph said as a word of its own ('X', 'the letter el'), which the goal read."""
    return w.used and (w.is_letter and w.upper or w.said is not None)


def _listed_place(words: list[Word], i: int) -> bool:
    """'7 / centre / person: 2 max', '- centre' as a list item, 'where: bottom': a lone side or middle word that is
    a whole item of a list or the value of a place label, the glyph's place on the grid ('top, then bottom' and
    'order: top; bottom' are parts)."""
    before = words[i - 1] if i > 0 else None
    glyph = before is not None and _the_glyph_word(before)
    if before is not None and before.is_mark and before.norm == ",":
        k = i - 2
        while k >= 0 and k > i - 5 and words[k].concept is C.FILLER and not words[k].is_mark:
            k -= 1  # "X pls, bottom", "T please, left": the glyph, the politeness, then where it goes
        glyph = k >= 0 and _the_glyph_word(words[k]) and (k == 0 or words[k - 1].is_mark)
    if before is None or not glyph and (not before.is_mark or before.norm not in (".", ";", ":", "-", "\n")):
        return False  # ("a T in the middle, make that the bottom": the T, then the place that replaced the middle)
    if before.norm == ":" and not (i > 1 and (words[i - 2].norm in PLACE_LABELS or _the_glyph_word(words[i - 2]))):
        return False  # ("where: left", "Build an L: left; robot only")
    nxt = words[i + 1] if i + 1 < len(words) else None
    after = words[i + 2] if i + 2 < len(words) else None
    ends = [".", ";", "!", "?", "-", "\n", *([","] if glyph else [])]  # (a line of a form ends its item)
    return nxt is None or nxt.is_mark and nxt.norm in ends and not (
        after is not None and after.concept in (C.POS, C.CORNER_POS, C.THEN, C.FIRST, C.LAST, C.BEFORE, C.AFTER))


def _count(words: list[Word], i: int) -> tuple[Count | Duration, int] | None:
    w = words[i]
    if w.norm == "both" and _is(words, i + 1, C.HUMAN, C.ROBOT) and words[i + 1].norm.endswith(("s", "people")):
        kind = "human" if words[i + 1].concept is C.HUMAN else "manipulator"
        return Count(words[i:i + 2], value=2, noun=kind), i + 2  # "with both robots"
    if w.concept is not C.NUMBER or w.kind == "cell" or w.used:
        if w.concept is C.DET and w.norm in ("a", "an") and _is(words, i + 1, C.UNIT_TIME):
            return _duration(words, i, i + 1, 1.0)
        return None
    j = i + 1
    if _is(words, j, C.UNIT_TIME) or _fraction(words, j) and _is(words, j + 1, C.UNIT_TIME):
        return _duration(words, i, j, float(w.value))
    if _free(words, j) and words[j].norm in UNIT_LETTERS and words[j].kind == "word":
        return Duration(words[i:j + 1], seconds=float(w.value) * UNIT_LETTERS[words[j].norm]), j + 1
    if _is(words, j, C.NUMBER) and words[j].norm in ("a", "an") or (_free(words, j) and words[j].norm in ("a", "an")
                                                                   and _is(words, j + 1, C.UNIT_TIME)):
        if _is(words, j + 1, C.UNIT_TIME):
            return Duration(words[i:j + 2], seconds=float(w.value) * words[j + 1].value), j + 2
    noun = None
    k = j
    while _free(words, k) and words[k].concept in (C.FILLER,) and words[k].norm in ("more", "extra", "individual"):
        k += 1
    if _free(words, k):
        nxt = words[k]
        if nxt.concept is C.ROBOT and nxt.norm in ("arm", "arms") and i > 0 and words[i - 1].norm == "the" \
                and not (_team_arms(words, k) or _arms_do(words, k)):
            return None  # "the three arms" of an E: a part
        if nxt.concept is C.HUMAN or (nxt.concept is C.ROBOT):
            noun, k = ("human" if nxt.concept is C.HUMAN else "manipulator"), k + 1
        elif nxt.concept is C.PART and nxt.value in ("cell", "part"):
            noun, k = "blocks", k + 1
        elif nxt.concept is C.UNIT_CELL:
            noun, k = "cells", k + 1
        elif nxt.norm in ("task", "tasks", "placements", "placement", "pieces", "of"):
            noun, k = "blocks", k + (2 if nxt.norm == "of" and _free(words, k + 1) and words[k + 1].norm == "them" else 1)
            if nxt.norm == "of" and k == j + 1 + 0:
                noun, k = None, j
                if _free(words, j + 2) and words[j + 1].norm in WHOSE and words[j + 2].concept is C.PART \
                        and words[j + 2].value == "cell":
                    noun, k = "blocks", j + 3  # "four of its blocks", "two of the blocks": of the glyph's
        else:
            k = j
    return Count(words[i:k], value=w.value, noun=noun), k


def _fraction(words: list[Word], j: int) -> float:
    """'and a half', 'and a quarter', 'and three quarters' at j: the fraction it adds (0 if none)."""
    return float(words[j].value) if _is(words, j, C.NUMBER) and words[j].norm.startswith("and ") else 0.0


def _duration(words: list[Word], i: int, j: int, amount: float) -> tuple[Duration, int]:
    """A time from i whose unit is at j, or at j + 1 after a fraction: "one and a half minutes", "a
    minute and a half", "two and a quarter hours", "an hour and a quarter"."""
    extra = _fraction(words, j)
    if extra:
        j += 1
    unit = words[j].value
    end = j + 1
    if not extra and _fraction(words, end):
        extra, end = _fraction(words, end), end + 1
    return Duration(words[i:end], seconds=(amount + extra) * unit), end


def chunk(words: list[Word], goal_text: str | None) -> list[Item]:
    """The mission's free words with their entities recognised; words of the goal stay words."""
    items: list[Item] = []
    i, n = 0, len(words)
    while i < n:
        w = words[i]
        if w.used or w.is_mark:
            items.append(w)
            i += 1
            continue
        found = None
        if w.concept is C.COLOUR:
            found = Colour([w], colour=w.value), i + 1
        elif w.concept in (C.HUMAN, C.ROBOT, C.ME) and not (w.norm in ("arm", "arms") and _part_arm(words, i)) \
                and not _letter_i(words, i, goal_text):
            found = _agent(words, i)
        if found is None:
            found = _place(words, i, goal_text) or _count(words, i) or _part(words, i, goal_text)
        if found is None and w.concept is C.OF:
            tail = _glyph_tail(words, i, goal_text)
            if tail:
                found = GlyphRef(words[i:i + tail]), i + tail
        if found is None and w.is_letter and goal_text and w.norm.upper() in goal_text and _free(words, i + 1) \
                and words[i + 1].norm == "'s":
            found = GlyphRef(words[i:i + 2]), i + 2  # "the T's bar": the goal named again, as its owner
        if found is None:
            items.append(w)
            i += 1
            continue
        entity = found[0]
        if isinstance(entity, Count) and entity.noun in ("human", "manipulator") and _is(words, found[1], C.MODAL,
                                                                                          C.DO, C.BUILD, C.BE):
            entity = _every_one_of(items, entity)  # (only as the subject: "with all three robots" is a team)
        if isinstance(entity, Agent) and items and isinstance(items[-1], Word) and not items[-1].used \
                and items[-1].concept is C.DET:
            entity.words.insert(0, items.pop())  # "the robot": the article belongs to the agent
        if isinstance(entity, Place) and (entity.anchor in ("top", "bottom", "left", "right") or entity.anchor ==
                                          "center" and items and isinstance(items[-1], Part) and items[-1].head == "bar") \
                and items and isinstance(items[-1], Part) and not items[-1].all and not entity.grid:
            # "the corners at the top": a part, not a place; "the line in the middle": the middle one
            items[-1].pos.append("middle" if entity.anchor == "center" else entity.anchor)
            items[-1].words += entity.words
        elif isinstance(entity, Part) and len(items) > 1 and isinstance(items[-2], Part) and _bare(items[-2]) \
                and isinstance(items[-1], Word) and items[-1].concept in (C.PREP, C.OF):
            entity.words[:0] = [*items[-2].words, items.pop()]  # "the blocks in the top row"
            items.pop()
            items.append(entity)
        else:
            items.append(entity)
        i = max(found[1], i + 1)
    _share_heads(items)
    return _counted_parts(items)


def _every_one_of(items: list[Item], count: Count) -> Count | Agent:
    """'every one of the three robots', 'each of the two people', 'all three robots': each agent of that kind, the
    subject of what follows (the words before are popped from items and become the agent's)."""
    k = len(items)
    if k and isinstance(items[k - 1], Word) and not items[k - 1].used and items[k - 1].concept is C.DET:
        k -= 1
    if k and isinstance(items[k - 1], Word) and not items[k - 1].used and items[k - 1].concept is C.OF:
        k -= 1
        if k and isinstance(items[k - 1], Count) and not items[k - 1].used \
                and [w.norm for w in items[k - 1].words] == ["one"]:
            k -= 1  # "every one of"
    if not (k and isinstance(items[k - 1], Word) and not items[k - 1].used and items[k - 1].norm in EVERY_ONE_WORDS):
        return count
    k -= 1
    words = [w for x in items[k:] for w in ([x] if isinstance(x, Word) else x.words)]
    del items[k:]
    return Agent([*words, *count.words], kind=count.noun)


def _one_of(part: Part, article: Word) -> bool:
    """'a corner', 'an arm': the indefinite article before a part named in the singular is one of them."""
    return article.norm in ("a", "an") and not article.used and part.head not in (None, "cell", "part") \
        and not (part.plural or part.all or part.rest or part.letter or part.cells) and part.count is None


def _counted_parts(items: list[Item]) -> list[Item]:
    """'two corners', 'one blue corner', 'a blue corner': a count before a part says how many of them
    (the colour between stays the colour's)."""
    out: list[Item] = []
    for k, item in enumerate(items):
        if isinstance(item, Word) and k + 2 < len(items) and isinstance(items[k + 1], Colour) \
                and isinstance(items[k + 2], Part) and _one_of(items[k + 2], item):
            items[k + 2].count = 1
            items[k + 2].words[:0] = [item]
            continue
        if isinstance(item, Count) and item.noun is None and not item.used and isinstance(item.value, int) \
                and item.value >= 1 and len(item.words) == 1:
            nxt = items[k + 1] if k + 1 < len(items) else None
            if isinstance(nxt, Colour) and k + 2 < len(items):
                nxt = items[k + 2]
            if isinstance(nxt, Part) and nxt.head and nxt.count is None and not (nxt.all or nxt.rest or nxt.letter):
                nxt.count = int(item.value)
                nxt.words[:0] = item.words
                continue
        out.append(item)
    return out


def _share_heads(items: list[Item]) -> None:
    """'the top, middle and bottom bars': the last noun names the parts before it too."""
    run: list[Part] = []
    for item in [*items, None]:
        if isinstance(item, Part):
            run.append(item)
            continue
        if isinstance(item, Word) and item.concept in (C.AND, C.OR) and run:
            continue
        if len(run) > 1 and run[-1].head:
            for part in run[:-1]:
                if part.head is None and part.pos and not (part.corner or part.orient):
                    part.head, part.plural = run[-1].head, False
        run = []


def _bare(part: Part) -> bool:
    """'the blocks': a part phrase that names no part."""
    return part.head in ("cell", None) and not part.named_beyond_cells
