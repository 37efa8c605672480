"""Never plan past a word that means something (issue 20).

What no rule claimed is either filler (greetings, thanks, stories, 'please'), which is ignored and listed,
or a span that says something of the mission: its agents, its blocks and parts, colours, places on the grid,
glyphs, counts, timing, an order, a limit, a negation or a correction. Such a span is never ignored in
silence and never planned past: the answer is a question back that quotes it and offers the readings the
grammar can do ("Did you mean to limit the person to 3 blocks?"). The same holds for a span the grammar
refused as not understood: when it speaks of the mission ("let Maria do the corners", "a mirrored L"), it is
asked back, not refused. The story around a request (context.py) is exempt: a number, a negation or a time in
a story about people who are not agents is no rule.

Which words carry meaning is data: `ABOUT` maps what a span can be about to the lexicon's concepts.
"""

from __future__ import annotations

import re

from .clauses import span_text
from .clock import QUESTION as CLOCK_QUESTION
from .clock import on_the_clock
from .context import of_a_thing, past, undecided
from .lexicon import (
    BLOCK_NOUNS,
    BLOCK_PROPERTIES,
    BRICK_BRANDS,
    CHANGE_VERBS,
    CLAUSE_BREAKS,
    COLOUR_NOUNS,
    COLOURFUL_WORDS,
    COMPASS_WORDS,
    DRAWING_STYLES,
    DRAWING_SURFACES,
    DRAWING_TOOLS,
    EARLIER_WORDS,
    EXACTLY,
    FORGET_WORDS,
    FREE_CHOICE,
    GLYPH_PRONOUNS,
    GREETINGS,
    KEEP_TO,
    LAYER_WORDS,
    LENGTH_UNITS,
    LETTER_NAMES,
    LIKENESS_WORDS,
    LIKING_VERBS,
    OMIT_WORDS,
    OTHER_THAN_SAID,
    ROOM_OBJECTS,
    STORY_OWNERS,
    SUBJECT_PRONOUNS,
    SURFACES,
    TEAM_NOUNS,
    TELLERS,
    TIME_OPENERS,
    TIME_WORDS,
    UNDO_PARTICLES,
    UNDO_PHRASAL,
    UNDO_VERBS,
    WAIVER_PHRASES,
    WAIVER_WORDS,
    WH_WORDS,
    C,
)
from .reading import Reading
from .word import Word

__all__ = ["ABOUT", "about", "absence_question", "kind_said", "meaningful", "unclaimed_meaning"]

# What a span can be about, and the concepts that say it.
ABOUT: dict[str, tuple[C, ...]] = {
    "agent": (C.HUMAN, C.ROBOT),
    "part": (C.PART, C.CROSS, C.REST),
    "colour": (C.COLOUR,),
    "place": (C.POS, C.CORNER_POS, C.CENTRED),
    "count": (C.NUMBER,),
    "time": (C.UNIT_TIME, C.WITHIN),
    "order": (C.BEFORE, C.AFTER, C.FIRST, C.THEN, C.LAST, C.BEGIN, C.END, C.ONCE, C.SWEEP),
    "limit": (C.LIMIT, C.FEWER, C.ATLEAST, C.MOST),
    "negation": (C.NEG, C.WITHOUT),
    "correction": (C.CORRECT,),
    "assign": (C.GIVE,),
    "spacing": (C.APART,),
}
_KINDS = {C.HUMAN: "human", C.ROBOT: "manipulator"}
_CONCEPTS = {c: what for what, concepts in ABOUT.items() for c in concepts}
_ANY_PART = ("cell", "part")  # "blocks", "pieces": the glyph's blocks, no part of it named


# What a span may say on its own and still ask for nothing: a count ("just a quick one"), a negation ("nothing
# fancy", "no rush"), an order or a time word ("whenever you're ready", "before I go"), a limit word, or a part
# ("I'd like the ends to stand out"). Each of them means something for the mission only beside another.
_WEAK = frozenset({"count", "negation", "order", "time", "limit", "part", "assign"})


