"""Context: the sentences and clauses around a request that say why, when or who is writing, not what to
do ("We're testing the arm today, so: ...", "When we did this last time, the foot got knocked over.",
"since the foot is the reference", "this is Marta from the front office").

Read before the goal and the rules, in one pass over the words: the mission is cut into segments (at the
sentence marks, commas, 'because', 'since', 'while', 'so', and 'and' before a new subject), and a segment
that is not a request is context when it tells a story (a verb in the past: 'did', 'was', 'got', 'has
been', 'looked'), gives a reason ('because', 'since' ...), sets a time ('last time', 'next week', 'this
morning', 'on Saturday'), or is a statement whose subject is not an agent of the mission ('It's my
daughter's birthday', 'Everyone is in the briefing', 'this is Marta'). Its words are claimed, so nothing
in it makes a goal or a rule ("the stem went down first" in a story of last time is no order), and it is
listed as ignored. A request stays a request wherever it is: an imperative, 'can you', 'I'd like',
'let's', 'please ...', and a statement of a plan outside the domain ("we would bake a cake").
"""

from __future__ import annotations

from .lexicon import (
    ABILITY_MODALS,
    AGREED_AFTER,
    AGREED_VERBS,
    APOLOGIES,
    BLOCK_NOUNS,
    DEFER_VERBS,
    DRAWING_STYLES,
    GROUP_WORDS,
    HABITUAL,
    LATER_WORDS,
    NO_ONE,
    NOT_KNOWN,
    PAST_WORDS,
    POINTED,
    POLITE_WORDS,
    PREFER_WORDS,
    REASON_OPENERS,
    REFERENCE_OPENERS,
    RELAYED_GREETINGS,
    RELAYED_MODALS,
    REPORT_VERBS,
    SEGMENT_CUTS,
    STATE_VERBS,
    STORY_OWNERS,
    STORY_SUBJECTS,
    TEAM_NOUNS,
    TIME_OPENERS,
    TIME_WORDS,
    UNDECIDED,
    UNDECIDED_AFTER,
    WH_WORDS,
    WISH_VERBS,
    WRITERS,
    C,
)
from .tokens import SEPARATORS, Word
from .unavailable import also_out, unavailable

__all__ = ["background", "claims_told", "of_a_thing", "past", "plans_elsewhere", "things_told", "undecided"]

_REQUEST_OPENERS = (C.BUILD, C.SPELL, C.DO, C.GIVE, C.LET, C.KEEP, C.USE, C.BEGIN, C.END, C.WANT, C.OPTIMISE,
                    C.SPARE, C.BALANCE, C.FIRST, C.THEN, C.LAST, C.ONLY, C.NEG, C.LIMIT, C.WITHIN, C.COLOUR)
_SKIPPED = (C.FILLER, C.AND, C.STOP, C.THEN)  # "so", "and then", "now", "please", "ok" before a segment's verb


def background(words: list[Word]) -> tuple[list[list[Word]], list[tuple[Word, list[Word]]]]:
    """The segments of the mission that are context (their words are claimed here), in order; and those that
    say an agent cannot work today (the agent, the segment: a rule for the reading, their words claimed too)."""
    found: list[list[Word]] = []
    out_today: list[tuple[Word, list[Word]]] = []
    aside = _in_parentheses(words)
    previous_out = False
    previous_story: list[Word] | None = None
    for segment in _with_appositions(words, _segments(words)):
        if all(w.used or w.is_mark for w in segment):
            continue  # read before (a clock time, an aside that says the glyph's kind): no story
        agents = unavailable(segment)
        also = also_out(segment) if previous_out and not agents else None  # "... and so is the person"
        previous_out = bool(agents) or also is not None
        story_goes_on = previous_story is not None and _goes_on(previous_story, segment)
        previous_story = None
        agreed = _agreed(segment)
        if agreed and not agents and also is None:
            found.append(agreed)  # "we agreed the human would place the corners": the agreement, its rule read
            for w in agreed:
                w.used = True
            continue
        if agents or also is not None:
            out_today += [(agent, segment) for agent in agents or [also]]
        elif not (story_goes_on or _is_context(segment) or all(id(w) in aside for w in segment) and _aside(segment)):
            continue
        else:
            found.append(segment)
            previous_story = segment
        for w in segment:
            w.used = True
    return found, out_today


