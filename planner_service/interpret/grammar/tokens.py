"""Tokens: a mission cut into words, each normalised and looked up in the lexicon, in one pass.

1. Split into runs of letters and digits (with inner apostrophes: "don't", "robot's") and single
   marks. The pattern has no nested or overlapping repetition, so it runs in linear time.
2. Join what belongs together: "top-left", "[2, 1]" cell pairs, quoted text, decimals, negative
   numbers, number words ("twenty five"), "30s" (a number and a unit).
3. Look every word up in the lexicon; a word that is not there may be a typo of one that is.
4. Merge fixed phrases ("as fast as possible", "at most") into one word, longest first.
"""

from __future__ import annotations

import re

from . import spoken
from .lexicon import (
    AGENT_COMPANY_WORDS,
    AGENT_DOES_WORDS,
    AGENT_EMOJI,
    AGENT_NUMBER_MARKS,
    AGENT_TEAM_WORDS,
    BLOCK_NOUNS,
    CENTRE_VERBS,
    CHANGE_VERBS,
    CONTRACTIONS,
    DRAWING_STYLES,
    GOAL_LABELS,
    GOES_TO_SIGNS,
    GREETINGS,
    KIN_NOUNS,
    LETTER_NAMES,
    LOOKALIKES,
    MACHINE_ADJECTIVES,
    MESSAGE_NOUNS,
    MULTIPLIER_FORM,
    NUMBER_WORDS,
    NUMBERED_AGENT_NOUNS,
    ORDER_ARROWS,
    OTHER_MACHINES,
    PHRASES,
    PLACE_LABELS,
    SHARE_NOUNS,
    SIGN_OFFS,
    SPELLING_ALPHABET,
    TITLES,
    UNAVAILABLE,
    UP_DOWN,
    WRITER_INDIFFERENT,
    C,
    closest,
    last_letter_dropped,
    lookup,
    phrase_starts,
)
from .word import Word

__all__ = ["MAX_FUZZY", "SEPARATORS", "Word", "tokenise"]

_RAW = re.compile(r"[^\W_]+(?:['’][^\W_]+)*|\S")
_UNIT_SUFFIX = re.compile(r"(\d+)(s|sec|secs|seconds|m|min|mins|minutes|h|hrs|hours|ms)")
_QUOTES = {'"': '"', "“": "”", "'": "'", "‘": "’", "«": "»"}
SEPARATORS = frozenset(".;!?\n:")
MAX_FUZZY = 200  # typo look-ups per mission: a long junk text is not worth more
HUGE = 10**30
# Numbers no range holds, read as numbers so that the range check says so ("a scale must be from 1
# to 8; the mission says '1e308'") rather than leaving the words ignored and the plan at its default.
_SCIENTIFIC = re.compile(r"\d{1,30}e\d{1,6}")
_NOT_FINITE = frozenset({"nan", "inf", "infinity"})
_PLACE_PREPS = frozenset({"at", "in", "on", "against", "along", "by", "next", "into", "onto", "across"})


_WRITING_FROM = frozenset({"on", "from", "because", "regarding", "about", "as", "with"})  # a letter's opening
# A line that opens with a capitalised word starts a statement of its own ("Dr. Okafor\nSent from my phone"); not a
# lone capital, which may be the glyph ("build the letter\nL").
# (after the marks a chat's markdown opens a line with: "**Human max:** 3", "- Glyph: T", "## Goal")
_LINE_OPENING = r"[ \t]*(?:[*_#>~`-]+[ \t]*)?"
_NEW_LINE_STATEMENT = re.compile(_LINE_OPENING + r"[A-Z][a-z]+\b")
_LABEL_LINE = re.compile(r"^" + _LINE_OPENING + r"[^\W\d_][\w '-]{0,24}:", re.MULTILINE)  # "glyph: T", "human max: 3"


def _label_breaks(text: str) -> list[int]:
    """Where a line break ends a statement: before or after a line written as a label and its value ('glyph: T',
    'anchor: bottom right'), as a form is filled in (a break inside a sentence that wraps is none)."""
    labels = {m.start() for m in _LABEL_LINE.finditer(text)}
    starts = [0] + [k + 1 for k, ch in enumerate(text) if ch == "\n"]
    out = []
    for n, start in enumerate(starts[1:], 1):
        line_start = starts[n - 1]
        this = any(line_start <= x < start for x in labels)
        nxt = any(start <= x < (starts[n + 1] if n + 1 < len(starts) else len(text) + 1) for x in labels)
        if this or nxt or _NEW_LINE_STATEMENT.match(text, start) and text[:start - 1].rstrip()[-1:] not in ",":
            out.append(start - 1)
    return out


def _raw(text: str) -> list[Word]:
    out: list[Word] = []
    breaks = _label_breaks(text) if "\n" in text else []
    for m in _RAW.finditer(text):
        s = m.group(0)
        while breaks and breaks[0] < m.start():
            k = breaks.pop(0)
            if out and not out[-1].is_mark:
                out.append(Word("\n", "\n", C.STOP, start=k, end=k + 1, kind="mark"))
        if s == "." and out and out[-1].norm in TITLES and out[-1].end == m.start():
            continue  # "Dr. Okafor": the title's full stop, no end of a sentence
        if s in _BULLETS and _line_start(text, m.start()):
            # "- the letter E\n- robot does the top bar": a list item is a statement of its own
            if out and not out[-1].is_mark:
                out.append(Word("\n", "\n", C.STOP, start=m.start(), end=m.end(), kind="mark"))
            continue
        if s in AGENT_EMOJI:
            out.append(Word(s, AGENT_EMOJI[s], C.UNKNOWN, start=m.start(), end=m.end()))  # "7 🤖 only": the robot
        elif len(s) == 1 and _pictograph(s):
            # "Robot's not working today 🙁 could the human ...": a face or a picture ends its sentence as '.' does;
            # after a greeting ("Hi all 👋 quick update from the lab: ...") it waves, and the greeting goes on
            if not any(w.norm in GREETINGS for w in out[-2:]):
                out.append(Word(s, ".", C.STOP, start=m.start(), end=m.end(), kind="mark"))
        elif len(s) == 1 and not s.isalnum():
            out.append(Word(s, s, C.STOP, start=m.start(), end=m.end(), kind="mark"))
        elif len(s) == 3 and s[0].isupper() and s[1:].lower() in ("'s", "’s"):
            # "the T's bar": the letter, and its 's
            out.append(Word(s[0], s[0].lower(), C.UNKNOWN, start=m.start(), end=m.start() + 1, upper=True))
            out.append(Word(s[1:], "'s", C.UNKNOWN, start=m.start() + 1, end=m.end()))
        else:
            norm = s.lower().replace("’", "'")
            out.append(Word(s, norm, C.UNKNOWN, start=m.start(), end=m.end(), upper=s.isupper()))
    return _postscripts(out, text)


