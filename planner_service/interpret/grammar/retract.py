"""Taking back what was just said, in the words people use: "build a T, no wait, an L", "E please, or rather an F",
"human max 4 - no sorry, 3", "in the top left, I mean top right", "a 7 in red... scratch that, make it blue",
"I want the letter E. Sorry, I was wrong, I want the letter H", "L: foot first. no, stem first", "Build the L
with the robot only. Actually make it the person, not the robot", "Make an L in blue. Nah, forget the colour".

One pass over the words, before anything reads them: the last request wins. After a correction (the lexicon's
C.CORRECT phrases; 'no,', 'sorry,' and 'actually' at the start of a statement), the first thing said is a glyph,
a number, a colour, a place, an agent or a part; the last thing of the same kind said before the correction is
replaced by it, and the correction's words are dropped ("I want the letter", "make it", "make that": they say
nothing more; "not the robot" repeats what was taken back). 'forget the colour' takes the colour back. What was
replaced is said, as a reading ("read 'top left, I mean top right' as 'top right'"). With nothing of that kind
before, nothing is taken back.
"""

from __future__ import annotations

from .lexicon import FORGET_WORDS, HESITATIONS, REVERSAL_PHRASES, TAKE_BACK_OPENERS, C
from .word import Word

__all__ = ["retract"]

_PREAMBLE = (C.FILLER, C.STOP, C.DET, C.LETTER, C.DIGIT, C.WANT, C.BUILD, C.PRON, C.ME, C.BE, C.AND, C.CORRECT,
             C.PREP)  # "no wait, in the bottom right": the words before what replaces
_BACK = 12  # how far back the thing taken back may be


def _kind(words: list[Word], i: int) -> tuple[str, int] | None:
    """What is said at i, and where it ends: a glyph, a number, a colour, a place, an agent or a part."""
    w = words[i]
    after_article = i > 0 and words[i - 1].norm in ("a", "an", "the", "letter")
    if w.said or w.is_letter and (w.upper and w.concept is not C.ME or after_article):  # ('I' the writer is no glyph)
        return "glyph", i + 1
    if w.upper and w.norm.isalnum() and i > 0 and (words[i - 1].concept in (C.SPELL, C.WORD)
                                                   or words[i - 1].concept is C.CORRECT and len(w.norm) > 1):
        return "glyph", i + 1  # "Spell HI. Wait, no, just an I": the word spelt; "Spell NO, I mean ON"
    if w.concept is C.NUMBER and w.kind != "cell" and isinstance(w.value, int) and 0 <= w.value <= 9 and i > 1 \
            and words[i - 1].norm in ("a", "an") and words[i - 2].concept in (C.PRON, C.BUILD):
        return "glyph", i + 1  # "On second thought, make it a 4": the digit built instead
    if w.concept is C.NUMBER and w.kind != "cell" and isinstance(w.value, int) and 0 <= w.value <= 9 and i > 0 \
            and words[i - 1].concept is C.DIGIT:
        return "glyph", i + 1  # "the digit 1, or rather the letter I": the digit is the glyph
    if w.concept is C.NUMBER and w.kind != "cell":
        return "number", i + 1
    if w.concept is C.COLOUR:
        return "colour", i + 1
    if w.concept is C.CORNER_POS or w.concept is C.CENTRED:
        return "place", i + 1
    if w.concept in (C.WITH, C.WITHOUT) and not w.is_mark:
        k = i + 1 + (1 if i + 1 < len(words) and words[i + 1].concept is C.ONLY else 0)
        k += 1 if k < len(words) and words[k].concept is C.DET else 0
        if k < len(words) and words[k].concept in (C.HUMAN, C.ROBOT):
            return "company", k + 1  # "with the human, er, I mean without the human": who takes part, said whole
    if w.concept in (C.HUMAN, C.ROBOT):
        return "agent", i + 1
    j = i
    while j < len(words) and j < i + 3 and words[j].concept in (C.POS, C.ORIENT, C.ORDINAL):
        j += 1
    if j < len(words) and words[j].concept is C.PART and words[j].value not in ("cell", "part"):
        return "part", j + 1
    if j > i and words[i].concept is C.POS:
        return "place", j
    return None