def _agreed(segment: list[Word]) -> list[Word]:
    """'we agreed the human operator would place the corner blocks', 'it was decided that the robot does the stem': the
    words that open an agreement about the mission's agents, parts or order (empty: none); what follows is a rule."""
    content = [w for w in segment if not w.is_mark]
    # after a time or a joint before it ("Last week we decided ...", "and we agreed ...")
    k = next((n for n in range(min(len(content), 5)) if content[n].norm in ("we", "i", "they", "it")), 0)
    opening = content[k:k + 2]
    if len(opening) == 2 and opening[0].norm in ("we", "i", "they") and opening[1].norm in AGREED_VERBS:
        pass
    elif len(content) > k + 2 and content[k].norm == "it" and content[k + 1].concept is C.BE \
            and content[k + 2].norm in AGREED_VERBS:
        opening = content[k:k + 3]  # "it was agreed that ..."
    else:
        return []
    j = k + len(opening)
    if j < len(content) and content[j].norm in AGREED_AFTER:
        opening.append(content[j])
        j += 1
    rest = content[j:]
    j = 1 if rest and rest[0].concept is C.DET else 0
    if not (len(rest) > j + 1 and rest[j].concept in (C.HUMAN, C.ROBOT)
            and any(w.concept in (C.DO, C.BUILD, C.MODAL, C.KEEP, C.PART) for w in rest[j + 1:])):
        return []  # ("we agreed on a date": no rule of the mission)
    return opening


def _goes_on(story: list[Word], segment: list[Word]) -> bool:
    """'last time our arm did everything and the person just watched': a statement joined by 'and' to a story told in
    the past, itself no request and in the past (a verb ending in -ed, or one of the story's), goes on telling it."""
    content = [w for w in segment if not w.is_mark]
    if not content or content[0].concept is not C.AND or content[0].is_mark or _is_request(content[1:] or content):
        return False
    told = [w for w in story if not w.is_mark]
    return any(_past(told, k) for k in range(len(told))) and any(
        _past(content, k) or w.norm.endswith("ed") and w.kind == "word" and w.concept is not C.PASSIVE
        for k, w in enumerate(content))


def _with_appositions(words: list[Word], segments: list[list[Word]]) -> list[list[Word]]:
    """'Maria, our operator, is off sick', 'Dave, who works beside the arm, is on holiday': a segment that opens with
    its verb continues the subject said before it between commas; joined to it when together they say that someone
    cannot work today."""
    out: list[list[Word]] = []
    for segment in segments:
        content = [w for w in segment if not w.is_mark]
        joined = None
        if content and content[0].norm in STATE_VERBS | {"can't", "cannot", "won't"} and out:
            for back in (2, 1):
                before = out[-back:]
                if len(before) == back and all(_after_comma(words, seg) for seg in [*before[1:], segment]) \
                        and sum(len(seg) for seg in before) <= 12 and unavailable([*sum(before, []), *segment]):
                    joined = back
                    break
        if joined:
            merged = [w for seg in out[-joined:] for w in seg] + segment
            del out[-joined:]
            out.append(merged)
        else:
            out.append(segment)
    return out


def _after_comma(words: list[Word], segment: list[Word]) -> bool:
    k = segment[0].pos - 1 if segment else -1
    return 0 <= k < len(words) and words[k] is not segment[0] and words[k].norm in (",", "(", ")")  # "Sam (our ...) is"


def _in_parentheses(words: list[Word]) -> set[int]:
    """The words said inside parentheses (their ids)."""
    inside: set[int] = set()
    depth = 0
    for w in words:
        if w.is_mark and w.norm == "(":
            depth += 1
        elif w.is_mark and w.norm == ")":
            depth = max(0, depth - 1)
        if depth or w.is_mark and w.norm == ")":
            inside.add(id(w))
    return inside


_MISSION_WORDS = (C.HUMAN, C.ROBOT, C.PART, C.COLOUR, C.LIMIT, C.FEWER, C.ATLEAST, C.MOST, C.WITHIN, C.UNIT_TIME,
                  C.POS, C.CORNER_POS, C.CENTRED, C.ONLY, C.FIRST, C.LAST, C.BEFORE, C.AFTER, C.APART, C.CORRECT,
                  C.NUMBER)