_POSTSCRIPTS = (("p", ".", "s", "."), ("p", ".", "s"), ("p", ".", "p", ".", "s", "."), ("ps",), ("pps",))


def _postscripts(words: list[Word], text: str) -> list[Word]:
    """'P.S.', 'PS:', 'p.s.' opening a sentence or a line ('Facilities\nP.S. ...': after a sign-off's name): a full
    stop, what follows is one more statement of the request ('P' is no glyph there, nor 'S')."""
    out: list[Word] = []
    i = 0
    while i < len(words):
        opens = not out or out[-1].is_mark or "\n" in text[out[-1].end:words[i].start]
        found = next((p for p in _POSTSCRIPTS if opens and tuple(w.norm for w in words[i:i + len(p)]) == p
                      and i + len(p) < len(words)), None)
        if found is None:
            out.append(words[i])
            i += 1
            continue
        last = words[i + len(found) - 1]
        out.append(Word(".", ".", C.STOP, start=words[i].start, end=last.end, kind="mark"))
        i += len(found)
        if i < len(words) and words[i].is_mark and words[i].norm in ":.-,":
            i += 1  # "PS:", "P.S. -"
    return out


_BULLETS = frozenset({"-", "*", "•", "–", "—", "·", "+"})


def _line_start(text: str, k: int) -> bool:
    """Is position k the first thing on its line (after a newline, spaces aside), not the mission's start?"""
    j = k - 1
    while j >= 0 and text[j] in " \t":
        j -= 1
    return j >= 0 and text[j] == "\n"


def _pictograph(s: str) -> bool:
    """An emoji or a pictograph (not an arrow or a sign, which say an order or a limit: "top → bottom", "robot ≤ 4")."""
    code = ord(s)
    return code >= 0x1F000 or 0x2600 <= code <= 0x2793  # (0x2794-0x27BF: the dingbat arrows, '➡')


def _adjacent(a: Word, b: Word) -> bool:
    return a.end == b.start


def _join(words: list[Word], text: str) -> list[Word]:
    """Cell pairs, hyphenated words, quotes, decimals and negative numbers; unit suffixes split."""
    out: list[Word] = []
    i, n = 0, len(words)
    while i < n:
        w = words[i]
        nxt = words[i + 1] if i + 1 < n else None
        if not w.is_mark and not w.norm[0].isdigit() and (nxt is None or nxt.norm not in ("-", "−", "/")):
            out.append(w)  # the common case: a plain word
            i += 1
            continue
        if w.is_mark and w.norm in ("[", "(") and i + 4 < n and _is_int(words[i + 1]) and words[i + 2].norm == "," \
                and _is_int(words[i + 3]) and words[i + 4].norm in ("]", ")"):
            cell = (_int(words[i + 1]), _int(words[i + 3]))
            out.append(Word(text[w.start:words[i + 4].end], "cell", C.NUMBER, cell, w.start, words[i + 4].end, "cell"))
            i += 5
            continue
        if w.is_mark and w.norm in _QUOTES:
            close = _QUOTES[w.norm]
            j = i + 1
            while j < n and j <= i + 5 and not (words[j].is_mark and words[j].norm == close):
                j += 1
            inner = words[i + 1:j]
            # ('"HI!"': a mark the font draws, typed inside the quotes, is built; a full stop there ends a sentence)
            if j < n and j <= i + 5 and inner and any(not x.is_mark for x in inner) \
                    and all(not x.is_mark or x.norm in ("!", "?", "+") for x in inner):
                quoted = text[inner[0].start:inner[-1].end]
                out.append(Word(text[w.start:words[j].end], quoted.lower(), C.UNKNOWN, quoted, w.start, words[j].end,
                                "quote", upper=quoted.isupper()))
                i = j + 1
                continue
        if w.is_mark and w.norm in ("-", "−") and i + 1 < n and _is_int(words[i + 1]) and _adjacent(w, words[i + 1]) \
                and not (out and not out[-1].is_mark and _adjacent(out[-1], w)):
            number = words[i + 1]
            out.append(Word(w.text + number.text, "-" + number.norm, C.NUMBER, -_int(number), w.start, number.end,
                            "number"))
            i += 2
            continue
        if w.norm == "w" and nxt is not None and nxt.norm == "/" and _adjacent(w, nxt):
            o = words[i + 2] if i + 2 < n and words[i + 2].norm == "o" and _adjacent(nxt, words[i + 2]) else None
            last = o or nxt  # "w/ both arms", "w/o the robot": chat for 'with' and 'without'
            out.append(Word(text[w.start:last.end], "w/o" if o else "w/", C.UNKNOWN, None, w.start, last.end))
            i += 3 if o else 2
            continue
        chain = _hyphen_chain(words, i)
        if chain > 3 and lookup("-".join(x.norm for x in words[i:i + chain:2])) is None:
            # "five-a-side", "state-of-the-art": three words or more joined by hyphens are one word of their own
            joined = "-".join(x.norm for x in words[i:i + chain:2])
            out.append(Word(text[w.start:words[i + chain - 1].end], joined, C.UNKNOWN, None, w.start,
                            words[i + chain - 1].end))
            i += chain
            continue
        if not w.is_mark and i + 2 < n and words[i + 1].norm in ("-", "−") and not words[i + 2].is_mark \
                and _adjacent(w, words[i + 1]) and _adjacent(words[i + 1], words[i + 2]):
            joined = f"{w.norm}-{words[i + 2].norm}"
            if lookup(joined) is not None or (joined,) in PHRASES or joined in LETTER_NAMES or joined in SPELLING_ALPHABET:
                out.append(Word(text[w.start:words[i + 2].end], joined, C.UNKNOWN, None, w.start, words[i + 2].end))
                i += 3
                continue
            out.append(w)  # "L-shaped": the hyphen only joins two words
            i += 2
            continue
        if _is_int(w) and i + 2 < n and words[i + 1].norm == ":" and _is_int(words[i + 2]) and len(w.norm) <= 2 \
                and len(words[i + 2].norm) == 2 and _adjacent(w, words[i + 1]) and _adjacent(words[i + 1], words[i + 2]):
            hour = text[w.start:words[i + 2].end]  # "14:30": an hour on the clock, one word (clock.py reads it)
            out.append(Word(hour, hour, C.UNKNOWN, None, w.start, words[i + 2].end, "hour"))
            i += 3
            continue
        if _is_int(w) and i + 2 < n and words[i + 1].norm in (".", ",") and _is_int(words[i + 2]) \
                and _adjacent(w, words[i + 1]) and _adjacent(words[i + 1], words[i + 2]) \
                and (words[i + 1].norm == "." or len(words[i + 2].norm) == 3):
            a, b = w.norm, words[i + 2].norm
            value: float | int = float(f"{a}.{b}") if words[i + 1].norm == "." and len(a) < 30 and len(b) < 30 \
                else _int(Word(a + b, a + b, C.NUMBER))
            out.append(Word(text[w.start:words[i + 2].end], f"{a}{words[i + 1].norm}{b}", C.NUMBER, value, w.start,
                            words[i + 2].end, "number"))
            i += 3
            continue
        m = _UNIT_SUFFIX.fullmatch(w.norm) if not w.norm.isdigit() else None
        if m:
            cut = w.start + len(m.group(1))
            out.append(Word(m.group(1), m.group(1), C.NUMBER, _int(Word(m.group(1), m.group(1), C.NUMBER)),
                            w.start, cut, "number"))
            out.append(Word(m.group(2), m.group(2), C.UNKNOWN, None, cut, w.end))
            i += 1
            continue
        out.append(w)
        i += 1
    return out