def about(words: list[Word], goal_text: str | None = None, every: list[Word] | None = None,
          strict: bool = True) -> dict[str, Word]:
    """What the words speak of, each with the first word that says it; {} when they ask for nothing. `every`:
    the mission's words, to look before the span. Not `strict` (of a span refused as not understood): a word
    read as a typo, or a word in capitals, says nothing on its own ("DROP TABLE missions")."""
    found: dict[str, Word] = {}
    for i, w in enumerate(words):
        seen, at = (every, w.pos) if every is not None else (words, i)  # the mission's words, and w's place in them
        if w.used or w.is_mark or every is not None and every[w.pos] is w and of_a_thing(every, w.pos):
            continue  # ("the train, which left at 8:15 and is 20 minutes late": the story's numbers and times)
        what = _CONCEPTS.get(w.concept)
        before = every[w.pos - 1] if every is not None and w.pos > 0 else words[i - 1] if i > 0 else None
        if what == "agent" and before is not None and before.norm == "about":
            what = None  # "a poem about robots": what it is about, no agent of the mission
        if w.read_as is not None and not w.said and not strict:
            what = None  # "cook dinner": 'dinner' is no 'inner'; a typo's reading alone is no evidence
        if what == "part" and w.value in _ANY_PART:
            what = "count" if i > 0 and words[i - 1].concept is C.NUMBER else None  # "4 blocks": a count of them
        if what == "count" and (w.norm in ("one", "ones") or goal_text and str(w.value) == goal_text):
            what = None  # "the last one", "just a quick one"; "Seven." said of the goal 7
        if w.said or (w.upper and w.kind == "word" and w.norm.isalnum() and w.concept is C.UNKNOWN
                      and (len(w.norm) > 1 and strict or len(w.norm) == 1 and w.norm not in "ai")):
            # "YO" after "Spell HI", a lone capital letter: something to build (the goal named again is none)
            what = None if goal_text and (w.said or w.text.upper()) in goal_text.split() + list(goal_text) else "glyph"
        if _chosen_part(w, seen):
            what = "chosen"  # "the part he likes", "whichever bit she wants": a part left to someone's choice
        if what is None and w.norm in LETTER_NAMES and w.kind == "word" and before is not None and before.used \
                and goal_text and (before.said or before.text.upper()) == goal_text.split()[-1]:
            what = "glyph"  # "spell zorp eye": a letter said by its name after the word read, not in it
        after = words[i + 1] if i + 1 < len(words) else None
        if what == "order" and w.norm in TIME_OPENERS and after is not None and after.norm in TIME_WORDS:
            what = None  # "last night", "next week": a time of the story, no order
        if w.norm in TEAM_NOUNS and i > 0 and words[i - 1].norm in ("both", "all", "two", "2"):
            what = "team"  # "the two agents work together": the mission's team, said as a whole
        if what == "limit" and every is not None and w.pos + 2 < len(every) and every[w.pos + 1].is_mark \
                and every[w.pos + 1].norm in ":=-" and every[w.pos + 2].concept is C.NUMBER and not every[w.pos + 2].used:
            found.setdefault("count", every[w.pos + 2])  # "max: 3": a label's limit, its count after the mark
        if w.norm in COMPASS_WORDS and not w.used:
            what = "place"  # "in the north-east corner": a side of the room, which the grid does not know
        if w.norm in LIKING_VERBS and any(x.norm in ("way", "the way") for x in seen[max(0, at - 3):at]):
            what = "reference"  # "the way Maria likes it", "the way I like it": a look the planner never saw
        if _grid_size(words, i):
            what = "gridsize"  # "on a 10x10 grid", "the grid is 6 by 6": the world's grid, which the mission does not set
        if w.norm in FORGET_WORDS and not w.used and any(x.concept in (C.NUMBER, C.COLOUR, C.PART, C.POS, C.HUMAN,
                                                                        C.ROBOT) for x in words[i + 1:i + 3]):
            what = "correction"  # "Forget the 3, make it 2": something said before taken back, which no rule read
        if w.norm in EXACTLY and after is not None and after.concept is C.NUMBER:
            what = "exact"  # "exactly 3": a count said as exact, which no rule read as one
        if w.concept is C.BETWEEN and after is not None and after.concept is C.NUMBER:
            what = "limit"  # "between 3 and 5": a range, of blocks or of cells
        if w.concept is C.KEEP and _keeps_to_a_count(words, i):
            what = "limit"  # "keep it to 3 blocks", "keep them under four": a limit said with 'keep'
        what = _unknown_kind(w, seen, goal_text) or what
        if what == "spacing" and w.norm == "apart" and not any(x.concept is C.NUMBER for x in words[max(0, i - 3):i]):
            what = None  # "take it apart again" undoes; "2 cells apart" is a distance
        if w.norm in COLOUR_NOUNS and before is not None and before.concept in (C.DET, C.ALL, C.UNKNOWN, C.NUMBER) \
                and not _waived(seen, at):
            what = "colours"  # "mix the colours", "each row a different colour": the noun, not the verb "colour an L"
        if w.norm in OMIT_WORDS and not w.used and _part_after(seen, at):
            what = "omitted"  # "skip the crossbar", "omit the foot": a part of the glyph left out
        if on_the_clock(w):
            what = "clock"  # "Build an L. 14:30": a time on the wall clock, wherever it stands
        if _earlier_build(w, seen):
            what = "earlier"  # "the same size as last time", "like yesterday": a build the planner never saw
        if undecided(w, seen):
            what = "undecided"  # "Build an L, or no, maybe... I'm not sure yet": what to plan is not settled
        elif (w.norm in FORGET_WORDS or w.norm == "never") and _forgets_the_goal(w, seen, goal_text):
            what = "undecided"  # "Build a U in red. Forget the U.": the glyph taken back with nothing in its place
        elif w.concept is C.NEG and _negates_the_goal(w, seen, goal_text) \
                or w.concept is C.VAGUE and after is not None and after.norm in OTHER_THAN_SAID:
            what = "undecided"  # "not the T, something else": the glyph taken back with nothing in its place
        elif w.concept is C.NEG and _negates_a_reading(w, seen):
            what = "negated"  # "Build an L, not in red": a 'not' no rule read, before what a rule read
        if w.norm in GLYPH_PRONOUNS and i > 0 and words[i - 1].concept is C.BUILD and after is not None \
                and after.concept in (C.UNKNOWN, C.COLOUR):
            what = "glyph"  # "make it glow", "paint it gold": the glyph, changed ("make it nice" asks nothing)
        if what is not None and (what not in found or what == "time" and w.concept is C.UNIT_TIME):
            found[what] = w  # (of a time, its unit is what a reading names: "within 2 minutes")
    if set(found) <= _WEAK and not (_strong_pairs(set(found))):
        return {}
    return found


_STATEMENT_ENDS = frozenset({",", ".", ";", ":", "!", "?", "\n", "/", "(", ")", "-", "–", "—"})


def _bare_parts(r: Reading, run: list[Word]) -> list[Word]:
    """The statement of the run when it is parts alone, with no word of what to do with them ("Build an L, stem",
    "Build an L. stem, foot"): an order, an assignment or a colour cut short, never filler (its words, from the
    first such statement to the last in a row; [] when the run's statement says more than parts)."""
    def ends(w: Word) -> bool:
        return w.is_mark and w.norm in _STATEMENT_ENDS  # (an apostrophe is no end: "the visitors' corner")

    def bare(k: int) -> tuple[int, int] | None:
        start = k
        while start > 0 and not ends(r.words[start - 1]):
            start -= 1
        end = k
        while end + 1 < len(r.words) and not ends(r.words[end + 1]):
            end += 1
        words = r.words[start:end + 1]
        parts = [w for w in words if w.concept is C.PART and w.value not in _ANY_PART]
        ok = parts and all(not w.used and w.concept in (C.PART, C.DET, C.POS, C.AND) for w in words)
        return (start, end) if ok else None

    first = bare(run[0].pos)
    if first is None:
        return []
    last = first
    while last[1] + 2 < len(r.words) and r.words[last[1] + 1].norm in (",", ";", "/") \
            and (nxt := bare(last[1] + 2)) is not None:
        last = nxt
    return r.words[first[0]:last[1] + 1]



_NEGATED = (C.COLOUR, C.PART, C.HUMAN, C.ROBOT, C.POS, C.CORNER_POS, C.CENTRED)