def _aside(segment: list[Word]) -> bool:
    """'(Writing this from my phone on the train, sorry for any typos)': said in parentheses with no word of the
    mission's agents, parts, colours, places, limits or order, an aside (but '(person cap: 4)' is a rule)."""
    return not any(w.concept in _MISSION_WORDS and w.value != "cell" or w.upper and w.is_letter and w.norm not in "ai"
                   for w in segment)


def _segments(words: list[Word]) -> list[list[Word]]:
    out: list[list[Word]] = []
    current: list[Word] = []
    outer: list[list[Word]] = []  # the segments an aside in parentheses interrupts, to go on after it
    for i, w in enumerate(words):
        nxt = words[i + 1] if i + 1 < len(words) else None
        after = words[i + 2] if i + 2 < len(words) else None
        if w.is_mark and w.norm == "(" and _aside(_inside(words, i)):
            # "... the bottom row (bad back, doctor's orders)": an aside is a segment of its own; "the kids (there
            # were 9 of them) built an L": the sentence around it one segment still
            outer.append(current)
            current = []
            continue
        if w.is_mark and w.norm == ")" and outer:
            if current:
                out.append(current)
            current = outer.pop()
            continue
        cut = w.is_mark and (w.norm in SEPARATORS or w.norm in (",", "—", "–")) or w.norm in SEGMENT_CUTS and bool(current) \
            or (w.concept is C.AND and not w.is_mark and nxt is not None and bool(current) and (
                nxt.norm.split(" ")[0] in STORY_SUBJECTS or nxt.concept is C.DET and after is not None
                and after.concept in (C.HUMAN, C.ROBOT)  # "the person is away and the robot is limited to 5"
                or nxt.concept is C.WANT and nxt.norm.split(" ")[0] in WRITERS)  # "next week and I'd like to ..."
                and current[0].norm not in ("both", "neither", "either"))  # ("both the robot and the person are off")
        if cut:
            if current:
                out.append(current)
            current = [] if w.is_mark else [w]
            continue
        current.append(w)
    for segment in [*outer, current]:
        if segment:
            out.append(segment)
    return out


def _inside(words: list[Word], i: int) -> list[Word]:
    """The words in the parentheses opened at i (to the end when they are never closed)."""
    end = next((k for k in range(i + 1, len(words)) if words[k].is_mark and words[k].norm in "()"), len(words))
    return words[i + 1:end]


def _the_team(content: list[Word]) -> bool:
    """'both agents', 'the two workers', 'all the agents': the mission's team, said as a whole."""
    return any(w.norm in TEAM_NOUNS and k > 0 and (content[k - 1].norm in ("both", "all", "two", "2")
                                                   or content[k - 1].concept is C.DET and k > 1
                                                   and content[k - 2].norm in ("both", "all"))
               for k, w in enumerate(content))


def _is_context(segment: list[Word]) -> bool:
    content = [w for w in segment if not w.is_mark]
    if not content or any(w.norm in PREFER_WORDS for w in content) or plans_elsewhere(content) \
            or any(undecided(w, segment) for w in content):
        return False  # ("I'm not sure yet": the request is not settled, which the meaning gate asks back)
    if content[-1].norm in RELAYED_GREETINGS and not any(w.concept in (C.DO, C.BUILD) for w in content):
        return True  # "My colleague Jenny from accounting says hi": a greeting passed on
    if _the_team(content):
        return False  # "it is necessary that both agents work": said of the mission's team, no story
    if _compared(content):
        return False  # "make it look nicer than yesterday's": a wish about this build, measured against the story's
    if content[0].norm in REASON_OPENERS:
        return True  # "because the stem went down first", "since the foot is the reference"
    opener = next((w for w in content if w.concept not in (C.AND, C.STOP)), content[0])
    if opener.norm in APOLOGIES:
        return True  # "sorry for the rambling", "Apologies for the late request", "and sorry again"
    wish = content[1:] if content[0].norm in ("i", "we") and len(content) > 1 else content
    if wish[0].norm in WISH_VERBS and not any(w.concept in (C.BUILD, C.SPELL, C.WANT, C.HUMAN, C.ROBOT) for w in wish):
        return True  # "Hope your day is going well", "I trust you slept well": a wish, no request
    if _wanted_by_others(content):
        return True  # "the poster team wants something built": what they want, said as a story; the request follows
    if _reference(content):
        return True  # "following our meeting with the three supervisors": an earlier event, the story's
    if _habit(content):
        return True  # "My colleague Sam usually handles this": what is done on other days
    if _is_request(content):
        return False
    if _introduction(content):
        return True  # "Shift lead here:", "Night supervisor speaking."
    story = any(_past(content, k) for k in range(len(content)))
    told = story or any(_time(content, k) for k in range(len(content)))
    while content and content[0].concept in (C.AND, C.STOP) and content[0].norm not in STORY_SUBJECTS:
        content = content[1:]  # "and it works fine again": the statement after its joint
    return told or bool(content) and _statement(content)