def _hyphen_chain(words: list[Word], i: int) -> int:
    """How many tokens from i make words joined by hyphens, with no space ("five - a - side": 5; 1 if none)."""
    k = i
    while k + 2 < len(words) and k < i + 12 and not words[k].is_mark and words[k + 1].norm in ("-", "−") \
            and not words[k + 2].is_mark and _adjacent(words[k], words[k + 1]) and _adjacent(words[k + 1], words[k + 2]):
        k += 2
    return k - i + 1


def _is_int(w: Word) -> bool:
    return w.kind == "word" and w.norm.isdigit() and w.norm.isascii()


def _int(w: Word) -> int:
    digits = w.norm.lstrip("0") or "0"
    return int(digits) if len(digits) <= 30 else HUGE


def _beyond_plain(norm: str) -> int:
    """'1e3' is 1000; '1e308', 'nan' and 'inf' are HUGE: outside every range, said with the mission's words."""
    if norm in _NOT_FINITE:
        return HUGE
    mantissa, exponent = norm.split("e")
    return int(mantissa) * 10 ** int(exponent) if len(mantissa.lstrip("0")) + int(exponent) <= 30 else HUGE


def _classify(w: Word, budget: list[int]) -> None:
    """Concept and value of one word: the lexicon, an agent id, a font, an ordinal, or a typo."""
    if w.kind != "word":
        if w.kind == "mark" and w.norm == ",":
            w.concept = C.AND
        return
    norm = w.norm
    if norm.isdigit() and norm.isascii():
        w.kind, w.concept, w.value = "number", C.NUMBER, _int(w)
        return
    if _SCIENTIFIC.fullmatch(norm) or norm in _NOT_FINITE:
        w.kind, w.concept, w.value = "number", C.NUMBER, _beyond_plain(norm)
        return
    if re.fullmatch(r"[rh]\d{1,3}", norm):
        w.concept, w.value = (C.ROBOT if norm[0] == "r" else C.HUMAN), norm
        return
    if norm in ("3x5", "5x7"):
        w.concept, w.value = C.FONT, norm
        return
    if (times := MULTIPLIER_FORM.fullmatch(norm)) is not None:
        w.concept, w.value = C.TIMES, int(times.group(1) or times.group(2))  # "2x as many": twice as many
        return
    if norm in CONTRACTIONS:
        norm = w.norm = CONTRACTIONS[norm]  # "wont" is "won't"
    entry = lookup(norm)
    if entry is None and norm in LETTER_NAMES:
        return  # a letter said by its name ("aitch") is no typo: `spoken.letters` reads it where a letter fits
    if entry is None and norm.endswith(("'s", "s'")) and len(norm) > 3:
        entry = lookup(norm[:-2])  # the robot's, the robots'
    if entry is None and budget[0] > 0 and not w.is_letter and not w.upper and norm not in DRAWING_STYLES:
        # ("WORLD" in capitals: a word to spell; "outlined", a way of drawing the glyph, is no slip for 'outline')
        budget[0] -= 1
        typo = closest(norm)
        if typo is not None:
            # the rules read the word meant; the typed text stays for what was understood
            entry, w.read_as, w.norm = lookup(typo), typo, typo
    if entry is None and len(norm) >= 6 and norm.endswith("ly") and not norm.endswith("ply") and norm.isalpha():
        entry = (C.FILLER, "ly")  # an adverb of attitude or manner ("honestly", "seriously"): it asks for nothing
    if entry is not None:
        w.concept, w.value = entry