def _does_after(every: list[Word], k: int) -> bool:
    """A verb of doing or building later in the statement of the word at k ("Kevin from accounting does the foot")."""
    for x in every[k + 1:k + 12]:
        if x.is_mark and x.norm in ".;!?\n":
            return False
        if x.concept in (C.DO, C.BUILD, C.PASSIVE, C.MODAL):
            return True
    return False


def _forgets_the_goal(w: Word, every: list[Word], goal_text: str | None) -> bool:
    """'Forget the U', 'never mind the T', 'ignore the L': the glyph being built taken back by name (retract.py reads
    it when another glyph is said after it)."""
    if goal_text is None or w.used:
        return False
    k = w.pos + 1
    if w.norm == "never" and not (k < len(every) and every[k].norm == "mind"):
        return False
    while k < len(every) and k <= w.pos + 3 and (every[k].concept in (C.DET, C.LETTER, C.DIGIT) or every[k].norm
                                                 in ("about", "mind")) and not every[k].is_mark:
        k += 1
    return k < len(every) and (every[k].said or every[k].text).upper() == goal_text


_PART_NOUNS = ("part", "parts", "bit", "bits", "piece", "pieces", "section", "sections", "side")
_CHOOSING = ("whichever", "whatever", "favourite", "favorite", "preferred")


def _chosen_part(w: Word, every: list[Word]) -> bool:
    """'the part he likes', 'the bit she prefers', 'whichever part they want', 'his favourite part': a part of the
    glyph that someone else would choose, which no rule can name (w: the wish, or the word of choosing)."""
    k = w.pos if 0 <= w.pos < len(every) and every[w.pos] is w else -1
    if k < 0:
        return False
    nxt = every[k + 1] if k + 1 < len(every) else None
    if w.norm in _CHOOSING and nxt is not None and nxt.norm in _PART_NOUNS:
        return True
    if w.concept is not C.WANT or k < 2:
        return False
    return every[k - 1].concept in (C.PRON, C.ME) and every[k - 2].norm in _PART_NOUNS


def _earlier_build(w: Word, every: list[Word]) -> bool:
    """'the same size as last time', 'like yesterday', 'same as before', 'the usual letter': a likeness to a build
    of an earlier day, which the planner never saw (a time before today, a word of likeness a few words before it)."""
    if w.norm == "usual":
        return True
    k = w.pos if 0 <= w.pos < len(every) and every[w.pos] is w else next((n for n, x in enumerate(every) if x is w), -1)
    nxt = every[k + 1] if 0 <= k < len(every) - 1 else None
    if not (w.norm in EARLIER_WORDS or w.norm in ("last", "previous") and nxt is not None
            and (nxt.norm in TIME_WORDS or nxt.norm in ("time", "round", "build", "one"))):
        return False
    for x in reversed(every[max(0, k - 5):k]):
        if x.is_mark and x.norm in ".;!?":
            return False
        if x.norm in LIKENESS_WORDS:
            return True
    return False


def _negates_a_reading(w: Word, every: list[Word]) -> bool:
    """A 'not' right before words a rule read ("not in red", "not the corners"): the rule may be the opposite of
    what was meant."""
    k = w.pos + 1
    # (a verb no rule claimed may stand between: "don't place the corners first", "never put the stem first")
    while k < len(every) and k <= w.pos + 3 and (every[k].concept in (C.DET, C.PREP) or every[k].concept in (
            C.DO, C.BUILD)) and not every[k].is_mark:
        k += 1
    return k < len(every) and every[k].used and every[k].concept in _NEGATED and every[k].value != "cell"


def _negates_the_goal(w: Word, every: list[Word], goal_text: str | None) -> bool:
    """'Build the letter T. No, wait, not the T': a 'not' no rule read before the glyph being built, said again (no
    glyph said after it in its place, or retract.py would have replaced it): what to build is taken back."""
    if goal_text is None or w.used or w.norm not in ("not", "no"):
        return False
    k = w.pos + 1
    while k < len(every) and k <= w.pos + 3 and every[k].concept in (C.DET, C.LETTER, C.DIGIT, C.WORD) \
            and not every[k].is_mark:
        k += 1
    if k >= len(every) or every[k].used or k == w.pos + 1 and not every[k].upper:
        return False
    said = every[k].said or (every[k].text.upper() if every[k].is_letter or every[k].concept is C.NUMBER else None)
    return said == goal_text


def _is_goal(w: Word | None, goal_text: str | None) -> bool:
    """The goal's own word (with no goal found, a capital letter: "T upside down")."""
    if w is None or not (w.is_letter or w.upper or w.said is not None or w.concept is C.NUMBER):
        return False
    if goal_text is None:
        return w.is_letter and w.upper
    return w.used and (w.said or w.text.upper()) == goal_text