_EVENT_OWNERS = frozenset({*STORY_OWNERS, "the", "yesterday's", "today's", "last", "this", "your"})


_COMPARATIVES = ("better", "worse", "nicer", "prettier", "neater", "tidier", "cleaner", "straighter", "bigger",
                 "smaller", "taller", "wider", "faster", "quicker", "slower", "sharper", "cooler", "more", "less")


def _compared(content: list[Word]) -> bool:
    """'nicer than yesterday's', 'better than last time': this build compared with an earlier one (a limit's 'more
    than 3' is read as one before the story is looked for)."""
    asked = content[0].norm in _COMPARATIVES or any(w.concept is C.BUILD for w in content)  # ("it was faster than
    # before" is the story's)
    return asked and any(w.norm == "than" and k > 0 and content[k - 1].norm in _COMPARATIVES and not content[k - 1].used
                         for k, w in enumerate(content))


def _reference(content: list[Word]) -> bool:
    """'following our meeting with the three supervisors', 'further to my email', 'as per the call this morning': an
    opener of REFERENCE_OPENERS and whose event it is, with no word a rule reads but a count of people."""
    k = 1 if content[0].concept in (C.AND, C.STOP) and len(content) > 2 else 0
    if k + 1 >= len(content) or content[k].norm not in REFERENCE_OPENERS or content[k + 1].norm not in _EVENT_OWNERS:
        return False
    return not any(w.concept in _ASKS_OF_US or w.concept in _REFERENCE_NEVER for w in content[k + 1:])


_REFERENCE_NEVER = (C.HUMAN, C.ROBOT, C.REST, C.POS, C.CORNER_POS, C.CENTRED, C.FIRST, C.THEN, C.LAST, C.BEFORE, C.AFTER)


def _habit(content: list[Word]) -> bool:
    """'My colleague Sam usually handles this', 'the intern normally does these': a habit said with its adverb before
    the verb, and what is done only pointed at (lexicon POINTED), or nothing ('Sam always helps'); a part, a colour
    or a number makes it a rule of the mission ('the robot usually does the stem')."""
    k = next((n for n, w in enumerate(content) if w.norm in HABITUAL), None)
    if k is None or k == 0 or k + 1 >= len(content):
        return False
    verb = content[k + 1]
    if verb.concept not in (C.DO, C.UNKNOWN, C.HELP) or verb.is_mark or verb.read_as is not None:
        return False
    rest = content[k + 2:]
    return all(w.norm in POINTED or w.concept in (C.DET, C.FILLER, C.STOP) for w in rest) \
        and not any(w.concept in (C.BUILD, C.SPELL, C.WANT, C.MODAL) for w in content[:k])


def undecided(w: Word, words: list[Word]) -> bool:
    """'I'm not sure which', 'not sure yet', 'unsure', 'can't decide': the writer says the request is not settled
    ('not sure how this works' is about something else). `words`: the words around w, indexed by their `pos` when
    they are the mission's, else by their place in the list."""
    if w.norm in UNDECIDED:
        return True
    k = w.pos if 0 <= w.pos < len(words) and words[w.pos] is w else next((n for n, x in enumerate(words) if x is w), -1)
    nxt = words[k + 1] if 0 <= k < len(words) - 1 else None
    after = words[k + 2] if 0 <= k < len(words) - 2 else None
    if w.norm in LATER_WORDS and k >= 0 and any(x.norm in DEFER_VERBS for x in words[max(0, k - 4):k]) \
            and any(x.norm in WRITERS or x.norm in WH_WORDS for x in words[max(0, k - 7):k]):
        return True  # "which one I will say you later", "I'll let you know which later": the choice put off
    before = words[k - 1] if k > 0 else None
    if w.norm == "not" and before is not None and before.norm in ("maybe", "perhaps", "or") \
            and (nxt is None or nxt.is_mark):
        return True  # "Build an L... or maybe not", "an H, or not": the request taken back as soon as said
    if w.concept is C.NEG and nxt is not None and nxt.norm == "idea" and w.norm == "no":
        return after is None or after.is_mark or after.norm in UNDECIDED_AFTER  # "no idea which"
    if w.concept is C.NEG and nxt is not None and nxt.norm in NOT_KNOWN and after is not None \
            and after.norm in ("what", "if", "whether") and _of_you(words, k + 3):
        return False  # "I'm not sure what else you need from me": unsure of what is asked of them, not of the request
    return w.concept is C.NEG and nxt is not None and nxt.norm in NOT_KNOWN and nxt.norm != "idea" \
        and (after is None or after.is_mark or after.norm in UNDECIDED_AFTER)  # "not sure yet", "I don't know"


