"""An agent that cannot work today, in the words people use for a machine or a person: "the arm is broken
today", "arm offline", "the robot is down for maintenance", "the gripper on the arm snapped this morning",
"our human operator just went home sick", "the person is on holiday this week", "Sam (the person who works
next to the arm) is off sick", "Dave, who normally works beside the arm, is on holiday", "Nobody's at the table
today", "the robot is unavailable and so is the person".

Read with the context (context.py), before the goal and the rules: such a statement is no story to drop but a
rule, the other kind places every block (an agent named by its id never does). The words that say it are the
lexicon's (UNAVAILABLE, UNAVAILABLE_AFTER_BE, UNAVAILABLE_PHRASES); one pass over the segment.
"""

from __future__ import annotations

from .lexicon import (
    ALL_OF,
    AWAY_EVENTS,
    FUTURE_MODALS,
    NOBODY,
    NONE_OF,
    NOT_NEEDED,
    NOT_NEEDED_TAIL,
    NOT_TODAY,
    SERVICE_NOUNS,
    SERVICE_VERBS,
    SOME_OF,
    STATE_VERBS,
    TODAY_WORDS,
    UNAVAILABLE,
    UNAVAILABLE_AFTER_BE,
    UNAVAILABLE_PHRASES,
    UNTIL_WORDS,
    C,
)
from .word import Word

__all__ = ["also_out", "unavailable", "until_span"]

_LONGEST = max(len(p) for p in UNAVAILABLE_PHRASES)
_ASKS = (C.BUILD, C.SPELL, C.KEEP, C.GIVE, C.LIMIT, C.WITHOUT)


def _agent(words: list[Word], i: int) -> bool:
    w = words[i]
    if w.concept not in (C.HUMAN, C.ROBOT) or w.value == "by_hand":
        return False
    prev = words[i - 1] if i > 0 else None
    return not (w.norm in ("hand", "hands") and prev is not None and (prev.norm in ("its", "their", "his", "her")
                                                                         or prev.norm.endswith("'s")))


def _says_unavailable(words: list[Word], k: int) -> int:
    """How many words at k say that someone cannot work (0: none)."""
    for length in range(min(_LONGEST, len(words) - k), 0, -1):
        if tuple(w.norm for w in words[k:k + length]) in UNAVAILABLE_PHRASES and _gone(words, k + length):
            return length
    w = words[k]
    if w.norm in UNAVAILABLE:
        return 1
    if w.norm in SERVICE_NOUNS and any(x.norm in SERVICE_VERBS and not x.is_mark for x in words[max(0, k - 4):k]):
        return 1  # "is getting a software update", "is in for a service"
    before = words[k - 1] if k > 0 else None
    if w.norm in ("at", "on", "in") and before is not None and before.norm in STATE_VERBS:
        # "the two people are at a safety training all day", "the operator is on a course": away at an event
        j = k + 1
        if j < len(words) and words[j].concept is C.DET:
            j += 1
        for n in range(j, min(len(words), j + 4)):
            if words[n].norm in AWAY_EVENTS:
                return n - k + 1
            if words[n].is_mark and words[n].norm != "-" or words[n].concept not in (C.UNKNOWN, C.FILLER, C.FIRST,
                                                                                        C.ORDINAL, C.STOP):
                break  # ("at a first-aid workshop": the event's own words between)
    before = words[k - 1] if k > 0 else None
    return 1 if w.norm in UNAVAILABLE_AFTER_BE and before is not None and before.norm in STATE_VERBS else 0


_LEAVING = ("leave", "go", "run")  # "had to leave", "has to go": gone, unless an object or an order follows
_AFTER_LEAVING = ("for", "early", "home", "today", "now", "so", "and", "because", "this", "out", "but", "again")


def _gone(words: list[Word], end: int) -> bool:
    """A phrase of leaving ends its statement or says when or why ("had to leave for the dentist"); with an object
    after it ("has to leave the stem to the human", "has to go first") it is no absence."""
    if words[end - 1].norm not in _LEAVING or end >= len(words):
        return True
    return words[end].is_mark or words[end].norm in _AFTER_LEAVING