_GLYPH_KINDS = (C.LETTER, C.DIGIT, C.WORD)  # "the letter", "the digit", "the number", "the word"
_LIMITS = (C.LIMIT, C.MOST, C.FEWER, C.ATLEAST)  # "scratch that: at most 2": the kind of limit, said again


_PAUSES = (",", ":", "—", "–", "-", "...", "…")  # the pause after 'no', 'sorry', 'wait' that makes them a correction


def _hesitation(words: list[Word], i: int) -> bool:
    """'Wait, no, just an I': an opener said again, or 'just' before what replaces."""
    w = words[i]
    nxt = words[i + 1] if i + 1 < len(words) else None
    return w.norm in TAKE_BACK_OPENERS and nxt is not None and nxt.norm in _PAUSES or w.norm == "just" \
        and nxt is not None and nxt.concept is C.DET


def _marker(words: list[Word], i: int) -> int:
    """How many words at i take back what was said before (0: none)."""
    w = words[i]
    if w.concept is C.CORRECT and not w.is_mark:
        return 1
    prev = words[i - 1] if i > 0 else None
    nxt = words[i + 1] if i + 1 < len(words) else None
    opens = prev is None or prev.is_mark
    if w.norm in TAKE_BACK_OPENERS and opens and i > 0 and nxt is not None and nxt.is_mark and nxt.norm in _PAUSES:
        length = 2  # "... no, stem first", "... sorry, 3", "Hmm, no: the person only"
        while i + length + 1 < len(words) and words[i + length].norm in TAKE_BACK_OPENERS \
                and words[i + length + 1].is_mark and words[i + length + 1].norm in _PAUSES:
            length += 2  # "... wait, no, let both work": the openers said one after another are one correction
        return length
    if w.norm in HESITATIONS and i > 0 and nxt is not None and not nxt.is_mark and nxt.norm in TAKE_BACK_OPENERS \
            and nxt.norm not in HESITATIONS:
        return 2  # "an ex um sorry an oh", "a T uh no an L": dictation writes the hesitation, not the comma
    if w.norm == "actually" and opens and i > 0:
        return 1  # "Actually make it the person"
    return 0


def _before(words: list[Word], start: int, kind: str) -> tuple[int, int] | None:
    """The last thing of that kind said before start (its first and end index)."""
    for k in range(start - 1, max(-1, start - _BACK), -1):
        found = _kind(words, k)
        if found is not None and found[0] == kind and found[1] <= start:
            first = k
            while kind in ("part", "place") and first > 0 and words[first - 1].concept in (C.POS, C.ORIENT, C.ORDINAL):
                first -= 1
            return first, found[1]
    return None


def _text(text: str, words: list[Word]) -> str:
    shown = [w for w in words if not w.is_mark]
    return text[shown[0].start:shown[-1].end] if shown else ""


_COLOUR_NOUNS = ("colour", "color", "colours", "colors")
_PLACE_WORDS = ("place", "position", "location", "placement", "spot")  # "forget the position": the place said


_SAYERS = ("i", "we", "i've", "we've")
_SAID = ("said", "wrote", "told", "asked", "mentioned", "typed")


def _forget_glyph(words: list[Word], i: int, k: int, m: int, end: int) -> tuple[list[Word], int, str] | None:
    """'Could you build a U? Oh, forget the U, let's have an O': the glyph said before, taken back by name, with
    another glyph said after it; the old glyph's words and the forgetting are dropped, the new glyph is read as said.
    Without another glyph after it, nothing is taken back here (what to build is then asked, meaning.py)."""
    digit = words[m].concept is C.NUMBER  # "Build a 3, scrap the 3 and do a 5": a digit, which reads as a number
    old = _before(words, i, "glyph") or (_before(words, i, "number") if digit else None)
    if old is None or _text_of(words[old[0]:old[1]]) != _text_of(words[m:end]):
        return None
    kinds = ("glyph", "number") if digit else ("glyph",)
    if not any(_kind(words, n) is not None and _kind(words, n)[0] in kinds for n in range(end, min(len(words), end + 8))):
        return None
    first = old[0] - (1 if old[0] > 0 and words[old[0] - 1].norm in ("a", "an", "the") else 0)
    while end < len(words) and words[end].is_mark and words[end].norm == ",":
        end += 1
    reading = "not " + " ".join(w.text for w in words[first:old[1]])
    # the statement that asked for the old glyph goes with it ("Could you build a U?"): its verb asked for it alone
    start = first
    while start > 0 and not (words[start - 1].is_mark and words[start - 1].norm in ".?!;\n"):
        start -= 1
    stop = old[1]
    while stop < i and not (words[stop].is_mark and words[stop].norm in ".?!;\n"):
        stop += 1
    if stop < i:
        stop += 1
    return [*words[:start], *words[stop:i], *words[end:]], end, reading