def _of_you(words: list[Word], k: int) -> bool:
    """'(what) else you need from me', '(if) you need anything more': a clause of what the reader needs or wants."""
    k += 1 if k < len(words) and words[k].norm == "else" else 0
    if k < len(words) and words[k].norm in ("you want", "you need"):
        return True  # (one word in the lexicon)
    return k + 1 < len(words) and words[k].norm == "you" and words[k + 1].norm in ("need", "want", "require", "expect")


def _introduction(content: list[Word]) -> bool:
    """'Shift lead here', 'Night supervisor speaking', 'Lab manager, here': who writes, by their role, in a few words
    of no concept of the mission."""
    last = content[-1]
    role = content[:-1]
    return last.norm in ("here", "speaking") and 0 < len(role) <= 3 and all(
        w.concept in (C.UNKNOWN, C.FILLER, C.DET, C.AND) and not w.is_letter and w.read_as is None for w in role) \
        and any(w.concept is C.UNKNOWN for w in role)


def _wanted_by_others(content: list[Word]) -> bool:
    """'the poster team wants something built on the table to show visitors': someone else (not the writer, not
    us) wants something said only vaguely; the request that says what is elsewhere."""
    k = next((n for n, w in enumerate(content) if w.concept is C.WANT), None)
    if k is None or k == 0 or content[k].norm.split()[0] in WRITERS:
        return False  # ("I'd like something colourful" is the writer's)
    if (content[0].norm in WRITERS or content[0].norm.startswith(("i'", "we'"))) and content[k - 1].concept is C.AND:
        return False  # "I'm preparing slides and need a picture of the 7": the writer's own want, its subject elided
    subject = [w for w in content[:k] if w.concept not in (C.AND, C.STOP, C.DET)]
    return bool(subject) and not any(w.norm in WRITERS or w.concept in (C.HUMAN, C.ROBOT, C.MODAL) for w in subject) \
        and any(w.concept is C.VAGUE for w in content[k + 1:k + 3])


def _is_request(content: list[Word]) -> bool:
    """An imperative, 'can you ...', 'I'd like ...', 'let's ...': what is asked for is read by the rules."""
    k = 0
    while k < len(content) and content[k].concept in _SKIPPED and content[k].norm not in STORY_SUBJECTS:
        k += 1
    if k == len(content):
        return False
    first = content[k]
    if first.norm in NO_ONE and k + 1 < len(content) and content[k + 1].concept is C.MODAL \
            and not any(w.concept in _SAYS_HOW for w in content):
        return False  # "Nobody could stop laughing at the demo": told of no one, no order ('nobody but the robot')
    if _time(content, k):
        rest = content[k + 2:] if k + 1 < len(content) and content[k + 1].concept is not C.FILLER else content[k + 1:]
        # "Last time the crossbar fell over": a time, not an order word; "This week let's try an E": a request
        return bool(rest) and rest[0].concept in (C.BUILD, C.SPELL, C.WANT) or bool(rest) and rest[0].norm in (
            "let's", "lets")
    if first.concept in _REQUEST_OPENERS or first.concept in (C.MODAL, C.HELP) or first.norm in ("let's", "lets"):
        return True
    if any(w.concept is C.WANT for w in content):
        return True  # "I'd like ...", "we need ..."
    if any(w.concept in (C.BUILD, C.SPELL) for w in content) \
            and any(w.concept is C.MODAL or w.norm in POLITE_WORDS for w in content):
        return True  # "I was wondering whether it would be possible to spell HI": a request, said politely
    after = content[k + 1] if k + 1 < len(content) else None
    # an unknown first word before an object is a verb: "bake a cake", "water the plants"
    return first.concept is C.UNKNOWN and after is not None and after.concept in (C.DET, C.ME, C.PRON) \
        and after.norm not in STORY_SUBJECTS