def _name(words: list[Word]) -> int | None:
    """'Tom is off today': a name opening the statement, where its agent would be (who is Tom? asked back)."""
    k = 0
    while k < len(words) and words[k].concept in (C.AND, C.STOP, C.FILLER) and not words[k].text[:1].isupper():
        k += 1
    w = words[k] if k < len(words) else None
    if w is not None and w.concept is C.UNKNOWN and w.text[:1].isupper() and not w.upper and w.read_as is None \
            and not w.is_letter and k + 1 < len(words) and words[k + 1].norm in STATE_VERBS:
        return k
    return None


def _person(said: Word) -> Word:
    """A person of the mission standing for words that say one without naming the kind ('nobody', 'Dave, who works
    beside the arm')."""
    return Word(said.text, "person", C.HUMAN, start=said.start, end=said.end)


_PRESENT = frozenset({"here", "around", "present", "available", "free", "in", "at", "today", "working", "about"})
_SAYS_WHO_PLACES = (C.PART, C.LIMIT, C.MOST, C.FEWER, C.ATLEAST, C.NUMBER, C.COLOUR)


def _nobody_present(words: list[Word]) -> Word | None:
    """'Nobody's at the table today', 'there is no one here', 'no one can come in today': no person works today."""
    k = 0
    while k < len(words) and (words[k].concept in (C.AND, C.STOP, C.FILLER) or words[k].norm in ("there", "there's")
                              or words[k].concept is C.BE):
        k += 1
    if k >= len(words) or not (words[k].norm in NOBODY or words[k].norm in ("nobody's", "no-one's", "noone's")):
        return None
    rest = words[k + 1:]
    if rest and rest[0].norm in ("else", "but", "except") or any(w.concept in _SAYS_WHO_PLACES for w in rest):
        return None  # "and nobody else", "nobody places the top row": who places, a rule
    if _present(rest) or any(_says_unavailable(rest, n) for n in range(len(rest))) \
            or any(w.norm in ("come", "coming", "work", "help", "staff", "staffing") for w in rest):
        return words[k]
    return None


def _present(rest: list[Word]) -> bool:
    """'(nobody)'s at the table', '(no one from the team) is in': a word of presence, no activity before it ('nobody
    could stop laughing at the demo' tells what no one could help doing, no absence)."""
    p = next((n for n, w in enumerate(rest) if w.norm in _PRESENT), None)
    return p is not None and not any(w.concept is C.UNKNOWN and w.norm.endswith("ing") for w in rest[:p])


_THE_TEAM = ("them", "us", "you", "those", "these")  # "neither of them": the team, no kind said
_COME = ("come", "coming", "work", "working", "help", "make")  # "none of our operators can come": present, negated


def _quantified(words: list[Word]) -> list[Word] | None:
    """'Neither of the two people is around', 'both robots are down', 'one of the two is off today': a subject that
    a quantifier says of the team (lexicon NONE_OF, ALL_OF, SOME_OF). None of a kind present, or all of it out: that
    kind cannot work. No kind said ('neither of them'), or one of them out that the words do not name: who is out is
    asked back (a word that names no kind, as a name does; value 'which' for one of several). None: no such
    subject, or it says nothing of today ('neither of them is sick': both work)."""
    k = 0
    while k < len(words) and words[k].concept in (C.AND, C.FILLER):
        k += 1
    if k + 1 >= len(words):
        return None
    q = words[k]
    which = "none" if q.norm in NONE_OF else "all" if q.norm in ALL_OF else "some" if q.norm in SOME_OF else None
    if which is None:
        return None
    j = k + 1
    of = words[j].concept is C.OF
    j += of
    while j < len(words) and (words[j].concept is C.DET or words[j].concept is C.NUMBER and j > k + 1):
        j += 1  # "of the two", "of our three"
    agent = words[j] if j < len(words) and _agent(words, j) else None
    if agent is not None or j < len(words) and of and words[j].norm in _THE_TEAM:
        j += 1
    elif not of or j == k + 2 and words[j - 1].concept is not C.NUMBER and words[j - 1].concept is not C.DET:
        return None  # "one more thing", "all of it"
    if j < len(words) and words[j].norm in ("nor", "or", "and"):
        return None  # "neither the robot nor the person": each said, read as they are
    rest = words[j:]
    if not rest or any(w.concept in _SAYS_WHO_PLACES or w.concept in _ASKS for w in rest):
        return None  # "none of the humans places the top row": who places, a rule
    out = any(_says_unavailable(rest, n) for n in range(len(rest)))
    if which == "none":
        out = not out and any(w.norm in _PRESENT or w.norm in _COME for w in rest)
    if not out:
        return None
    if agent is not None and which != "some":
        return [agent]
    said = words[k:j]
    return [Word(" ".join(w.text for w in said), "one of them", C.UNKNOWN, value="which" if which == "some" else None,
                 start=said[0].start, end=said[-1].end)]