def _agent_does_before(words: list[Word], i: int) -> bool:
    """'the robot the other', 'robot make other', 'the arm should do the others': an agent, then perhaps a modal, a
    verb of doing and 'the', right before the word at i."""
    k = i - 1
    if k >= 0 and words[k].norm == "the":
        k -= 1
    if k >= 0 and words[k].concept in (C.DO, C.BUILD):
        k -= 1
        if k >= 0 and words[k].concept is C.MODAL:
            k -= 1
    return k >= 0 and k < i - 1 and words[k].concept in (C.HUMAN, C.ROBOT)


def _times_signs(words: list[Word]) -> list[Word]:
    """'2× as many', '× 3 bigger': a number with the times sign beside it is a factor (TIMES), as '2x' is."""
    out: list[Word] = []
    for w in words:
        prev = out[-1] if out else None
        if w.norm == "×" and prev is not None and prev.kind == "number" and isinstance(prev.value, int):
            prev.kind, prev.concept = "word", C.TIMES  # "2×"
            continue
        if w.kind == "number" and isinstance(w.value, int) and prev is not None and prev.norm == "×":
            out[-1] = w
            w.kind, w.concept = "word", C.TIMES  # "×2"
            continue
        out.append(w)
    return out


def _numbered_agents(words: list[Word]) -> list[Word]:
    """'Person 2 has gone home', 'robot #1 is broken', 'without human 1': one agent named by its kind and
    number is that agent's id (h2, r1), one word; 'robot 3, human 2' and 'human 2 blocks' stay a kind and a count."""
    out: list[Word] = []
    k = 0
    while k < len(words):
        w = words[k]
        j = k + 1
        if j < len(words) and words[j].norm in AGENT_NUMBER_MARKS:
            j += 1
        n = words[j] if j < len(words) else None
        letter = NUMBERED_AGENT_NOUNS.get(w.norm) if w.concept in (C.HUMAN, C.ROBOT) and w.value is None else None
        if letter is None or n is None or n.kind != "number" or not isinstance(n.value, int) or not 1 <= n.value <= 64:
            out.append(w)
            k += 1
            continue
        after = words[j + 1] if j + 1 < len(words) else None
        before = out[-1] if out else None
        marked = j > k + 1
        does = after is not None and (after.concept in (C.BE, C.MODAL, C.NEG, C.KEEP, C.PASSIVE)
                                      or after.norm in AGENT_DOES_WORDS or after.norm in UNAVAILABLE)
        company = before is not None and before.norm in AGENT_COMPANY_WORDS and (
            after is None or after.is_mark or after.concept in (C.AND, C.DET, C.ONLY))
        team = before is not None and before.norm in AGENT_TEAM_WORDS and (
            after is None or after.concept in (C.AND, C.ONLY) and not after.is_mark
            or after.is_mark and after.norm in (".", "!", ";"))  # ("with robot 3, human 2": a terse limit)
        if not (marked or does or company or team):
            out.append(w)
            k += 1
            continue
        out.append(Word(f"{w.text} {n.text}", f"{letter}{n.value}", w.concept, f"{letter}{n.value}", w.start, n.end,
                        upper=w.upper))
        k = j + 1
    return out


def _numbers(words: list[Word]) -> list[Word]:
    """Number words in a row make one number: "twenty five" is 25, "one hundred" 100."""
    out: list[Word] = []
    for w in words:
        prev = out[-1] if out else None
        if w.kind == "word" and w.norm in NUMBER_WORDS and w.read_as is None and prev is not None \
                and prev.kind == "word" and prev.norm in NUMBER_WORDS and prev.concept is C.NUMBER \
                and isinstance(prev.value, int) and isinstance(w.value, int) and w.value != 0:
            total = prev.value * w.value if w.value in (100, 1000, 1_000_000, 1_000_000_000) else prev.value + w.value
            if w.value in (100, 1000) or (prev.value >= 20 and prev.value % 10 == 0 and w.value < 10) or prev.value >= 100:
                prev.value, prev.end = total, w.end
                prev.text = prev.text + " " + w.text
                continue
        out.append(w)
    return out


def _phrases(words: list[Word], text: str) -> list[Word]:
    out: list[Word] = []
    i, n = 0, len(words)
    while i < n:
        longest = phrase_starts(words[i].read_as or words[i].norm)
        merged = False
        for length in range(min(longest, n - i), 0, -1):
            key = tuple(x.read_as or x.norm for x in words[i:i + length])
            if any(x.kind not in ("word", "number") for x in words[i:i + length]):
                continue
            entry = PHRASES.get(key)
            if entry is not None:
                first, last = words[i], words[i + length - 1]
                typo = " ".join(key) if any(x.read_as for x in words[i:i + length]) else None
                out.append(Word(text[first.start:last.end], " ".join(key), entry[0], entry[1], first.start, last.end,
                                read_as=typo))
                i += length
                merged = True
                break
        if not merged:
            out.append(words[i])
            i += 1
    return out


_COMPARATIVES = frozenset({"more", "less", "fewer", "longer", "shorter", "bigger", "larger", "smaller", "later",
                           "earlier", "rather", "other"})


def _than(words: list[Word]) -> None:
    """'more then 3 blocks': 'then' right after a comparative is the common slip for 'than'; 'first the top bar
    and than the stem': 'than' after 'and' or a comma, with no comparative to follow, is 'then' (each said so)."""
    for k, (prev, w) in enumerate(zip(words, words[1:])):
        if w.read_as is not None:
            continue
        before = words[k - 1] if k > 0 else None  # "more blocks then human": the comparative two words back
        if w.norm == "then" and ((prev.read_as or prev.norm) in _COMPARATIVES or before is not None
                                 and (before.read_as or before.norm) in ("more", "fewer", "less")
                                 and prev.norm in ("blocks", "of", "cubes", "bricks", "pieces")):
            _read_as(w, "than")
        elif w.norm == "than" and prev.norm in ("and", ","):
            _read_as(w, "then")
        elif w.norm == "of" and (prev.read_as or prev.norm) in ("more", "less", "fewer") and k + 2 < len(words) \
                and words[k + 2].concept is C.NUMBER:
            _read_as(w, "than")  # "not more of 4 blocks": 'than', as other languages say it