def _past(content: list[Word], k: int) -> bool:
    w = content[k]
    if w.norm in PAST_WORDS:
        return True
    nxt = content[k + 1] if k + 1 < len(content) else None
    if w.norm == "left" and k > 0 and nxt is not None and nxt.concept is C.DET \
            and content[k - 1].concept in (C.UNKNOWN, C.FILLER, C.PRON):
        return True  # "the students left the grid a mess": the verb, not the side
    if w.norm in ("been",) and k > 0 and content[k - 1].norm in ("has", "have", "had", "'s", "'ve", "'d"):
        return True  # "has been", "we've been"
    before = content[k - 1] if k > 0 else None
    if w.norm in DRAWING_STYLES or k > 1 and content[k - 2].concept is C.BUILD:
        return False  # "make it curved", "an F, mirrored": how the glyph looks, no verb in the past
    # "the last F looked crooked": a verb in -ed right after its subject (not after 'is' or 'to': a passive rule)
    if w.norm.endswith("ed") and before is not None and before.concept in (C.HUMAN, C.ROBOT) and (
            any(w.norm == g[0] for g in GROUP_WORDS) or nxt is not None and nxt.concept in (C.DO, C.BUILD, C.MODAL)
            and not nxt.norm.endswith("ed") and nxt.norm not in PAST_WORDS):
        return False  # "the 2 people combined place more": the agents described, the verb after them in the present
    if w.norm.endswith("ed") and before is not None and (before.concept in (C.HUMAN, C.ROBOT)
                                                         or before.norm in STORY_SUBJECTS and not _named_letter(content, k - 1)):
        return True  # "the robot placed the corners", "we built it": told of an agent, not asked of one
    # "L mirrored": the glyph, described; "with the blocks stacked", "the bricks glued": the blocks described
    return w.norm.endswith("ed") and w.concept is C.UNKNOWN and before is not None \
        and before.concept not in (C.BE, C.MODAL, C.PREP, C.DET) and not before.is_mark \
        and not any(x.concept is C.WITH or x.norm.startswith("with ") for x in content[max(0, k - 3):k]) \
        and not (before.concept is C.PART and before.value == "cell") \
        and before.norm.rsplit(" ", 1)[-1] not in BLOCK_NOUNS \
        and not (before.is_letter and before.upper)  # ("every block stacked": the blocks described, as above)


_RELATIVES = ("which", "that", "who")
_THING_VERBS = (C.BE, C.MODAL, C.PASSIVE)
# what makes a statement about a thing speak of the mission after all
_ASKS_OF_US = (C.BUILD, C.SPELL, C.WANT, C.LET, C.HUMAN, C.ROBOT, C.PART, C.COLOUR, C.LETTER, C.DIGIT, C.WORD, C.GIVE,
               C.LIMIT, C.FEWER, C.ATLEAST, C.CORRECT, C.ONLY)