def _described(words: list[Word]) -> tuple[Word, int] | None:
    """'Dave, who normally works beside the arm, is on holiday': a name, then who they are; the agent the
    description says (a person who works beside the arm is a person), and where the statement's verb is."""
    if len(words) < 4 or not (words[0].concept is C.UNKNOWN and words[0].text[:1].isupper() and not words[0].is_letter
                              and words[1].norm in ("who", "whom", "that")):
        return None
    verb = next((n for n in range(2, len(words)) if words[n].norm in STATE_VERBS | {"can't", "cannot", "won't"}
                 and n > 2), None)
    if verb is None:
        return None
    said = words[2:verb]
    if said and said[0].norm in ("is", "'s") and len(said) > 1:  # "Rex, who is our arm, is broken": what Rex is
        named = next((w for w in said[1:] if _agent(said, said.index(w))), None)
        if named is not None:
            return named, verb
    human = next((w for w in said if w.concept is C.HUMAN), None)
    if human is not None:
        return human, verb
    if any(w.concept is C.ROBOT for w in said):
        return _person(words[0]), verb  # who works beside, with or at the arm: a person
    return None


def unavailable(segment: list[Word]) -> list[Word]:
    """The agents a segment says cannot work today (its subject, 'the robot and the person' both), or none; a name
    where the agent would be ('Tom is off today': no agent of the mission, asked back) is returned as it is."""
    words = _to_until([w for w in segment if not w.is_mark])
    today = _today(words)
    said = {n + m for n in range(len(words)) for m in range(_says_unavailable(words, n))}  # ("on leave": no 'leave')
    if any(w.norm in NOT_TODAY and not (today and w.norm in FUTURE_MODALS)
           or w.concept in _ASKS and not w.used and n not in said for n, w in enumerate(words)):
        return []
    quantified = _quantified(words)
    if quantified is not None:
        return quantified
    nobody = _nobody_present(words)
    if nobody is not None:
        return [_person(nobody)]
    described = _described(words)
    first: int | None
    if described is not None:
        agent, verb = described
        return [agent] if any(_says_unavailable(words, k) for k in range(verb, len(words))) else []
    first = next((i for i in range(len(words)) if _agent(words, i)), None)
    if first is None:
        first = _name(words)
    if first is None:
        return []
    if any(w.concept is C.LET and k + 1 < len(words) and (words[k + 1].concept in (C.DET, C.HUMAN, C.ROBOT, C.PRON))
           and not (w.norm in ("has", "have", "had") and k > 0 and _agent(words, k - 1))  # "the human has a sprain"
           for k, w in enumerate(words)):
        return []  # "let the robot rest": a request (but "the person we have at the table" says who)
    if any(_says_unavailable(words, k) for k in range(first + 1, len(words))) or _not_needed(words, first):
        return [words[first], *_and_agents(words, first)]
    return []