def _forget(words: list[Word], i: int, j: int) -> tuple[list[Word], int, str] | None:
    """'forget the colour', 'never mind the blue', 'Forget the bottom, put it at the top', 'ignore the top left': the
    colour or the place said before is taken back (the words left, where what took it back ends, and what it was read
    as); what is said after it, if anything, is read as said."""
    k = j
    while k < len(words) and k < j + 2 and (words[k].concept in (C.FILLER, C.STOP) or words[k].is_mark):
        k += 1
    said_by = _forgetting(words, k)
    if not said_by:
        return None
    m = k + said_by
    if m + 3 < len(words) and words[m].norm == "what" and words[m + 1].norm in _SAYERS and words[m + 2].norm in _SAID \
            and words[m + 3].norm == "about":
        m += 3  # "Ignore what I said about the top left", "forget what I told you about the colour"
    m += 1 if m < len(words) and words[m].norm == "about" else 0
    m += 1 if m < len(words) and words[m].concept is C.DET else 0
    if m >= len(words):
        return None
    said = _kind(words, m)
    kind = "colour" if words[m].norm in _COLOUR_NOUNS else "place" if words[m].norm in _PLACE_WORDS \
        else said[0] if said is not None and said[0] in ("colour", "place", "glyph") else None
    if kind is None and said is not None and said[0] == "number" and isinstance(words[m].value, int) \
            and 0 <= words[m].value <= 9 and (said[1] >= len(words) or words[said[1]].is_mark
                                              or words[said[1]].concept is C.AND):
        kind = "glyph"  # "Build a 3, scrap the 3 and do a 5": the digit built, taken back
    if kind is None:
        return None
    if kind == "glyph":
        return _forget_glyph(words, i, k, m, said[1] if said is not None else m + 1)
    old = _before(words, i, kind)
    if old is None or said is not None and said[0] == kind \
            and _text_of(words[m:said[1]]) != _text_of(words[old[0]:old[1]]):
        if said is not None and said[0] == "colour":
            # "in blue. Never mind the red": no red was said to take back; the colour is no rule of its own, and the
            # forgetting, a correction no rule reads, is asked back (meaning.py)
            for w in words[k:k + said_by]:
                w.concept = C.CORRECT
            for w in words[m:said[1]]:
                w.concept, w.value = C.FILLER, None
        return None  # "at the top. Forget the bottom": not what was said
    first, last = old
    if kind == "colour":
        first -= 1 if first > 0 and words[first - 1].norm in ("in", "with") else 0
    else:
        while first > 0 and words[first - 1].concept in (C.DET, C.PREP) and not words[first - 1].is_mark:
            first -= 1  # "at the bottom of the grid": the place with its preposition and what it is of
        if last < len(words) and words[last].concept is C.PART and words[last].value in _PLACE_NOUNS:
            last += 1
        if last + 1 < len(words) and words[last].concept is C.OF:
            last += 2 + (1 if last + 2 < len(words) and words[last + 1].concept is C.DET else 0) - 1
            last += 1 if last < len(words) and words[last].concept is C.FILLER else 0
    end = m + (said[1] - m if said is not None and said[0] == kind else 1)
    if kind == "place" and end < len(words) and words[end].concept is C.PART and words[end].value in _PLACE_NOUNS:
        end += 1
    reading = "no colour" if kind == "colour" else "not " + " ".join(w.text for w in words[first:last] if not w.is_mark)
    return [*words[:first], *words[last:i], *words[end:]], end, reading


