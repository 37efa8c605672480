"""Spoken and written forms that stand for something else: punctuation said as words ("comma", "full stop",
"new line", as dictation software writes them), comparison signs for a limit ("robot <= 4 blocks"), a slash or
an arrow between fragments ("person: 2 / robot: 3"), and letters said by their English names ("the letter el",
"spell aitch eye", "build an aitch").

Two passes of the tokeniser, each one pass over the words: `marks` before the words are looked up (a said
mark becomes the mark; a sign becomes the words it says), `letters` after (a letter name where a letter is
expected becomes that letter, and the plan says so: "read 'el' as 'L'"). The word lists are the lexicon's
(SPOKEN_MARKS, SIGNS, STATEMENT_MARKS, LETTER_NAMES).
"""

from __future__ import annotations

from rapidfuzz import distance

from .lexicon import (
    CANNOT_STAND_ALONE,
    HESITATIONS,
    LETTER_NAMES,
    PHRASES,
    PLAIN_LETTER_NAMES,
    SIGNS,
    SPELLING_ALPHABET,
    SPOKEN_MARKS,
    STATEMENT_MARKS,
    TAKE_BACK_OPENERS,
    C,
)
from .word import Word

__all__ = ["emphasis", "letters", "markdown", "marks"]

_LONGEST = max(len(k) for k in SPOKEN_MARKS)
_PAIRS = {("<", "="): "<=", ("=", "<"): "=<", (">", "="): ">=", ("-", ">"): "->", ("=", ">"): "=>"}


def _mark(text: str, norm: str, start: int, end: int) -> Word:
    return Word(text, norm, C.STOP, start=start, end=end, kind="mark")


def marks(words: list[Word], text: str) -> list[Word]:
    """Said punctuation as marks, signs as the words they say, a spaced slash or arrow as a full stop."""
    out: list[Word] = []
    i, n = 0, len(words)
    while i < n:
        w = words[i]
        nxt = words[i + 1] if i + 1 < n else None
        if w.is_mark and nxt is not None and nxt.is_mark and w.end == nxt.start and (w.norm, nxt.norm) in _PAIRS:
            w = _mark(text[w.start:nxt.end], _PAIRS[(w.norm, nxt.norm)], w.start, nxt.end)
            i += 1
        if w.is_mark and w.norm in SIGNS:
            concept, value = PHRASES[tuple(SIGNS[w.norm].split())]
            out.append(Word(w.text, SIGNS[w.norm], concept, value, w.start, w.end, kind="sign"))
            i += 1
            continue
        joined = bool(out) and nxt is not None and out[-1].norm.isalpha() and nxt.norm.isalpha() and not out[-1].is_mark
        if w.is_mark and w.norm == "+" and (_spaced(text, w) or joined):  # ("top+bottom": two words, never numbers)
            out.append(Word(w.text, "and", C.AND, None, w.start, w.end))  # "robot + human": the two of them
            i += 1
            continue
        if w.is_mark and w.norm in STATEMENT_MARKS and _spaced(text, w):
            out.append(_mark(w.text, ".", w.start, w.end))
            i += 1
            continue
        said = _said_mark(words, i)
        if said:
            length, mark = said
            out.append(_mark(text[w.start:words[i + length - 1].end], mark, w.start, words[i + length - 1].end))
            i += length
            continue
        out.append(w)
        i += 1
    return out


_EMPHASIS_MARKS = frozenset("*_`~")


def markdown(words: list[Word]) -> list[Word]:
    """'in the *top left* corner', '**Build the letter L**', '`robot only`': the marks of emphasis a chat or an
    editor writes, touching a word on one side only, go; the words are read as if said plainly ('* item' at the
    start of a line, spaced on both sides, stays a mark)."""
    out: list[Word] = []
    n = len(words)
    for i, w in enumerate(words):
        if w.is_mark and w.norm in _EMPHASIS_MARKS:
            j = i
            while j > 0 and words[j - 1].is_mark and words[j - 1].norm == w.norm and words[j - 1].end == words[j].start:
                j -= 1
            k = i
            while k + 1 < n and words[k + 1].is_mark and words[k + 1].norm == w.norm and words[k].end == words[k + 1].start:
                k += 1
            before = words[j - 1] if j > 0 else None
            after = words[k + 1] if k + 1 < n else None
            # (a mark between counts as the word it touches: "**Goal:** H", "*robot only*.")
            touches_before = before is not None and before.norm not in _EMPHASIS_MARKS | {"\n"} \
                and before.end == words[j].start
            touches_after = after is not None and after.norm not in _EMPHASIS_MARKS and words[k].end == after.start
            if touches_before != touches_after:
                continue  # emphasis around words
        out.append(w)
    return out


