"""A reading: what the rules have understood of a mission so far, and what is left over.

Rules add relations (goal size, colours, rules, objective, team) and claim the words that say
them. What no rule claimed is either filler, which is ignored and listed, or an unknown word. An
unknown word in a clause that otherwise says nothing, or right after a verb that wanted it as its
object ("make coffee", "the robot places the dragon"), makes the mission not understood; an unknown
word beside a clear request is ignored and listed, so a person can catch a misread.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from rapidfuzz import distance

from planner_service.domain.spec import (
    MAX_BLOCKS,
    MAX_DEADLINE_S,
    MAX_INDEX,
    BlockRule,
    Rule,
    Selector,
    SelectorPart,
    SequenceStep,
)

from .clauses import Clause, span_text, words_of
from .context import plans_elsewhere
from .entities import Agent, Colour, Item, Part, Place
from .lexicon import QUANTIFIERS, SUBJECT_POSSESSIVES, THIRD_PERSONS, WH_WORDS, C
from .parts import Ambiguous, check_count, resolve
from .tokens import Word

__all__ = ["RANGES", "Reading"]

# Every number a mission can carry, and its sane range (inclusive).
RANGES = {
    "blocks": (0, MAX_BLOCKS, "a number of blocks"),
    "deadline": (0.001, MAX_DEADLINE_S, "a deadline"),
    "separation": (1, 16, "a separation"),
    "team": (0, 64, "a team"),
    "height": (1, 64, "a glyph height"),
    "scale": (1, 8, "a scale"),
    "index": (0, MAX_INDEX, "a row or column"),
    "cell": (0, MAX_INDEX, "a cell coordinate"),
}
_SUBJECTS = (C.ME, C.PRON, C.TEAM, C.NEG)  # a statement about someone, or a "no ...": not an imperative
_VAGUE_GOAL = (C.LETTER, C.DIGIT, C.WORD)  # "a letter", "a digit", "a word": the goal asked back
_BEFORE_NOUN = (C.DET, C.FOR, C.PREP, C.OF, C.FROM, C.NUMBER)  # what a noun follows, not a verb ("from accounting")
_QUIET = (C.STOP, C.DET, C.AND, C.OR, C.OF, C.PREP, C.FOR, C.BY, C.WITH, C.FROM, C.PRON, C.BE, C.MODAL, C.ME)


@dataclass
class Reading:
    text: str
    words: list[Word]
    goal_text: str | None = None
    size: dict = field(default_factory=dict)
    blocks: list[BlockRule] = field(default_factory=list)
    rules: list[Rule] = field(default_factory=list)
    objective: dict = field(default_factory=dict)
    team: dict = field(default_factory=dict)
    questions: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    invalid: list[str] = field(default_factory=list)
    mentioned: list[Selector] = field(default_factory=list)
    chain: list[SequenceStep] = field(default_factory=list)
    chain_words: list[Word] = field(default_factory=list)
    chain_open: bool = False           # the last clause left an order open ("first the stem,")
    pending_after: list[Part] | None = None
    previous_parts: list[Part] = field(default_factory=list)  # a clause that only named parts ("top bar,")
    named_parts: list[Part] = field(default_factory=list)  # the parts the last clause naming parts named
    last_assign: tuple | None = None   # (who, mode) of the last assignment, for "and the person the K"
    goal_found: object = None          # goal.GoalFinding
    ignored: list[str] = field(default_factory=list)
    read_as: dict[str, str] = field(default_factory=dict)
    rule_keys: set[str] = field(default_factory=set)  # the rules so far, without their words: each once
    last_said: list[tuple[str, int]] = field(default_factory=list)  # ("rules" | "blocks", index): the last clause's
    avoided: list[tuple[str, str]] = field(default_factory=list)  # (anchor, words): "not in the middle"
    said_as: dict[str, str] = field(default_factory=dict)  # words understood with no rule: "within the grid"
    absent: list[tuple[str, str]] = field(default_factory=list)  # (kind, words): "the robot is broken today"
    left_out: list[tuple[str, str, str]] = field(default_factory=list)  # (colour, words, of what): "don't use red"
    subject: object = None  # entities.Agent: who the last clause gave a rule ("human helps, max 2 blocks": the human's)
    helpers: list[str] = field(default_factory=list)  # kinds said to help ("the robot makes the I and the human helps")

    # -- what the rules call -----------------------------------------------------------------------

    def claim(self, *items: Item | None) -> None:
        for item in items:
            if item is not None:
                for w in words_of(item):
                    w.used = True

    def source(self, *items: Item | None) -> str:
        return span_text(self.text, (w for item in items if item is not None for w in words_of(item)))

    def add(self, rule: Rule, *items: Item | None, source: str | None = None) -> None:
        """A rule, with the mission's own words for it; a repeated rule is kept once."""
        self.claim(*items)
        rule = rule.model_copy(update={"source": source or self.source(*items) or None})
        key = rule.model_dump_json(exclude={"source"})
        if key not in self.rule_keys:
            self.rule_keys.add(key)
            self.rules.append(rule)

    def ask(self, question: str) -> None:
        if question not in self.questions:
            self.questions.append(question)

    def selector(self, parts: list[Part]) -> Selector | None:
        """One selector for parts named together ("the stem and the foot"), or None (a question
        was asked when a name is ambiguous here)."""
        chosen: list[Selector] = []
        for part in parts:
            if part.rest:
                chosen.append(self.rest())
                continue
            if not self.numbers_fit(part):
                return None
            try:
                sel = resolve(part, self.goal_text)
                if sel is not None:
                    check_count(part, sel, self.goal_text)
            except Ambiguous as exc:
                self.ask(str(exc))
                return None
            if sel is None:
                return None
            chosen.append(sel)
        if not chosen:
            return None
        if len(chosen) == 1:
            result = chosen[0]
        elif any(s.negate for s in chosen):
            result = next(s for s in chosen if s.negate)
        else:
            pieces = [p for s in chosen for p in s.parts()]
            unique = list({p.model_dump_json(): p for p in pieces}.values())
            first = unique[0]
            result = Selector(kind=first.kind, index=first.index, cells=first.cells, also=unique[1:])
        if not result.negate and result not in self.mentioned:
            self.mentioned.append(result)
        return result

    def rest(self) -> Selector:
        """'The rest': every cell the parts named so far do not cover."""
        if not self.mentioned:
            return Selector()
        pieces = list({p.model_dump_json(): p for s in self.mentioned for p in s.parts()}.values())
        first = pieces[0]
        return Selector(kind=first.kind, index=first.index, cells=first.cells, also=pieces[1:], negate=True)

    def numbers_fit(self, part: Part) -> bool:
        """Row and column numbers and cell coordinates of a part, in range (else the mission is invalid)."""
        if part.index is not None and not self.number(part.index, "index", self.source(part)):
            return False
        return all(self.number(v, "cell", f"[{c}, {r}]") for c, r in part.cells for v in (c, r))

    def number(self, value: float, what: str, shown: str, *, whole: bool = True) -> bool:
        """Is the number in its sane range? If not, say the range (the mission is invalid)."""
        lo, hi, name = RANGES[what]
        if whole and value != int(value):
            self.invalid.append(f"{name} must be a whole number from {lo:g} to {hi:g}; the mission says {shown!r}")
            return False
        if not lo <= value <= hi:
            if what == "deadline":
                self.invalid.append(f"a deadline must be more than 0 s and at most {hi:g} s (24 hours); "
                                    f"the mission says {shown!r}")
            elif what == "team":
                self.invalid.append(f"a team has at most {hi:g} agents of each kind; the mission says {shown!r}")
            else:
                self.invalid.append(f"{name} must be from {lo:g} to {hi:g}; the mission says {shown!r}")
            return False
        return True

    # -- what is left over -------------------------------------------------------------------------

    def leftovers(self, clauses: list[Clause]) -> tuple[list[list[Word]], dict[str, str]]:
        """The ignored runs of words and the typos read as lexicon words; unknown words that cannot be
        ignored become problems."""
        # "I need the letter of my company logo": a glyph asked for, only described, is asked back (issue 20)
        described = self.goal_text is None and any(_glyph_described(clause, told=True) for clause in clauses)
        # "He wants a 7 ... build one": a goal found but asked back (which of two) stands for the goal beside a story
        chosen = self.goal_text is not None or getattr(self.goal_found, "question", None) is not None
        for clause in clauses:
            _imperatives(clause)
            free = clause.free_words()
            unknown = [w for w in free if _unknown(w)]
            if described and _glyph_described(clause):
                # its unknown words say which glyph ('the two-letter code of our lab'): no request of its own
                said = span_text(self.text, [w for w in free if not w.is_mark]) or clause.text
                self.ask(f"What should I build for '{said}'? I don't know which glyph that is: name it, for example "
                         f"'Build the letter L' or 'Spell HI'.")
                continue
            if unknown and not clause.has_meaning() and not ((chosen or _said_something(clause) or described)
                                                             and self._social(clause)):
                self.problems.append(clause.text)
                continue
            if _attempted_rule(clause) and not self.questions and not _preference(clause):
                self.problems.append(_from_agent(self.text, clause))
                continue
            self._dangling(clause)
        ignored: list[list[Word]] = []
        run: list[Word] = []
        for w in self.words + [Word("", "", C.STOP, kind="mark", used=True)]:
            if not w.used and not w.is_mark:
                run.append(w)
                continue
            while run and run[0].concept in _QUIET:
                run.pop(0)
            while run and run[-1].concept in _QUIET:
                run.pop()
            if run and any(x.concept not in _QUIET for x in run):
                ignored.append(run)
            run = []
        read_as = {w.text: w.read_as for w in self.words if w.used and w.read_as and w.text.lower() != w.read_as}
        return ignored, read_as

    def _social(self, clause: Clause) -> bool:
        """A statement of its own that asks for nothing: no request verb with an object we do not know
        ("Good luck everyone!", "No pressure, take your time.", "so bear with me"), beside a goal found
        elsewhere. A clause joined on by 'and' or 'then' continues a request ("and then clean the
        kitchen"), and a verb with an unknown object is a request of its own ("Bake a cake"): neither
        is social."""
        words = [w for item in clause.items for w in words_of(item) if not w.is_mark]
        if not words or plans_elsewhere(words):
            return False  # "I promised the kids we would bake a cake": a plan outside the domain, said as a story
        before = self.words[words[0].pos - 1] if words[0].pos > 0 else None
        if before is not None and not before.is_mark and before.concept in (C.AND, C.THEN):
            return False  # "..., and make coffee"
        verb_seen = subject = someone = False
        for i, w in enumerate(words):
            if w.concept in (C.AND, C.THEN) and not w.is_mark and i == 0:
                return False
            subject = subject or (i > 0 and words[i - 1].concept in _SUBJECTS and words[i - 1].norm != "you") \
                or (w.concept is C.BE and not verb_seen and any(x.concept in (C.HUMAN, C.ROBOT) for x in words[:i]))
            # ("the person at the table is new": an agent is the subject of a statement about them)
            if i > 0 and words[i - 1].norm in SUBJECT_POSSESSIVES and w.concept in (C.FILLER, C.UNKNOWN) and not verb_seen:
                subject = someone = True  # "My daughter is learning ...", "Our kids love ...": a noun, the subject
            elif i == 1 and words[0].norm in THIRD_PERSONS:
                subject = someone = True  # "He doesn't want a cake", "she loves horses": told of a third person
            elif w.concept is C.WANT and not w.used and someone:
                verb_seen = False  # "my niece wants to be an engineer": what someone else wants, told, not asked
            elif w.concept in (C.BUILD, C.SPELL, C.WANT) and not w.used:
                verb_seen = True
            elif w.concept in (C.DO, C.GIVE, C.USE) and not w.used:
                verb_seen = verb_seen or not subject  # "they've done a lot" is said, "do the dishes" asked
            elif w.concept in (C.PRON, C.OF):
                verb_seen = False  # "take it easy", "best of luck": the object is a pronoun, or a noun phrase
            elif _unknown(w):
                if verb_seen:
                    return False  # "make coffee", "fly to the moon", "please bake a cake"
                if i > 0 and (words[i - 1].concept in _BEFORE_NOUN or words[i - 1].norm in QUANTIFIERS
                              or _unknown(words[i - 1]) and i > 1 and words[i - 2].concept in _BEFORE_NOUN):
                    continue  # "For the school newsletter", "three meetings and no coffee": a noun, not a verb

                # the first word of a statement with no subject is its verb ("Bake a cake", "water the plants")
                verb_seen = not subject
        return True

    def _dangling(self, clause: Clause) -> None:
        """An unknown word right after a free verb: the verb wanted it ("the robot places the dragon");
        or right after 'and' or 'then': a request of its own ("and fly to the moon")."""
        words = [w for item in clause.items for w in words_of(item)]
        verb_at = None
        for i, w in enumerate(words):
            if not w.used and w.concept in (C.DO, C.GIVE, C.KEEP, C.BUILD) and w.norm not in ("get", "got") \
                    and not (i > 0 and words[i - 1].concept in (C.PREP, C.OF, C.DET, C.FOR)):
                verb_at = i  # (after a preposition or an article it is a noun: "a lesson on shapes")
            elif verb_at is not None and _unknown(w) and i - verb_at <= 3:
                self.problems.append(span_text(self.text, words[verb_at:i + 1]))
                return
            elif _unknown(w) and i > 0 and words[i - 1].concept in (C.AND, C.THEN) and words[i - 1].norm != ",":
                self.problems.append(span_text(self.text, words[i:]))
                return
            elif _unknown(w) and i > 1 and words[i - 1].concept is C.DET and _request_after_and(words, i - 1):
                # "and then clean the kitchen", "and also water the plants": a thing of its own to do
                self.problems.append(span_text(self.text, words[_request_after_and(words, i - 1):]))
                return
            elif w.used or (w.concept is C.PRON and w.norm in ("it", "this", "that", "them")):
                verb_at = None  # "take it easy": the verb's object is the pronoun