def _forgetting(words: list[Word], k: int) -> int:
    """How many words at k say to forget what was said ('forget', 'ignore', 'never mind'; 0: none)."""
    if k >= len(words):
        return 0
    if words[k].norm in FORGET_WORDS:
        return 1
    return 2 if words[k].norm == "never" and k + 1 < len(words) and words[k + 1].norm == "mind" else 0


def _skip(words: list[Word], j: int) -> int:
    while j < len(words) and (words[j].is_mark or words[j].concept in _PREAMBLE) and not _kind(words, j):
        j += 1
    return j


def _not_but(words: list[Word], i: int) -> tuple[int, int, int] | None:
    """'not a C, an O', 'not red but blue': a thing taken back and, of the same kind, what replaces it (where what
    is taken back starts and ends, and where what replaces it ends); None if the words at i say no such thing."""
    if words[i].concept is not C.NEG or words[i].norm not in ("not", "no"):
        return None
    j = _skip(words, i + 1)
    taken = _kind(words, j) if j < len(words) and j <= i + 3 else None
    if taken is None:
        return None
    k = taken[1]
    if k < len(words) and words[k].is_mark and words[k].norm == ",":
        k += 1
    if k < len(words) and words[k].norm in ("but", "rather", "instead"):
        k += 1
    m = _skip(words, k)
    new = _kind(words, m) if m < len(words) and m <= k + 3 else None  # (", I want the R")
    if new is None or new[0] != taken[0] or _text_of(words[j:taken[1]]) == _text_of(words[m:new[1]]):
        return None
    return j, taken[1], m


def _placing(words: list[Word], j: int) -> bool:
    """'On second thought, put it on the left', 'I changed my mind, move it to the top': a verb of placing said of
    the glyph ('it') says no more than 'make it' does; what follows is what replaces."""
    return words[j].concept is C.DO and j + 1 < len(words) and words[j + 1].concept is C.PRON


def _not_after(words: list[Word], i: int, text: str, read: dict[str, str]) -> tuple[list[Word], int] | None:
    """'the digit 4, er, the letter A, not 4', 'in red, um, blue, not red': what replaces said first, then what it
    takes back, after 'not', at the end of its statement; the thing said before is replaced (the words left and where
    to go on reading; None if the words at i say no such thing)."""
    if words[i].concept is not C.NEG or words[i].norm != "not" or i < 2 or words[i - 1].norm != ",":
        return None
    j = _skip(words, i + 1)
    taken = _kind(words, j) if j < len(words) and j <= i + 3 else None
    if taken is None or taken[1] < len(words) and not words[taken[1]].is_mark:
        return None  # "..., not the robot places the corners": a statement of its own
    k = i - 2  # the last word of what replaces, before ", not"
    digit = taken[0] == "number" and isinstance(words[j].value, int) and 0 <= words[j].value <= 9
    kinds = (taken[0], "glyph") if digit else (taken[0],)  # "not 4": the digit taken back, said bare
    start = next((n for n in range(k, max(-1, k - 3), -1) if (f := _kind(words, n)) is not None
                  and f[0] in kinds and f[1] == k + 1), None)
    if start is None:
        return None
    kind = _kind(words, start)[0]
    while kind == "glyph" and start > 0 and words[start - 1].concept in _GLYPH_KINDS:
        start -= 1  # "the letter A": the kind of glyph goes with it
    between = start
    while between > 0 and (words[between - 1].is_mark or words[between - 1].concept in (C.FILLER, C.STOP, C.DET, C.PREP)
                           or words[between - 1].norm in HESITATIONS):
        between -= 1  # ", er, the", ", um, in": the hesitation before what replaces
    old = _before(words, between, kind)
    if old is None or between == start or _text_of(words[old[0]:old[1]])[-1:] != _text_of(words[j:taken[1]])[-1:]:
        return None
    first = old[0]
    while kind == "glyph" and first > 0 and words[first - 1].concept in _GLYPH_KINDS:
        first -= 1  # "the digit 4": the old kind of glyph is taken back with it
    new = words[start:k + 1]
    read[_text(text, words[first:taken[1]])] = _text(text, new)
    return [*words[:first], *new, *words[old[1]:between], *words[taken[1]:]], first + len(new)