def emphasis(words: list[Word]) -> list[Word]:
    """'ONLY. THE. PERSON.': one word a sentence, three or more in a row, is one statement said with emphasis
    when one of them cannot be a sentence of its own (an article, 'only', 'not'); the marks between go."""
    out: list[Word] = []
    i, n = 0, len(words)
    while i < n:
        j = i
        while j + 1 < n and not words[j].is_mark and words[j + 1].is_mark and words[j + 1].norm in ".!" \
                and (j == 0 or words[j - 1].is_mark):
            j += 2  # a word and its mark, after a mark
        run = words[i:j:2]
        if len(run) >= 3 and any(w.norm in CANNOT_STAND_ALONE for w in run):
            out += run
            out.append(words[j - 1])  # the last mark ends the statement
            i = j
            continue
        out.append(words[i])
        i += 1
    return out


def _spaced(text: str, w: Word) -> bool:
    return (w.start == 0 or text[w.start - 1].isspace()) and (w.end >= len(text) or text[w.end].isspace())


def _said_mark(words: list[Word], i: int) -> tuple[int, str] | None:
    for length in range(min(_LONGEST, len(words) - i), 0, -1):
        key = tuple(w.norm for w in words[i:i + length])
        if key in SPOKEN_MARKS and not any(w.is_mark for w in words[i:i + length]):
            if key in (("dot",), ("period",)) and not (i + 1 == len(words) or words[i + 1].is_mark
                                                       or words[i + 1].text[:1].isupper()):
                continue  # "dot", "period": a full stop only at the end of what was said ("a period of 2 minutes")
            return length, SPOKEN_MARKS[key]
    return None


def _letter_word(first: Word, last: Word, text: str, glyphs: str) -> Word:
    w = Word(text[first.start:last.end], glyphs.lower(), C.UNKNOWN, None, first.start, last.end, read_as=glyphs,
             upper=True)
    w.said = glyphs
    return w


def _expects_letter(out: list[Word]) -> bool:
    """After 'letter' or 'letters' (and an article), after 'spell', after a letter name and 'and' or 'or' ("the
    letters aitch and eye", "the letter bee or dee"), or after a building verb and 'a' or 'an' ("build an ee", "make me a jay": what is
    built is a glyph, so the name is a letter's): a letter is what comes."""
    k = len(out) - 1
    if k > 0 and (out[k].concept is C.AND or out[k].concept is C.OR) and not out[k].is_mark and out[k - 1].said:
        return True  # "aitch and eye", "bee or dee": a second letter named, joined to the first
    if k > 0 and out[k].norm in ("a", "an") and not out[k].is_mark:
        j = k - 1
        if j > 0 and out[j].concept is C.ME:
            j -= 1  # "make me a jay"
        if out[j].concept is C.BUILD and not out[j].is_mark:
            return True
        while j > 0 and j > k - 4 and not out[j].is_mark and (out[j].norm in HESITATIONS or out[j].norm in
                                                             TAKE_BACK_OPENERS or out[j].concept is C.CORRECT):
            j -= 1  # "an ex um sorry an oh": a letter said by name, taken back, and another in its place
        if j < k - 1 and out[j].said:
            return True
    while k >= 0 and out[k].concept is C.DET and not out[k].is_mark:
        k -= 1
    return k >= 0 and not out[k].is_mark and (out[k].concept is C.LETTER or out[k].concept is C.SPELL)