def _unknown_kind(w: Word, every: list[Word], goal_text: str | None) -> str | None:
    """What an unknown word says by where it stands: a way to draw the glyph ("make the L hollow", "an H in
    cursive", "a mirrored L", "T upside down"), a name where an agent goes ("let Maria do the corners"), a unit of
    length after a number ("2 cm"), another build referred to ("like the one on my whiteboard"), or which of the
    agents ("the third robot")."""
    prev = every[w.pos - 1] if 0 < w.pos <= len(every) else None
    prev2 = every[w.pos - 2] if 1 < w.pos <= len(every) else None
    nxt = every[w.pos + 1] if w.pos + 1 < len(every) else None
    if w.concept is C.ORDINAL and nxt is not None and nxt.concept in (C.HUMAN, C.ROBOT):
        return "which"
    if w.norm in ("one", "ones") and prev is not None and prev.norm == "the" and prev2 is not None \
            and prev2.norm in ("like", "as"):
        return "reference"
    if _undoes(w, every, goal_text):
        return "undone"  # "then take it apart again", "knock the L down", "dismantle it": no agent removes a block
    if w.norm in DRAWING_STYLES:
        return "style"  # "an F, mirrored", "lay it diagonally", "with a drop shadow": wherever it stands
    if w.norm in LAYER_WORDS and not w.used:
        return "layered"  # "two layers high", "with a second layer": blocks on blocks; the team builds one layer
    target = every[w.pos + 2] if nxt is not None and nxt.concept is C.DET and w.pos + 2 < len(every) else nxt
    opens = prev is None or prev.is_mark or prev.concept in (C.AND, C.THEN, C.FILLER, C.MODAL) \
        or prev.norm in CLAUSE_BREAKS or prev.norm == "to" and w.concept is C.UNKNOWN  # "to bring the blocks over"
    if (opens or prev is not None and prev.concept is C.FIRST) and w.concept in (C.DO, C.UNKNOWN, C.FILLER, C.BEGIN) \
            and not w.used and not w.upper and w.read_as is None and target is not None \
            and target.norm in ROOM_OBJECTS and (nxt is target or nxt is not None and nxt.concept is C.DET):
        return "world"  # "Move the table to the other side of the room", "open the window": done to the room
    if w.norm in DRAWING_SURFACES and _after(every, w.pos, ("on", "onto", "across")):
        return "surface"  # "on the whiteboard", "onto a sheet of paper": drawn there, not built on the grid
    if w.norm in DRAWING_TOOLS and _after(every, w.pos, ("with", "using", "in", "by")):
        return "drawtool"  # "with a marker", "in chalk": a tool that draws, where the team places blocks
    if w.norm in BLOCK_PROPERTIES and nxt is not None and nxt.norm.rsplit(" ", 1)[-1] in BLOCK_NOUNS:
        return "material"  # "glow-in-the-dark blocks", "magnetic cubes": blocks of a kind the world has not
    if _material(w, every, goal_text):
        return "material"  # "out of wooden planks", "made of paper", "an L from cardboard": I build with blocks only
    if w.concept is C.UNKNOWN and w.read_as is None and prev is not None and prev.concept is C.DET and not w.is_letter \
            and prev2 is not None and prev2.concept is C.LET and nxt is not None and nxt.concept in (C.DO, C.BUILD):
        return "name"  # "have the dog place the blocks", "let the intern build a T": a doer who is no agent of mine
    if w.concept is C.UNKNOWN and w.read_as is None and not w.is_letter and nxt is not None \
            and nxt.concept in (C.DO, C.BUILD) and _let_the(every, w.pos):
        return "name"  # "have the new intern build the I", "let our summer student place it": adjectives between
    if w.concept is C.UNKNOWN and w.read_as is None and prev is not None and prev.concept is C.DET \
            and prev2 is not None and prev2.concept is C.USE and not w.is_letter:
        return "tool"  # "Use the forklift to ...": a machine or tool the team does not have
    if w.concept is C.UNKNOWN and w.read_as is None and w.norm.endswith(("ed", "ing")) and prev is not None \
            and (prev.concept is C.PART or prev.norm.rsplit(" ", 1)[-1] in BLOCK_NOUNS) and not w.is_letter:
        return "verb"  # "with the blocks stacked two high", "the corners glued": done to the blocks
    if (w.concept is C.UNKNOWN or nxt is not None and nxt.concept is C.ME) and w.read_as is None and prev is not None \
            and prev.concept in (C.AND, C.THEN) and not prev.is_mark and not w.is_mark and _of_the_glyph(w, every):
        return "done"  # "and send me a photo of it by email": done with the glyph, which I only build
    if opens and w.read_as is None and not w.is_letter and w.concept in (C.UNKNOWN, C.FILLER) and " " not in w.norm \
            and target is not None \
            and (target.norm in GLYPH_PRONOUNS and nxt is target or _is_goal(target, goal_text)) \
            and prev is not None and (prev.concept in (C.AND, C.THEN) or prev.norm in CLAUSE_BREAKS):
        return "done"  # "and then photograph it", "but laminate the T": done to the glyph, which I only build
    if not (w.concept is C.UNKNOWN or w.concept is C.FILLER and w.value == "ly") or w.read_as is not None or w.is_letter:
        return None  # (an unknown word ending in -ly, "sparkly", is read as an adverb: unknown still)
    if w.norm in LENGTH_UNITS and prev is not None and prev.concept is C.NUMBER:
        return "unit"
    if w.text[:1].isupper() and not w.upper and prev is not None and not prev.is_mark and (
            nxt is not None and nxt.concept in (C.DO, C.PASSIVE, C.MODAL) or prev.concept in (C.LET, C.WITH, C.BY)
            or nxt is not None and nxt.concept is C.FROM and _does_after(every, w.pos)):
        return "name"  # "let Maria do the corners", "Kevin from accounting does the foot" ("... says hi": no doer)
    after = every[w.pos + 2] if w.pos + 2 < len(every) else None
    if w.text[:1].isupper() and not w.upper and (prev is None or prev.is_mark) and nxt is not None and (
            nxt.concept in (C.DO, C.PASSIVE) or nxt.concept is C.MODAL and after is not None
            and after.concept in (C.DO, C.BUILD) or nxt.concept is C.BUILD and w.concept is C.UNKNOWN
            and nxt.norm.endswith("s")):
        return "name"  # "Pedro will place the corners", "Ana does the stem", "Mike builds the L": a name, opening its
        # statement (a verb of building with its -s: "Mike builds", not "Please build")
    if w.concept is C.UNKNOWN and target is not None and target.concept in (
            C.PART, C.HUMAN, C.ROBOT, C.COLOUR, C.CORNER_POS, C.POS, C.ORIENT, C.CROSS) and opens:
        return "verb"  # "Frobnicate the corners red", "glue the blocks together", "but wobble the stem": a verb I do
        # not know, acting on the mission's blocks, parts or agents
    if nxt is not None and nxt.concept in (C.ME, C.PRON, C.DET):
        return None  # "an X fro me", "a lesson for us": no way of drawing the glyph
    if _is_goal(prev, goal_text) or prev is not None and prev.norm in ("in", "as") and _is_goal(prev2, goal_text) \
            or _is_goal(nxt, goal_text) or nxt is not None and nxt.is_letter and nxt.upper and nxt.norm not in "ai" \
            and prev is not None and prev.concept in (C.DET, C.BUILD):
        return "style"  # "make the L hollow", "an H in cursive", "a mirrored L", "T upside down"
    return None