def _read_as(w: Word, meant: str) -> None:
    entry = lookup(meant)
    w.norm = w.read_as = meant
    w.concept, w.value = entry if entry is not None else (C.STOP, None)


def _colour_expected(words: list[Word], i: int) -> bool:
    """Before the blocks ('blu blocks', 'blu ones') or after 'in' at the end of a clause ('a T in blu')."""
    nxt = words[i + 1] if i + 1 < len(words) else None
    prev = words[i - 1] if i > 0 else None
    return nxt is not None and nxt.norm in ("blocks", "block", "ones", "bricks", "cubes") \
        or prev is not None and prev.norm == "in" and (nxt is None or nxt.is_mark)


def _sign_between(words: list[Word], i: int) -> Word:
    """An arrow or '=' between a part and an agent is a label ('corners → human' is 'corners: human'); between an
    agent and a number after a limit word it is the limit ('limit human=3', 'max robot = 4': at most 3)."""
    w, prev, nxt = words[i], words[i - 1], words[i + 1]
    nxt_agent = nxt.concept in (C.HUMAN, C.ROBOT) or nxt.concept is C.DET and i + 2 < len(words) \
        and words[i + 2].concept in (C.HUMAN, C.ROBOT)
    if prev.concept in (C.PART, C.REST) and nxt_agent:
        return Word(w.text, ":", C.STOP, start=w.start, end=w.end, kind="mark", pos=i)
    if w.text in ORDER_ARROWS and prev.concept in (C.PART, C.REST) and _part_ahead(words, i + 1):
        return Word(w.text, "then", C.THEN, start=w.start, end=w.end, kind="sign", pos=i)  # "stem → foot": in turn
    limited = any(x.concept is C.LIMIT and not x.is_mark for x in words[max(0, i - 3):i - 1])
    if prev.concept in (C.HUMAN, C.ROBOT) and nxt.concept is C.NUMBER and nxt.kind != "cell" and limited:
        concept, value = PHRASES[("at", "most")]
        return Word(w.text, "at most", concept, value, w.start, w.end, kind="sign", pos=i)
    key = next((k for k in range(i - 1, max(-1, i - 4), -1) if k == 0 or words[k - 1].is_mark), None)
    if w.text == "=" and key is not None and not any(x.is_mark for x in (*words[key:i], nxt)):
        return Word(w.text, ":", C.STOP, start=w.start, end=w.end, kind="mark", pos=i)  # "who=human": a key, its value
    return w


def _part_ahead(words: list[Word], k: int) -> bool:
    """A part at k, after at most an article ("→ the foot", "-> bottom row")."""
    k += 1 if k < len(words) and words[k].concept is C.DET else 0
    return k < len(words) and words[k].concept in (C.PART, C.REST) or k + 1 < len(words) \
        and words[k].concept is C.POS and words[k + 1].concept is C.PART


_EDGES = ("top", "bottom", "left", "right")


def _edge_middles(words: list[Word]) -> list[Word]:
    """'at the bottom centre', 'top middle', 'middle left': the middle of an edge is that edge, where the glyph goes
    (the anchor centres it along the edge); before a part's noun ('the top middle cell') both words stay, and the
    part asks which cell."""
    out: list[Word] = []
    i = 0
    while i < len(words):
        w = words[i]
        nxt = words[i + 1] if i + 1 < len(words) else None
        after = words[i + 2] if i + 2 < len(words) else None
        pair = nxt is not None and w.concept is C.POS and nxt.concept is C.POS and _adjacent_or_spaced(w, nxt) \
            and {w.value, nxt.value} & {"middle"} and {w.value, nxt.value} & set(_EDGES) and w.value != nxt.value
        if pair and nxt is not None and not (after is not None and after.concept in (C.PART, C.REST)):
            edge = w.value if w.value in _EDGES else nxt.value
            out.append(Word(f"{w.text} {nxt.text}", edge, C.POS, edge, w.start, nxt.end))
            i += 2
            continue
        out.append(w)
        i += 1
    return out


def _adjacent_or_spaced(a: Word, b: Word) -> bool:
    return 0 <= b.start - a.end <= 1  # "bottom centre", "bottom-centre"


def _opens(words: list[Word], i: int) -> bool:
    """Does the word at i open a statement (its verb, as an imperative): first, after a mark, 'and', 'please' or
    'could you'?"""
    prev = words[i - 1] if i > 0 else None
    return prev is None or prev.is_mark or prev.concept in (C.AND, C.FILLER) or prev.norm in ("you", "then")