def _glyph_described(clause: Clause, *, told: bool = False) -> bool:
    """'the letter of my company logo', 'the two-letter code of our lab', 'the first letter of our founder's
    surname': a word for a glyph (a letter, a digit, a word) no rule took, every unknown word of the clause after
    it, an 'of' right after it: the words say which glyph is meant without naming it (the question asks which). `told`: described or only
    asked for ('the same letter as before'), beside which a story ('The client liked it') is no request."""
    words = [w for item in clause.items for w in words_of(item) if not w.is_mark]
    k = next((n for n, w in enumerate(words) if w.concept in _VAGUE_GOAL and (told or not w.used)), None)
    if k is None or any(_unknown(w) for w in words[:k]):
        return False
    # ('the letter like last week' is a likeness, asked back as one)
    return told or any(w.concept is C.OF for w in words[k + 1:k + 4]) and any(_unknown(w) for w in words[k:])


def _said_something(clause: Clause) -> bool:
    """A yes-or-no question to us, or an offer of work ("are you free?", "do you have a minute?"): beside no goal
    it asks what to build. A question for facts we do not have ("What is the weather like?") or words we do
    not know at all ("xyzzy plugh") are not understood."""
    words = [w for item in clause.items for w in words_of(item) if not w.is_mark]
    return any(w.norm in ("you", "u", "ya") for w in words) and not any(w.norm in WH_WORDS for w in words)