def _statement_end(words: list[Word], k: int) -> int:
    while k < len(words) and not (words[k].is_mark and words[k].norm in ".;!?\n"):
        k += 1
    return k


def _text_of(words: list[Word]) -> str:
    return " ".join(w.norm for w in words if not w.is_mark)


def _replaced(words: list[Word], i: int, text: str, read: dict[str, str]) -> list[Word] | None:
    """'Build a C. Wait, not a C, an O': the thing said before and taken back by 'not' is replaced by what follows
    it (the words left; None when nothing the same was said before)."""
    found = _not_but(words, i)
    if found is None:
        return None
    j, taken_end, m = found
    kind, new_end = _kind(words, m)
    old = _before(words, i, kind)
    if old is None and kind == "glyph":
        # "Sorry, not the P, I want the R": a glyph said not to be built, with none said before: what follows it is
        read[_text(text, words[i:new_end])] = _text(text, words[m:new_end])
        return [*words[:i], *words[m:]]
    if old is None or _text_of(words[old[0]:old[1]])[-1:] != _text_of(words[j:taken_end])[-1:]:
        return None
    read[_text(text, words[old[0]:new_end])] = _text(text, words[m:new_end])
    return [*words[:old[0]], *words[m:new_end], *words[old[1]:i], *words[new_end:]]