def tokenise(text: str) -> list[Word]:
    """The mission as normalised, classified words, phrases merged."""
    words = _join(spoken.marks(spoken.emphasis(spoken.markdown(_raw(text))), text), text)
    if text.isupper():
        for w in words:
            w.upper = False  # a mission in capitals says nothing by its capitals
    budget = [MAX_FUZZY]
    for w in words:
        _classify(w, budget)
    words = _times_signs(words)
    _than(words)
    out = _edge_middles(_numbered_agents(spoken.letters(_phrases(_numbers(words), text), text)))
    for i, w in enumerate(out):
        w.pos = i
        if w.concept is C.UNKNOWN and w.kind == "word" and not w.is_letter and i + 1 < len(out) \
                and out[i + 1].concept in (C.BIG, C.SMALL):
            w.concept = C.FILLER  # an intensifier of a size: "teeny tiny", "super big", "itsy small"
        elif w.norm in ("right", "just", "smack") and i + 1 < len(out) and (
                out[i + 1].norm in _PLACE_PREPS and i + 2 < len(out) and (out[i + 2].concept is C.DET
                                                                          or out[i + 1].norm == "next"
                                                                          and out[i + 2].norm == "to")
                or out[i + 1].concept is C.CENTRED):
            w.concept = C.FILLER  # "right at the top", "right in the middle": exactly there, not the right side
        elif w.concept is C.UNKNOWN and w.norm in GOAL_LABELS and (i == 0 or out[i - 1].is_mark) \
                and i + 1 < len(out) and out[i + 1].norm == ":":
            w.concept = C.FILLER  # "Goal: ...", "Target: ...": a form's label for what to build (goal.py claims it)
        elif w.norm in ("right", "alright", "okay", "ok") and (i == 0 or out[i - 1].is_mark) and i + 1 < len(out) \
                and (out[i + 1].is_mark or out[i + 1].norm in ("then", "so", "let's", "lets")) \
                and not (i > 1 and out[i - 1].norm == ":" and out[i - 2].norm in PLACE_LABELS):  # "where: right"
            w.concept = C.FILLER  # "Right, let's get going", "Right then": a word that opens talk, no side
        elif w.concept is C.SPELL and w.norm in ("write", "writing", "wrote") and i + 2 < len(out) \
                and out[i + 1].norm == "to" and out[i + 2].kind == "word" and not out[i + 2].is_letter \
                and not out[i + 2].upper and out[i + 2].said is None \
                and out[i + 2].concept not in (C.DET, C.LETTER, C.WORD, C.DIGIT, C.NUMBER, C.SPELL):
            w.concept = C.FILLER  # "I am writing to request the letter T", "writing to ask you ...": a letter's opening
        elif w.concept is C.SPELL and w.norm in ("writing", "wrote") and i > 0 \
                and (out[i - 1].concept is C.BE or out[i - 1].norm in ("i'm", "we're", "i", "we")) \
                and i + 2 < len(out) and out[i + 1].norm in _WRITING_FROM and not out[i + 2].is_letter \
                and out[i + 2].concept not in (C.LETTER, C.WORD, C.DIGIT, C.NUMBER, C.SPELL) and out[i + 2].said is None:
            w.concept = C.FILLER  # "I am writing on behalf of the lab", "we're writing from the front office"
        elif w.concept is C.FAST and w.norm in ("quick", "short", "brief") and i + 1 < len(out) \
                and out[i + 1].norm in MESSAGE_NOUNS:
            w.concept = C.FILLER  # "quick background:", "a quick question": the message is short, not the plan
            if out[i + 1].concept is C.UNKNOWN:
                out[i + 1].concept = C.FILLER  # ("a quick note": what the message calls itself)
        elif w.norm in ("other", "others") and _agent_does_before(out, i) and (i + 1 == len(out) or out[i + 1].is_mark):
            # "the human the corners and the robot the other", "robot make other": the rest, said as in some languages
            w.concept = C.REST
        elif w.norm in CENTRE_VERBS and w.concept is C.POS and _opens(out, i) and i + 1 < len(out) and (
                out[i + 1].concept in (C.DET, C.LETTER, C.DIGIT, C.WORD) or out[i + 1].is_letter and out[i + 1].upper
                or out[i + 1].norm in ("it", "that", "this") and (i + 2 == len(out) or out[i + 2].is_mark)):
            # "Centre a K on the board", "could you center the letter Z", "..., centre it.": a verb
            w.concept, w.value = C.CENTRED, None
        elif w.norm in OTHER_MACHINES and w.concept is C.ROBOT and i > 0 and out[i - 1].concept is C.UNKNOWN \
                and out[i - 1].kind == "word" and not out[i - 1].is_letter and out[i - 1].read_as is None \
                and (i == 1 or out[i - 2].concept is C.DET or out[i - 2].is_mark) \
                and out[i - 1].norm not in MACHINE_ADJECTIVES:
            # "the coffee machine is broken", "- coffee machine still broken" (a note): another machine, not the arm
            w.concept, w.value = C.FILLER, None
        elif w.norm in ("year", "years") and i > 0 and out[i - 1].concept is C.DET and i + 1 < len(out) \
                and out[i + 1].kind == "number" and isinstance(out[i + 1].value, int) and out[i + 1].value >= 0:
            w.concept = C.DIGIT  # "Build the year 2024": the number named as a year, drawn as its digits
        elif w.norm == "first" and 1 < i < len(out) - 1 and out[i - 1].norm == "the" \
                and out[i - 2].norm in ("in", "within", "inside") and (
                    out[i + 1].concept is C.UNIT_TIME or out[i + 1].concept is C.NUMBER and i + 2 < len(out)
                    and out[i + 2].concept is C.UNIT_TIME):
            out[i - 1].concept = w.concept = C.FILLER  # "in the first 20 seconds", "within the first minute": within
            if out[i + 1].concept is C.UNIT_TIME:
                w.concept, w.value = C.NUMBER, 1  # "the first minute": one of them
        elif w.norm == "ones" and i > 0 and out[i - 1].concept is C.COLOUR \
                and any(x.norm in BLOCK_NOUNS for x in out[max(0, i - LOOK_BACK):i]):
            w.norm, w.concept, w.value = "blocks", C.PART, "cell"  # "red blocks on top and blue ones below": blocks
        elif w.is_mark and w.norm in ("–", "—") and 0 < i < len(out) - 1 and not _adjacent(out[i - 1], w) \
                and (out[i + 1].concept in (C.CORNER_POS, C.CENTRED, C.FAST) or out[i - 1].concept in (
                    C.CORNER_POS, C.CENTRED) or out[i - 1].kind == "quote"):
            w.norm = ","  # '"1" – top right – asap': a dash between the glyph, its place and its pace, as a comma
        elif w.is_mark and w.text in GOES_TO_SIGNS | ORDER_ARROWS and 0 < i < len(out) - 1:
            out[i] = _sign_between(out, i)  # "corners → human", "bottom row = person", "limit human=3"
        elif w.norm in UP_DOWN and i + 1 < len(out) and out[i + 1].concept is C.PART \
                and out[i + 1].value in ("part", "bar", "row", "side", "half") and i > 0 and out[i - 1].concept is C.DET:
            w.concept, w.value = C.POS, UP_DOWN[w.norm]  # "the up part", "the down line": the top, the bottom
        elif w.concept is C.ME and i + 1 < len(out) and out[i + 1].norm in WRITER_INDIFFERENT:
            w.concept = C.FILLER  # "I don't care who does it": the writer leaves it to us, no person at the table
        elif w.concept in (C.PRON, C.ME) and w.norm in ("he", "she", "it", "they") and i > 0 \
                and out[i - 1].concept in (C.HUMAN, C.ROBOT) and i + 1 < len(out) and not out[i + 1].is_mark:
            w.concept = C.FILLER  # "the human he don't touch ...": the subject said again, as some languages do
        elif w.norm in CHANGE_VERBS and i + 2 < len(out) and out[i + 1].concept is C.DET \
                and out[i + 2].norm in BLOCK_NOUNS:
            w.concept, w.value = C.UNKNOWN, None  # "paint the blocks yellow": the blocks changed, not a glyph drawn
        elif w.norm in ("under", "below") and i + 2 < len(out) and out[i + 1].norm in ("a", "one") \
                and out[i + 2].norm in SHARE_NOUNS:
            w.concept, w.value = C.FEWER, None  # "under a quarter of the blocks", "below a third": fewer than
        elif w.norm == "over" and i + 1 < len(out) and out[i + 1].concept is C.NUMBER and out[i + 1].kind != "cell" \
                and not (i + 2 < len(out) and out[i + 2].concept is C.UNIT_TIME):
            w.concept, w.value = C.LIMIT, "more"  # "over four blocks": more than four (not "over 30 s")
        elif w.norm in ("share", "portion", "part") and i > 0 and out[i - 1].concept in (C.HUMAN, C.ROBOT) \
                and out[i - 1].norm.endswith(("'s", "’s")) and i + 2 < len(out) and out[i + 1].concept in (C.MODAL, C.BE):
            w.concept, w.value = C.DO, None  # "the human's share should be one third at most": what the human places
        elif w.concept is C.POS and w.norm in ("centre", "center", "middle") and i > 0 and out[i - 1].is_mark \
                and out[i - 1].norm in (",", "-", "–", "—", "|") and (i + 1 == len(out) or out[i + 1].is_mark):
            w.concept, w.value = C.CENTRED, None  # "C, centre, color: blue": the place said alone, as a fragment
        elif w.concept in (C.CENTRED, C.POS) and w.norm in ("centre", "center", "centres", "centers") and i > 0 \
                and out[i - 1].concept is C.UNKNOWN and out[i - 1].kind == "word" and len(out[i - 1].norm) > 2 \
                and not out[i - 1].upper and out[i - 1].read_as is None:
            w.concept, w.value = C.UNKNOWN, None  # "the visitor centre", "our call center": a place of the story
        elif w.concept is C.UNKNOWN and len(w.norm) == 3 and _colour_expected(out, i) \
                and (meant := last_letter_dropped(w.norm)) is not None:
            _read_as(w, meant)  # "only use blu blocks", "a T in blu"
    if any(w.concept in (C.HUMAN, C.ROBOT) and w.text not in AGENT_EMOJI for w in out):
        for w in out:  # "T, robot only 🤖👍": beside the word it pictures, an emoji is decoration
            if w.text in AGENT_EMOJI:
                w.norm, w.concept, w.kind = w.text, C.STOP, "mark"
    out = _up_and_down_as_places(_dislocated_subject(out))
    _glyph_kind_said(out)
    _names_of_people(out)
    return out