def _undo_end(w: Word, every: list[Word], goal_text: str | None) -> int | None:
    """Where the span that undoes the build ends ('take it apart', 'knock the L down', 'dismantle it'; None: w
    undoes nothing). What is undone is the glyph (a pronoun, its word, its name) or its blocks."""
    if w.is_mark or w.upper or w.read_as is not None or w.norm not in UNDO_VERBS | UNDO_PHRASAL:
        return None
    k = w.pos + 1
    if k < len(every) and every[k].concept is C.DET:
        k += 1
    if k < len(every) and every[k].concept is C.LETTER:
        k += 1  # "knock the letter down"
    if k >= len(every):
        return None
    target = every[k]
    said = target.norm in GLYPH_PRONOUNS or _is_goal(target, goal_text) or target.is_letter and target.upper \
        or target.norm.rsplit(" ", 1)[-1] in BLOCK_NOUNS
    if not said:
        return None
    if w.norm in UNDO_VERBS:
        return k
    nxt = every[k + 1] if k + 1 < len(every) else None
    return k + 1 if nxt is not None and not nxt.is_mark and nxt.norm in UNDO_PARTICLES else None


def _undoes(w: Word, every: list[Word], goal_text: str | None) -> bool:
    return _undo_end(w, every, goal_text) is not None


def _after(every: list[Word], k: int, preps: tuple[str, ...]) -> bool:
    """Does the word at k follow one of `preps`, with at most an article and an adjective between ("on the
    whiteboard", "with a thick marker")?"""
    j = k - 1
    if j > 0 and every[j].concept is C.UNKNOWN and not every[j].is_mark and every[j - 1].concept is C.DET:
        j -= 1  # "a thick marker"
    if j >= 0 and every[j].concept is C.DET:
        j -= 1
    return j >= 0 and every[j].norm in preps and not every[j].is_mark


def _let_the(every: list[Word], k: int) -> bool:
    """Does the word at k follow 'have'/'let' and an article, with up to two unknown adjectives between ('have the
    new intern', 'let my summer student')?"""
    j = k - 1
    while j >= 0 and j >= k - 2 and every[j].concept is C.UNKNOWN and not every[j].is_mark:
        j -= 1
    return j > 0 and every[j].concept in (C.DET, C.PRON) and every[j - 1].concept is C.LET


def _material(w: Word, every: list[Word], goal_text: str | None) -> bool:
    """Is w the material the glyph is said to be made of: the word after 'out of', 'made of', 'built from', or
    after 'from' right after the glyph ('an L from cardboard'), when it is no word of mine (not 'blocks', a colour
    or a count; 'wooden blocks' are blocks)?"""
    if w.is_mark or w.is_letter or not (w.concept is C.UNKNOWN or w.read_as is not None):
        return False
    k = w.pos - 1
    if k > 0 and every[k].concept is C.DET:
        k -= 1  # "out of the cardboard"
    opener, before = (every[k] if k >= 0 else None), (every[k - 1] if k > 0 else None)
    if opener is None or before is None:
        return False
    opens = opener.concept is C.OF and (before.concept is C.AWAY and before.norm == "out" or before.concept is C.BUILD) \
        or opener.concept is C.FROM and (before.concept is C.BUILD or _is_goal(before, goal_text))
    after = every[w.pos + 1] if w.pos + 1 < len(every) else None
    # 'wooden blocks' are blocks; a name before them is another kind of brick ('Lego bricks', 'Duplo blocks')
    named = w.text[:1].isupper() and not w.upper or w.norm in BRICK_BRANDS
    return opens and not (after is not None and after.norm.rsplit(" ", 1)[-1] in BLOCK_NOUNS and not named)


def _of_the_glyph(w: Word, every: list[Word]) -> bool:
    """Does the statement a verb opens speak of the glyph built ('send me a photo of it', 'tell me when it is
    done')? Up to its end, at most 6 words on."""
    for k in range(w.pos + 1, min(len(every), w.pos + 7)):
        x = every[k]
        if x.is_mark or x.concept in (C.AND, C.THEN):
            return False
        if x.norm in GLYPH_PRONOUNS and k > w.pos + 1:
            return True
    return False


_BY_SIZE = re.compile(r"\d+\s*[x×*]\s*\d+")


def _grid_size(words: list[Word], i: int) -> bool:
    """A size of the grid said at i: '10x10' or '6 by 6' with a word for the grid in its statement."""
    w = words[i]
    sized = bool(_BY_SIZE.fullmatch(w.norm)) or w.concept is C.NUMBER and i + 2 < len(words) \
        and words[i + 1].norm in ("by", "x", "×") and words[i + 2].concept is C.NUMBER
    if not sized:
        return False
    near = words[max(0, i - 4):i + 5]
    return any(x.norm in SURFACES and not x.is_mark for x in near)


def _waived(words: list[Word], k: int) -> bool:
    """A word that leaves the thing at k to us, in its statement ("any colour is fine", "never mind the colour",
    "colours don't matter")."""
    start, end = k, k
    while start > 0 and not (words[start - 1].is_mark and words[start - 1].norm in ".;!?,") and k - start < 6:
        start -= 1
    while end + 1 < len(words) and not (words[end + 1].is_mark and words[end + 1].norm in ".;!?,") and end - k < 6:
        end += 1
    said = " ".join(w.norm for w in words[start:end + 1])
    return any(part in WAIVER_WORDS for part in said.split()) or any(p in said for p in (*WAIVER_PHRASES, *FREE_CHOICE))


def _part_after(words: list[Word], k: int) -> bool:
    """A part of the glyph within two words after k ("skip the crossbar", "omit the top row")."""
    return any(w.concept in (C.PART, C.CROSS) and w.value not in _ANY_PART for w in words[k + 1:k + 4])


def _keeps_to_a_count(words: list[Word], i: int) -> bool:
    """'keep it to 3 blocks', 'keep them under 4': 'keep', at most two words, a preposition of KEEP_TO, a number."""
    for k in range(i + 1, min(len(words) - 1, i + 4)):
        if words[k].norm in KEEP_TO and not words[k].is_mark:
            return words[k + 1].concept is C.NUMBER
    return False


def _strong_pairs(what: set[str]) -> bool:
    """Weak on their own, meaning something together: a count of blocks or of time, a part with an order, a
    limit, a negation or a verb that gives it to someone ("give it the stem") ("the rest, not the corners"), a limit with its count."""
    return bool({"count", "time"} <= what or {"count", "limit"} <= what or "part" in what and what & {
        "order", "limit", "negation", "count", "assign"})