def _request_after_and(words: list[Word], i: int) -> int:
    """The start of a request of its own that ends at words[i]: a free 'and' or 'then' at most three
    free words before it ("and then clean the", "and also water the", "and also go to the"); 0 if none."""
    for j in range(i - 1, max(-1, i - 5), -1):
        w = words[j]
        if w.concept in (C.AND, C.THEN) and not w.is_mark and w.norm != ",":
            return j + 1 if j + 1 < i else 0
        if w.used or w.is_mark or not (_unknown(w) or w.concept in (C.FILLER, C.STOP, C.PREP)):
            return 0
    return 0


def _attempted_rule(clause: Clause) -> bool:
    """An agent and a verb that no rule took: a rule about who does what that was not understood
    ("the robot places the first three blocks of the stem"), not filler to drop."""
    agent_seen = reported = False
    for item in clause.items:
        if isinstance(item, Word) and item.norm in WH_WORDS and not agent_seen:
            reported = True  # "he keeps asking what the robot can do": a question reported, no rule said
        elif isinstance(item, Agent) and not item.used and not item.me and not reported:
            agent_seen = True
        elif agent_seen and isinstance(item, Word) and not item.used and item.concept in (C.DO, C.PASSIVE, C.GIVE,
                                                                                           C.KEEP):
            return True
    return False