def letters(words: list[Word], text: str) -> list[Word]:
    """Letter names read as the letters they name, where a letter is expected; a run of names after 'spell'
    is one word ("spell aitch eye" is HI)."""
    out: list[Word] = []
    i, n = 0, len(words)
    while i < n:
        w = words[i]
        name = _name(w)
        double = _double_you(words, i)  # "the letter double you", as dictation writes it
        if name is None and (code := _code_word(words, i, out)):
            out.append(_letter_word(w, words[i + len(code) - 1], text, "".join(code)))  # "the letter echo"
            i += len(code)
            continue
        if name is None and _spelling(out) and i + 1 < n and (_name(words[i + 1]) is not None
                                                             or _near_name(words[i + 1]) is not None):
            name = _near_name(w)  # "spell eich eye": a name spelt by ear, in a run of names after 'spell'
        if not (double and _expects_letter(out)) and (name is None or not (_expects_letter(out) or _plain(words, i))):
            out.append(w)
            i += 1
            continue
        j, glyphs = (i + 2, "W") if double else (i + 1, LETTER_NAMES[name or ""])
        spelling = _spelling(out)
        while spelling and j < n and (_name(words[j]) is not None or _double_you(words, j)
                                      or _near_name(words[j]) is not None):
            glyphs += "W" if _double_you(words, j) else LETTER_NAMES[_name(words[j]) or _near_name(words[j]) or ""]
            j += 2 if _double_you(words, j) else 1
        out.append(_letter_word(w, words[j - 1], text, glyphs))
        i = j
    return out


def _code(w: Word) -> str | None:
    """The letter a word of the spelling alphabet names ('echo' E, 'x-ray' X); not a word in capitals ('HOTEL')."""
    said = w.text.lower()
    return SPELLING_ALPHABET.get(said) if w.kind == "word" and not w.text.isupper() else None


def _code_word(words: list[Word], i: int, out: list[Word]) -> list[str]:
    """The letters of spelling-alphabet words at i: one after a letter's noun ('the letter oscar'), a run of two or
    more after 'spell' ('spell hotel india'); [] elsewhere ('spell hotel' is the word, 'Mike builds it' a name)."""
    if _code(words[i]) is None:
        return []
    run: list[str] = []
    while i + len(run) < len(words) and (c := _code(words[i + len(run)])) is not None:
        run.append(c)
    k = len(out) - 1
    while k >= 0 and out[k].concept is C.DET and not out[k].is_mark:
        k -= 1
    noun = k >= 0 and not out[k].is_mark and out[k].concept is C.LETTER
    if noun and not out[k].norm.endswith("s"):
        return run[:1]
    return run if (noun or _spelling(out)) and len(run) >= 2 else []


def _spelling(out: list[Word]) -> bool:
    """After 'spell' (and an article), or after a letter's noun said in the plural ('spell the letters', 'the
    letters'): a run of names is one word, each name a letter of it."""
    k = len(out) - 1
    while k >= 0 and out[k].concept is C.DET and not out[k].is_mark:
        k -= 1
    if k >= 0 and out[k].concept is C.LETTER and out[k].norm.endswith("s") and not out[k].is_mark:
        return True  # "spell the letters aitch eye", "the letters bee ee"
    return k >= 0 and out[k].concept is C.SPELL and not out[k].is_mark


def _double_you(words: list[Word], i: int) -> bool:
    """'double you', 'double u': the name of W said in two words."""
    return words[i].kind == "word" and words[i].text.lower() == "double" and i + 1 < len(words) \
        and words[i + 1].text.lower() in ("you", "u", "yoo", "yu")


def _near_name(w: Word) -> str | None:
    """The letter name an unknown word is one edit from, spelt by ear ('eich' for 'eitch', 'ell' for 'el'), when only
    one name of three letters or more is that near; None for a word of the lexicon or a word in capitals."""
    said = w.text.lower()
    if w.kind != "word" or w.concept is not C.UNKNOWN or w.text.isupper() or len(said) < 3 or said in LETTER_NAMES:
        return None
    near = {name for name in LETTER_NAMES if len(name) >= 3 and distance.Levenshtein.distance(said, name) <= 1}
    letters = {LETTER_NAMES[name] for name in near}
    return min(near) if len(letters) == 1 else None


def _name(w: Word) -> str | None:
    said = w.text.lower().replace("’", "'")
    return said if w.kind == "word" and said in LETTER_NAMES else None


def _plain(words: list[Word], i: int) -> bool:
    """A name nobody uses for anything else, after an article or standing alone before a mark ('eff, the
    human does the top bar'), or one of a run joined by 'and' ('aitch and eye')."""
    w = words[i]
    if _name(w) not in PLAIN_LETTER_NAMES:
        return False
    prev = words[i - 1] if i > 0 else None
    nxt = words[i + 1] if i + 1 < len(words) else None
    return prev is None or prev.is_mark or prev.norm in ("a", "an", "the", "and", "one") or nxt is None \
        or nxt.is_mark or prev.concept in (C.BUILD, C.WANT, C.FILLER)