def _target(w: Word, r: Reading) -> str:
    """What a verb acts on ('the table' after 'move')."""
    k = w.pos + 1 + (1 if w.pos + 1 < len(r.words) and r.words[w.pos + 1].concept is C.DET else 0)
    return r.words[k].text if k < len(r.words) else "room"


def _material_said(w: Word, r: Reading) -> str:
    """The material's words, to the end of its statement ('wooden planks')."""
    k = end = w.pos
    while end + 1 < len(r.words) and end < k + 3 and not r.words[end + 1].is_mark and not r.words[end + 1].used:
        end += 1
    return span_text(r.text, r.words[k:end + 1]) if k < len(r.words) else w.text


def _agent(w: Word) -> str:
    said = w.text.lower()
    return said if said.startswith(("the ", "my ", "our ")) or w.norm[:1] in "rh" and w.norm[1:].isdigit() \
        else f"the {said}"


def _readings(found: dict[str, Word], r: Reading) -> list[str]:
    """What the span could ask that the grammar can do, most specific first."""
    glyph = r.goal_text or next((w.said or w.text for w in r.words if w.is_letter and w.upper), None) or "glyph"
    out: list[str] = []
    if "style" in found:
        out.append(f"the {glyph} as I draw it ('Build the {glyph}': upright, in my font, from whole blocks; I can't "
                   f"make it '{found['style'].text}')")
    elif "reference" in found:
        out.append(f"the {glyph} as I draw it ('Build the {glyph}': I can't see the one you mean)")
    if "undone" in found:
        w = found["undone"]
        said = span_text(r.text, r.words[w.pos:(_undo_end(w, r.words, r.goal_text) or w.pos) + 1])
        out.append(f"the {glyph} built and left standing ('Build the {glyph}': I only place blocks; no one takes them "
                   f"away again, so I can't '{said}')")
    if "done" in found:
        out.append(f"the {glyph} as I build it, from blocks on the grid (I only place blocks; I can't "
                   f"'{found['done'].text}' it)")
    if "world" in found:
        out.append(f"the {glyph} built on the grid as it stands (I only place blocks; I can't "
                   f"{found['world'].text.lower()} the {_target(found['world'], r)})")
    if "material" in found:
        out.append(f"the {glyph} built from the blocks on the table (I build with blocks only; I have no "
                   f"'{_material_said(found['material'], r)}')")
    if "layered" in found:
        out.append(f"the {glyph} as one layer of blocks, flat on the table (I place each block on the grid; I can't "
                   f"stack them: '{found['layered'].text}')")
    if "earlier" in found:
        out.append(f"the {glyph} as you say it now (I don't remember earlier builds: say its size, place or rules "
                   "again, for example 'a small one in the top left')")
    if "chosen" in found:
        out.append("a part you name ('the top bar', 'the corners', 'the left column'), since I can't know which "
                   "part that is")
    if "undecided" in found:
        out.append(f"to build the {glyph} as I read it ('Build the {glyph}'), or to wait until you have decided (say "
                   "what to build when you know)")
    if "surface" in found:
        out.append(f"the {glyph} built from blocks on the grid (I place blocks on the grid; I can't draw on the "
                   f"'{found['surface'].text}')")
    if "drawtool" in found:
        out.append(f"the {glyph} built from blocks on the grid (I place blocks; I have no '{found['drawtool'].text}')")
    if "painted" in found:
        out.append(f"the {glyph} built from the blocks as they are ('Build the {glyph}'; I place blocks, I can't "
                   f"'{found['painted'].text.lower()}' it)")
    if "tool" in found:
        out.append(f"the team I have, the robot and the human ('only the robot'; I have no '{found['tool'].text}')")
    if "verb" in found:
        out.append(f"to place them, the one thing I do with blocks ('the robot places the corners'; I don't know "
                   f"'{found['verb'].text}')")
    if "unit" in found:
        out.append("a number of cells ('2 cells between them', since I measure the grid in cells)")
    if "team" in found:
        out.append("that both of them take part, the work balanced between them ('both of them work on it')")
    if "which" in found:
        out.append("an agent by its id ('r1 places the top bar')")
    agent = _agent(found["agent"]) if "agent" in found else None
    n = found["count"].value if "count" in found else None
    n = int(n) if isinstance(n, float) and n == int(n) else n
    if agent and "order" in found:
        out.append(f"an order of the parts each agent places (I order parts, not agents: '{agent} places the stem "
                   "first, then the other agent the rest')")
    if agent and n is not None and "time" not in found:
        out.append(f"to limit {agent} to {n} block{'s' if n != 1 else ''} ('{agent} places at most {n} blocks')")
    if agent and "part" in found:
        out.append(f"that {agent} places the {found['part'].text.lower()} ('{agent} places the "
                   f"{found['part'].text.lower()}')")
    if agent and "negation" in found and n is None:
        out.append(f"that {agent} places no blocks ('without {agent}')")
    if agent and not out:
        out.append(f"that only {agent} places blocks ('only {agent}'), or a part for {agent} ('{agent} places "
                   "the corners')")
    if "time" in found and n is not None:
        out.append(f"a time limit ('within {n} {found['time'].text.lower()}')")
    if "colour" in found:
        out.append(f"blocks of that colour ('all in {found['colour'].norm}', 'the corners in {found['colour'].norm}')")
    if "place" in found:
        out.append(f"a place on the grid for the {glyph} ('in the top left corner', 'on the left')")
    if ("order" in found or "limit" in found) and not agent and not {"done", "verb", "undone"} & set(found):
        out.append("an order of the parts ('the stem first, then the foot') or a limit ('the human places at most "
                   "3 blocks')")
    if "gridsize" in found:
        out.append(f"the {glyph} on the grid I have (its size is the world's, set outside the mission: for example "
                   "'tessera plan --grid 10x10', or the service's world; if it is that size already, leave the size "
                   "out)")
    if "exact" in found:
        out.append("an exact count for one of them ('the robot places exactly 3 blocks')")
    if "omitted" in found:
        out.append(f"the whole {glyph} ('Build the {glyph}': I place every block of the glyph; I can't leave a part "
                   "out)")
    if "colours" in found:
        out.append("blocks of one colour ('all in red') or colours by part ('the corners in blue, the rest in red')")
    if "spacing" in found and "count" not in found:
        out.append("a distance between the person and the robot ('keep 2 cells between the robot and the person'); "
                   f"the blocks of the {glyph} themselves always touch")
    if "listed" in found and not agent:
        out.append("an order of the parts ('the stem first, then the foot'), who places them ('the robot places the "
                   "stem'), or their colour ('the stem in red')")
    if "glyph" in found and not {"style", "reference"} & set(found):
        g = found["glyph"]
        shown = g.said or (LETTER_NAMES[g.norm] if g.norm in LETTER_NAMES and not g.upper else g.text)  # 'eye': I
        ask = f"'Build the letter {shown}'" if len(shown) == 1 else f"'Spell {shown}'"
        out.append(f"to build {shown} ({ask})" if found["glyph"].norm not in GLYPH_PRONOUNS else
                   f"the {glyph} as I build it, from the blocks as they are")
    if n is not None and not out:
        out.append(f"a number of blocks for someone ('the human places at most {n} blocks') or a time ('within "
                   f"{n} seconds')")
    if "correction" in found:
        out.append("to take back what you said before it")
    if "negated" in found:
        out.append(f"the opposite of what I read there (I read it without the '{found['negated'].text}'; say what "
                   "you want instead, for example 'all in blue' or 'the robot never places the corners')")
    return out or ["one of the rules I can read ('only the robot', 'the human places the corners')"]