def _preference(clause: Clause) -> bool:
    """'I'd rather the arm stayed away from the front edge': a wish the rules could not read is listed as
    ignored (a person can see it was not planned), never refused as a rule misread nor made into another."""
    return any(isinstance(x, Word) and x.norm in ("rather", "prefer", "preferably") for x in clause.items)


def _from_agent(text: str, clause: Clause) -> str:
    words = [w for item in clause.items for w in words_of(item)]
    first = next(i for i, item in enumerate(clause.items) if isinstance(item, Agent) and not item.used)
    start = len([w for item in clause.items[:first] for w in words_of(item)])
    return span_text(text, words[start:])


_GLYPH_PRONOUNS = ("it", "them")
_BOTH = ("both", "all")  # "place them both in red", "put it all in blue"


def _of_the_glyph(items: list, i: int) -> None:
    """'put it in the top left', 'place them both in red', 'do it in green', 'set it all in blue': a verb that opens
    its statement, then the glyph said as a pronoun, then a place or a colour a rule read: the verb and the pronoun
    say where or in what the glyph is built, part of that rule (said of an agent, "the robot places it", it is
    the agent's rule's)."""
    verb = items[i]
    prev = items[i - 1] if i > 0 else None
    if not (prev is None or isinstance(prev, Word) and (prev.is_mark or prev.concept in (C.AND, C.THEN, C.FILLER)
                                                        or prev.concept is C.MODAL or prev.norm in ("you", "u"))):
        return
    said = [verb]
    j = i + 1
    if j < len(items) and isinstance(items[j], Part) and " ".join(w.norm for w in items[j].words) in (
            "it all", "them all", "all of it", "all of them"):
        said.append(items[j])  # "put it all in blue": 'it all' read as the whole glyph
        j += 1
    elif j + 2 < len(items) and _said(items[j], _BOTH) and _said(items[j + 1], ("of",)) \
            and _said(items[j + 2], _GLYPH_PRONOUNS):
        said += items[j:j + 3]  # "make both of them red"
        j += 3
    elif j < len(items) and _said(items[j], _GLYPH_PRONOUNS):
        said.append(items[j])
        j += 1
        if j < len(items) and _said(items[j], _BOTH):
            said.append(items[j])  # "place them both in red", "make them all green"
            j += 1
    else:
        return
    while j < len(items) and isinstance(items[j], Word) and items[j].concept in (C.PREP, C.DET) and not items[j].is_mark:
        said.append(items[j])
        j += 1
    if j < len(items) and isinstance(items[j], (Place, Colour)) and items[j].used:
        for x in said:
            for w in words_of(x):
                w.used = True