def of_a_thing(words: list[Word], k: int) -> bool:
    """Is the word at k in a statement about a thing that is no agent of the mission, which asks nothing: a relative
    clause after such a thing ('the train, which left at 8:15 and is already 20 minutes late') or a statement with
    such a thing for its subject ('the fire drill is at 11:00 tomorrow', 'the lab will be closed for an hour')? Its
    number, its time and its clock time are the story's (issue 20: no rule from a story about what is no agent)."""
    first = k
    while first > 0 and (not _thing_cut(words[first - 1]) or words[first - 1].concept is C.AND
                         and words[first].concept in _THING_VERBS):
        first -= 1  # ("... which left at 8:15 and is already late": the subject before the 'and')
    last = k
    while last + 1 < len(words) and not (words[last + 1].is_mark and words[last + 1].norm in ".;!?,\n"
                                         or words[last + 1].norm in SEGMENT_CUTS):
        last += 1
    statement = [w for w in words[first:last + 1] if not w.is_mark]
    if not statement or any(w.concept in _ASKS_OF_US or w.is_letter and w.upper and w.norm not in "ai"
                            for w in statement):
        return False
    lead = statement[0]
    if lead.norm in _RELATIVES and first > 1 and words[first - 1].is_mark and words[first - 1].norm == ",":
        noun = words[first - 2]
        return noun.concept in (C.UNKNOWN, C.FILLER) and not noun.is_mark and not noun.is_letter
    if lead.norm in ("next", "last") and len(statement) > 1 and statement[1].concept in (C.UNKNOWN, C.FILLER) \
            and not statement[1].is_letter and statement[1].kind == "word":
        return True  # "- next meeting in 2 weeks", "last audit went fine": a note about a thing, with its own time
    j = 1 if lead.concept is C.DET or lead.norm in ("my", "our", "their", "his", "her", "your") else 0
    if not j:
        return False
    n = j
    while n < len(statement) and n < j + 3 and statement[n].concept is C.UNKNOWN and not statement[n].is_letter:
        n += 1  # "the fire drill", "our bus"
    if n > j and n < len(statement) and statement[n].concept is C.PREP:
        m = n + 1  # "the printer on floor 2 is jammed", "the coffee machine in the kitchen is broken": where it is
        while m < len(statement) and m < n + 4 and (statement[m].concept in (C.UNKNOWN, C.DET, C.NUMBER)
                                                    and not statement[m].is_letter):
            m += 1
        if m > n + 1 and m < len(statement) and statement[m].concept in _THING_VERBS \
                and statement[m - 1].concept is not C.DET:
            return True
    return n > j and n < len(statement) and statement[n].concept in _THING_VERBS


def things_told(words: list[Word]) -> list[list[Word]]:
    """The statements about a thing that is no agent (of_a_thing), their words claimed: the story's, listed."""
    spans: list[list[Word]] = []
    for w in words:
        if w.used or w.is_mark or not of_a_thing(words, w.pos):
            continue
        if spans and spans[-1][-1].pos >= w.pos - 2 and all(x.is_mark and x.norm not in ".;!?\n"
                                                            for x in words[spans[-1][-1].pos + 1:w.pos]):
            spans[-1].append(w)
        else:
            spans.append([w])
        w.used = True
    return spans


def claims_told(words: list[Word]) -> list[list[Word]]:
    """The sentences that report what someone who is no agent claims ('My colleague bet me 5 euros that the arm
    can't keep up with a person', 'my boss thinks the robot is faster'), their words claimed before any rule reads
    them: the claim is theirs, a story, listed (what it says of the agents makes no rule)."""
    spans: list[list[Word]] = []
    start = 0
    for k in range(len(words) + 1):
        if k < len(words) and not (words[k].is_mark and words[k].norm in ".;!?\n"):
            continue
        sentence = words[start:k]  # (the context may have claimed its start as a story already)
        left = [w for w in sentence if not w.used and not w.is_mark]
        if left and _reported_claim(sentence):
            for w in left:
                w.used = True
            spans.append(left)
        start = k + 1
    return spans


def _reported_claim(sentence: list[Word]) -> bool:
    """A sentence that reports what someone who is no agent claims: their noun after 'my', 'our', ... or their
    name, then a verb of claiming (lexicon REPORT_VERBS), and nothing in it that says what should be done (a
    modal of obligation, a building verb, a colour, a limit, a correction, a glyph)."""
    content = [w for w in sentence if not w.is_mark]
    while content and content[0].concept in (C.FILLER, C.STOP) and content[0].norm not in STORY_OWNERS:
        content.pop(0)  # "so", "anyway"
    if len(content) < 3:
        return False
    k = 0
    if content[0].norm in STORY_OWNERS:
        k = 1
        while k < len(content) and k < 3 and content[k].concept in (C.UNKNOWN, C.HUMAN, C.FILLER) \
                and not content[k].is_letter and content[k].norm not in REPORT_VERBS:
            k += 1  # "my colleague", "our team lead"
        if k == 1:
            return False
    elif content[0].text[:1].isupper() and content[0].concept is C.UNKNOWN and not content[0].upper:
        k = 1  # "Ravi bet me ..."
    if not k or k >= len(content) or content[k].norm not in REPORT_VERBS:
        return False
    told = content[k + 1:]
    return not any(w.norm in RELAYED_MODALS or w.concept in (C.BUILD, C.SPELL, C.COLOUR, C.LIMIT, C.FEWER, C.ATLEAST,
                                                               C.CORRECT, C.GIVE, C.LET, C.WANT)
                   and not (w.concept in (C.BUILD, C.SPELL) and _after_ability(told, n))
                   or w.is_letter and w.upper and w.norm not in "ai" for n, w in enumerate(told))
    # ("that a robot couldn't write a letter faster than her": what it can do, claimed; no building asked)


