"""The goal: which letter, digit or word to build, found before anything else (the other rules
refer to it: "the top of the T", "the O and the K").

Strong evidence names the kind of thing or follows a building verb: "the letter L", "the number
nine", "the word HI", "build an H", "spell hello", "make a 7". Weak evidence is a lone letter
after an article ("an H, please"); it counts only when nothing stronger is there. A count is
never a digit: "three" in "the three bars" or "with three robots" is followed by its noun.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .lexicon import (
    CAPITAL_WORDS,
    CASE_NOUNS,
    DRAWING_STYLES,
    GOAL_LABELS,
    LOWER_CASE_WORDS,
    MADE_WORDS,
    MARK_FRONT_PLACES,
    MARK_JOINERS,
    MARK_PLACES,
    NAME_POSSESSIVES,
    NAMED_MARKS,
    NUMBER_WORDS,
    PASSIVE_AUX,
    RECIPIENTS,
    TEAM_NOUNS,
    WHOLE_WORDS,
    C,
)
from .tokens import SEPARATORS, Word

__all__ = ["GoalFinding", "Question", "find_goal", "lower_case", "named_marks"]

_SKIP_BEFORE_OBJECT = (C.DET, C.FILLER, C.BIG, C.SMALL, C.TALL, C.COLOUR, C.ME, C.STOP, C.TIMES, C.SCALE,
                      C.ONLY)  # ("the robot makes alone the letter T": the word order of some languages)
_COUNTED = (C.PART, C.HUMAN, C.ROBOT, C.UNIT_CELL, C.UNIT_TIME, C.POS, C.ORIENT, C.CROSS, C.LETTER, C.DIGIT)
MAX_TEXT = 16
WHAT = ("What should I build? I can build a letter (A-Z), a digit (0-9) or a short word, "
        "for example 'Build the letter L' or 'Spell HI'.")
WHICH = {
    C.LETTER: "Which letter should I build? Any of A-Z, for example 'Build the letter L'.",
    C.DIGIT: "Which digit should I build? Any of 0-9, for example 'Build the number 7'.",
    C.WORD: "Which word should I spell? For example 'Spell HI'.",
}


@dataclass(frozen=True)
class Question:
    text: str


@dataclass
class GoalFinding:
    text: str | None = None
    question: str | None = None
    problems: list[str] = field(default_factory=list)  # "make coffee": a verb whose object is unknown
    too_long: str | None = None
    verbs: list[Word] = field(default_factory=list)    # the building verbs (the subject of one builds it)
    asked: list[Word] = field(default_factory=list)    # "build me a letter": the words the question is about
    read_as: dict[str, str] = field(default_factory=dict)  # "build it": 'it' read as the glyph a story named
    miscounted: str | None = None  # "Build 3 letters H and I": the question a count that is not the glyphs' gets


def _caps(text: str) -> str:
    """Capitals, except for characters whose capital is not one character ('ß'): kept as typed, to
    be refused as not drawable."""
    return "".join(c.upper() if len(c.upper()) == 1 else c for c in text)


def _glyphs(w: Word) -> str:
    """What a word names to build: a letter said by its name is that letter ("el": L)."""
    return w.said or _caps(w.text)


def _next(words: list[Word], i: int, skip: tuple[C, ...] = _SKIP_BEFORE_OBJECT) -> int:
    """The index of the next word at or after i that carries content (len(words) if none)."""
    n = len(words)
    while i < n and not words[i].is_mark and (words[i].concept in skip or words[i].norm in WHOLE_WORDS
                                              or words[i].norm in DRAWING_STYLES) \
            and not _glyph_token(words, i) \
            and not (words[i].upper and len(words[i].norm) > 1 and words[i].concept is C.FILLER):
        i += 1
    return i


def _glyph_token(words: list[Word], i: int) -> bool:
    """A lone letter or capital letter that cannot be the article or pronoun it resembles."""
    w = words[i]
    if not w.is_letter:
        return False
    if w.norm not in ("a", "i"):
        return True
    prev = words[i - 1] if i > 0 else None
    after_article = prev is not None and (prev.norm in ("an", "the", "a", "letter", "character")
                                          or prev.norm in CAPITAL_WORDS)  # "a lower case a"
    if after_article:
        return True
    nxt = words[i + 1] if i + 1 < len(words) else None
    return w.upper and (nxt is None or nxt.is_mark or nxt.concept in (C.FILLER, C.WITH, C.PREP, C.FOR, C.AND))


# "build the whole L", "the entire letter T": the goal, not a part of it
_NOT_A_WORD = (C.FOR, C.BY, C.ME, C.MODAL, C.BE, C.PRON)  # "a word for me", "a word that ...": no word named


def _lets(words: list[Word], i: int) -> list[Word]:
    return [words[i - 1]] if i > 0 and words[i - 1].norm in ("let's", "lets") else []


def _shape_after(words: list[Word], i: int) -> list[Word]:
    """'-shaped figure', 'shape', 'built': words that only say the goal is a shape to make."""
    out = []
    while i < len(words) and len(out) < 3 and (words[i].concept in (C.SHAPE, C.VAGUE) or (
            words[i].norm in MADE_WORDS and not (i + 1 < len(words) and words[i + 1].concept in (C.OF, C.AWAY)))) \
            and not words[i].used:
        out.append(words[i])
        i += 1
    return out


def _end_of_clause(words: list[Word], i: int) -> bool:
    return i >= len(words) or (words[i].is_mark and words[i].norm in SEPARATORS | {","})


def _letters(words: list[Word], i: int) -> tuple[str, int]:
    """'H and I', 'H, I' after 'the letters': the letters in order and the index after them."""
    text, j = "", i
    while j < len(words) and (words[j].is_letter or (words[j].upper and len(words[j].norm) == 1)):
        text += _glyphs(words[j])
        k = j + 1
        if k < len(words) and words[k].concept is C.AND and k + 1 < len(words) and words[k + 1].is_letter \
                and _lone(words, k + 1):
            j = k + 1
            continue
        j = k
        break
    return text, j


def _lone(words: list[Word], i: int) -> bool:
    """A letter that cannot be the word 'I' or 'a' starting a statement: "H and I", "H and I side by side",
    but not "the letter U and I promised her one"."""
    if words[i].norm not in ("a", "i"):
        return True
    nxt = words[i + 1] if i + 1 < len(words) else None
    return nxt is None or nxt.is_mark or nxt.concept in (C.JOINED, C.FILLER)


def _digits_after_noun(words: list[Word], j: int) -> str | None:
    w = words[j]
    if w.concept is C.NUMBER and isinstance(w.value, int) and w.kind in ("number", "word") and w.value >= 0:
        return str(w.value)
    if w.kind == "number" and isinstance(w.value, int):
        return str(w.value)  # negative: "-5" is drawn as '-' and '5'
    return None


def _named(words: list[Word], i: int, found: GoalFinding) -> tuple[str | None, list[Word]]:
    """The goal after a noun at i: the letter L, the number nine, the word 'ok'."""
    noun = words[i]
    prev = words[i - 1] if i > 0 else None
    if prev is not None and (prev.concept in (C.ORDINAL, C.FIRST, C.LAST, C.ALL) or prev.norm in ("each", "every")) \
            and prev.norm not in WHOLE_WORDS:
        return None, []  # "the first letter", "each letter": a part of a word
    if prev is not None and prev.norm in ("which", "what") and noun.concept in WHICH and not found.question \
            and (i < 2 or words[i - 2].is_mark or words[i - 2].concept in (C.AND, C.FILLER)):
        # "Which letter would look best?", "what word do you think fits?": a question that asks me to choose
        end = i + 1
        while end < len(words) and end < i + 12 and not (words[end].is_mark and words[end].norm in ".?!;\n"):
            end += 1
        said = " ".join(w.text for w in words[i - 1:end] if not w.is_mark)
        asked, offer = WHICH[noun.concept].split("? ", 1)
        found.question = f"{asked}? I can't choose for you ('{said}'); {offer[:1].lower()}{offer[1:]}"
        found.asked = words[i - 1:end]
        return None, []
    j = i + 1
    if j < len(words) and words[j].norm in ("called", "named", "of") and noun.concept is not C.DIGIT:
        if words[j].norm == "of":
            return None, []
        j += 1
    if j < len(words) and words[j].norm in ("of",):
        return None, []
    before = _glyph_before_noun(words, i)
    if before is not None:
        return before
    if j >= len(words):
        if noun.concept in WHICH and not found.question:
            found.question, found.asked = WHICH[noun.concept], [*_verb_before(words, i), noun]
        return None, []
    j = _named_as(words, j, noun)  # "spell my name: ANA", "the word is HI", "The letter is H", "the digit will be 7"
    w = words[j]
    if _owned(words, i) and not (w.upper or w.kind == "quote"):
        return None, []  # "her name starts with an E", "our team name starts with ...": someone's name, no word to spell
    noun_and_verb = [*_verb_before(words, i), noun]
    if w.kind == "quote":
        return str(w.value).upper(), [*noun_and_verb, w]
    if noun.concept is C.LETTER:
        if w.is_letter or (w.upper and len(w.norm) == 1):
            text, end = _letters(words, j)
            # "two letters: H and I": the count of the letters said is theirs
            return text, [*_counted(prev, noun, text, len(text), found), *noun_and_verb, *words[j:end]]
        if w.upper and w.norm.isalnum() and noun.norm.endswith("s"):
            text = _glyphs(w)  # "the 5 letters HELLO"
            return text, [*_counted(prev, noun, text, len(text), found), *noun_and_verb, w]
        if w.kind == "number" and isinstance(w.value, int) and 0 <= w.value <= 9:
            return str(w.value), [*noun_and_verb, w]  # "letter 7": a digit, whatever its noun
    elif noun.concept is C.DIGIT:
        digits = _digits_after_noun(words, j)
        if digits is not None and noun.norm.endswith("s"):
            # "the digits 1 and 0 next to each other", "the two digits 4 and 2": each digit listed, as one number
            listed, k = [w], j + 1
            while k + 1 < len(words) and words[k].concept is C.AND and not words[k].used \
                    and (more := _digits_after_noun(words, k + 1)) is not None and len(more) == 1:
                digits += more
                listed += [words[k], words[k + 1]]
                k += 2
            return digits, [*_counted(prev, noun, digits, len(digits), found), *noun_and_verb, *listed]
        if digits is not None:
            return digits, [*noun_and_verb, w]
    elif noun.concept is C.WORD and not w.is_mark and noun.norm.endswith("s") and len(run := _words_listed(words, j)) > 1:
        # "the two words HI and LO": each word, a space between
        n_words = sum(1 for x in run if x.concept not in (C.AND, C.THEN))
        text = " ".join(_glyphs(x) for x in run if x.concept not in (C.AND, C.THEN))
        return text, [*_counted(prev, noun, text, n_words, found), *noun_and_verb, *run]
    elif noun.concept is C.WORD and not w.is_mark and (w.concept not in (C.VAGUE, C.DET, C.OF, *_NOT_A_WORD)
                                                       or w.upper and len(w.norm) > 1 and w.kind == "word") \
            and (w.upper or not (prev is not None and prev.norm in ("a", "an") and w.concept is not C.UNKNOWN)):
        # "spell the word hello", "a word HI", "the word IT"; but "spell a word for me" names no word
        return _glyphs(w), [*_counted(prev, noun, _glyphs(w), 1, found), *noun_and_verb, w]
    if noun.concept in WHICH and not found.question and (w.is_mark or w.concept in (C.FILLER, C.VAGUE, C.STOP,
                                                                                     C.WITH, C.PREP, C.AND,
                                                                                     *_NOT_A_WORD)):
        found.question, found.asked = WHICH[noun.concept], [*_verb_before(words, i), noun]
    return None, []


def _glyph_before_noun(words: list[Word], i: int) -> tuple[str, list[Word]] | None:
    """'E letter, ...', 'make 7 digit please': the glyph said before its noun, as learners and terse messages
    order them, with nothing after the noun that could be the glyph instead (the glyph and its words; None if not)."""
    noun = words[i]
    if noun.concept not in (C.LETTER, C.DIGIT) or noun.norm.endswith("s") or i == 0:
        return None
    prev = words[i - 1]
    nxt = words[i + 1] if i + 1 < len(words) else None
    if prev.used or not (nxt is None or nxt.is_mark or nxt.concept in (C.FILLER, C.PREP, C.WITH)):
        return None
    opens = i == 1 or words[i - 2].is_mark or words[i - 2].concept in (C.DET, C.BUILD, C.WANT) and not words[i - 2].used
    if not opens:
        return None
    if noun.concept is C.LETTER and prev.is_letter and prev.upper and len(prev.norm) == 1:
        return prev.norm.upper(), [*_verb_before(words, i - 1), prev, noun]
    if noun.concept is C.DIGIT and prev.kind == "number" and isinstance(prev.value, int) and 0 <= prev.value <= 9:
        return str(prev.value), [*_verb_before(words, i - 1), prev, noun]
    return None


def _counted(prev: Word | None, noun: Word, text: str, n: int, found: GoalFinding) -> list[Word]:
    """The count said before a plural glyph noun ('two letters: H and I', 'the 3 digits 1, 2 and 3'): claimed when it
    counts the glyphs named; when it does not ('Build 3 letters H and I'), which of the two was meant is asked (the
    count is never dropped in silence)."""
    if prev is None or prev.concept is not C.NUMBER or prev.used or not noun.norm.endswith("s") \
            or not isinstance(prev.value, (int, float)) or prev.value != int(prev.value):
        return []
    if int(prev.value) == n:
        return [prev] if n > 1 else []
    each = text.split() if noun.concept is C.WORD else list(text.replace(" ", ""))
    named = ", ".join(each[:-1]) + f" and {each[-1]}" if len(each) > 1 else each[0]
    found.miscounted = (f"You said {prev.text} {noun.text} but named {n}: {named}. Should I build "
                      f"{_what(text)} ('{'Spell' if len(text) > 1 else 'Build'} {text}'), or which {noun.text} did "
                      "you mean?")
    return [prev]


_NAMED_AS = (("is",), ("'s",), ("will", "be"), ("should", "be"), ("must", "be"), ("shall", "be"), ("would", "be"),
             ("is", "going", "to", "be"), ("=",))


def _owned(words: list[Word], i: int) -> bool:
    """'her name', 'the client's name', 'our team name', 'my company's brand name': the noun at i is someone's, its
    owner said before it (a noun or two of its own between)."""
    k = i - 1
    while k >= 0 and k >= i - 3 and words[k].concept in (C.UNKNOWN, C.FILLER, C.TEAM) and not words[k].is_letter \
            and not words[k].norm.endswith("'s"):
        k -= 1  # ("our team name": the team's)
    return k >= 0 and (words[k].norm in NAME_POSSESSIVES or words[k].norm.endswith("'s") and not words[k].is_mark)


def _named_as(words: list[Word], j: int, noun: Word) -> int:
    """Past the words that say what the noun is ("the letter is H", "The letter should be H", "the word: HI"): where
    the glyph named then stands (j itself when none; a letter or a digit is named so only when one follows)."""
    if j + 1 >= len(words):
        return j
    if words[j].is_mark and words[j].norm == ":" and noun.concept is C.WORD:
        return j + 1
    if words[j].is_mark and words[j].norm == "," and noun.concept is C.WORD and noun.norm.endswith("s") \
            and words[j + 1].upper and words[j + 1].kind == "word" and len(words[j + 1].norm) > 1:
        return j + 1  # "write two words, OK and then GO"
    if words[j].is_mark and words[j].norm == ":" and noun.concept is C.LETTER and noun.norm.endswith("s") \
            and (words[j + 1].is_letter or words[j + 1].upper and len(words[j + 1].norm) == 1):
        return j + 1  # "two letters: H and I, next to each other"
    for said in _NAMED_AS:
        k = j + len(said)
        if tuple(w.norm for w in words[j:k]) != said:
            continue
        if k + 1 < len(words) and words[k].norm in ("a", "an"):
            k += 1  # "The letter should be a K"
        w = words[k] if k < len(words) else None
        if w is not None and (noun.concept is C.WORD and w.norm not in ("a", "an") or w.is_letter
                              or w.upper and len(w.norm) == 1 or w.said is not None or w.kind == "quote"
                              or noun.concept is C.DIGIT and w.concept is C.NUMBER):
            return k
    return j


def _words_listed(words: list[Word], j: int) -> list[Word]:
    """'HI and LO', 'HI, LO and OK': words typed in capitals, listed (the 'and's between included)."""
    run: list[Word] = []
    while j < len(words) and len(run) < 2 * MAX_TEXT:
        w = words[j]
        if w.upper and w.kind == "word" and w.norm.isalnum() and len(w.norm) > 1 or w.kind == "quote":
            run.append(w)
        elif w.concept in (C.AND, C.THEN) and run and run[-1].concept not in (C.AND, C.THEN) \
                or w.concept is C.THEN and run and run[-1].concept is C.AND:
            run.append(w)  # "HI and LO", "OK and then GO", "OK, then GO"
        else:
            break
        j += 1
    while run and run[-1].concept in (C.AND, C.THEN):
        run.pop()
    return run


def _whole_after(words: list[Word], i: int) -> bool:
    """'handle the whole L', 'take care of the entire T': a verb of doing whose object is the whole goal."""
    j = i + 1
    while j < len(words) and j < i + 4 and words[j].norm in ("the", "of", "care"):
        j += 1
    return j < len(words) and words[j].norm in WHOLE_WORDS


def _verb_before(words: list[Word], i: int) -> list[Word]:
    """The building verb (and article) before a noun: "build the letter", "I want a digit"."""
    j = i - 1
    while j >= max(0, i - 4) and (words[j].concept in _SKIP_BEFORE_OBJECT or words[j].concept is C.NUMBER
                                  and words[i].norm.endswith("s")) and not words[j].is_mark:
        j -= 1  # (and the count of a plural noun: "write the two words")
    if j >= 0 and (words[j].concept in (C.BUILD, C.SPELL, C.WANT) or words[j].norm == "form") and not words[j].used:
        return words[j:i]
    return [w for w in words[max(0, j + 1):i] if w.concept is C.DET]


_POINTING = ("that", "this", "the", "which", "another", "other", "same", "each", "every", "that very")


def _object(words: list[Word], i: int, found: GoalFinding) -> tuple[str | None, list[Word]]:
    """The goal after a building verb at i: build an H, make a 7, spell hello, build "OK"."""
    verb = words[i]
    if verb.norm == "like" and i > 0 and not (words[i - 1].concept in (C.ME, C.PRON, C.MODAL, C.STOP, C.NEG)
                                              or words[i - 1].norm in ("'d", "d", "would", "i'd", "we'd")):
        return None, []  # "a 7 like the one on my whiteboard": 'like' compares, it asks for nothing
    start = i + 1
    if start + 1 < len(words) and words[start].norm in RECIPIENTS and words[start + 1].concept is C.DET:
        start += 1  # "build us an A", "make him a T": whom it is for, then the goal
    j = _next(words, start, (C.DET, C.ME, C.AWAY) if verb.concept is C.SPELL else _SKIP_BEFORE_OBJECT)
    if _end_of_clause(words, j):
        return None, []
    if words[j].concept is C.NUMBER and words[j].value == 1 and j + 1 < len(words) and (
            _glyph_token(words, j + 1) or words[j + 1].kind in ("number", "quote")):
        j += 1  # "I'd like one T", "build a single 7", "build one 'C' letter": the count of the glyph, not the digit 1
    w = words[j]
    # with its article, and the words that only say "a capital": "build me a capital"
    verb = [*_lets(words, i), verb, *(x for x in words[i + 1:j] if x.concept in (C.DET, C.ME) or x.norm in CAPITAL_WORDS
                                      or (x.pos == i + 1 and x.norm in RECIPIENTS)
                                      or (x.concept is C.NUMBER and x.value == 1)
                                      or x.norm in WHOLE_WORDS)]
    if w.concept in (C.LETTER, C.DIGIT, C.WORD) or w.concept is C.VAGUE:
        if w.concept is C.VAGUE and not found.question:
            found.question = WHICH[C.WORD] if verb[0].concept is C.SPELL else WHAT
            found.asked = [*verb, w]
        return None, []  # "build the letter L": the noun rule reads it
    if w.kind == "quote":
        return str(w.value).upper(), [*verb, w]
    if w.concept is C.NUMBER and j + 1 < len(words) and words[j + 1].concept in (C.LETTER, C.DIGIT, C.WORD):
        return None, []  # "write the two words HI and LO": the noun rule reads them
    if verb[0].concept is C.SPELL and not w.is_mark and w.kind in ("word", "number"):
        run = _capitals_after(words, j)
        if len(run) > 1:  # "Spell HI YO": every word typed in capitals is spelt, a space between words
            return " ".join(_glyphs(x) for x in run), [*verb, *run]
        listed = _words_listed(words, j) if w.upper and w.kind == "word" and len(w.norm) > 1 else []
        if any(x.concept in (C.AND, C.THEN) for x in listed):  # "Spell OK and then GO", "Spell HI and LO": both
            return " ".join(_glyphs(x) for x in listed if x.concept not in (C.AND, C.THEN)), [*verb, *listed]
        return _glyphs(w), [*verb, w]
    if _glyph_token(words, j):
        return _glyphs(w), [*verb, w, *_shape_after(words, j + 1)]
    if w.concept is C.NUMBER and w.norm in ("one", "ones") and words[j - 1].norm in _POINTING:
        return None, []  # "Build that one", "make the other one": a pronoun, not the digit 1
    if w.concept is C.NUMBER and w.kind != "cell":
        k = j + 1
        if k < len(words) and not words[k].used and words[k].concept in _COUNTED:
            return None, []  # "build three blocks", "make one L": a count
        if words[i].concept is C.DO and not any(x.concept is C.DET for x in words[i + 1:j]) and _agent_does(words, i):
            return None, []  # "the person can only do 2", "the robot places 3": how many, not the digit
        if isinstance(w.value, int) and w.value >= 0 and (w.kind == "number" or w.value <= 9) and " " not in w.norm:
            return str(w.value), [*verb, w]
        return None, []
    if w.upper and len(w.norm) > 1 and w.norm.isalnum() and w.concept in (C.UNKNOWN, C.FILLER):
        listed = _words_listed(words, j)
        if any(x.concept in (C.AND, C.THEN) for x in listed):  # "Build HI and HO": both words, as 'spell' reads them
            return " ".join(_glyphs(x) for x in listed if x.concept not in (C.AND, C.THEN)), [*verb, *listed]
        return _glyphs(w), [*verb, w]
    if w.norm in ("more", "fewer", "less", "most", "twice", "half"):
        return None, []  # "the robot must make more blocks than the human": how many, compared (compare.py)
    typo_for_a_thing = w.read_as is not None and words[j - 1].norm in ("a", "an") \
        and w.concept not in (C.LETTER, C.DIGIT, C.WORD, C.VAGUE, C.HUMAN, C.ROBOT)
    noun = _described_noun(words, j)
    named = words[noun.pos + 1] if noun is not None and noun.pos + 1 < len(words) else None
    if noun is not None and named is not None and not named.used and (named.is_letter and named.upper
                                                                     or noun.concept is C.DIGIT and named.kind == "number"
                                                                     and isinstance(named.value, int)):
        return _glyphs(named), [*verb, *words[j:noun.pos + 2]]  # "build our logo letter K": described, then named
    if noun is not None and verb[0].concept in (C.BUILD, C.SPELL) and not found.question:
        # "build our company logo letter", "make my favourite digit": a glyph's noun said with what describes it, and
        # no glyph named: which one is asked
        found.question, found.asked = WHICH[noun.concept], [*verb, *words[j:noun.pos + 1]]
        return None, []
    if verb[0].concept in (C.BUILD, C.SPELL) and (w.concept is C.UNKNOWN or typo_for_a_thing):
        end = j + 1
        while end < len(words) and end < j + 4 and not _end_of_clause(words, end) \
                and words[end].concept in (C.UNKNOWN, C.FILLER, C.STOP):
            end += 1
        found.problems.append(" ".join(x.text for x in words[i:end]))
    return None, []


def _described_noun(words: list[Word], j: int) -> Word | None:
    """A letter's, digit's or word's noun after up to three words that describe it (unknown words, a possessive:
    'our company logo letter', 'my favourite digit'), with no glyph after it; None when there is none."""
    k = j
    while k < len(words) and k < j + 4 and not words[k].is_mark and (
            words[k].concept in (C.UNKNOWN, C.DET) or words[k].norm in NAME_POSSESSIVES) and not words[k].upper:
        k += 1
    if k == j or k >= len(words) or words[k].concept not in (C.LETTER, C.DIGIT, C.WORD) or words[k].norm.endswith("s"):
        return None
    if not any(words[n].concept is C.UNKNOWN for n in range(j, k)):
        return None  # ("build the letter": the noun rule reads it)
    return words[k]


def _capitals_after(words: list[Word], j: int) -> list[Word]:
    """The words typed in capitals from j on, one after the other ("HI YO")."""
    run: list[Word] = []
    while j < len(words) and words[j].upper and words[j].kind == "word" and words[j].norm.isalnum() \
            and len(run) < MAX_TEXT:
        run.append(words[j])
        j += 1
    return run


def _agent_does(words: list[Word], i: int) -> bool:
    """Is the verb at i said of an agent ("the person can only do", "the robot may place")?"""
    k = i - 1
    while k >= max(0, i - 4) and words[k].concept in (C.MODAL, C.ONLY, C.BE, C.FILLER, C.STOP) and not words[k].is_mark:
        k -= 1
    return k >= 0 and words[k].concept in (C.HUMAN, C.ROBOT)


def _weak_digit(words: list[Word], i: int) -> tuple[str | None, list[Word]]:
    """A lone digit after an article, or alone in its clause: "a 3 in blue", "a seven", "7 please"."""
    w = words[i]
    if not (w.concept is C.NUMBER and isinstance(w.value, int) and 0 <= w.value <= 9 and w.kind in ("number", "word")
            and " " not in w.norm):
        return None, []  # "a couple of" is a count, not the digit 2
    nxt = words[i + 1] if i + 1 < len(words) else None
    after = words[i + 2] if i + 2 < len(words) else None
    # "7 🤖 only", "4 robot only": a digit opening the message, then one agent, singular, alone: the goal and who
    # builds it, no count of agents (seven robots are "7 robots")
    solo = (i == 0 or words[i - 1].is_mark and words[i - 1].norm in SEPARATORS) and nxt is not None \
        and nxt.concept in (C.HUMAN, C.ROBOT) and w.value != 1 and not nxt.norm.endswith("s") \
        and nxt.norm not in ("people", "men", "women", "staff") and after is not None and after.concept is C.ONLY
    if nxt is not None and not nxt.used and (nxt.concept in _COUNTED or nxt.norm in TEAM_NOUNS) and not solo \
            and not _place_follows(words, i):
        return None, []  # "a couple of blocks", "two robots", "2 agents min": a count
    k = i - 1
    while k >= max(0, i - 3) and words[k].concept in (C.BIG, C.SMALL, C.TALL, C.COLOUR) and not words[k].is_mark:
        k -= 1  # "a blue 7", "a big red 3"
    if k >= 0 and words[k].norm in ("a", "an"):
        return str(w.value), [words[k], w]
    prev = words[i - 1] if i > 0 else None
    if prev is not None and prev.norm == "the" and (made := _made(words, i + 1)):
        return str(w.value), [prev, w, *made]  # "so the 7 is built with the robot": the digit, built
    if _after_a_limit(words, i):
        return None, []  # "H (person cap: 4)", "robot max 5 ... make that 2": how many, not what
    listed = prev is not None and (prev.norm == "," and nxt is not None and nxt.concept is C.AND
                                   or prev.concept is C.AND and not prev.is_mark) \
        and i > 1 and words[i - 2].concept is C.NUMBER and words[i - 2].kind == "number"  # "1, 2 and 3"
    alone = (prev is None or prev.is_mark) and (nxt is None or nxt.is_mark or nxt.concept is C.FILLER) or solo \
        or listed and (nxt is None or nxt.is_mark or nxt.concept is C.AND)
    opens = (prev is None or prev.is_mark and prev.norm in SEPARATORS) and nxt is not None and not nxt.is_mark \
        and nxt.concept in _AFTER_HEAD  # "7 at the top, robot alone": a digit as the goal's noun phrase
    return (str(w.value), [w]) if (alone or opens) and w.kind == "number" else (None, [])


def _place_follows(words: list[Word], i: int) -> bool:
    """'7 top edge thx', '3 bottom left corner', '5 left side pls': a digit opening the message, then a side or a
    corner of the grid said bare, to the end of its clause (the place, not seven top blocks)."""
    if not (i == 0 or words[i - 1].is_mark and words[i - 1].norm in SEPARATORS):
        return False
    j = i + 1
    if j >= len(words) or words[j].concept not in (C.POS, C.CORNER_POS):
        return False
    named = words[j].concept is C.CORNER_POS
    j += 1
    if j < len(words) and words[j].concept is C.PART and words[j].value in ("side", "corner", "half") \
            and not words[j].norm.endswith("s"):
        named, j = True, j + 1
    while j < len(words) and words[j].concept is C.FILLER and not words[j].is_mark:
        j += 1  # "thx", "pls"
    return named and (j >= len(words) or words[j].is_mark)


def _made(words: list[Word], j: int) -> list[Word]:
    """'is built', 'should be made', 'gets built', 'needs to be assembled' after a glyph: the glyph said as the one
    built, in the passive (its words, the verb last; none when no verb of building follows)."""
    k = j
    while k < len(words) and k < j + 4 and not words[k].used and not words[k].is_mark and words[k].norm in PASSIVE_AUX:
        k += 1
    if k > j and k < len(words) and not words[k].used and words[k].concept is C.BUILD and words[k].norm.endswith(
            ("t", "ed", "de", "en", "wn")):
        return words[j:k + 1]
    return []


def _alone(words: list[Word], i: int) -> bool:
    """Does the word at i stand alone between marks (or the message's ends)?"""
    prev = words[i - 1] if i > 0 else None
    nxt = words[i + 1] if i + 1 < len(words) else None
    return (prev is None or prev.is_mark) and (nxt is None or nxt.is_mark)


def _after_a_limit(words: list[Word], i: int) -> bool:
    """A number after a limit word or an agent's label, marks between ("cap: 4", "human max 4 - no, 3")."""
    k = i - 1
    while k >= 0 and (words[k].is_mark or words[k].concept in (C.FILLER, C.STOP, C.CORRECT, C.NEG)) and k >= i - 5:
        k -= 1
    return k >= 0 and not words[k].is_mark and words[k].concept in (C.LIMIT, C.FEWER, C.ATLEAST, C.HUMAN, C.ROBOT)


def _weak(words: list[Word], i: int) -> tuple[str | None, list[Word]]:
    """A lone letter after an article, or alone in its clause: "an H, please", "L please"."""
    w = words[i]
    if w.concept is C.NUMBER:
        return _weak_digit(words, i)
    if not (w.is_letter and (w.upper or w.norm not in ("a", "i"))):
        return None, []
    prev = words[i - 1] if i > 0 else None
    k = i - 1
    while k >= max(0, i - 3) and (words[k].concept in (C.BIG, C.SMALL, C.TALL, C.COLOUR, C.FILLER)
                                  or words[k].norm in WHOLE_WORDS) and not words[k].is_mark:
        k -= 1  # "a big K", "a nice red T", "the whole E"
    whole = k >= 0 and words[k].norm == "the" and all(x.norm in WHOLE_WORDS for x in words[k + 1:i])
    if k >= 0 and k < i - 1 and (words[k].norm in ("an", "a") or whole):
        return _glyphs(w), [words[k], *(x for x in words[k + 1:i] if x.norm in WHOLE_WORDS), w,
                               *_shape_after(words, i + 1)]
    if prev is not None and (prev.norm in ("an", "a", "the") or w.upper and prev.concept is C.NUMBER
                             and prev.value == 1 and prev.kind == "word" and _lone(words, i)):
        # "an H", "One H please"; not "which one I will say you later", the person talking after 'one'
        made = _made(words, i + 1) if prev.norm == "the" else []  # "the H is built by the robot"
        return _glyphs(w), [prev, w, *_shape_after(words, i + 1), *made]
    if prev is not None and prev.concept is C.AND and prev.norm != "," and i > 1 and _glyph_token(words, i - 2):
        # "H and I": a second letter named like the first (a lone "I" or "A" only at the end of the clause)
        nxt = words[i + 1] if i + 1 < len(words) else None
        if w.norm not in ("a", "i") or nxt is None or nxt.is_mark or nxt.concept in (C.JOINED, C.FILLER):
            return _glyphs(w), [prev, w]
    nxt = words[i + 1] if i + 1 < len(words) else None
    if w.upper and prev is not None and prev.norm == "," and i > 1 and _glyph_token(words, i - 2) \
            and nxt is not None and nxt.concept is C.AND:
        return _glyphs(w), [w]  # "A, B and C": a letter in the middle of a list of letters
    alone = (prev is None or prev.is_mark) and (i + 1 >= len(words) or words[i + 1].is_mark
                                                 or words[i + 1].concept in (C.FILLER, C.SHAPE))
    owned = prev is not None and prev.concept is C.OF and i > 1 and words[i - 2].concept in (C.PART, C.REST, C.POS) \
        and w.upper and w.norm not in ("a", "i")  # "the rest of T", "the top of L": the goal, named as the parts' owner
    if alone and w.upper or owned or _heads_message(words, i):
        return _glyphs(w), [w]
    return None, []


# what may follow a glyph that opens a message as its noun phrase: "T in the top left", "T out of blue
# blocks", "T with the robot", "T built by the person", "T, all of it red", "T in the middle"
_AFTER_HEAD = (C.PREP, C.AWAY, C.WITH, C.WITHOUT, C.COLOUR, C.BY, C.ONLY, C.PASSIVE, C.BUILD, C.BIG, C.SMALL, C.TALL,
               C.WITHIN, C.CENTRED, C.CORNER_POS, C.POS, C.FAST, C.HUMAN, C.ROBOT)
# ... "H top left", "C asap", "X w/ both arms", "T top bar first", "H robot only"
_ADJECTIVES = (C.BIG, C.SMALL, C.TALL, C.COLOUR)


def _heads_message(words: list[Word], i: int) -> bool:
    """A capital letter (not the words 'A' or 'I') opening the message or a sentence, followed by what
    describes it, or after an adjective that opens it ("red X in the corner", "the biggest T you can do",
    "largest L possible"): the letter is the goal, said as a noun phrase with no verb."""
    w = words[i]
    if not w.upper:
        return False
    k = i - 1
    while k >= max(0, i - 4) and words[k].concept in _ADJECTIVES and not words[k].is_mark:
        k -= 1  # "red", "the biggest", "largest", "small blue"
    described = k < i - 1
    if w.norm in ("a", "i") and not described:
        return False  # the article, or the person talking; "the smallest A" is the letter
    if described and k >= 0 and words[k].norm == "the":
        k -= 1
    # a spaced dash after an opener opens the request too ("quick one - C on the left side plz")
    opens = k < 0 or words[k].is_mark and (words[k].norm in SEPARATORS or words[k].norm in ("-", "–", "—"))
    nxt = words[i + 1] if i + 1 < len(words) else None
    return opens and (described or nxt is not None and not nxt.is_mark and (nxt.concept in _AFTER_HEAD
                                                                            or nxt.norm in DRAWING_STYLES))


def _counted_glyph(words: list[Word], i: int) -> tuple[str, int, list[Word]] | None:
    """'two Ls', '2 T', 'a pair of Hs', 'three L's': a count of one glyph (the glyph, the count, the words)."""
    w = words[i]
    if not (w.concept is C.NUMBER and isinstance(w.value, int) and 2 <= w.value <= MAX_TEXT and w.kind != "cell"):
        return None
    nxt = words[i + 1] if i + 1 < len(words) else None
    plural = words[i + 2] if i + 2 < len(words) else None
    if nxt is not None and not nxt.used and nxt.kind == "number" and isinstance(nxt.value, int) \
            and 0 <= nxt.value <= 9 and len(nxt.text) == 1 and plural is not None and plural.text in ("s", "'s") \
            and plural.start == nxt.end:
        return nxt.text, w.value, [w, nxt, plural]  # "three 1s", "two 7's": the digit, its plural's -s joined to it
    if nxt is None or nxt.used or nxt.kind != "word":
        return None
    if len(nxt.text) == 2 and nxt.text[0].isupper() and nxt.text[0].isalpha() and nxt.text[1] == "s":
        return nxt.text[0], w.value, [w, nxt]  # "two Ls"
    after = words[i + 2] if i + 2 < len(words) else None
    if nxt.is_letter and nxt.upper and (nxt.norm not in ("a", "i") or after is not None and after.norm == "'s"):
        tail = [after] if after is not None and after.norm == "'s" else []
        return nxt.text.upper(), w.value, [w, nxt, *tail]  # "2 T please", "three L's", "three I's"
    digit = NUMBER_WORDS.get(nxt.text.lower().removesuffix("s")) if nxt.text.lower().endswith("s") else None
    if isinstance(digit, int) and 0 <= digit <= 9:
        return str(digit), w.value, [w, nxt]  # "two sevens"
    said = nxt.text.lower().replace("’", "'")
    if len(said) in (2, 3) and said[0].isdigit() and said[1:] in ("s", "'s"):
        return said[0], w.value, [w, nxt]  # "2 1's", as one word
    return None


def _counted_question(words: list[Word], found: GoalFinding) -> bool:
    """Several of one glyph are one word of that letter again and again, or one of them: asked back; said side by
    side ("two Ls next to each other", "three I's in a row"), the word."""
    joined = [w for w in words if w.concept is C.JOINED and not w.used]
    for i in range(len(words)):
        counted = _counted_glyph(words, i)
        if counted is not None:
            glyph, n, claim = counted
            if joined:
                found.text = glyph * n
                for x in [*_verb_before(words, i), *claim, *joined]:
                    x.used = True
                return True
            article = "an" if glyph in "AEFHILMNORSX" else "a"
            said = " ".join(x.text for x in claim).replace(" 's", "'s")
            found.question = (f"'{said}': do you mean {n} {glyph}s side by side, as the word {glyph * n}, or one "
                              f"{glyph}? Say 'Spell {glyph * n}' or 'Build {article} {glyph}'.")
            found.asked = claim
            for x in claim:
                x.used = True
            return True
    return False


def find_goal(words: list[Word]) -> GoalFinding:
    """The goal of the mission; its words are marked used."""
    found = GoalFinding()
    if _counted_question(words, found):
        return found
    strong: list[tuple[str, list[Word]]] = []
    weak: list[tuple[str, list[Word]]] = []
    for i, w in enumerate(words):
        if w.used:
            continue
        text, claim = None, []
        if w.concept in (C.LETTER, C.DIGIT, C.WORD):
            text, claim = _named(words, i, found)
        elif w.concept in (C.BUILD, C.SPELL, C.WANT) or (w.concept is C.DO and (w.norm in ("do", "place", "put")
                                                                                  or _whole_after(words, i))):
            text, claim = _object(words, i, found)
            if text is None and w.concept in (C.BUILD, C.SPELL) and not found.problems:
                found.verbs.append(w)
        if text:
            strong.append((text, claim))
            found.verbs += [x for x in claim if x.concept in (C.BUILD, C.SPELL, C.WANT, C.DO)]
        elif w.kind == "quote" and _alone(words, i) and w.norm.replace(" ", "").isalnum():
            weak.append((w.norm.upper(), [w]))  # '"1" – top right – asap', '`O`, 2 agents min': the quoted glyph
        elif w.is_letter or w.upper or w.concept is C.NUMBER:
            text, claim = _weak(words, i)
            if text:
                weak.append((text, [*_make_it(words, claim[0].pos), *claim]))
    # "spell HI; the robot builds the H": a letter of the word, named with 'the', is a part of it
    words_named = [t for t, _ in strong if len(t) > 1]
    strong = [(t, claim) for t, claim in strong
              if not (len(t) == 1 and any(t in wn for wn in words_named) and _after_the(words, claim))]
    chosen = strong or [c for c in weak if not strong]
    texts = list(dict.fromkeys(t for t, _ in chosen))
    if len(texts) == 1 and strong:
        # "build an L and a T": a second thing named after the goal, not one of its letters
        listed = any(claim[0].concept is C.AND for _, claim in weak)  # "A, B and C": a list, its commas too
        texts += [t for t, claim in weak if t not in texts and t not in texts[0]
                  and (claim[0].norm in ("a", "an") or claim[0].concept is C.AND
                       or listed and claim[0].pos > 0 and words[claim[0].pos - 1].norm == ","
                       and len(t) == 1)]
        texts = list(dict.fromkeys(texts))
    joined = [w for w in words if w.concept is C.JOINED and not w.used]
    beside = _beside(words, [c for c in [*strong, *weak] if c[0] in texts]) if len(texts) == 2 else None
    if beside is not None:  # "a T and then an L to its right": one word, in the order they stand
        side, said = beside
        named = [c for c in [*strong, *weak] if c[0] in texts]
        found = _joined(found, named, said)
        if side == "left" and found.text is not None:
            found.text = found.text[::-1] if len(texts[0]) == len(texts[1]) == 1 else found.text
        return found
    if len(texts) > 1 and joined:
        return _joined(found, [c for c in [*strong, *weak] if c[0] in texts], joined)
    in_sequence = _as_one_word(words, texts) if len(texts) > 1 else []
    if in_sequence:  # "two letters: an L followed by a T", "a three-letter word: A, B and C": one word
        return _joined(found, [c for c in [*strong, *weak] if c[0] in texts], in_sequence)
    if len(texts) > 1 and strong:
        # "build the letter L and the letter T": one at a time, or a word?
        found.question = (f"I build one thing at a time: {' or '.join(_what(t) for t in texts)}? "
                          f"To build them as one word, say 'Spell {''.join(texts)}'.")
        return found
    if texts:
        text = texts[0]
        if len(weak) > 1 and not strong and len(set(t for t, _ in weak)) > 1:
            found.question = f"Which should I build: {' or '.join(_what(t) for t in dict.fromkeys(t for t, _ in weak))}?"
            return found
        for t, claim in chosen:
            if t == text:
                last = max(x.pos for x in claim)
                for x in [*claim, *_shape_after(words, last + 1), *_label_before(words, claim)]:
                    x.used = True
        if len(text.replace(" ", "")) > MAX_TEXT:
            found.too_long = text
            return found
        found.text = text
        # ("Build 3 letters H and I": the count said is asked, with the reading)
        found.question = found.miscounted
        _repeated(words, found, next(claim for t, claim in chosen if t == text))
    return found


_FONT_MARKS = "-+!?."  # the marks the fonts draw (domain/glyphs.py)


def named_marks(words: list[Word], found: GoalFinding) -> None:
    """'Spell HI! with the exclamation mark', 'OK with a question mark at the end', 'HI followed by a dot': a mark named
    after a joining word is part of what to build, after it (once, if typed there too); a mark or symbol the fonts do
    not draw ('HI with a heart', 'with a comma') is asked back naming it, never left out in silence."""
    if found.text is None:
        return
    for k, w in enumerate(words):
        if w.used:
            continue
        name, size = _mark_name(words, k)
        if name is None or k + size < len(words) and words[k + size].concept is C.OF:
            continue  # ("with a dash of red": a little red, no mark)
        j = k - 1
        while j >= 0 and (words[j].concept is C.DET or words[j].norm in ("by", "a", "an", "one")):
            j -= 1
        if j < 0 or words[j].norm not in MARK_JOINERS or words[j].used:
            continue
        front = _mark_place(words, k + size, MARK_FRONT_PLACES)
        said = [*words[j:k + size], *(front or _mark_place(words, k + size, MARK_PLACES))]
        mark = NAMED_MARKS[name]
        if mark not in _FONT_MARKS:
            found.question = (f"My fonts have no {name}: I can build the letters A-Z, the digits 0-9 and - + ! ? . "
                              f"Shall I spell {found.text} without it? Say 'Spell {found.text}'.")
            return
        if front:
            found.text = mark + found.text  # "HI with a dot in front": .HI
        elif not found.text.endswith(mark):
            found.text += mark
        for x in said:
            x.used = True
        k_typed = next((x for x in words if x.is_mark and x.norm == mark and x.text == mark and not x.used), None)
        if k_typed is not None and k_typed.pos > 0 and words[k_typed.pos - 1].end == k_typed.start:
            k_typed.used = True  # "HI!" typed, then named: the same mark
        return


def _mark_name(words: list[Word], k: int) -> tuple[str | None, int]:
    """The name of a mark at k ('exclamation mark', read as '!' when dictated; 'plus sign'; 'heart') and its words."""
    w = words[k]
    if w.is_mark and w.text.lower() in NAMED_MARKS:
        return w.text.lower(), 1
    if k + 1 < len(words) and f"{w.norm} {words[k + 1].norm}" in NAMED_MARKS:
        return f"{w.norm} {words[k + 1].norm}", 2
    if not w.is_mark and w.norm in NAMED_MARKS:
        return w.norm, 1
    return None, 0


def _mark_place(words: list[Word], k: int, places: tuple[tuple[str, ...], ...]) -> list[Word]:
    """'at the end', 'after it' (where a mark goes anyway), 'in front': the words at k that say where the mark goes."""
    for place in places:
        got = words[k:k + len(place)]
        if [x.norm for x in got] == list(place):
            return got
    return []


def lower_case(words: list[Word], text: str) -> str | None:
    """'Make a lowercase g', 'spell hi in lower case', 'a small letter g', 'in small letters': my fonts have capitals
    only, and a lower-case letter is another shape (a g has a tail, an l is one stroke), so the capital is offered in a
    question, never built in its place in silence ('small letter' may also mean a small capital: both offered)."""
    if not any(c.isalpha() for c in text):
        return None
    said = next((w for w in words if w.norm in LOWER_CASE_WORDS), None)
    small = next((w for k, w in enumerate(words[:-1]) if w.concept is C.SMALL and w.norm in ("small", "little")
                  and words[k + 1].norm in CASE_NOUNS and (  # "in small letters", "a small letter g"
                      k > 0 and words[k - 1].norm in ("in", "as", "using")
                      or k + 2 < len(words) and words[k + 2].is_letter)), None)
    if said is None and small is None:
        return None
    one = len(text) == 1
    asked = f"a lower-case {text.lower()}" if one else f"{text} in lower case"
    offer = f"'Build {'an' if text in 'AEFHILMNORSX' else 'a'} {text}'" if one else f"'Spell {text}'"
    question = (f"My fonts have capital letters only, so I can't build {asked}. Shall I build "
                f"{'the capital ' + text if one else text + ' in capitals'} instead? Say {offer}")
    if said is None and one:  # "a small letter g": a lower-case g, or a small capital G?
        question += f", or 'Build a small {text}' for a small capital"
    return question + "."


_SIZE_AFTER = ("as", "the", "size", "bigger", "larger", "taller", "smaller", "scale", "scaled", "over")


def _repeated(words: list[Word], found: GoalFinding, claim: list[Word]) -> None:
    """'the letter L twice, side by side', 'an H three times in a row': the glyph said again and again after it is
    named, the word of it that many times; with no 'side by side', one of it or several is asked, as 'two Ls' is
    ('twice as big', 'twice the size' are its size, read by the size rule)."""
    k = max(x.pos for x in claim) + 1
    while k < len(words) and words[k].used and not words[k].is_mark:
        k += 1
    if k >= len(words) or words[k].used:
        return
    said = [words[k]]
    if words[k].concept is C.TIMES and words[k].norm in ("twice", "thrice"):
        n = int(words[k].value)
    elif words[k].concept is C.NUMBER and isinstance(words[k].value, int) and 2 <= words[k].value <= MAX_TEXT \
            and k + 1 < len(words) and words[k + 1].norm in ("times", "x"):
        n, said = words[k].value, words[k:k + 2]
    else:
        return
    after = words[k + len(said)] if k + len(said) < len(words) else None
    if after is not None and not after.is_mark and (after.norm in _SIZE_AFTER or after.concept in (C.BIG, C.SMALL,
                                                                                                   C.TALL, C.SCALE)):
        return  # "twice as big", "three times the size"
    glyph = found.text or ""
    joined = [w for w in words if w.concept is C.JOINED and not w.used]
    if joined and len(glyph) * n <= MAX_TEXT and " " not in glyph:
        found.text = glyph * n
        for x in [*said, *joined]:
            x.used = True
        return
    shown = " ".join(x.text for x in said)
    if len(glyph) == 1:
        article = "an" if glyph in "AEFHILMNORSX8" else "a"
        found.question = (f"'{glyph} {shown}': do you mean {n} {glyph}s side by side, as the word {glyph * n}, or one "
                          f"{glyph}? Say 'Spell {glyph * n}' or 'Build {article} {glyph}'.")
    else:
        found.question = (f"'{glyph} {shown}': do you mean the word {glyph} {n} times, as '{' '.join([glyph] * n)}', or "
                          f"once? Say 'Spell {' '.join([glyph] * n)}' or 'Spell {glyph}'.")
    found.text = None
    found.asked = said
    for x in said:
        x.used = True


def _beside(words: list[Word], named: list[tuple[str, list[Word]]]) -> tuple[str, list[Word]] | None:
    """'an L to its right', 'an L to the left of it', 'an L next to it', 'an L beside it': the second glyph put
    beside the first (the side, 'right' for next to it, and the words)."""
    if not named:
        return None
    j = max(x.pos for _, claim in named for x in claim) + 1
    said = words[j:j + 5]
    norms = [w.norm for w in said]
    for k in range(min(2, len(norms))):
        rest = norms[k:]
        if rest[:3] in (["to", "its", "right"], ["on", "its", "right"], ["to", "its", "left"], ["on", "its", "left"]):
            return rest[2], said[k:k + 3]
        if rest[:5] in (["to", "the", "right", "of", "it"], ["to", "the", "left", "of", "it"]):
            return rest[2], said[k:k + 5]
        if rest[:2] in (["beside", "it"], ["after", "it"]) or rest[:3] == ["next", "to", "it"]:
            return "right", said[k:k + (3 if rest[0] == "next" else 2)]
    return None


def _as_one_word(words: list[Word], texts: list[str]) -> list[Word]:
    """The words that say the glyphs named make one word (none: they do not): a count of letters that is theirs
    ('two letters: an L and a T', 'the three digits 1, 2 and 3'), or 'followed by' between them ('an L followed by
    a T', as one reads a word)."""
    if not all(len(t) == 1 for t in texts) or any(w.norm == "or" and not w.used for w in words):
        return []  # ("an L or a T": one of them, asked)
    for i, w in enumerate(words[:-1]):
        nxt = words[i + 1]
        prev = words[i - 1] if i > 0 else None
        if w.concept is C.NUMBER and w.value == len(texts) and nxt.norm in ("letters", "digits", "characters") \
                and not w.used and not (prev is not None and (prev.norm in NAME_POSSESSIVES or prev.norm.endswith("'s"))):
            verb = [x for x in words[max(0, i - 3):i] if x.concept in (C.BUILD, C.SPELL) and not x.used]
            return [*verb, w, nxt, *(x for x in words if x.norm == "followed by" and not x.used)]
    said = [w for w in words if w.norm == "followed by" and not w.used]
    return said if len(said) == len(texts) - 1 else []


def _joined(found: GoalFinding, named: list[tuple[str, list[Word]]], joined: list[Word]) -> GoalFinding:
    """'Build H and I side by side': the things named, in the order named, make one word."""
    first: dict[str, tuple[int, list[Word]]] = {}
    for text, claim in named:
        at = next((x.pos for x in claim if _glyphs(x) == text), claim[-1].pos)
        if text not in first or at < first[text][0]:
            first[text] = (at, claim)
    ordered = sorted(first.items(), key=lambda kv: kv[1][0])
    text = "".join(t for t, _ in ordered)
    if len(text) > MAX_TEXT:
        found.too_long = text
        return found
    for _, (_, claim) in ordered:
        for x in claim:
            x.used = True
    for x in joined:
        x.used = True
    found.text, found.question = text, None
    return found


def _label_before(words: list[Word], claim: list[Word]) -> list[Word]:
    """'Goal: H', '**Target:** the letter T', 'Glyph: 7': the label (lexicon GOAL_LABELS) and its colon before the
    goal's words, as a form or a chat's markdown writes them."""
    k = min(x.pos for x in claim)
    while k > 0 and words[k - 1].used and not words[k - 1].is_mark:
        k -= 1
    if k > 1 and words[k - 1].is_mark and words[k - 1].norm == ":" and words[k - 2].norm in GOAL_LABELS \
            and (k == 2 or words[k - 3].is_mark):
        return words[k - 2:k]
    return []


def _make_it(words: list[Word], i: int) -> list[Word]:
    """'make it an E', 'change it to a T': the verb and 'it' before a goal named on its own."""
    j = i - 1
    if j >= 0 and words[j].norm == "to":
        j -= 1
    if j >= 1 and words[j].norm == "it" and words[j - 1].concept is C.BUILD and not words[j - 1].used:
        return words[j - 1:i]
    return []


def _after_the(words: list[Word], claim: list[Word]) -> bool:
    letter = claim[-1] if claim[-1].is_letter else next((x for x in claim if x.is_letter), None)
    if letter is None:
        return False
    i = letter.pos
    return i > 0 and words[i - 1].norm == "the"


def _what(text: str) -> str:
    if len(text) == 1:
        return f"the {'digit' if text.isdigit() else 'letter'} {text}"
    return f"the word {text}"