def _said(item, norms: tuple[str, ...]) -> bool:
    """Is the item one word (or a part of one word) of these?"""
    return isinstance(item, (Word, Part)) and len(words_of(item)) == 1 and words_of(item)[0].norm in norms \
        and not (isinstance(item, Word) and item.is_mark)


def _imperatives(clause: Clause) -> None:
    """'Place the top bar before the stem': the verb of a part a rule took is part of that rule."""
    items = clause.items
    for i, item in enumerate(items[:-1]):
        if isinstance(item, Word) and not item.used and item.concept in (C.DO, C.BUILD) and not item.is_mark:
            _of_the_glyph(items, i)
    for i, item in enumerate(items[:-1]):
        if isinstance(item, Word) and not item.used and item.concept in (C.DO, C.BUILD, C.GIVE) and not item.is_mark:
            j = i + 1
            while j < len(items) and isinstance(items[j], Word) and items[j].concept is C.DET and j < i + 3:
                j += 1
            if j < len(items) and isinstance(items[j], Part) and items[j].used:
                item.used = True


def _unknown(w: Word) -> bool:
    """A word no rule took that is not in the lexicon; a typo that only came close to a filler word
    (not one letter off) counts as unknown too: 'weather' is not 'whether'."""
    if w.used or w.is_mark or w.is_letter:
        return False  # a lone letter is a glyph named again, or asked about
    if w.read_as is not None:  # one edit off a word that only names what to build leaves it asked ("a leter")
        return w.concept not in (C.FILLER, C.STOP, *_VAGUE_GOAL) and not (w.concept is C.PART and w.value == "cell") \
            or distance.OSA.distance(w.text.lower(), w.read_as) > 1
    return w.concept is C.UNKNOWN


def union(selectors: list[Selector]) -> Selector:
    pieces: list[SelectorPart] = list({p.model_dump_json(): p for s in selectors for p in s.parts()}.values())
    first = pieces[0]
    return Selector(kind=first.kind, index=first.index, cells=first.cells, also=pieces[1:])