def _after_ability(words: list[Word], n: int) -> bool:
    """'couldn't write', 'could never spell', 'can't build': the verb at n after a modal of ability (a 'not' or
    'never' between)."""
    return n > 0 and words[n - 1].norm in ABILITY_MODALS or n > 1 and words[n - 1].concept is C.NEG \
        and words[n - 2].norm in ABILITY_MODALS


def _thing_cut(w: Word) -> bool:
    return w.is_mark and w.norm in ".;!?,:\n" or w.concept is C.AND and w.norm == "and" or w.norm in SEGMENT_CUTS


def past(words: list[Word]) -> bool:
    """Is a verb of these words in the past ("the demo went great", "we built an H")?"""
    content = [w for w in words if not w.is_mark]
    return any(_past(content, k) for k in range(len(content)))


def _named_letter(content: list[Word], k: int) -> bool:
    """'letter i finished inside 60 s', 'an i built by the robot': a lone 'i' after a letter noun or an
    article is the letter I, not the person talking."""
    return content[k].is_letter and k > 0 and (content[k - 1].concept is C.LETTER or content[k - 1].norm in ("an", "the"))


def _time(content: list[Word], k: int) -> bool:
    w = content[k]
    if w.norm in TIME_WORDS or w.norm.removesuffix("'s") in TIME_WORDS - {"tomorrow", "tonight"}:
        return True  # ("yesterday's T", "last week's demo": a time of the story)
    nxt = content[k + 1] if k + 1 < len(content) else None
    after = content[k + 2] if k + 2 < len(content) else None
    # "last time", "next week", "for the next half hour", "all morning": a time of the story, no deadline
    said = nxt.norm.removesuffix("'s") if nxt is not None else ""  # ("last week's demo", "last time's L")
    return w.norm in TIME_OPENERS and nxt is not None and (
        said == "time" and w.norm == "last" or said in TIME_WORDS and w.norm in ("last", "this", "next")
        or w.norm == "next" and (nxt.concept is C.UNIT_TIME or after is not None and after.concept is C.UNIT_TIME))


def _statement(content: list[Word]) -> bool:
    """A statement about someone or something that is not an agent of the mission: a pronoun, a name or
    someone's noun as the subject, then its verb ("It's my daughter's birthday", "this is Marta",
    "Tomasz has been ...", "Nobody could stop laughing"); with no word that says who places what, in what order, or how."""
    first = content[0]
    nxt = content[1] if len(content) > 1 else None
    subject = first.norm in STORY_SUBJECTS and first.norm != "i" and nxt is not None and not nxt.is_mark \
        or first.norm in NO_ONE and nxt is not None \
        or first.norm in ("my", "our", "his", "her", "their") \
        or first.upper is False and first.text[:1].isupper() and first.concept is C.UNKNOWN and nxt is not None \
        and (nxt.concept in (C.BE, C.MODAL) or nxt.norm in ("has", "have"))
    if not subject:
        return False
    return not any(w.concept in _SAYS_HOW for w in content)


_SAYS_HOW = (C.HUMAN, C.ROBOT, C.PART, C.COLOUR, C.LIMIT, C.FEWER, C.ATLEAST, C.MOST, C.WITHIN, C.APART, C.ONLY,
             C.FIRST, C.LAST, C.BEFORE, C.AFTER, C.TIRED, C.EFFORT, C.SPARE, C.IDLE, C.FAST, C.BALANCE, C.JOIN,
             C.BUILD, C.SPELL, C.GIVE, C.WANT, C.LETTER, C.DIGIT, C.WORD, C.HELP)


def plans_elsewhere(content: list[Word]) -> bool:
    """'I promised the kids we would bake a cake': a plan to do something outside the domain, in any tense,
    is never dropped as context (the rules refuse it); what nobody could do is no plan ('nobody could stop talking')."""
    for k in range(len(content) - 2):
        if k > 0 and content[k - 1].norm in NO_ONE:
            continue
        if content[k].concept is C.MODAL and content[k + 1].concept is C.UNKNOWN \
                and content[k + 2].concept in (C.DET, C.UNKNOWN) and content[k + 1].norm not in ("work",):
            return True
    return False