def retract(words: list[Word], text: str) -> tuple[list[Word], dict[str, str]]:
    """The words with every correction applied, and what each correction was read as."""
    read: dict[str, str] = {}
    i = 0
    while i < len(words):
        replaced = _replaced(words, i, text, read)
        if replaced is not None:
            words = replaced
            continue
        taken_back = _not_after(words, i, text, read)
        if taken_back is not None:
            words, i = taken_back
            continue
        after = _said_before_marker(words, i, text, read)
        if after is not None:
            words, i = after
            continue
        length = _marker(words, i)
        opens = i > 0 and (words[i - 1].is_mark or words[i - 1].concept is C.FILLER and (i == 1 or words[i - 2].is_mark))
        if not length and _forgetting(words, i) and opens:  # ("..., actually scrap the 3 and do a 5")
            forgotten = _forget(words, i, i)  # "Forget the bottom, put it at the top": the forgetting opens its statement
            if forgotten is not None:
                read[_text(text, words[i:forgotten[1]])] = forgotten[2]
                words = forgotten[0]
                continue
        if not length:
            i += 1
            continue
        forgotten = _forget(words, i, i + length)
        if forgotten is not None:
            read[_text(text, words[i:forgotten[1]])] = forgotten[2]
            words = forgotten[0]
            continue
        reversed_ = _reversal(words, i, i + length, text, read)
        if reversed_ is not None:
            words, i = reversed_
            continue
        statement = _statement_after(words, i, i + length)
        if statement is not None:
            read[_text(text, words[statement[0]:statement[1]])] = _text(text, words[i + length:statement[2]])
            words = statement[3]
            continue
        j, limit = i + length, None
        while j < len(words) and (words[j].is_mark or words[j].concept in _PREAMBLE or _hesitation(words, j)
                                  or words[j].concept in _LIMITS or _placing(words, j)) and not _kind(words, j):
            limit = j if words[j].concept in _LIMITS and limit is None else limit
            j += 1
        found = _kind(words, j) if j < len(words) else None
        old = _before(words, i, found[0]) if found is not None else None
        if found is not None and old is None and words[j].concept is C.NUMBER and found[0] in ("glyph", "number"):
            # "Build the digit 7. Actually, make it a 1", "Build a 3. Sorry, a 5": a digit, built or counted
            old = _before(words, i, "number" if found[0] == "glyph" else "glyph")
            old = old if old is not None and words[old[0]].concept is C.NUMBER else None
        if found is None or old is None:
            i += length
            continue
        if limit is not None and found[0] == "number":
            # "at most 5 blocks. Scratch that: at most 2": the limit said again with its number replaces both
            old = (old[0] - 1 if old[0] > 0 and words[old[0] - 1].concept in _LIMITS else old[0], old[1])
            j = limit
        if found[0] == "glyph":
            # "the digit 1, or rather the letter I": the kind of glyph is said again with it, and replaces the old one
            while j > i + length and words[j - 1].concept in _GLYPH_KINDS:
                j -= 1
            if any(w.concept in _GLYPH_KINDS for w in words[j:found[1]]):
                while old[0] > 0 and words[old[0] - 1].concept in _GLYPH_KINDS:
                    old = (old[0] - 1, old[1])
        if found[0] == "place":
            # "in the centre — correction, in the top right corner": the place said again whole, with its preposition
            # and its noun, replaces the old one with its own
            j, found, old = _whole_place(words, i + length, j, found, old)
        new = words[j:found[1]]
        if found[0] in ("part", "agent") and _text_of(words[old[0]:old[1]]) == _text_of(new) \
                and not any(w.is_mark and w.norm in ".;!?\n" for w in words[old[1]:i - 1]):
            # "corners human. Scratch that: corners robot": the part said again, so the statement is what changes:
            # the one before the marker is taken back whole, the one after stands
            start = old[0]
            while start > 0 and words[start - 1].concept is C.DET:
                start -= 1
            read[_text(text, words[start:i + length])] = _text(text, words[j:_statement_end(words, j)])
            words = [*words[:start], *words[j:]]
            i = start
            continue
        tail = found[1]
        if tail < len(words) and words[tail].concept is C.CORRECT and words[tail].norm in ("i mean", "i meant") \
                and (tail + 1 == len(words) or words[tail + 1].is_mark):
            tail += 1  # "the top left... sorry, bottom right I mean": the correction said on both sides, one correction
        tail = _said_again(words, old[1], i, tail)  # "foot first. no, stem first": what followed is said again
        if tail + 1 < len(words) and words[tail].is_mark and words[tail].norm == ",":
            tail += 1
        again = tail + 1 < len(words) and words[tail].norm == "no" and words[tail + 1].is_mark  # ", no, an L": one more
        ahead = min(len(words), tail + 4)  # (a mission may end within the four words)
        if tail < len(words) and words[tail].concept is C.NEG and not again \
                and _before(words[:ahead], ahead, found[0]):
            tail = min(len(words), _skip_to(words, tail, found[0]))  # ", not the robot": what was taken back
        read[_text(text, words[old[0]:found[1]])] = _text(text, new)
        words = [*words[:old[0]], *new, *words[old[1]:i], *words[tail:]]
        i = old[0] + len(new)
    for k, w in enumerate(words):
        w.pos = k
    return words, read


_TRAILING = ("i mean", "i meant", "rather", "i should say", "i should have said", "sorry")


def _said_before_marker(words: list[Word], i: int, text: str, read: dict[str, str]) -> tuple[list[Word], int] | None:
    """'in red, er, blue I mean', 'the top left... top right, sorry': the correction said after what replaces,
    at the end of its statement; what of the same kind was said before is taken back (the words left, and where to
    go on reading; None if the words at i say no such thing)."""
    w = words[i]
    if not (w.concept is C.CORRECT or w.norm == "sorry") or w.is_mark or w.norm not in _TRAILING:
        return None
    nxt = words[i + 1] if i + 1 < len(words) else None
    if nxt is not None and not (nxt.is_mark and nxt.norm in ".;!?,\n"):
        return None  # "..., I mean blue": said before what replaces, read as such
    k = i - 1
    while k >= 0 and words[k].is_mark and words[k].norm == ",":
        k -= 1
    noun = k >= 0 and words[k].concept is C.PART and words[k].value == "cell"  # "2 blocks I mean"
    start = next((n for n in range(k, max(-1, k - 3), -1) if (f := _kind(words, n)) is not None
                  and f[1] == k + 1 - noun), None)
    if start is None:
        return None
    kind = _kind(words, start)[0]
    between = start
    while between > 0 and (words[between - 1].is_mark or words[between - 1].concept in (C.FILLER, C.STOP, C.DET)
                           or words[between - 1].norm in ("sorry", "oops", "whoops", "oh")):
        between -= 1  # ", er, ", "... sorry, ": the hesitation before what replaces
    old = _before(words, between, kind)
    if old is None or between == start:
        return None
    new = words[start:k + 1]
    read[_text(text, words[old[0]:i + 1])] = _text(text, new)
    return [*words[:old[0]], *new, *words[old[1]:between], *words[i + 1:]], old[0] + len(new)