def kind_said(kind: str) -> str:
    return "the robot" if kind == "manipulator" else "the human"


def absence_question(r: Reading, kind: str, absence: str, said: str) -> str:
    """The question a request gets that gives work to an agent said to be out ('The robot is broken today, build a 7
    with the robot'): which of the two statements holds is the writer's to say."""
    other = kind_said("human" if kind == "manipulator" else "manipulator")
    glyph = r.goal_text or "glyph"
    return (f"You said '{absence}', but '{said}' gives {kind_said(kind)} work. Did you mean that {other} builds the "
            f"{glyph} alone ('only {other}'), or is {kind_said(kind)} working today after all (leave out "
            f"'{absence}')?")


def _question(span: str, found: dict[str, Word], r: Reading) -> str:
    if "name" in found:
        name = found["name"].text
        return (f"Who is '{name}' in '{span}': the human or the robot? Say it as one of them, for example 'the human "
                "does the corners'.")
    if "clock" in found:
        return CLOCK_QUESTION.format(said=span)
    out = next((a for a in r.absent if "agent" in found and a[0] == _KINDS.get(found["agent"].concept)), None)
    if out is not None:  # "The robot is broken today, build a 7 with the robot": which of the two holds?
        return absence_question(r, out[0], out[1], span)
    readings = _readings(found, r)
    if "chosen" in found and found["chosen"].pos >= 2 and found["chosen"].concept is C.WANT:
        k = found["chosen"].pos - 2  # "the part he likes": the part with its article, to the wish
        k -= 1 if k > 0 and r.words[k - 1].concept is C.DET else 0
        span = r.text[r.words[k].start:found["chosen"].end]
    shown = span if len(span) <= 80 else span[:77] + "..."
    return (f"I'm not sure what '{shown}' asks of the plan. Did you mean {', or '.join(readings[:2])}? Say it in "
            "other words, or leave it out.")


def _words_of(r: Reading, span: str) -> list[Word]:
    if span.startswith("I can't understand '") and span.endswith("'"):
        span = span[len("I can't understand '"):-1]
    at = r.text.find(span)
    if at < 0:  # the refusal quotes a hyphen as a space ("a mirror image F" of "a mirror-image F")
        at = r.text.replace("-", " ").find(span.replace("-", " "))
    if at < 0:
        return []
    return [w for w in r.words if at <= w.start and w.end <= at + len(span)]


def _sentence(r: Reading, run: list[Word], to_its_end: bool = False) -> list[Word]:
    """The words of the run's sentence, from its start (after the last full stop, '?', '!' or ';') to the run's end
    (`to_its_end`: to the end of its statement, the next mark)."""
    k = run[0].pos
    while k > 0 and k > run[0].pos - _SENTENCE and not (r.words[k - 1].is_mark and r.words[k - 1].norm in ".;!?\n"):
        k -= 1  # (a bounded look back: linear in the mission)
    end = run[-1].pos
    while to_its_end and end + 1 < len(r.words) and end < run[-1].pos + _SENTENCE and not r.words[end + 1].is_mark \
            and r.words[end + 1].concept is not C.AND and r.words[end + 1].norm not in CLAUSE_BREAKS:
        end += 1  # "Human he is tired today": the statement the agent opens
    return [w for w in r.words[k:end + 1] if not w.is_mark]


_SENTENCE = 40  # how far back a run's sentence may start
_ASKING = (C.DO, C.GIVE, C.KEEP, C.LET, C.USE, C.BUILD, C.PASSIVE, C.WANT)


def _story(r: Reading, run: list[Word]) -> bool:
    """A statement that tells rather than asks, with nothing in it a rule could take (a count of blocks, a colour,
    a limit, a correction): its subject someone who is not an agent ("Two of us are at the table today", "we
    finally have both the arm and the new operator set up", "my students are learning how robots and people
    share work"), a greeting that names the team ("yo robot + human team"), a team said as it is ("two people and
    a robot today"), or an agent described, not asked anything ("the arm is a bit slow after the update", "the
    person at the table is new"). Context (context.py) claimed most stories before; these name what the mission
    names."""
    if any(w.concept in (C.COLOUR, C.LIMIT, C.FEWER, C.ATLEAST, C.CORRECT) or w.concept is C.NUMBER
           and w.norm not in ("one", "two", "2") for w in run):
        return False
    sentence = _sentence(r, run, to_its_end=True)
    content = [w for w in sentence if w.concept not in (C.FILLER, C.STOP, C.AND, C.THEN) or w.norm in GREETINGS]
    if not content:
        return False
    first = content[0]
    nxt = content[1] if len(content) > 1 else None
    if first.norm in GREETINGS or past(run):
        return True  # a greeting, or what happened ("the last group of students left the grid a mess")
    if first.norm in TELLERS or first.norm in STORY_OWNERS or first.concept is C.NUMBER and nxt is not None and (
            nxt.concept in (C.OF, C.HUMAN, C.ROBOT)):
        # a statement of the writer's or the team's, not a request ("we need ..." asks, so does "they should place");
        # a modal in a question reported ("he keeps asking what the robot can do") asks nothing of us
        return not any(w.concept is C.WANT or w.concept is C.MODAL for w in _before_wh(sentence))
    k = 1 if first.concept in (C.HUMAN, C.ROBOT) else 2 if nxt is not None and first.concept is C.DET and \
        nxt.concept in (C.HUMAN, C.ROBOT) else 0
    if not k:
        return False
    if any(w.used and w.pos < run[0].pos for w in sentence[k:]):
        return False  # "The robot is broken today, build a 7 with the robot": the run is in the request read after
        # the statement, not in the statement about the agent
    if k < len(content) and content[k].norm in SUBJECT_PRONOUNS:
        k += 1  # "Human he is tired today": the subject said again, as some languages do
    rest = content[k:]
    j = 0
    while j < len(rest) and j < 4 and rest[j].concept in (C.PREP, C.DET, C.UNKNOWN, C.OF, C.FROM):
        j += 1  # "the person at the table is new", "a colleague from accounting is visiting"
    return j < len(rest) and (rest[j].concept is C.BE or rest[j].norm in ("has", "had", "have", "got", "seems", "looks")) \
        and not any(w.concept in (*_ASKING, C.NEG) and not w.used for w in rest[j + 1:])


