"""A person's preference said in the chat ("I'd rather do the corners", "give me fewer blocks",
"not so close to me", "I'm tired"), its withdrawal ("forget my preferences", "I'm fine doing the
corners again"), or who is speaking ("I'm h1"): recognised here, apart from the grammar.

Only a message that is one of these statements as a whole is one (filler and a scope aside): a
mission ("Build an L, I'm tired") stays the grammar's, which reads "I" as the human, for that mission
only. What a statement says of a part ("the corners") is read by the grammar itself, on the same
statement said of the person in the third person ("h1 places the corners"), so that a preference is
an ordinary spec rule: a part assignment or avoidance, a limit, a separation; "I'm tired" is the
grammar's own reading of it, the effort weight of the objective (service/preferences.py applies
them to missions).

The scope is said, or the kind's default: "today", "for now", "this time", "for this mission" hold
for one mission; "from now on", "always", "until I say otherwise" until withdrawn. Tiredness passes
(this mission), a wish about the work lasts (until withdrawn).

Word by word and by anchored patterns over a short message: no backtracking over long input (a
message longer than MAX_CHARS is no statement).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

from planner_service.domain.preferences import PreferenceKind, Scope

__all__ = ["MAX_CHARS", "Identify", "Said", "Show", "Statement", "Withdraw", "recognise"]

MAX_CHARS = 200

Withdrawn = Literal["all", "part", "avoid", "fewer", "distance", "tired"]


@dataclass(frozen=True)
class Said:
    """A preference: its kind, the part it names (in the speaker's words), a count, its scope (None:
    the kind's default), and who is speaking when the message says so ("I'm h1, ...")."""

    kind: PreferenceKind
    part: str | None = None
    count: int | None = None
    scope: Scope | None = None
    speaker: str | None = None


@dataclass(frozen=True)
class Withdraw:
    """Take back preferences: all of the speaker's, or those of a kind (about a part, for `part`)."""

    what: Withdrawn
    part: str | None = None
    speaker: str | None = None


@dataclass(frozen=True)
class Identify:
    """'I'm h1': the conversation speaks for this person from now on."""

    agent_id: str


@dataclass(frozen=True)
class Show:
    """'What are my preferences?'"""

    speaker: str | None = None


Statement = Said | Withdraw | Identify | Show

_MISSION_SCOPE = (
    r"for today|today|for now|for the moment|right now|this time|just this once|for this mission|"
    r"for this one|on this mission|in this mission|this mission|for the rest of (?:it|this mission|the mission)"
)
_STANDING_SCOPE = (
    r"from now on|from here on|always|in general|in future|in the future|until i say otherwise|"
    r"until further notice|for good|every time|all the time|for every mission|permanently"
)
_SCOPES = re.compile(rf"(?:^|\s)(?:(?P<mission>{_MISSION_SCOPE})|(?P<standing>{_STANDING_SCOPE}))(?=\s|$)")
_FIRST = {
    "please",
    "ok",
    "okay",
    "actually",
    "hey",
    "well",
    "so",
    "oh",
    "hmm",
    "um",
    "uh",
    "also",
    "and",
    "but",
    "honestly",
    "sorry",
    "look",
    "listen",
    "hi",
    "hello",
}
_LAST = {
    "please",
    "thanks",
    "thank you",
    "if possible",
    "if you can",
    "if that's ok",
    "if that's okay",
    "if that is ok",
    "ok",
    "okay",
    "though",
    "too",
    "as well",
}
_NUMBERS = {
    "one": 1,
    "two": 2,
    "three": 3,
    "four": 4,
    "five": 5,
    "six": 6,
    "seven": 7,
    "eight": 8,
    "nine": 9,
    "ten": 10,
    "eleven": 11,
    "twelve": 12,
    "a single": 1,
    "a couple of": 2,
    "a couple": 2,
}
_N = r"(?P<n>\d{1,3}|one|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|a single|a couple of|a couple)"
_DO = r"(?:do|place|take|handle|build|work on|put down|lay)"
_I_AM = r"(?:i'm|i am|im)"
_WORK = r"(?:blocks?|tasks?|work|of them|pieces?)"

# Each: (pattern, what it is). Anchored; tried in this order (the first that matches the whole message).
_PATTERNS: tuple[tuple[re.Pattern[str], str], ...] = tuple(
    (re.compile(p), what)
    for p, what in (
        # --- withdrawals ---
        (
            r"(?:forget|clear|drop|withdraw|remove|delete|cancel|reset|ignore)(?: all)?(?: of)? my (?:preferences?|wishes|"
            r"requests)",
            "withdraw:all",
        ),
        (r"(?:forget|never mind|ignore|disregard) what i (?:said|asked for|wanted)(?: before| earlier)?", "withdraw:all"),
        (r"no (?:more )?preferences(?: for me)?|back to normal|i have no preferences(?: any ?more)?", "withdraw:all"),
        (rf"{_I_AM} (?:fine|ok|okay|good|alright|all right) (?:now|again)", "withdraw:all"),
        (
            rf"{_I_AM} (?:not tired|no longer tired|rested|feeling better|better now|fresh again|not tired any ?more)"
            r"(?: any ?more| now)?",
            "withdraw:tired",
        ),
        (
            rf"{_I_AM} (?:fine|ok|okay|happy|good|alright) (?:doing|to do|with|placing|taking|to take) (?P<part>.+?)"
            r"(?: again| now| after all)?",
            "withdraw:part",
        ),
        (r"i (?:can|could) (?:do|take|place) (?P<part>.+?) again", "withdraw:part"),
        (r"i (?:don't|do not|dont) mind (?:doing |placing |taking )?(?P<part>.+)", "withdraw:part"),
        (
            rf"(?:i can do|give me|i can take|i'll take|i will take) (?:more|more {_WORK}|my share|as many as you like|"
            rf"as many as you want|the usual)(?: again)?",
            "withdraw:fewer",
        ),
        (r"(?:you|the robot|the arm|it|they) (?:can|may) (?:come|get|work) (?:closer|close|near me)(?: to me)?(?: again)?", "withdraw:distance"),
        (r"(?:the distance|closeness|being close) is (?:fine|ok|okay)(?: again| now)?", "withdraw:distance"),
        # --- showing them ---
        (r"(?:what are|show|list|show me|tell me) my preferences\??", "show"),
        # --- preferences ---
        (rf"(?:i'd|i would|id) rather not {_DO} (?P<part>.+)", "avoid"),
        (rf"i(?:'d| would)? prefer not to {_DO} (?P<part>.+)", "avoid"),
        (rf"i (?:don't|do not|dont) (?:want|like|wish) to {_DO} (?P<part>.+)", "avoid"),
        (rf"i (?:don't|do not|dont) like {_DO}ing (?P<part>.+)", "avoid"),
        (r"keep me (?:away from|off) (?P<part>.+)", "avoid"),
        (r"(?:not|no) (?P<part>(?:the )?(?!more\b|preferences?\b).+?) for me", "avoid"),
        (
            rf"(?:give me|i want|i'd like|i would like|let me do|can i have|could i have|i'd rather do|i would rather do|"
            rf"i'd rather have|i would rather have|i'd prefer|i would prefer) (?:a few |a bit |a little |some )?(?:fewer|less)"
            rf"(?: {_WORK})?",
            "fewer",
        ),
        (rf"(?:fewer|less) {_WORK} for me", "fewer"),
        (rf"(?:that's|that is|it's|its|this is) too (?:many {_WORK}|much work|much) for me", "fewer"),
        (rf"i (?:have|got|get) too (?:many {_WORK}|much work|much to do)", "fewer"),
        (
            rf"(?:give me|i'll do|i will do|let me do|i want|i can do|i'd rather do|i would rather do|i'd like|"
            rf"i would like) (?:at most|no more than|only|just|up to|not more than) {_N} {_WORK}",
            "at_most",
        ),
        (r"(?:not so|don't come so|dont come so|do not come so|don't get so|dont get so|too) close(?: to me)?", "distance"),
        (
            r"(?:keep|stay)(?: the robot| the arm| it| the robots| the arms)?(?: a bit)?(?: further| farther| more)? "
            r"away from me",
            "distance",
        ),
        (r"(?:give me|i need|i want|i'd like|i would like) (?:a bit |a little |some )?more (?:room|space)", "distance"),
        (r"(?:the robot|the arm|it|the robots|the arms) (?:is|comes|gets|are|come|get) (?:too|so|very) close(?: to me)?", "distance"),
        (
            rf"(?:{_I_AM}|i feel|i'm feeling|i am feeling|i'm getting|i am getting|i got|getting)"
            r"(?: a bit| very| so| really| quite| pretty| a little| kind of| rather| getting)? (?:tired|exhausted|worn out|"
            r"fatigued|weary|sore|knackered)",
            "tired",
        ),
        (r"i (?:need|could use|want) a (?:break|rest)", "tired"),
        (rf"(?:i'd|i would|id) rather {_DO} (?P<part>.+)", "part"),
        (rf"i(?:'d| would)? prefer (?:to {_DO} |{_DO}ing )?(?P<part>.+)", "part"),
        (rf"(?:let me|i want to|i'd like to|i would like to|i'll|i will|can i|could i) {_DO} (?P<part>.+?)\??", "part"),
    )
)

_IDENTITY = re.compile(r"(?:i'm|i am|im|this is|it's|its|here is|me,?)\s+(?P<id>[a-z][a-z0-9_-]*)(?:\s+(?:here|speaking))?")
_IDENTITY_ALONE = re.compile(r"(?P<id>[a-z][a-z0-9_-]*)\s+(?:here|speaking)")


def _normal(message: str) -> str:
    text = message.lower().replace("’", "'").replace("‘", "'")
    text = re.sub(r"[!.;]+", " ", text)
    text = re.sub(r"\s+", " ", text).strip(" ,?")
    return text


def _trim(text: str) -> str:
    """The statement without the filler around it ("ok, please ... thanks")."""
    changed = True
    while changed and text:
        changed = False
        text = text.strip(" ,")
        first = text.split(" ", 1)[0].strip(",")
        if first in _FIRST:
            text, changed = text[len(text.split(" ", 1)[0]) :], True
            continue
        for last in sorted(_LAST, key=len, reverse=True):
            if text == last:
                return ""
            if text.endswith(" " + last) or text.endswith("," + last):
                text, changed = text[: -len(last)], True
                break
    return text.strip(" ,")


def _scope(text: str) -> tuple[str, Scope | None]:
    """The scope said, and the text without it."""
    found: Scope | None = None
    for m in _SCOPES.finditer(text):
        found = "mission" if m.group("mission") else "standing"
    return _SCOPES.sub(" ", text).strip(" ,"), found


def _count(word: str) -> int:
    return int(word) if word.isdigit() else _NUMBERS[word]


def recognise(message: str, people: frozenset[str] | set[str] = frozenset()) -> Statement | None:
    """What the message states, if it is one of the statements above as a whole; else None (a
    mission, a follow-up or a command: the grammar's). `people` are the world's person ids, the only
    ones "I'm X" can name."""
    if len(message) > MAX_CHARS or not message.strip():
        return None
    text = _trim(_normal(message))
    speaker = None
    head, sep, rest = text.partition(",")
    m = _IDENTITY.fullmatch(head.strip()) or _IDENTITY_ALONE.fullmatch(head.strip())
    if m and m.group("id") in people:
        if not sep or not rest.strip():
            return Identify(m.group("id"))
        speaker, text = m.group("id"), _trim(rest)
    else:  # "I'm h1 and I'd rather do the corners"
        m2 = re.match(r"(?:i'm|i am|im|this is) (?P<id>[a-z][a-z0-9_-]*) and (?P<rest>.+)", text)
        if m2 and m2.group("id") in people:
            speaker, text = m2.group("id"), _trim(m2.group("rest"))
        else:
            whole = _IDENTITY.fullmatch(text) or _IDENTITY_ALONE.fullmatch(text)
            if whole and whole.group("id") in people:
                return Identify(whole.group("id"))
    text, scope = _scope(text)
    text = _trim(text)
    if not text:
        return None
    for pattern, what in _PATTERNS:
        found = pattern.fullmatch(text)
        if found is None:
            continue
        groups = found.groupdict()
        part = _part(groups.get("part"))
        if groups.get("part") is not None and part is None:
            continue
        if what == "show":
            return Show(speaker)
        if what.startswith("withdraw:"):
            return Withdraw(what.removeprefix("withdraw:"), part, speaker)  # type: ignore[arg-type]
        count = _count(groups["n"]) if groups.get("n") else None
        return Said(what, part, count, scope, speaker)  # type: ignore[arg-type]
    return None


def _part(words: str | None) -> str | None:
    """The part a statement names, as words the grammar reads after 'places' (None: not a part: the
    statement is another one, as 'I'd rather do fewer blocks')."""
    if words is None:
        return None
    words = words.strip(" ,")
    if not words or re.fullmatch(rf"(?:a few |a bit |some )?(?:fewer|less|more)(?: {_WORK})?|(?:it|that|this|them)", words):
        return None
    return words