def _to_until(words: list[Word]) -> list[Word]:
    """The words before an 'until' that says when the absence ends ('offline until tomorrow', 'away till Monday'):
    the agent is out now, and the day it comes back says nothing of today."""
    k = next((n for n, w in enumerate(words) if w.norm in UNTIL_WORDS and n > 0), None)
    if k is None or any(w.concept in (C.PART, C.HUMAN, C.ROBOT, C.END) for w in words[k + 1:]):
        return words  # "the robot waits until the stem is done": an order, no time it comes back
    return words[:k] if any(_says_unavailable(words[:k], n) for n in range(k)) else words


def until_span(words: list[Word]) -> list[Word]:
    """The words from an 'until' that ends a statement that an agent cannot work ('The robot is offline until
    tomorrow'): when the absence ends, no time of the plan (clock.py leaves them to the context)."""
    k = next((n for n, w in enumerate(words) if w.norm in UNTIL_WORDS and n > 0), None)
    if k is None or len(_to_until(words)) == len(words) or not unavailable(words):
        return []
    return words[k:]


def _today(words: list[Word]) -> bool:
    """Is today said outright ('today', 'now', 'this morning'): 'the arm will be offline today' is today's state."""
    return any(w.norm in TODAY_WORDS or w.norm == "this" and k + 1 < len(words)
               and words[k + 1].norm in ("morning", "afternoon", "evening")
               for k, w in enumerate(words))


def _not_needed(words: list[Word], first: int) -> bool:
    """'the robot is not needed', 'the robot is not need', 'human not touch', 'the person isn't required': the
    agent has no part in the work, said to end its statement (not 'the human does not touch the corners': a rule)."""
    k = first + 1
    while k < len(words) and (words[k].concept in (C.BE, C.DO, C.MODAL) or words[k].norm in STATE_VERBS) \
            and words[k].concept is not C.NEG:
        k += 1
    if k >= len(words) or words[k].concept is not C.NEG or words[k].norm not in ("not", "isn't", "aren't", "don't",
                                                                                  "doesn't", "no", "never",
                                                                                  "do not", "does not", "did not"):
        return False
    rest = [w for w in words[k + 1:] if w.concept not in (C.FILLER, C.STOP) and w.norm not in NOT_NEEDED_TAIL]
    return len(rest) == 1 and rest[0].norm in NOT_NEEDED


def _and_agents(words: list[Word], first: int) -> list[Word]:
    """'the robot and the person are both off': the agents joined to the subject, of another kind."""
    k = first + 1
    out: list[Word] = []
    while k + 1 < len(words) and words[k].norm in ("and", "&", "nor"):
        k += 1
        while k < len(words) and words[k].concept is C.DET:
            k += 1
        if k < len(words) and _agent(words, k):
            if words[k].concept is not words[first].concept:
                out.append(words[k])
            k += 1
        else:
            break
    return out


_ALSO = ("too", "also", "as well", "either", "neither")


def also_out(segment: list[Word]) -> Word | None:
    """'... and so is the person', 'the human too', 'as is the arm', 'neither is the person': after a statement that
    an agent cannot work, another agent said in the same state (the agent), else None."""
    words = [w for w in segment if not w.is_mark]
    while words and words[0].concept in (C.AND, C.STOP) and words[0].norm not in ("so", "as", "neither", "nor"):
        words = words[1:]
    if not words or any(w.concept in _ASKS or w.concept in _SAYS_WHO_PLACES for w in words):
        return None
    k = next((i for i in range(len(words)) if _agent(words, i)), None)
    if k is None:
        return None
    head = [w.norm for w in words[:k] if w.concept is not C.DET]
    tail = [w.norm for w in words[k + 1:]]
    echo = len(head) >= 2 and head[0] in ("so", "as", "neither", "nor") and head[-1] in STATE_VERBS | {
        "does", "do", "can", "can't", "is", "are"} and len(head) <= 3
    alone = not head and " ".join(t for t in tail if t not in STATE_VERBS) in _ALSO
    return words[k] if echo or alone else None