_ORDER_WORDS = (C.FIRST, C.THEN, C.LAST, C.BEFORE, C.AFTER)
_PLACE_NOUNS = ("corner", "side", "half")  # what a place may end with: "the top right corner", "the left side"


def _whole_place(words: list[Word], start: int, j: int, found: tuple[str, int],
                 old: tuple[int, int]) -> tuple[int, tuple[str, int], tuple[int, int]]:
    """A place said after a correction, whole: from its preposition ("in the top right corner") to its noun; the place
    taken back then goes with its own preposition and article (where the new place and the old one start and end)."""
    end = found[1]
    if end < len(words) and words[end].concept is C.PART and words[end].value in _PLACE_NOUNS:
        end += 1  # "the top right corner"
    prep = next((k for k in range(j - 1, start - 1, -1) if words[k].concept is C.PREP and not words[k].is_mark), None)
    first = old[0]
    if prep is not None:
        while first > 0 and words[first - 1].concept in (C.DET, C.PREP) and not words[first - 1].is_mark:
            first -= 1  # "in the top left": the old place's own preposition goes with it
    last = old[1]
    if end > found[1] and last < len(words) and words[last].concept is C.PART and words[last].value in _PLACE_NOUNS:
        last += 1  # "in the top left corner, I mean in the bottom right corner"
    return (j if prep is None else prep), (found[0], end), (first, last)


def _reversal_length(words: list[Word], k: int) -> int:
    """How many words at k say 'the other way round' ('vice versa', 'swap them'), 0: none."""
    norms = [w.norm for w in words[k:k + 4]]
    return next((len(p) for p in REVERSAL_PHRASES if tuple(norms[:len(p)]) == p), 0)


def _reversal(words: list[Word], i: int, j: int, text: str, read: dict[str, str]) -> tuple[list[Word], int] | None:
    """'Bottom row first, then the top row - no, the other way round: top row first': the order said before the
    correction is taken back, and the order said after it stands; with none said after it ('... no, vice versa'),
    the two parts of the order before swap places. The words left and where to go on reading; None when the words
    after the correction say no reversal or no order was said before."""
    k = j
    while k < len(words) and (words[k].is_mark or words[k].concept is C.FILLER):
        k += 1
    length = _reversal_length(words, k)
    if not length:
        return None
    start = i
    while start > 0 and (words[start - 1].is_mark or words[start - 1].concept is C.FILLER):
        start -= 1
    first = start
    while first > 0 and not (words[first - 1].is_mark and words[first - 1].norm in ".;!?"):
        first -= 1
    said = words[first:start]
    if not any(w.concept in _ORDER_WORDS for w in said):
        return None
    m = k + length
    while m < len(words) and words[m].is_mark and words[m].norm not in ".;!?":
        m += 1
    end = m
    while end < len(words) and not (words[end].is_mark and words[end].norm in ".;!?"):
        end += 1
    if any(w.concept in _ORDER_WORDS for w in words[m:end]):  # the order said again: it replaces the one before
        read[_text(text, words[first:m])] = _text(text, words[m:end])
        kept = _glyphs(said)  # "Build an E, the middle bar after the stem. no, reverse that: ...": the E stays
        return [*words[:first], *kept, *([said[-1]] if kept and said[-1].is_mark else []), *words[m:]], first + len(kept)
    parts = [(n, _kind(said, n)) for n in range(len(said))]
    spans = []
    for n, found in parts:
        if found is not None and found[0] == "part" and not any(a <= n < b for a, b in spans):
            a = n
            while a > 0 and said[a - 1].concept in (C.POS, C.ORIENT, C.ORDINAL):
                a -= 1
            spans.append((a, found[1]))
    if len(spans) != 2 or m != end:
        return None
    (a1, b1), (a2, b2) = spans
    swapped = [*said[:a1], *said[a2:b2], *said[b1:a2], *said[a1:b1], *said[b2:]]
    read[_text(text, words[first:m])] = _text(text, said[a2:b2]) + " and " + _text(text, said[a1:b1]) + " swapped"
    return [*words[:first], *swapped, *words[m:]], first + len(swapped)