def _before_wh(content: list[Word]) -> list[Word]:
    """The words before a question word ('he keeps asking what the robot can do': what follows is reported)."""
    k = next((n for n, w in enumerate(content) if n > 0 and w.norm in WH_WORDS), len(content))
    return content[:k]


def unclaimed_meaning(r: Reading, runs: list[list[Word]]) -> None:
    """Ask back the first unclaimed run (or refused span) that speaks of the mission."""
    for problem in list(r.problems):
        words = _words_of(r, problem)
        found = about(words, r.goal_text, r.words, strict=False)
        if found:
            r.problems.remove(problem)
            r.ask(_question(span_text(r.text, words) or problem, found, r))
    colourful = next((w for w in r.words if w.norm in COLOURFUL_WORDS), None)
    if colourful is not None and not r.blocks and r.goal_text is not None:
        # "Make a colourful H": colours wished for, none named (no colour rule: the blocks come as they lie)
        r.ask(f"Which colours should the {r.goal_text} be ('{colourful.text}')? I build with the colours you name: "
              f"for example 'in red with blue corners' or 'the top row in blue, the rest in red'.")
        return
    painted = _painted(r)
    if painted is not None:
        r.ask(_question(_quoted(r, [painted], {"painted": painted}), {"painted": painted}, r))
        return
    for run in runs if r.goal_text is not None else []:  # with no goal, what to build is asked first
        if _wish(r, run) and not any(_chosen_part(w, r.words) for w in run):
            continue  # (but "the bit she prefers" is no wish of the writer's: a part left to someone's choice)
        parts = _bare_parts(r, run)
        if parts:
            found = {"listed": next(w for w in parts if w.concept is C.PART)}
            r.ask(_question(span_text(r.text, parts), found, r))
            return
        for piece in _pieces(run):
            found = about(piece, r.goal_text, r.words)
            if found and not _story(r, piece):
                r.ask(_question(_quoted(r, run, found), found, r))
                return


def _painted(r: Reading) -> Word | None:
    """'Paint the letter T on the table': a verb that changes or coats (lexicon CHANGE_VERBS) read as the build,
    with no colour and no blocks said anywhere, asks for paint, not blocks ('paint the foot red' is a colour,
    'paint an S with the blocks' is blocks)."""
    if r.goal_text is None:
        return None
    verb = next((w for w in r.words if w.concept is C.BUILD and w.norm in CHANGE_VERBS), None)
    if verb is None or any(w.concept is C.COLOUR or w.norm.rsplit(" ", 1)[-1] in BLOCK_NOUNS for w in r.words):
        return None
    return verb


def _quoted(r: Reading, run: list[Word], found: dict[str, Word]) -> str:
    """The words to quote: the run with its article, to the end of its statement ("the robot zorbs on the
    left")."""
    first = r.words[run[0].pos - 1] if run[0].pos > 0 else None
    start = first.start if first is not None and not first.used and first.concept is C.DET else run[0].start
    lead = r.words[first.pos - 1] if first is not None and first.concept is C.DET and first.pos > 0 else None
    if lead is not None and not lead.used and lead.concept in (C.WITH, C.USE) and not lead.is_mark:
        start = lead.start  # "with the robot": the preposition that says what the agent is for
    end = run[-1].pos
    while end + 1 < len(r.words) and not (r.words[end + 1].is_mark and r.words[end + 1].norm in ".;!?,") \
            and not (r.words[end + 1].concept is C.AND and end + 2 < len(r.words) and r.words[end + 2].used):
        end += 1  # to the end of its statement: "the robot zorbs on the left", "frobnicate the corners red" (not the
        # request read after an 'and': "use the forklift to bring the blocks over and build an E")
    return r.text[start:r.words[end].end]


def _pieces(run: list[Word]) -> list[list[Word]]:
    """A run cut at its 'and's: each statement of it judged on its own ("the arm is due for maintenance and we
    want ...")."""
    out: list[list[Word]] = [[]]
    for w in run:
        if w.concept is C.AND and not w.is_mark and w.norm == "and" and out[-1]:
            out.append([])
        else:
            out[-1].append(w)
    return [p for p in out if p]


def _wish(r: Reading, run: list[Word]) -> bool:
    """'I'd rather the arm stayed away from the front edge': a preference the rules cannot read is listed, a
    wish the plan may miss (it says so by listing it), not a request planned past."""
    return any(w.norm in ("rather", "prefer", "preferably", "ideally") for w in _sentence(r, run))


def meaningful(r: Reading) -> list[str]:
    """The spans a reading lists as ignored that speak of the mission (what the benchmark counts as planned
    past: none, when the gate holds)."""
    out = []
    for phrase in r.ignored:
        words = _words_of(r, phrase)
        if words and not _wish(r, words) and any(about(p, r.goal_text, r.words) and not _story(r, p)
                                                 for p in _pieces(words)):
            out.append(phrase)
    return out