LOOK_BACK = 12  # how far back "blue ones" looks for the blocks it stands for

_NAME_CONCEPTS = (C.UNKNOWN, C.FILLER, C.LIMIT)  # what a capitalised name may also be ('Max', 'Will', 'Grace')


def _dislocated_subject(words: list[Word]) -> list[Word]:
    """'Robot and human, both must work on it', 'the arm and the person, they do it together': the subject said
    first, then taken up again by 'both' or 'they', as some languages do; the comma between is no end of a
    statement (the pronoun is dropped, 'both' kept)."""
    out: list[Word] = []
    for i, w in enumerate(words):
        nxt = words[i + 1] if i + 1 < len(words) else None
        if w.is_mark and w.norm == "," and nxt is not None and nxt.norm in ("both", "they", "together") \
                and _two_agents_before(words, i):
            if nxt.norm == "they":
                nxt.concept = C.FILLER
            continue
        prev = words[i - 1] if i > 0 else None
        if w.norm in ("he", "she", "it", "they") and prev is not None and prev.concept in (C.HUMAN, C.ROBOT) \
                and nxt is not None and nxt.concept in (C.DO, C.MODAL, C.NEG, C.BUILD):
            continue  # "the person he does not put ...", "the robot it places": the subject taken up again at once
        out.append(w)
    for k, w in enumerate(out):
        w.pos = k
    return out


def _two_agents_before(words: list[Word], i: int) -> bool:
    """Do the words before i, back to the statement's start, name two agents joined by 'and' and nothing else?"""
    k = i - 1
    kinds = []
    while k >= 0 and not words[k].is_mark:
        w = words[k]
        if w.concept in (C.HUMAN, C.ROBOT):
            kinds.append(w.concept)
        elif not (w.concept in (C.DET, C.AND) or w.norm in ("both",)):
            return False
        k -= 1
    return len(set(kinds)) == 2 and len(kinds) == 2


def _a_name(w: Word) -> bool:
    return w.kind == "word" and len(w.text) > 1 and w.text[:1].isupper() and not w.upper and not w.is_letter \
        and w.concept in _NAME_CONCEPTS and w.said is None