_SAYS = (C.LET, C.DO, C.GIVE, C.KEEP, C.USE, C.ONLY, C.BEGIN, C.FIRST)  # a statement of its own after the correction
# ("let me rephrase: start with the top bar")


def _statement_after(words: list[Word], i: int, j: int) -> tuple[int, int, int, list[Word]] | None:
    """'the person alone builds the T.. hmm no, let both of them work on it': a statement after the correction
    takes back the statement before it, but for what it builds (the first and last index of what was taken
    back, the end of the new statement, and the words left)."""
    k = j
    while k < len(words) and words[k].is_mark:
        k += 1
    subject = k
    while subject < len(words) and subject < k + 3 and words[subject].concept in (C.DET, C.HUMAN, C.ROBOT):
        subject += 1  # "I take that back, the robot places the corners": the statement's subject, then its verb
    if not (k < len(words) and words[k].concept in _SAYS
            or subject > k and subject < len(words) and words[subject].concept in (*_SAYS, C.MODAL)
            and any(w.concept in (C.HUMAN, C.ROBOT) for w in words[k:subject])):
        return None
    start = i
    while start > 0 and (words[start - 1].is_mark or words[start - 1].concept is C.FILLER):
        start -= 1  # "the T.. hmm": the marks and the hesitation between
    first = start
    while first > 0 and not (words[first - 1].is_mark and words[first - 1].norm in ".;!?"):
        first -= 1
    said = words[first:start]
    if not any(w.concept in (C.HUMAN, C.ROBOT, C.PART, C.COLOUR, C.NUMBER) for w in said):
        return None
    kept = _glyphs(said)
    if not kept:
        return None
    end = k
    while end < len(words) and not (words[end].is_mark and words[end].norm in ".;!?"):
        end += 1
    return first, start, end, [*words[:first], *kept, *[w for w in words[start:i] if w.is_mark], *words[k:]]


def _glyphs(said: list[Word]) -> list[Word]:
    """The glyph said in a statement taken back, with its article and the verb that builds it ("Only the person
    should build this O. Correction: only the arm": build this O): what it builds stays."""
    glyph = [n for n in range(len(said)) if _kind(said, n) is not None and _kind(said, n)[0] == "glyph"]
    verb = next((n for n in range(glyph[0] - 1, max(-1, glyph[0] - 4), -1) if said[n].concept is C.BUILD), None) \
        if glyph else None
    return [w for n, w in enumerate(said) if n in glyph or n == verb
            or n + 1 < len(said) and said[n].concept is C.DET and n + 1 in glyph]


def _said_again(words: list[Word], start: int, i: int, tail: int) -> int:
    """Past what followed the thing taken back (words[start:i]) when it is said again after what replaces it, whole
    or to its statement's end ("the human places at most 2 blocks - sorry, I meant the robot places at most 2")."""
    said = [w.norm for w in words[start:i] if not w.is_mark and w.concept is not C.FILLER]
    k = tail
    while k < len(words) and k - tail < len(said) and words[k].norm == said[k - tail]:
        k += 1
    matched = k - tail
    ends = k == len(words) or words[k].is_mark and words[k].norm in ".;!?"
    return k if said and (matched == len(said) or matched >= 2 and ends) else tail


def _skip_to(words: list[Word], k: int, kind: str) -> int:
    """The index after the thing of that kind at most three words after k ("not the robot")."""
    for m in range(k + 1, min(len(words), k + 4)):
        found = _kind(words, m)
        if found is not None and found[0] == kind:
            return found[1]
    return k
