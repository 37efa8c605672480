"""Clauses: the mission's items cut where one statement ends and the next begins, and the small
scanning helpers the rules are written with. Every helper looks at most a bounded number of
items ahead or behind, so each rule is one linear pass over its clause."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .entities import Agent, Colour, GlyphRef, Item, Part
from .lexicon import ANY_OTHER, CLAUSE_BREAKS, GETS_TO, GOES_WORDS, LABEL_NOUNS, C
from .tokens import SEPARATORS, Word

__all__ = ["LABEL_MARKS", "LOOK", "Clause", "Predicate", "is_", "is_label", "is_part_label", "parts_at", "parts_ending_at",
           "predicate", "skip", "span_text", "split_clauses", "words_of"]

LOOK = 12  # how far a rule looks for the other end of a relation
_VERBS = (C.DO, C.PASSIVE, C.GIVE, C.LET)
_STARTERS = (C.LET, C.KEEP, C.NEG, C.BUILD, C.SPELL, C.GIVE)


@dataclass
class Clause:
    items: list[Item]
    text: str

    def __len__(self) -> int:
        return len(self.items)

    def free_words(self) -> list[Word]:
        return [w for item in self.items for w in words_of(item) if not w.used]

    def has_meaning(self) -> bool:
        return any(w.used for item in self.items for w in words_of(item))


def words_of(item: Item) -> list[Word]:
    return [item] if isinstance(item, Word) else item.words


def is_(item: Item | None, *concepts: C) -> bool:
    return isinstance(item, Word) and not item.used and item.concept in concepts


def skip(items: list[Item], i: int, *concepts: C, limit: int = LOOK) -> int:
    """The first index at or after i that is not a free word of these concepts."""
    stop = min(len(items), i + limit)
    while i < stop and isinstance(items[i], Word) and items[i].concept in concepts and not items[i].is_mark:
        i += 1
    return i


def parts_at(items: list[Item], i: int) -> tuple[list[Part], int]:
    """Parts joined by 'and', 'or' and commas starting at i ("the stem, the foot and the bar"),
    and the index after them (i itself when there are none)."""
    stop = min(len(items), i + 4 * LOOK)
    j = skip(items, i, C.DET, C.FILLER, limit=3)
    parts: list[Part] = []
    while j < stop and isinstance(items[j], Part) and not items[j].used:
        parts.append(items[j])
        j += 1
        if j < len(items) and isinstance(items[j], GlyphRef):
            j += 1
        if j < len(items) and is_(items[j], C.AND, C.OR):
            m = skip(items, j + 1, C.DET, C.FILLER, C.STOP, limit=3)
            if m < len(items) and isinstance(items[m], Part) and not items[m].used:
                j = m
                continue
        break
    return parts, (j if parts else i)


def parts_ending_at(items: list[Item], k: int, reuse: bool = False) -> list[Part]:
    """The parts of a list that ends with the part at k ("the stem and the foot"), in order; with
    `reuse`, parts another rule has read too."""
    if not (0 <= k < len(items) and isinstance(items[k], Part) and (reuse or not items[k].used)):
        return []
    start = k
    while start - 2 >= 0 and is_(items[start - 1], C.AND, C.OR) and isinstance(items[start - 2], Part) \
            and (reuse or not items[start - 2].used) and k - start < 4 * LOOK:
        start -= 2
    return [x for x in items[start:k + 1] if isinstance(x, Part)]


def _is_break(items: list[Item], i: int, verb_seen: bool, part_seen: bool) -> bool:
    item = items[i]
    if not isinstance(item, Word):
        return False
    if item.is_mark and item.norm == ":" and (is_label(items, i) or is_part_label(items, i)
                                              or is_part_label(items, i, Colour)):
        return False  # "Robot: the stem", "The robot's task: the stem", "stem: human": a label, not the end of a statement
    if item.is_mark and item.norm == ":" and i > 0 and isinstance(items[i - 1], Word) \
            and items[i - 1].concept is C.WITHIN and (i == 1 or isinstance(items[i - 2], Word) and items[i - 2].is_mark):
        return False  # "Deadline: 150 seconds", "Time limit: 2 minutes": the heading of what follows
    if item.is_mark and item.norm in SEPARATORS:
        return True
    if item.norm in CLAUSE_BREAKS and not item.used:
        after = items[i + 1] if i + 1 < len(items) else None
        before = items[i - 1] if i > 0 else None
        if item.norm == "but" and isinstance(before, Word) and before.norm in ("nothing", "none", "anything"):
            return False  # "places nothing but the top bar": only it
        if item.norm == "but" and isinstance(after, Colour) and before is not None and words_of(before) \
                and words_of(before)[-1].norm in ANY_OTHER:
            return False  # "any colour but red": the colour left out (looks.py)
        return not (isinstance(after, Word) and after.concept is C.ONLY and after.value == "else")  # "but nothing else"
    if item.is_mark and item.norm == ",":
        before = items[i - 1] if i > 0 else None
        after = items[i + 1] if i + 1 < len(items) else None
        # "the stem, the foot": a list; but "blue corners, the rest doesn't matter": a statement of its own
        predicate_after = i + 2 < len(items) and isinstance(items[i + 2], Word) and items[i + 2].concept in (C.NEG,)
        # "the human places the bottom row, the stem first": an order of its own after a statement with its verb
        own_order = verb_seen and isinstance(after, Part) and is_(_after_going(items, i + 2), C.FIRST, C.LAST)
        # (and "..., the left column goes first", "..., the foot should be placed last": with its own verb)
        listed = isinstance(before, Part) and (isinstance(after, Part) or isinstance(after, Word)
                                               and after.concept is C.ONLY and after.value == "else") \
            and not predicate_after and not own_order  # "the stem, the foot"; "the stem, nothing else"
        letters = isinstance(before, Word) and isinstance(after, Word) and before.is_letter and after.is_letter
        # "First, lay the foot", "Before anything else, the bottom row": the order word opens this statement
        opener = isinstance(before, Word) and before.concept in (C.FIRST, C.THEN, C.LAST) and not before.used \
            and (i == 1 or (isinstance(items[i - 2], Word) and items[i - 2].is_mark and items[i - 2].norm in SEPARATORS))
        return not (listed or letters or opener)
    if item.concept is C.AND and not item.used and item.norm != ",":
        after = items[i + 1] if i + 1 < len(items) else None
        if isinstance(after, Agent) and verb_seen and part_seen:
            return True
        # "... places at most 2 blocks and none of the corners": the parts the same statement's agent never places
        none_of = isinstance(after, Word) and after.norm in ("none", "no", "never") and verb_seen and i + 2 < len(items) \
            and (isinstance(items[i + 2], Part) or is_(items[i + 2], C.OF) and i + 3 < len(items)
                 and isinstance(items[i + 3], Part))
        if isinstance(after, Word) and after.concept in _STARTERS and (verb_seen or _has_goal_verb(items, i)) \
                and not none_of:
            return True
        if isinstance(after, Word) and after.concept is C.THEN:
            return True
    return False


def _after_going(items: list[Item], k: int) -> Item | None:
    """What follows a verb of going or placing at k ('goes', 'comes', 'should be placed': at most three words)."""
    end = min(len(items), k + 3)
    while k < end and isinstance(items[k], Word) and not items[k].is_mark and (
            items[k].norm in GOES_WORDS or items[k].norm in ("comes", "come", "go") or items[k].concept in (
                C.MODAL, C.BE, C.PASSIVE, C.DO)):
        k += 1
    return items[k] if k < len(items) else None


def _has_goal_verb(items: list[Item], i: int) -> bool:
    """Is there a building verb of the goal before i in this stretch ("Build an L and let ...")?"""
    for j in range(i - 1, max(-1, i - LOOK), -1):
        item = items[j]
        if isinstance(item, Word) and item.is_mark and item.norm in SEPARATORS:
            return False
        if isinstance(item, Word) and item.used and item.concept in (C.BUILD, C.SPELL, C.WANT):
            return True
    return False


def split_clauses(items: list[Item], text: str) -> list[Clause]:
    clauses: list[Clause] = []
    current: list[Item] = []
    verb_seen = part_seen = False
    for i, item in enumerate(items):
        if _is_break(items, i, verb_seen, part_seen):
            if current:
                clauses.append(_clause(current, text))
            current, verb_seen, part_seen = [], False, False
            if isinstance(item, Word) and (item.concept is C.AND or item.norm in CLAUSE_BREAKS):
                item.used = True  # a joint between statements, not a word to report
            continue
        current.append(item)
        verb_seen = verb_seen or (isinstance(item, Word) and item.concept in _VERBS)
        part_seen = part_seen or isinstance(item, Part)
    if current:
        clauses.append(_clause(current, text))
    return clauses


def _clause(items: list[Item], text: str) -> Clause:
    spans = [w for item in items for w in words_of(item) if not w.is_mark]
    shown = text[spans[0].start:spans[-1].end] if spans else ""
    return Clause(_verb_last(items), shown)


def _verb_last(items: list[Item]) -> list[Item]:
    """'the human shall only the corners make', 'the robot must the top bar place': a learner's verb said last, after
    a modal and the parts (German, Dutch order), read in English order, the verb after the modal."""
    end = len(items)
    while end and isinstance(items[end - 1], Word) and items[end - 1].is_mark:
        end -= 1
    verb = items[end - 1] if end else None
    if not (isinstance(verb, Word) and verb.concept in (C.DO, C.BUILD) and not verb.used and end >= 4):
        return items
    a = next((k for k, x in enumerate(items[:end - 1]) if isinstance(x, Agent)), None)
    if a is None:
        return items
    k = a + 1
    while k < end - 1 and isinstance(items[k], Word) and items[k].concept in (C.MODAL, C.NEG, C.ONLY) \
            and not items[k].is_mark:
        k += 1
    modal = any(is_(x, C.MODAL) for x in items[a + 1:k])
    between = items[k:end - 1]
    if not (modal and between and isinstance(between[-1], Part) and all(
            isinstance(x, Part) or is_(x, C.AND, C.DET) and not x.is_mark for x in between)):
        return items
    return [*items[:k], verb, *between, *items[end:]]


def span_text(text: str, words: Iterable[Word]) -> str:
    words = [w for w in words if not w.is_mark]
    if not words:
        return ""
    return text[min(w.start for w in words):max(w.end for w in words)]


@dataclass
class Predicate:
    """What follows an agent: modals, a negation, 'only', and the verb ("should not place")."""

    neg: list[Word]
    only: list[Word]
    verb: Word | None
    words: list[Word]
    end: int                     # the index after the verb (or after the modals, without one)
    label: bool = False          # "Human: max 3 blocks", "Robot - the stem": the agent is a label


LABEL_MARKS = frozenset(":-–—")


_AUX = (C.MODAL, C.BE, C.FILLER, C.STOP)


def predicate(items: list[Item], i: int, verbs: tuple[C, ...] = (C.DO,)) -> Predicate:
    """The predicate after the agent at items[i - 1], starting at i."""
    neg: list[Word] = []
    only: list[Word] = []
    seen: list[Word] = []
    j, stop = i, min(len(items), i + LOOK)
    label = is_label(items, i) or is_label(items, i + 1) and isinstance(items[i], Word)
    if label:
        seen += items[i:i + 1] if is_label(items, i) else items[i:i + 2]  # ":", or "task :"
        j += len(seen)
    while j < stop:
        item = items[j]
        if not isinstance(item, Word) or item.is_mark:
            break
        if item.norm in GETS_TO and j + 2 < len(items) and is_(items[j + 1], C.PREP) and items[j + 1].norm == "to" \
                and is_(items[j + 2], *verbs):
            seen += [item, items[j + 1]]  # "the robot gets to place just one": the verb is the next one
            j += 2
            continue
        if item.concept in verbs and (not item.used or item.concept is C.BUILD or _verb_of_goal(items, j)):
            seen.append(item)
            j += 1
            # "take care of", "work on", "puts down": a verb's particle
            # "puts in the crossbar": 'in' before a part (before a place it says where: "works in the top left")
            if j < len(items) and (is_(items[j], C.PREP) and items[j].norm in ("on", "with", "to")
                                   or is_(items[j], C.STOP) and items[j].norm == "down"
                                   or is_(items[j], C.PREP) and items[j].norm == "in" and j + 1 < len(items)
                                   and isinstance(items[j + 1], Part)):
                seen.append(items[j])
                j += 1
            return Predicate(neg, only, item, seen, j, label)
        if item.concept is C.NEG and not item.used:
            neg.append(item)
        elif item.concept is C.ONLY and item.norm in ("only", "just", "solely", "exclusively") and not item.used:
            only.append(item)
        elif item.concept in _AUX or (item.concept is C.PREP and item.norm == "to") or item.norm in ("allowed", "each", "both"):
            pass
        else:
            break
        seen.append(item)
        j += 1
    return Predicate(neg, only, None, seen, j, label)


def _verb_of_goal(items: list[Item], j: int) -> bool:
    """'let the robot do the whole L': a verb of doing that the goal claimed with its object."""
    nxt = items[j + 1] if j + 1 < len(items) else None
    return items[j].concept is C.DO and isinstance(nxt, Word) and nxt.used and not nxt.is_mark


def is_part_label(items: list[Item], i: int, value: type[Item] = Agent) -> bool:
    """Is items[i] the mark after a part that labels who places it ("stem: human", "top bar - robot"), or, of
    `value` Colour, its colour ("corners: red", "stem = blue")?"""
    if not (0 < i < len(items) - 1 and isinstance(items[i], Word) and items[i].is_mark and items[i].norm in LABEL_MARKS):
        return False
    listed = parts_ending_at(items, i - 1, reuse=True)  # "top and bottom = robot", "top + bottom: robot"
    first = i - 1 - 2 * (len(listed) - 1) if listed else i - 1
    opens = first == 0 or isinstance(items[first - 1], Word) and items[first - 1].is_mark \
        or first == 1 and _the_glyph(items[0])
    ends = i + 2 >= len(items) or isinstance(items[i + 2], Word) and items[i + 2].is_mark
    return isinstance(items[i - 1], Part) and opens and isinstance(items[i + 1], value) and ends


def _the_glyph(item: Item) -> bool:
    """The glyph, named first ("X bottom row: person": the fragment's part is the X's)."""
    return isinstance(item, GlyphRef) or isinstance(item, Word) and item.used and (item.is_letter and item.upper
                                                                                   or item.said is not None)


def is_label(items: list[Item], i: int) -> bool:
    """Is items[i] the mark after an agent that labels a statement ("Robot: the stem", "Person - at most 2",
    "The robot's task: the top bar")?"""
    if not (0 < i < len(items) and isinstance(items[i], Word) and items[i].is_mark and items[i].norm in LABEL_MARKS):
        return False
    k = i - 1
    if k > 0 and isinstance(items[k], Word) and not items[k].used and items[k].norm in LABEL_NOUNS \
            and isinstance(items[k - 1], Agent) and any(w.norm.endswith(("'s", "s'")) for w in items[k - 1].words):
        k -= 1  # "the robot's task:"
    elif k > 0 and isinstance(items[k], Word) and not items[k].used and items[k].concept is C.LIMIT \
            and items[k].value is None and isinstance(items[k - 1], Agent):
        k -= 1  # "person cap:", "robot max:": the agent's limit, labelled
    if k > 0 and isinstance(items[k], Agent) and _limit_first(items, k - 1):
        # "Max for the person:", "max person:": the limit said first, then whose it is
        k -= 2 if isinstance(items[k - 1], Word) and items[k - 1].concept is not C.LIMIT else 1
    return isinstance(items[k], Agent | Word) and (k == 0 or (isinstance(items[k - 1], Word) and items[k - 1].is_mark)) \
        and (isinstance(items[k], Agent) or k + 1 < i and isinstance(items[k + 1], Agent | Word) and _limit_first(
            items, k + (0 if isinstance(items[k + 1], Agent) else 1)))


def _limit_first(items: list[Item], k: int) -> bool:
    """A limit word at k, or at k - 1 with 'for', 'of' or 'per' at k ("Max for the person")."""
    w = items[k] if 0 <= k < len(items) else None
    if isinstance(w, Word) and w.concept is C.LIMIT and not w.used and w.value is None:
        return True
    before = items[k - 1] if k > 0 else None
    return isinstance(w, Word) and (w.concept in (C.FOR, C.OF) or w.norm == "per") and isinstance(before, Word) \
        and before.concept is C.LIMIT and not before.used and before.value is None