def _names_of_people(words: list[Word]) -> None:
    """A capitalised name right after a noun for someone of a story ('my son Max is 7', 'our dog Rex'), and the name
    that signs a message off ('Thanks, Leo', 'Cheers,\nMax'): a person of the story, never a word of the lexicon
    ('Max' is no limit there) nor a request (lexicon KIN_NOUNS, SIGN_OFFS)."""
    for i, w in enumerate(words):
        if i > 0 and words[i - 1].norm in KIN_NOUNS and _a_name(w):
            w.concept, w.value = C.UNKNOWN, None  # "my son Max": a name
    last = len(words) - 1
    while last >= 0 and words[last].is_mark:
        last -= 1
    first = last
    while first > 0 and first > last - 2 and _a_name(words[first - 1]):
        first -= 1  # "Thanks, Leo Martins"
    while first > 2 and words[first - 1].norm == "." and words[first - 2].is_letter and words[first - 2].kind == "word" \
            and words[first - 2].text.isupper() and last - first < 3:
        first -= 2  # "Yours faithfully,\nD. Okafor", "Best, J. R. Smith": initials before the name
    initial = last >= 0 and words[last].is_letter and words[last].upper and words[last].kind == "word"
    if last < 0 or not (_a_name(words[last]) or initial) or first < 2:
        return  # ("Best,\nK.": an initial signs off as a name does)
    mark, signed = words[first - 1], words[first - 2]
    if mark.is_mark and mark.norm in (",", "\n", "-", "—") and not signed.is_mark \
            and (signed.norm in SIGN_OFFS or signed.norm.split(" ")[-1] in SIGN_OFFS):
        for w in words[first:last + 1]:
            w.concept, w.value = C.FILLER, None  # the writer's name, which signs the message off
            w.upper = False  # (an initial is no letter to build)
        if signed.concept is C.UNKNOWN:
            signed.concept = C.FILLER  # "Best, Anna"


_SIDES = {"left": "x", "right": "x", "top": "y", "bottom": "y"}
_HIGH_LOW = {"high": "top", "higher": "top", "low": "bottom", "lower": "bottom"}  # before a side: the row said


def _up_and_down_as_places(words: list[Word]) -> list[Word]:
    """'in the down of the grid', 'in the corner left of down', 'down left', 'at the up': 'up' and 'down' said
    as nouns of a place, as some languages do, are the top and the bottom; 'left of bottom' is the corner both say
    (the 'of' between two sides of another axis dropped)."""
    for i, w in enumerate(words):
        if w.norm in _HIGH_LOW and i + 1 < len(words) and words[i + 1].concept is C.POS \
                and _SIDES.get(str(words[i + 1].value)) == "x":
            w.concept, w.value = C.POS, _HIGH_LOW[w.norm]  # "the high right corner", "low left": the top, the bottom
            continue
        if w.norm not in UP_DOWN or w.concept is not C.STOP:
            continue
        prev = words[i - 1] if i > 0 else None
        prev2 = words[i - 2] if i > 1 else None
        nxt = words[i + 1] if i + 1 < len(words) else None
        after_place = prev is not None and prev.concept is C.DET and prev2 is not None and prev2.norm in _PLACE_PREPS \
            and (nxt is None or nxt.is_mark or nxt.concept in (C.OF, C.AND, C.FILLER))  # "in the down (of the grid)"
        of_a_side = prev is not None and prev.concept is C.OF and prev2 is not None and prev2.concept is C.POS \
            and _SIDES.get(str(prev2.value)) == "x"  # "left of down"
        beside_a_side = any(x is not None and x.concept is C.POS and _SIDES.get(str(x.value)) == "x" for x in (prev, nxt)) \
            and prev is not None and (prev.concept in (C.DET, C.POS) or prev.norm in _PLACE_PREPS)  # "in the down left"
        if after_place or of_a_side or beside_a_side:
            w.concept, w.value = C.POS, UP_DOWN[w.norm]
    out = [w for i, w in enumerate(words) if not (
        w.concept is C.OF and 0 < i < len(words) - 1 and words[i - 1].concept is C.POS and words[i + 1].concept is C.POS
        and {_SIDES.get(str(words[i - 1].value)), _SIDES.get(str(words[i + 1].value))} == {"x", "y"})]
    merged: list[Word] = []
    for w in out:  # "left down", "left (of) down": the corner both sides say
        last = merged[-1] if merged else None
        if last is not None and last.concept is C.POS and w.concept is C.POS \
                and {_SIDES.get(str(last.value)), _SIDES.get(str(w.value))} == {"x", "y"}:
            y, x = (last, w) if _SIDES.get(str(last.value)) == "y" else (w, last)
            merged[-1] = Word(f"{last.text} {w.text}" if w.start > last.end else last.text + w.text,
                              f"{last.norm} {w.norm}", C.CORNER_POS, f"{y.value}_{x.value}", start=last.start, end=w.end)
        else:
            merged.append(w)
    for i, w in enumerate(merged):
        w.pos = i
    return merged


def _glyph_kind_said(words: list[Word]) -> None:
    """'an O (the letter, not the digit zero)': an aside right after a glyph that says which kind of glyph it is,
    and which it is not, confirms it; its words are claimed. Said of the other kind, it makes the glyph its
    lookalike ('an O (the digit)' is 0, 'a 1 (the letter)' is I); with no lookalike it is left to the goal."""
    for i, w in enumerate(words[:-1]):
        if not (words[i + 1].is_mark and words[i + 1].norm == "(" and (w.is_letter and w.upper or w.concept is C.NUMBER)):
            continue
        end = next((k for k in range(i + 2, min(len(words), i + 12)) if words[k].is_mark and words[k].norm == ")"), None)
        if end is None:
            continue
        inside = words[i + 2:end]
        if not all(x.concept in (C.DET, C.LETTER, C.DIGIT, C.AND, C.STOP, C.NEG, C.NUMBER) or x.is_letter
                   for x in inside):
            continue
        said = next((x.concept for k, x in enumerate(inside) if x.concept in (C.LETTER, C.DIGIT)
                     and not any(y.concept is C.NEG for y in inside[max(0, k - 2):k])), None)
        if said is not None and said is not (C.LETTER if w.is_letter else C.DIGIT):
            other = LOOKALIKES.get(w.norm if w.is_letter else str(w.value))
            if other is None:
                continue  # "a T (the digit)": no digit looks so; left for the goal to ask
            words[i] = w = Word(w.text, other.lower(), C.NUMBER, int(other), w.start, w.end, kind="number", pos=i) \
                if other.isdigit() else Word(w.text, other.lower(), C.UNKNOWN, None, w.start, w.end, upper=True, pos=i)
            w.read_as = other  # "an O (the digit)": the digit 0, said so
            w.said = None if other.isdigit() else other
        if said is not None:
            for x in words[i + 1:end + 1]:
                x.concept, x.used = C.FILLER, True
