"""A part said to be both agents' or either's: 'both place the corners', 'the human and the robot do the top bar',
'the robot places any of the corners'.

Each names who may place a part without saying who places which block of it: shared between the two (each some
of it), or left to either (no rule), or the part given to the agent named. No reading is clearly meant, so the
statement is asked back, quoting it and offering the phrasings the grammar reads; it is never planned past.
"""

from __future__ import annotations

from .clauses import span_text
from .lexicon import BLOCK_NOUNS, SHARED_SUBJECTS, SHARED_WORDS, STORY_OWNERS, C
from .reading import Reading
from .table import Example, document
from .tokens import Word

__all__ = ["shared_parts"]

document(
    "shared parts",
    "who",
    "both place the corners, each of them does the top bar, the human and the robot place the corners, the robot "
    "places any of the corners, the robot can place any block",
    "who places which blocks of the part is asked back, quoting the statement and offering the phrasings read "
    "('the human places the top corners and the robot the bottom corners'), or leaving it out",
    Example("Build an H; both place the corners", asks="Who places which of the corners ('both place the corners')"),
    Example("Build an H, the robot places any of the corners", asks="Do you mean that the robot places the corners"),
    Example("Build an H, the robot must not place any of the top row", ("build the letter H", "the robot never places the top row")),
)

_PART_CONCEPTS = (C.PART, C.CORNER_POS, C.CROSS, C.ORIENT)
_VERBS = (C.DO, C.BUILD)
_ENDS = ".;!?,"
_SUBJECT_WORDS = (C.DET, C.ALL, C.PRON, C.OF, C.NUMBER, C.MODAL, C.FILLER, C.STOP, C.AND, C.HUMAN, C.ROBOT, C.TEAM)


def shared_parts(r: Reading) -> None:
    """Ask back the first statement that gives a part to both agents, or to either, or 'any of' a part to one."""
    for statement in _statements(r.words):
        if _part_shared(statement):
            said = span_text(r.text, [w for w in statement if not w.is_mark])
            r.ask(
                f"Who places which blocks ('{said}')? Say how they share it, for example 'the human places the top "
                "corners and the robot the bottom corners', or leave it out and either may place any of it."
            )
            return
        verb = next((k for k, w in enumerate(statement) if w.concept in _VERBS and not w.used), None)
        if verb is None or verb == 0:
            continue
        part = _part_after(statement, verb)
        agent = next((w for w in statement[:verb] if w.concept in (C.HUMAN, C.ROBOT)), None)
        if part is None and agent is not None and _any_block(statement, verb) and not any(w.concept is C.NEG for w in statement):
            # "the robot can place any block": every block for it, or a choice it may make beside the other agent?
            who = f"the {agent.text.lower()}"
            said = span_text(r.text, [w for w in statement if not w.is_mark])
            r.ask(
                f"Do you mean that {who} places every block ('only {who}'), or that it may place any of them and the "
                f"other agent the rest (leave it out)? ('{said}')"
            )
            return
        if part is None:
            continue
        subject = statement[:verb]
        said = span_text(r.text, [w for w in statement if not w.is_mark])
        end = part
        while end < len(statement) and statement[end].concept in (C.DET, C.ALL, C.OF, C.POS, C.AND, *_PART_CONCEPTS):
            end += 1
        what = span_text(r.text, statement[part:end])
        if _both(subject):
            r.ask(
                f"Who places which of {what} ('{said}')? Say how they share it, for example 'the human places the top "
                "corners and the robot the bottom corners', or leave it out and either may place any of it."
            )
            return
        any_at = next((k for k, w in enumerate(statement[verb + 1 : end]) if w.norm == "any"), None)  # (not "in any order")
        agent = next((w for w in subject if w.concept in (C.HUMAN, C.ROBOT)), None)
        if any_at is not None and agent is not None and not any(w.concept is C.NEG for w in statement):
            who = f"the {agent.text.lower()}" if agent.kind == "word" else agent.text
            named = span_text(r.text, [w for w in statement[part:end] if w.norm not in ("of", "any")]).removeprefix("the ")
            named = named if named.endswith("s") else named + "s"  # "any corner": one of the corners
            r.ask(
                f"Do you mean that {who} places the {named} ('{who} places the {named}'), or that it may place any of "
                f"them and the other agent the rest (leave it out)? ('{said}')"
            )
            return


def _any_block(statement: list[Word], verb: int) -> bool:
    """'any block', 'any of the blocks', 'any blocks it can reach' right after the verb."""
    k = verb + 1
    while k < len(statement) and k <= verb + 2 and statement[k].concept in (C.MODAL, C.ONLY):
        k += 1
    if k >= len(statement) or statement[k].norm != "any":
        return False
    rest = [w.norm for w in statement[k + 1 : k + 4] if w.concept not in (C.DET, C.OF)]
    return bool(rest) and rest[0].rsplit(" ", 1)[-1] in BLOCK_NOUNS


def _part_shared(statement: list[Word]) -> bool:
    """'the corners are shared', 'the top bar is split between them', 'the corners are done by both': a part, then
    'is', then a word of sharing, or 'by' and both or either."""
    k = 0
    while k < len(statement) and statement[k].concept in (C.DET, C.ALL, C.POS):
        k += 1
    if k >= len(statement) or statement[k].concept not in _PART_CONCEPTS or statement[k].value in ("cell", "part"):
        return False
    rest = statement[k + 1 :]
    if not rest or rest[0].concept is not C.BE:
        return False
    said = [w.norm for w in rest[1:5]]
    return any(n in SHARED_WORDS for n in said) or "by" in said and any(n in SHARED_SUBJECTS for n in said)


def _statements(words: list[Word]) -> list[list[Word]]:
    out: list[list[Word]] = [[]]
    for w in words:
        if w.is_mark and w.norm in _ENDS or w.norm in (";",):
            out.append([])
        else:
            out[-1].append(w)
    return [s for s in out if s]


def _part_after(statement: list[Word], verb: int) -> int | None:
    """Where the part after the verb starts (its article), or None when no part is named there."""
    k = verb + 1
    while k < len(statement) and (statement[k].concept in (C.DET, C.OF, C.ALL) or statement[k].norm == "any"):
        k += 1
    if (
        k < len(statement)
        and statement[k].concept in _PART_CONCEPTS
        and statement[k].value not in ("cell", "part")
        and not statement[k].used
        or k < len(statement)
        and statement[k].concept is C.POS
        and k + 1 < len(statement)
        and statement[k + 1].concept in _PART_CONCEPTS
    ):
        start = verb + 1
        while start < k and statement[start].concept is not C.DET:
            start += 1
        return start if start < k else k
    return None


def _both(subject: list[Word]) -> bool:
    """'both', 'they both', 'each of them', 'either', 'the two of them', 'the human and the robot' as the subject."""
    if any(w.concept not in _SUBJECT_WORDS or w.norm in STORY_OWNERS for w in subject if not w.is_mark):
        return False  # ("my kids both place the corners when we play": people of a story, no agents)
    words = [w for w in subject if w.concept not in (C.MODAL, C.AND) or w.norm == "and"]
    if any(w.norm in SHARED_SUBJECTS for w in words) and not any(w.concept in (C.HUMAN, C.ROBOT) for w in words):
        return True
    kinds = {w.concept for w in words if w.concept in (C.HUMAN, C.ROBOT)}
    return len(kinds) == 2 and any(w.norm == "and" for w in words)
