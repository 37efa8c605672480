"""The words the grammar knows. Every word maps to a concept (and a value); fixed phrases of
several words map to one concept.

A word missing from the lexicon is compared with the lexicon's words of four letters or more
(rapidfuzz, optimal string alignment distance): a four-letter word only by a swap of two letters
or a missing letter, five and six letters by one edit, longer words by two if the first letter is
right ("trouble" is not "double") and neither word is shorter than seven letters ("sparkles" is not
"spares"); a three-letter word only as a colour with its last letter left off,
where a colour is expected ("blu blocks"). Nothing else is corrected, so "bake a cake" stays two unknown
words and is refused.
"""

from __future__ import annotations

import re
from enum import StrEnum
from functools import lru_cache

from rapidfuzz import distance, fuzz, process

__all__ = ["BLOCK_NOUNS", "C", "CANNOT_STAND_ALONE", "CENTRE_VERBS", "CHANGE_VERBS", "GOES_TO_SIGNS", "LOOKALIKES", "MACHINE_ADJECTIVES", "MULTIPLIER_FORM", "OTHER_MACHINES", "UP_DOWN", "WRITERS", "CONTRACTIONS", "CLOCK_PREPS", "CLOCK_WORDS", "DAY_PARTS", "FUTURE_DAYS", "LATER_OPENERS", "LOOSE_CLOCK_PREPS", "COLOURS", "DRAWING_STYLES", "Entry", "LENGTH_UNITS", "LETTER_NAMES", "PHRASES", "PLAIN_LETTER_NAMES", "POSTURES", "SIGNS", "SPOKEN_MARKS",
           "STATEMENT_MARKS", "UNAVAILABLE", "UNAVAILABLE_AFTER_BE", "UNAVAILABLE_PHRASES", "UNIT_LETTERS", "closest", "last_letter_dropped", "lookup", "phrase_starts"]

# Units written as letters: only right after a number ("30 s", "30s"), else they are letters.
UNIT_LETTERS = {"s": 1.0, "m": 60.0, "h": 3600.0, "ms": 0.001}
# A factor written with a times sign, as people write it in chat ("2x as many", "x3 the blocks", "2× bigger"): the
# concept TIMES with that factor, as 'twice' (tokens.py); "3x5" is a font, read before this.
MULTIPLIER_FORM = re.compile(r"(\d{1,2})[x×]|[x×](\d{1,2})")


TITLES = ("dr", "prof", "mr", "mrs", "mx")  # before a name; their full stop ends no sentence (tokens.py)


class C(StrEnum):
    """Word concepts. The parser's rules are written in these, not in words."""

    BUILD = "build"        # build, make, draw, assemble: the goal follows
    SPELL = "spell"        # spell, write: a word follows
    WANT = "want"          # I want, I'd like, give me: the goal follows
    LETTER = "letter"      # letter, character
    DIGIT = "digit"        # digit, number, numeral
    WORD = "word"          # word, text, name
    SHAPE = "shape"        # shape, shaped ("an L shape")
    JOINED = "joined"      # side by side, next to each other: the letters named make one word
    VAGUE = "vague"        # something, a pattern, a design
    HELP = "help"          # help, assist
    HUMAN = "human"
    ROBOT = "robot"
    ME = "me"              # I, me: the person talking, a human in "let me do the corners"
    MODAL = "modal"        # should, must, will, can, has to
    NEG = "neg"            # not, never, don't, no
    WITHOUT = "without"
    ONLY = "only"          # only, just, alone, by itself
    ALL = "all"            # everything, all of it, the whole thing
    DO = "do"              # place, do, handle, take care of
    PASSIVE = "passive"    # placed, done, built (followed by "by")
    GIVE = "give"          # give, leave, assign, reserve
    LET = "let"            # let, have, allow, ask
    KEEP = "keep"          # keep, stay
    AWAY = "away"          # away, off, clear
    USE = "use"            # use, using, involve
    LIMIT = "limit"        # at most, no more than, up to, limit, cap
    FEWER = "fewer"        # fewer than, less than
    ATLEAST = "at_least"
    MOST = "most"          # most of, the majority of
    WITHIN = "within"      # within, in under, deadline
    UNIT_TIME = "unit_time"  # value: seconds per unit
    APART = "apart"        # apart, distance, gap, separation
    UNIT_CELL = "unit_cell"  # cells, squares
    BETWEEN = "between"
    BEFORE = "before"      # before, prior to, ahead of
    AFTER = "after"
    FIRST = "first"        # first, to begin with
    THEN = "then"          # then, next, followed by, after that
    LAST = "last"          # last, at the end
    BEGIN = "begin"        # begin, start
    END = "end"            # end, finish (with)
    ONCE = "once"          # once, when (the stem is done)
    SWEEP = "sweep"        # value: top_to_bottom, bottom_to_top, left_to_right, right_to_left
    POS = "pos"            # value: top, bottom, left, right, middle
    CORNER_POS = "corner_pos"  # value: top_left, top_right, bottom_left, bottom_right
    ORIENT = "orient"      # value: vertical, horizontal
    PART = "part"          # value: the part noun (bar, stem, foot, row, corner, piece ...)
    CROSS = "cross"        # cross (-bar)
    REST = "rest"          # the rest, the others, everything else
    ORDINAL = "ordinal"    # value: 0-based index, -1 for last
    COLOUR = "colour"
    BIG = "big"
    SMALL = "small"
    TALL = "tall"          # tall, high
    SCALE = "scale"
    FONT = "font"
    TIMES = "times"        # value: factor (double, twice, triple)
    CENTRED = "centred"
    FAST = "fast"
    OPTIMISE = "optimise"  # minimise, optimise for, prioritise: what follows is what matters
    SPARE = "spare"        # spare, protect, go easy on
    TIRED = "tired"        # I'm tired, exhausted
    EFFORT = "effort"      # effort, strain, fatigue, ergonomic
    BALANCE = "balance"    # balance, share, split evenly
    TEAM = "team"          # team, crew
    JOIN = "join"          # take part, participate, work together: every agent named has a share of the work
    IDLE = "idle"          # watches, observes, supervises, stands by: the agent places nothing
    CORRECT = "correct"    # I mean, or rather: what follows replaces what was just said
    AND = "and"
    OR = "or"
    PREP = "prep"          # in, at, on, to, towards, near
    OF = "of"
    FOR = "for"
    BY = "by"
    WITH = "with"
    FROM = "from"
    DET = "det"            # the, a, an
    PRON = "pron"          # it, this, that, them
    BE = "be"              # is, are, be
    NUMBER = "number"      # value: the number (from digits or number words)
    FILLER = "filler"      # please, thanks, nice, on the table: ignored, and listed as ignored
    STOP = "stop"          # grammar words: ignored silently
    UNKNOWN = "unknown"


Entry = tuple[C, object]

# Dictation: punctuation said as words, as dictation software writes it ("build an L comma robot only full
# stop"), and the marks they stand for. A spaced slash or arrow between fragments ("person: 2 / robot: 3")
# ends a statement as a full stop does.
SPOKEN_MARKS: dict[tuple[str, ...], str] = {
    ("comma",): ",", ("full", "stop"): ".", ("fullstop",): ".", ("full-stop",): ".", ("new", "line"): ".",
    ("newline",): ".", ("new", "paragraph"): ".", ("next", "line"): ".", ("question", "mark"): "?",
    ("exclamation", "mark"): "!", ("exclamation", "point"): "!", ("colon",): ":", ("semicolon",): ";",
    ("semi", "colon"): ";", ("dot",): ".", ("period",): ".",
}
# Marks and symbols named as part of what to build ("Spell HI! with the exclamation mark", "OK with a question mark
# at the end", "HI and a heart"): the font draws - + ! ? . and no other (goal.py: the mark is added to the word, or
# asked back naming it). Keys are the names as typed, after a dictated mark is read as the mark it names.
NAMED_MARKS: dict[str, str] = {
    "exclamation mark": "!", "exclamation point": "!", "exclamation": "!", "question mark": "?",
    "full stop": ".", "fullstop": ".", "full-stop": ".", "dot": ".", "period": ".", "plus": "+",
    "plus sign": "+", "minus": "-", "minus sign": "-", "hyphen": "-", "dash": "-", "comma": ",", "colon": ":",
    "semicolon": ";", "semi colon": ";", "apostrophe": "'", "heart": "♥", "hearts": "♥", "star": "*", "stars": "*",
    "asterisk": "*", "ampersand": "&", "hashtag": "#", "hash": "#", "at sign": "@", "smiley": "☺", "smiley face": "☺",
    "emoji": "☺", "slash": "/", "underscore": "_", "equals sign": "=", "arrow": "→", "percent sign": "%",
    "dollar sign": "$", "quotation mark": '"', "quotation marks": '"', "quote marks": '"',
}
MARK_JOINERS = frozenset({"with", "and", "plus", "then", "followed", "followed by", "and then"})  # "HI with/and/followed by an exclamation mark"
MARK_PLACES = (("at the end",), ("at", "the", "end"), ("on", "the", "end"), ("after", "it"), ("after", "that"),
               ("at", "the", "back"), ("at the back",), ("after the word",), ("after", "the", "word"))
MARK_FRONT_PLACES = (("in", "front"), ("in front of", "it"), ("at the start",), ("at the beginning",), ("before", "it"),
                     ("first",), ("at", "the", "front"))  # "with a dot in front": before the word
STATEMENT_MARKS = frozenset({"/", "->", "→", "|", "=>"})
# Comparison signs written for a limit ("robot <= 4 blocks", "human ≤ 3"), and the words they say.
SIGNS: dict[str, str] = {"<=": "at most", "=<": "at most", "≤": "at most", "<": "fewer than", ">=": "at least",
                         "≥": "at least", ">": "more than"}

# An agent that cannot work today (unavailable.py): words that say it wherever they stand, words that say it
# after 'is' or 'has' ("the person is away", "the arm is down"), and phrases.
UNAVAILABLE = frozenset({
    "broken", "offline", "unavailable", "sick", "ill", "unwell", "absent", "faulty", "jammed", "crashed", "snapped",
    "busy", "recalibrated", "recalibrating", "calibrating", "serviced", "servicing", "repaired", "repairing",
    "maintenance", "unplugged", "disconnected", "overheated", "overheating", "malfunctioning", "defective",
    "injured", "hurt", "stuck", "dead", "sprained", "sprain", "injury", "bruised", "aching", "rebooting", "updating",
    "fault", "faults", "malfunction", "malfunctioned", "glitching", "glitched", "breakdown", "e-stopped",
    # what a person has that keeps them from the work today: "the person has a sore wrist"
    "upgrading", "restarting", "undergoing", "sore", "fractured", "quarantined", "isolating",
})
# What is being done to a machine that keeps it from the work today, after a verb of undergoing it ("the robot is
# getting a software update this morning", "the arm is having an inspection"; not "slow after the update")
# (unavailable.py)
SERVICE_NOUNS = frozenset({"update", "upgrade", "inspection", "overhaul", "reboot", "restart", "check-up", "checkup",
                           "service", "repair", "repairs", "calibration", "recalibration", "quarantine"})
# Where a person is when away from the table for an event ("the two people are at a safety training all day", "the
# operator is on a course", "our human is at the dentist"), after 'at', 'on' or 'in' and an article, with up to two
# words between ("at a first-aid workshop") (unavailable.py)
AWAY_EVENTS = frozenset({"training", "trainings", "workshop", "course", "seminar", "conference", "meeting",
                         "meetings", "offsite", "off-site", "appointment", "dentist", "doctor", "doctor's", "hospital",
                         "funeral", "wedding", "briefing", "induction", "exam", "lecture", "class", "webinar",
                         "fair", "trade", "retreat", "trip", "errand", "vacation", "holiday", "leave", "strike"})
SERVICE_VERBS = frozenset({"getting", "having", "undergoing", "receiving", "gets", "has", "undergoes", "in", "for",
                           "being", "needs", "due"})
# An agent with no part in the work, after a 'not' that ends its statement: "the robot is not needed", "human not
# touch", "the person isn't required today" (unavailable.py); what may follow it and say nothing more.
NOT_NEEDED = frozenset({"need", "needed", "required", "require", "necessary", "wanted", "touch", "touching", "help",
                        "helping", "involved", "participate", "participating", "used", "use", "work", "working"})
NOT_NEEDED_TAIL = frozenset({"it", "them", "anything", "at", "all", "today", "this", "time", "here", "now", "for",
                             "please", "pls", "ok", "okay"})
# One agent of a kind named by its number ("Person 2 has gone home", "robot #1 is broken", "human number 2 places
# the corners", "without human 1"): the agent of that id, h2 or r1 (tokens.py), where what follows says
# what the agent is or does (a verb, 'is', a modal, a negation) or a word that leaves it out goes before it; "robot 3,
# human 2" (a terse limit) stays a kind and a count.
NUMBERED_AGENT_NOUNS = {"person": "h", "human": "h", "operator": "h", "worker": "h", "helper": "h", "robot": "r",
                        "arm": "r", "manipulator": "r", "cobot": "r", "bot": "r"}
AGENT_NUMBER_MARKS = frozenset({"#", "number", "no", "no.", "nr", "nº"})
AGENT_DOES_WORDS = frozenset({"went", "gone", "left", "had", "has", "called", "took", "takes", "was", "is", "isn't",
                              "wasn't", "does", "did", "places", "builds", "handles", "puts", "makes"})
# Before a counted kind of agent, what says each of them ("every one of the three robots", "each of the two people",
# "all three robots should place at least one block"): the kind, each agent of it (entities.py)
EVERY_ONE_WORDS = frozenset({"every", "each", "all"})
AGENT_COMPANY_WORDS = frozenset({"without", "except", "besides", "but", "than"})
# Words that name who builds before a numbered agent ("do the O with arm 1 and the person", "using robot 2 only"):
# the agent, when another agent, 'only' or the clause's end follows (tokens.py)
AGENT_TEAM_WORDS = frozenset({"with", "using", "use", "by"})
UNAVAILABLE_AFTER_BE = frozenset({"out", "off", "down", "away", "gone", "missing", "charging", "elsewhere"})
UNAVAILABLE_PHRASES: frozenset[tuple[str, ...]] = frozenset(tuple(p.split()) for p in (
    "not working", "isn't working", "is not working", "doesn't work", "does not work", "won't work",
    "out of order", "out of service", "out of action", "in the shop", "in repair", "under repair",
    "on holiday", "on vacation", "on leave", "off sick", "out sick", "went home", "gone home", "has left",
    # away from the table for a while: "the person is at lunch", "both people are on a break"
    "at lunch", "on a break", "on break", "on lunch", "on lunch break", "on a lunch break", "on their break",
    "on her break", "on his break", "at a meeting", "in a meeting", "on a call",
    "can't come", "cannot come", "can not come", "couldn't come", "not coming", "isn't coming", "won't be in",
    "not here", "isn't here", "not in today", "not available", "isn't available", "day off", "off today",
    "not feeling well", "at the offsite", "at a conference", "called in sick", "down for",
    "can't work", "cannot work", "can not work", "can't be used", "cannot be used", "unable to work",
    "not able to work", "isn't able to work", "can't move", "cannot move", "can't do anything",
    # a machine without power: "the robot is switched off", "the arm is powered down"
    "switched off", "turned off", "powered off", "powered down", "shut down", "shut off", "not switched on",
    "not turned on", "not powered", "not plugged in", "out of battery", "out of power",
    # kept from use until someone looks at it: "arm 2 is locked out", "the robot is tagged out"
    "locked out", "tagged out", "locked down", "on lockout",
    # a fault said as something the agent has: "the manipulator has a fault", "the arm is having issues"
    "has a problem", "has problems", "has an issue", "has issues", "having issues", "having problems",
    "has an error", "in an error state", "in error", "throwing errors", "broke down", "has broken down",
    "has a flat battery", "has a bad back", "has the flu", "has a cold", "has covid",
    # said of today in the future tense: "the robot won't be available today", "the person will not be around"
    "won't be available", "will not be available", "not be available", "won't be around", "will not be around",
    "not be around", "isn't around", "not around", "won't be here", "will not be here", "not be here",
    "won't be working", "will not be working", "not be working", "won't be able to work", "will not be able to work",
    "not be able to work", "won't be able to help", "can't make it", "cannot make it", "won't make it",
    "can't be here", "cannot be here", "can't be there", "won't be there", "not be in",
    # gone from the table, said as leaving: "our operator had to leave", "the person had to go home", "she left early"
    "had to leave", "has to leave", "had to go", "has to go", "had to go home", "has to go home", "had to head out",
    "had to step out", "stepped out", "has stepped out", "left early", "left for the day", "went home early",
    "has gone out", "had to rush off", "had to run",
))


def _auxiliary_joined(phrase: tuple[str, ...]) -> tuple[str, ...]:
    """The phrase as the words read it: 'does not' is one negation there ("the robot does not work"), 'had to' one
    modal."""
    out: list[str] = []
    for w in phrase:
        if w == "not" and out and out[-1] in ("do", "does", "did") or w == "to" and out and out[-1] in (
                "had", "has", "have", "need", "needs"):
            out[-1] = f"{out[-1]} {w}"  # ("had to leave": 'had to' one word, as the lexicon's phrases make it)
        else:
            out.append(w)
    return tuple(out)


UNAVAILABLE_PHRASES = UNAVAILABLE_PHRASES | {_auxiliary_joined(p) for p in UNAVAILABLE_PHRASES}

# Contractions typed without their apostrophe, read as typed with it ("the robot wont work today").
CONTRACTIONS = {
    "wont": "won't", "cant": "can't", "dont": "don't", "doesnt": "doesn't", "isnt": "isn't", "arent": "aren't",
    "wasnt": "wasn't", "werent": "weren't", "shouldnt": "shouldn't", "mustnt": "mustn't", "wouldnt": "wouldn't",
    "couldnt": "couldn't", "didnt": "didn't", "havent": "haven't", "hasnt": "hasn't", "ive": "i've",
    "youre": "you're", "theyre": "they're", "thats": "that's", "whats": "what's", "its'": "it's",
}

# Times on the wall clock and dates (clock.py): a deadline the mission clock cannot keep ("by 5pm", "before
# lunch"), said after one of CLOCK_PREPS.
CLOCK_PREPS = frozenset({"by", "before", "until", "till", "til", "no later than", "not later than", "ahead of",
                         "prior to", "in time for"})
# After these only a time that can be nothing else ("ready at 14:30", "for 3pm", "around 4 o'clock"): "at noon" in
# "we have visitors at noon" is the story's.
LOOSE_CLOCK_PREPS = frozenset({"at", "around", "for", "about", "from"})
# Parts of a day after an hour ("by 3 this afternoon", "by 10 tomorrow", "at 4 in the afternoon").
DAY_PARTS = frozenset({"morning", "afternoon", "evening", "tonight", "today", "tomorrow"})
# A day to come, said of the building without 'by' or 'until' ("build a 1 on Friday", "the letter C tomorrow
# morning", "an L this afternoon", "next week"): a date on the calendar, no duration on the mission's clock.
FUTURE_DAYS = frozenset({"tomorrow", "tonight", "monday", "tuesday", "wednesday", "thursday", "friday", "saturday",
                         "sunday", "tues", "thurs", "fri"})
LATER_OPENERS = {"this": frozenset({"morning", "afternoon", "evening"}),
                 "next": frozenset({"week", "month", "morning", "afternoon", "evening"}) | FUTURE_DAYS - {"tonight"}}
# Months of the calendar ("by 24 December", "by the 3rd of May", "by March 1"): a date, no time on the mission's
# clock; 'may' and 'march' count only beside a day's number (else a modal, a verb)
MONTHS = frozenset({"january", "february", "march", "april", "may", "june", "july", "august", "september", "october",
                    "november", "december", "jan", "feb", "mar", "apr", "jun", "jul", "aug", "sep", "sept", "oct",
                    "nov", "dec"})
CLOCK_WORDS = frozenset({
    "christmas", "xmas", "easter", "new year", "new year's", "halloween",
    "noon", "midday", "midnight", "lunch", "lunchtime", "breakfast", "dinner", "supper", "tonight", "tomorrow",
    "eod", "monday", "tuesday", "wednesday", "thursday", "friday", "saturday", "sunday", "weekend", "meeting",
    "o'clock", "oclock", "pm", "am", "visitors", "class", "shift", "closing", "lesson",
    # an event of the day, a time on the wall clock as much as 'lunch' is ("before the coffee break", "by the
    # stand-up", "until my next call")
    "break", "standup", "stand-up", "call", "presentation", "appointment", "seminar", "workshop", "briefing",
    "assembly", "recess", "teatime",
})

# Units of length the grid is not measured in ("2 cm between the blocks"): asked back, offering cells.
LENGTH_UNITS = frozenset({"cm", "mm", "centimetre", "centimetres", "centimeter", "centimeters", "millimetre",
                          "millimetres", "millimeter", "millimeters", "inch", "inches", "metre", "metres", "meter",
                          "meters", "ft"})

# Ways of drawing or finishing the glyph that the planner cannot do: it lays whole blocks flat, upright, in its
# own font ("an F, mirrored", "lay it diagonally across the grid", "with a drop shadow", "in italics"). Said
# anywhere in a span no rule read, the span is asked back quoting it (meaning.py).
DRAWING_STYLES = frozenset({
    "mirrored", "mirror", "mirror-image", "flipped", "reversed", "backwards", "backward", "rotated", "sideways",
    "diagonal", "diagonally", "slanted", "slanting", "tilted", "skewed", "italic", "italics", "cursive", "bold",
    "hollow", "outlined", "upside", "shadow", "shadows", "shadowed", "shading", "3d", "embossed", "raised", "inverted",
    "upside-down", "curved", "curvy", "wavy", "wobbly", "glowing", "sparkly", "serif", "serifs", "underlined",
    "strikethrough", "zigzag",
    # decorated, where the glyph is plain blocks ("with sparkles", "with glitter", "with stripes")
    "sparkles", "sparkle", "sparkling", "glittering", "shiny", "striped", "stripes", "stripy", "decorated",
    "decorations", "ribbons", "polka", "glitter", "sprinkles", "confetti",
    # filled in, where the font leaves the glyph's inside open ("a solid O", "a filled-in 8", "a thick, chunky A")
    "solid", "filled", "filled-in", "chunky", "stencil", "dotted", "dashed",
})

# What a part of the glyph does where it is ("its bar should lie on the top row of the grid").
POSTURES = frozenset({"lie", "lies", "lay", "sit", "sits", "stand", "stands", "rest", "rests", "run", "runs",
                      "go", "goes", "be", "end", "ends", "touch", "touches"})

# The English names of the letters, as people say them and dictation writes them ("the letter el", "spell
# aitch eye"). The names that are also everyday words ("you", "see", "oh") are read as letters only where a
# letter is expected: after 'letter', in what is spelt, or in a run of letter names.
LETTER_NAMES: dict[str, str] = {
    "ay": "A", "bee": "B", "cee": "C", "see": "C", "sea": "C", "dee": "D", "ee": "E", "eff": "F", "ef": "F",
    "gee": "G", "aitch": "H", "haitch": "H", "eye": "I", "jay": "J", "kay": "K", "el": "L", "ell": "L", "em": "M",
    "en": "N", "oh": "O", "pee": "P", "pea": "P", "cue": "Q", "queue": "Q", "ar": "R", "are": "R", "ess": "S",
    "tee": "T", "tea": "T", "you": "U", "yoo": "U", "vee": "V", "double-you": "W", "doubleyou": "W",
    "double-u": "W", "ex": "X", "why": "Y", "wye": "Y", "zed": "Z", "zee": "Z",
    # as a name sounds, spelt by ear or by dictation ("the letter eks", "an aych", "dubya")
    "eks": "X", "ecks": "X", "ekks": "X", "aych": "H", "eitch": "H", "aich": "H", "emm": "M", "enn": "N",
    "arr": "R", "dubya": "W", "dubbya": "W", "kyoo": "Q", "zedd": "Z", "jey": "J", "elle": "L", "yu": "U",
}
# The spelling alphabet (NATO, as voice assistants and radio use it): a letter only where a letter's noun asks for one
# ("the letter echo", "the letter x-ray") or in a run after 'spell' ("spell hotel india"; one word alone after 'spell'
# is the word: "spell hotel") (spoken.py)
SPELLING_ALPHABET: dict[str, str] = {
    "alfa": "A", "alpha": "A", "bravo": "B", "charlie": "C", "delta": "D", "echo": "E", "foxtrot": "F", "golf": "G",
    "hotel": "H", "india": "I", "juliet": "J", "juliett": "J", "kilo": "K", "lima": "L", "mike": "M", "november": "N",
    "oscar": "O", "papa": "P", "quebec": "Q", "romeo": "R", "sierra": "S", "tango": "T", "uniform": "U",
    "victor": "V", "whiskey": "W", "whisky": "W", "x-ray": "X", "xray": "X", "yankee": "Y", "zulu": "Z",
}
# Names nobody uses for anything else here: a letter wherever they stand ("build an aitch", "eff, ...").
PLAIN_LETTER_NAMES = frozenset({"aitch", "haitch", "eff", "el", "ell", "ess", "zed", "double-you", "doubleyou",
                                "double-u", "wye", "cee", "dee", "vee", "ay", "tee", "ex", "em", "en", "ar",
                                "eks", "ecks", "ekks", "aych", "eitch", "aich", "emm", "enn", "arr", "dubya",
                                "dubbya", "kyoo", "zedd"})


def _verb(*bases: str) -> list[str]:
    """Regular inflections of verbs: place, places, placed, placing."""
    forms = []
    for base in bases:
        forms.append(base)
        if base.endswith("e"):
            forms += [base + "s", base + "d", base[:-1] + "ing"]
        elif base.endswith(("sh", "ch", "s", "x")):
            forms += [base + "es", base + "ed", base + "ing"]
        elif base.endswith("y") and base[-2] not in "aeiou":
            forms += [base[:-1] + "ies", base[:-1] + "ied", base + "ing"]
        else:
            forms += [base + "s", base + "ed", base + "ing"]
    return forms


def _plural(*nouns: str) -> list[str]:
    return [w for n in nouns for w in (n, n + ("es" if n.endswith(("s", "sh", "ch", "x")) else "s"))]


COLOURS = ("red", "blue", "green", "yellow", "black", "white", "orange", "purple", "grey", "pink", "brown")

_WORDS: dict[C, list[str]] = {
    C.BUILD: [*_verb("build", "create", "draw", "assemble", "form", "construct", "produce", "render", "compose",
                     "arrange", "shape", "display", "depict", "paint", "colour", "color"), "built", "make", "makes",
              "making", "made", "drew",
              "drawn", "lay", "lays", "laying", "laid"],
    C.SPELL: ["spell", "spells", "spelled", "spelling", "spelt", "write", "writes", "writing", "wrote"],
    C.WANT: ["want", "wants", "wanted", "need", "needs", "like", "wish", "fancy", "prefer"],
    # "the alphabet S", "alphabet K": learners name a letter by its alphabet
    C.LETTER: [*_plural("letter", "character", "char", "capital", "initial"), "alphabet"],
    C.DIGIT: _plural("digit", "number", "numeral"),
    C.WORD: _plural("word", "text", "name"),
    C.SHAPE: ["shape", "shaped", "shapes", "outline", "form", "figure"],
    C.VAGUE: ["something", "anything", "stuff", "thing", "things", *_plural("pattern", "design", "structure", "object",
              "picture", "drawing", "sculpture", "artwork"), "art", "whatever", "somewhat",
              "surprise"],  # "surprise me": whatever I choose, so asked back
    C.HELP: _verb("help", "assist"),
    C.HUMAN: [*_plural("human", "operator", "worker", "coworker", "user", "colleague", "teammate", "helper", "lady"),
              "person", "persons", "people", "man", "woman", "men", "women", "co-worker", "hand", "hands"],
    C.ROBOT: [*_plural("robot", "manipulator", "cobot", "machine", "bot", "automaton"), "robotic", "arm", "arms"],
    C.ME: ["i", "me", "myself", "i'll", "ill"],
    C.MODAL: ["should", "must", "will", "shall", "can", "may", "might", "could", "would", "ought", "'ll", "ll",
              "needs", "gets", "got", "allowed", "supposed", "going", "meant", "expected"],
    C.NEG: ["not", "never", "no", "don't", "dont", "doesn't", "doesnt", "didn't", "shouldn't", "shouldnt", "mustn't",
            "mustnt", "can't", "cant", "cannot", "won't", "wont", "isn't", "isnt", "aren't", "arent", "wouldn't",
            "nobody", "none", "neither", "nor", "nothing", "n't"],
    C.WITHOUT: ["without", "excluding", "except", "minus", "w/o"],
    C.ONLY: ["only", "just", "solely", "exclusively", "alone", "solo", "itself", "himself", "herself", "themselves",
             "single-handedly", "unassisted", "entirely"],
    C.ALL: ["everything", "all", "whole", "entire", "every", "each", "both", "complete", "everybody"],
    C.DO: [*_verb("place", "handle", "touch", "fill", "cover", "position", "set", "manage", "own", "move", "carry",
                  "complete", "lay", "work", "tackle", "finish", "deal"), "put", "puts", "putting", "do", "does",
           "doing", "did", "done", "take", "takes", "taking", "took", "get", "gets", "getting", "got", "handles",
           # 'gets' as non-native English says it: "the robot becomes the corners" (German 'bekommt'), "receives"
           *_verb("receive"), "becomes"],
    C.PASSIVE: ["placed", "done", "built", "handled", "laid", "put", "made", "taken", "covered", "completed",
                "positioned", "set", "finished", "assembled", "filled", "built"],
    C.GIVE: [*_verb("give", "leave", "assign", "delegate", "allocate", "entrust", "reserve", "hand", "save"),
             "gave", "given", "left"],
    C.LET: [*_verb("let", "allow", "ask", "tell", "permit", "get"), "have", "has", "had", "lets", "letting"],
    C.KEEP: [*_verb("keep", "stay", "remain", "hold", "avoid", "skip"), "kept", "stays"],
    C.AWAY: ["away", "off", "clear", "out", "far"],
    C.USE: [*_verb("use", "involve", "employ", "utilise", "utilize"), "involvement", "help", "assistance"],
    C.LIMIT: [*_verb("limit", "cap", "restrict"), "max", "maximum", "tops", "most", "maximally", "maximum of", "max of",
              "at maximum", "at max"],
    C.FEWER: ["fewer", "less"],
    C.WITHIN: ["within", "deadline", "under"],
    C.APART: ["apart", "distance", "separation", "gap", "margin", "buffer", "clearance", "spacing", "separated",
              "closer", "nearer"],
    C.BETWEEN: ["between", "betwixt"],
    C.BEFORE: ["before", "earlier", "preceding", "precede", "precedes", "beforehand", "until"],
    C.AFTER: ["after", "afterwards", "afterward", "following", "follows", "later", "wait", "waits", "waiting"],
    C.FIRST: ["first", "firstly", "initially", "beginning"],
    C.THEN: ["then", "next", "subsequently", "second", "secondly", "thereafter"],
    C.LAST: ["last", "lastly", "finally", "final"],
    C.BEGIN: [*_verb("begin", "start", "open", "kick"), "began", "begun"],
    C.END: [*_verb("end", "conclude", "wrap", "close")],
    C.ONCE: ["once", "when", "whenever"],
    C.CROSS: ["cross"],
    C.REST: ["rest", "others", "remainder", "remaining", "leftover", "leftovers"],
    C.BIG: ["big", "bigger", "biggest", "large", "larger", "largest", "huge", "giant", "enormous", "tall",
            "taller", "tallest", "maximal"],
    C.SMALL: ["small", "smaller", "smallest", "tiny", "little", "mini", "miniature", "compact", "minimal", "short"],
    C.TALL: ["tall", "high", "height", "high", "rows"],
    C.SCALE: ["scale", "scaled", "magnification", "zoom"],
    C.FONT: ["font", "typeface"],
    C.CENTRED: ["centred", "centered", "centrally", "centered"],
    C.FAST: ["fast", "faster", "fastest", "quick", "quickly", "quicker", "quickest", "asap", "rapid", "rapidly",
             "speedy", "speedily", "hurry", "urgent", "urgently", "swift", "swiftly", "promptly", "speed", "makespan",
             "makespans", "snappy", "pronto"],
    C.OPTIMISE: [*_verb("minimise", "minimize", "optimise", "optimize", "prioritise", "prioritize", "maximise",
                        "maximize", "shorten", "focus", "reduce"), "optimisation", "optimization", "priority", "priorities"],
    C.SPARE: [*_verb("spare", "protect", "relieve", "save", "shield")],
    C.TIRED: ["tired", "exhausted", "sore", "weary", "worn", "fatigued", "sleepy"],
    C.EFFORT: ["effort", "strain", "fatigue", "ergonomic", "ergonomics", "ergonomically", "workload", "exertion",
               "back", "energy"],
    C.BALANCE: [*_verb("balance", "share", "split", "divide", "distribute"), "evenly", "equally", "fairly", "fair",
                "even", "equal", "balanced", "splitting", "fifty-fifty", "50-50", "50/50"],
    C.TEAM: ["team", "crew", "squad"],
    C.JOIN: [*_verb("participate", "collaborate", "cooperate", "contribute")],
    C.IDLE: [*_verb("watch", "observe", "supervise", "spectate", "oversee")],
    C.AND: ["and", "plus", "&", "as well as"],
    C.OR: ["or"],
    C.PREP: ["in", "at", "on", "to", "towards", "toward", "near", "into", "onto", "inside", "along", "beside",
             "around", "against", "across"],
    C.OF: ["of"],
    C.FOR: ["for"],
    C.BY: ["by"],
    C.WITH: ["with", "using", "via", "through", "w/"],
    C.FROM: ["from"],
    C.DET: ["the", "a", "an", "this", "that", "these", "those", "its", "their", "his", "her", "your", "my", "our",
            "some", "any", "teh", "hte", "th"],
    C.PRON: ["it", "them", "they", "one", "ones", "itself", "this", "that", "him", "he", "she", "we", "us", "you",
             "they've", "we've", "you've", "i've", "he's", "she's", "they'll", "we'll", "you'll"],
    C.BE: ["is", "are", "be", "been", "being", "was", "were", "'s", "'re", "am", "gets", "get"],
    C.FILLER: [
        "please", "pls", "plz", "kindly", "thanks", "thank", "thx", "ty", "cheers", "hey", "hi", "hello", "ok",
        "okay", "well", "maybe", "perhaps", "actually", "basically", "simply", "really", "very", "quite", "rather",
        "nice", "cool", "pretty", "lovely", "beautiful", "neat", "good", "great", "awesome", "simple", "standard",
        "normal", "regular", "proper", "clean", "sure", "certain", "mind", "friend", "mate", "buddy", "pal", "folks",
        "guys", "together", "block", "blocks", "brick", "bricks", "cube", "cubes", "tile", "tiles", "grid",
        "table", "tabletop", "board", "field", "workspace", "workbench", "surface", "mat", "area", "available",
        "appreciate", "appreciated", "love", "happy", "glad", "gonna", "wanna", "alright", "yes", "yeah", "yep",
        "hmm", "um", "uh", "er", "erm", "uhm", "umm", "hm", "oh", "wow", "again", "also", "too", "job", "task", "tasks", "work", "now", "today",
        "soon", "real", "lot", "bunch", "try", "attempt", "able", "possible", "if", "whether", "chance", "moment",
        "while", "meanwhile", "so", "then", "dear", "sir", "madam", "boss", "hiya", "greetings", "morning",
        "afternoon", "evening", "there", "here", "kind", "enough", "right", "away", "go", "ahead", "let's", "lets",
        "much", "many", "thing", "bit", "somehow", "instead", "anyway", "anyways", "btw", "hopefully", "ideally",
        "preferably", "exactly", "precisely", "properly", "carefully", "neatly", "nicely", "gently", "safely",
        "everyone", "everybody", "someone", "somebody", "anyone", "agent", "agents", "capital", "uppercase",
        "regards", "sincerely", "colourful", "colorful", "bright", "cheerful", "photo", "photos", "photograph", "snapshot", "result", "outcome", "see",
        # seeing the build, said of whoever watches it ("I'd like to show the robot working alone")
        "show", "showcase", "demonstrate", "demo'ing",
        "upper-case", "block-letter", "lowercase", "lower-case", "small-case", "minuscule", "mission", "plan", "please?", "kid", "kids", "son", "daughter", "birthday",
        "party", "demo", "demonstration", "test", "practice", "fun", "sake", "time", "ready", "tessera",
        *TITLES, "professor",  # titles before a name in a sign-off ("Kind regards, Dr. Okafor")
        "merci", "gracias", "grazie", "danke", "bitte", "obrigado", "obrigada", "prego", "tack", "arigato",
        "responsibility", "responsibilities", "duty", "duties", "business", "remit", "trouble", "bother", "rush", "convenience", "grateful", "flush", "snug", "aligned", "pushed", "justified", "sorry", "oops", "whoops",
        # how the glyph sits in the place said next ("tucked into the top left corner", "nestled in the corner")
        "tucked", "nestled", "squeezed", "wedged", "snuggled",
        # a story announced or laughed at in a chat ("so funny story, ...", "... lol")
        "story", "stories", "anecdote", "lol", "lmao", "rofl", "haha", "hahaha", "hehe", "omg",
    ],
    C.STOP: ["as", "so", "than", "up", "down", "about", "which", "who", "whom", "what", "where", "there", "here",
             "also", "still", "even", "yet", "own", "way", "such", "other", "another", "same", "both", "either",
             "like", "if", "do", "did", "does", "whose", "how", "why", "whole", "over", "per", "each", "any",
             "all", "'d", "d", "'ve", "ve", "'m", "m", "'s", "s", "ll", "re", "it's", "that's", "i'm", "im", "i'd",
             "id", "you're", "we're", "they're", "let", "make", "goes", "belongs", "belong", "falls"],
}

_PARTS: dict[str, str] = {
    **{w: "bar" for w in _plural("bar", "stroke", "line", "beam")},
    **{w: "crossbar" for w in _plural("crossbar", "cross-bar", "crossstroke")},
    **{w: "stem" for w in _plural("stem", "spine", "trunk", "upright", "post", "pole", "stalk", "mast", "shaft")},
    **{w: "leg" for w in _plural("leg")}, "uprights": "leg",  # an H's two uprights are its legs, not one stem
    "foot": "foot", "feet": "foot", "base": "foot", "bases": "foot",
    **{w: "arm" for w in ("arm", "arms", "branch", "branches")},
    **{w: "row" for w in _plural("row")},
    **{w: "column" for w in _plural("column", "col")},
    **{w: "side" for w in _plural("side", "edge", "flank", "border", "wall")},
    **{w: "part" for w in [*_plural("part", "portion", "section", "segment", "region", "piece", "chunk"), "ones"]},
    **{w: "half" for w in ("half", "halves")},
    **{w: "corner" for w in _plural("corner", "end", "tip", "extremity")},
    **{w: "cell" for w in _plural("cell", "square", "block", "brick", "cube", "tile", "spot", "position")},
}

_VALUES: dict[str, Entry] = {
    **{w: (C.POS, "top") for w in ("top", "upper", "uppermost", "topmost", "highest", "tops")},
    **{w: (C.POS, "bottom") for w in ("bottom", "lower", "lowest", "bottommost", "bottoms")},
    **{w: (C.POS, "left") for w in ("left", "leftmost", "lefthand", "left-hand")},
    **{w: (C.POS, "right") for w in ("right", "rightmost", "righthand", "right-hand")},
    **{w: (C.POS, "middle") for w in ("middle", "centre", "center", "central", "mid", "centre's", "inner")},
    **{w: (C.ORIENT, "vertical") for w in ("vertical", "vertically", "verticals", "upright", "standing")},
    **{w: (C.ORIENT, "horizontal") for w in ("horizontal", "horizontally", "horizontals", "flat", "lying")},
    **{c: (C.COLOUR, c) for c in COLOURS},
    "gray": (C.COLOUR, "grey"), "violet": (C.COLOUR, "purple"), "reds": (C.COLOUR, "red"),
    "blues": (C.COLOUR, "blue"), "greens": (C.COLOUR, "green"),
    **{w: (C.UNIT_TIME, 1.0) for w in ("second", "seconds", "sec", "secs")},
    **{w: (C.UNIT_TIME, 60.0) for w in ("minute", "minutes", "min", "mins")},
    **{w: (C.UNIT_TIME, 3600.0) for w in ("hour", "hours", "hr", "hrs")},
    **{w: (C.UNIT_TIME, 0.001) for w in ("millisecond", "milliseconds")},
    **{w: (C.UNIT_CELL, 1) for w in _plural("cell", "square", "space", "tile", "step", "position", "block")},
    **{w: (C.TIMES, 2) for w in ("double", "twice", "doubled")},
    **{w: (C.TIMES, 3) for w in ("triple", "thrice", "tripled")},
    **{w: (C.ORDINAL, i) for i, w in enumerate(("first", "second", "third", "fourth", "fifth", "sixth", "seventh",
                                                 "eighth", "ninth", "tenth"))},
    "1st": (C.FIRST, None), "2nd": (C.ORDINAL, 1), "3rd": (C.ORDINAL, 2), "4th": (C.ORDINAL, 3),
    "5th": (C.ORDINAL, 4), "last": (C.ORDINAL, -1),
}

NUMBER_WORDS = {
    "zero": 0, "nought": 0, "nil": 0, "one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
    "eight": 8, "nine": 9, "ten": 10, "eleven": 11, "twelve": 12, "thirteen": 13, "fourteen": 14, "fifteen": 15,
    "sixteen": 16, "seventeen": 17, "eighteen": 18, "nineteen": 19, "twenty": 20, "thirty": 30, "forty": 40,
    "fifty": 50, "sixty": 60, "seventy": 70, "eighty": 80, "ninety": 90, "hundred": 100, "thousand": 1000,
    "million": 1_000_000, "billion": 1_000_000_000, "dozen": 12, "couple": 2, "pair": 2, "single": 1, "half": 0.5,
}

# Phrases: several words, one meaning. Matched longest first over the normalised words.
RELAYED_GREETINGS = frozenset({"says hi", "says hello", "say hi", "said hi", "sends her regards", "sends his regards",
                               "sends their regards", "sends regards", "sends greetings", "says thanks", "sends her love",
                               "sends his love", "says hey"})
# What says that a second colour is a fallback for the first ("blue if possible, otherwise red", "if you can't use
# only blue blocks, red is fine too", "preferably blue, but red is fine too"): either will do (__init__.py)
FALLBACK_WORDS = frozenset({"otherwise", "if possible", "is fine", "fine", "as well", "else", "or else", "failing that",
                            "preferably", "ideally", "if not", "can't", "cannot", "also fine", "will do", "would do",
                            "works too", "okay too", "ok too", "acceptable"})
# Verbs of throwing away what was just said: "<verb> that" takes it back, the last request wins (corrections.py)
# What a verb of throwing away may be said of, besides 'that' ("disregard the previous message", "ignore my last
# message"): what was just said ("forget what I said about the colour" takes back the colour alone: retract.py)
DISCARDED = ("the previous message", "my previous message", "the last message", "my last message", "the above",
             "the previous one", "my last request", "the previous request",
             "everything above", "all that", "all of that", "the previous instruction", "my earlier message")
DISCARD_VERBS = ("scrap", "scratch", "strike", "cancel", "delete", "nix", "ditch", "bin", "erase", "disregard",
                 "undo")

# the request put off to think it over ("let me think about it", "I'll get back to you"): one word each (PHRASES)
THINKING_IT_OVER = ("let me think", "let me think about it", "i need to think", "i'll think about it",
                    "i will think about it", "let me get back to you", "i'll get back to you", "let me sleep on it",
                    "give me a minute to think", "let me check first", "i'll let you know")
# The writer's indifference ("I don't care who does it", "I don't mind which"; entities.py): no agent
WRITER_INDIFFERENT = frozenset({"don't care", "do not care", "don't mind", "do not mind", "couldn't care less",
                                "really don't care", "honestly don't care"})
# A free choice left to us ("you choose the colours", "the size is up to you"): no rule, and no question of it
FREE_CHOICE = frozenset({*(f"you {v}" for v in ("choose", "pick", "decide", "select", "like", "prefer", "want",
                                                "can choose", "can pick", "can decide", "may choose")),
                         "up to you", "your choice", "your call"})


PHRASES: dict[tuple[str, ...], Entry] = {tuple(k.split()): v for k, v in {
    "as fast as possible": (C.FAST, None), "as fast as you can": (C.FAST, None),
    "as quickly as possible": (C.FAST, None), "as quick as possible": (C.FAST, None),
    "as soon as possible": (C.FAST, None), "as quickly as you can": (C.FAST, None),
    "in a hurry": (C.FAST, None), "no time to lose": (C.FAST, None), "in no time": (C.FAST, None),
    "shortest time": (C.FAST, None), "minimum time": (C.FAST, None), "least time": (C.FAST, None),
    "as early as possible": (C.FAST, None), "as little time as possible": (C.FAST, None),
    "least amount of time": (C.FAST, None), "shortest possible time": (C.FAST, None),
    "shortest makespan": (C.FAST, None), "shortest amount of time": (C.FAST, None),
    "lowest makespan": (C.FAST, None), "minimal makespan": (C.FAST, None), "minimum makespan": (C.FAST, None),
    "as big as possible": (C.BIG, "max"), "as large as possible": (C.BIG, "max"),
    "as big as you can": (C.BIG, "max"), "as large as you can": (C.BIG, "max"),
    "as big as it fits": (C.BIG, "max"), "as large as fits": (C.BIG, "max"), "as big as fits": (C.BIG, "max"),
    "as big as the blocks allow": (C.BIG, "max"), "as large as the blocks allow": (C.BIG, "max"),
    "as small as possible": (C.SMALL, "min"), "as small as you can": (C.SMALL, "min"),
    "full size": (C.BIG, "max"), "maximum size": (C.BIG, "max"), "maximal size": (C.BIG, "max"), "minimum size": (C.SMALL, "min"),
    "no one": (C.NEG, None), "no-one": (C.NEG, None),
    **{p: (C.FILLER, None) for p in THINKING_IT_OVER},
    "fifty fifty": (C.BALANCE, None), "50 50": (C.BALANCE, None),  # "split it fifty-fifty": evenly  # not settled yet: asked back (context.undecided)
    # the auxiliary and 'not' said apart ("the person does not put more than 3"): one negation, as "doesn't" is
    "does not": (C.NEG, None), "do not": (C.NEG, None), "did not": (C.NEG, None),
    # a job said without saying what ("Can you sort it out?", "she said you'd take care of it"): what to build, asked
    **{p: (C.VAGUE, None) for p in ("sort it out", "sort that out", "sort this out", "take care of it",
                                    "take care of that", "deal with it", "work your magic", "do your thing",
                                    "make it happen", "handle it", "figure it out", "come up with something")},
    "stand by": (C.IDLE, None), "stands by": (C.IDLE, None), "look on": (C.IDLE, None),
    "looks on": (C.IDLE, None), "sit out": (C.IDLE, None), "sits out": (C.IDLE, None),
    "i mean": (C.CORRECT, None), "i meant": (C.CORRECT, None), "or rather": (C.CORRECT, None),
    # taking back what was just said, in the words people use (corrections.py): the last request wins
    "no wait": (C.CORRECT, None), "wait no": (C.CORRECT, None), "no sorry": (C.CORRECT, None),
    "sorry no": (C.CORRECT, None), "scratch that": (C.CORRECT, None), "strike that": (C.CORRECT, None),
    # a verb of throwing away, said of what was just said ("scrap that", "cancel that", "delete that", "nix that")
    **{f"{verb} {what}": (C.CORRECT, None) for verb in DISCARD_VERBS for what in ("that", "this", *DISCARDED)},
    **{f"{verb} {what}": (C.CORRECT, None) for verb in ("ignore", "forget") for what in DISCARDED},
    # what replaces, said as better ("On reflection, the right side works better"): the place or part said is it
    **{p: (C.FILLER, None) for p in ("works better", "would work better", "would be better", "looks better",
                                     "would look better", "works best")},  # ("the arm is better at ..." tells)
    "correction": (C.CORRECT, None), "i was wrong": (C.CORRECT, None), "my mistake": (C.CORRECT, None),
    "my bad": (C.CORRECT, None), "hmm no": (C.CORRECT, None), "nah": (C.CORRECT, None),
    "actually no": (C.CORRECT, None), "no actually": (C.CORRECT, None), "make that": (C.CORRECT, None),
    "change that to": (C.CORRECT, None), "on second thought": (C.CORRECT, None),
    "on second thoughts": (C.CORRECT, None), "let me rephrase": (C.CORRECT, None),
    "on reflection": (C.CORRECT, None), "on further reflection": (C.CORRECT, None),
    "come to think of it": (C.CORRECT, None), "thinking about it again": (C.CORRECT, None),
    "i take that back": (C.CORRECT, None), "take that back": (C.CORRECT, None), "i take it back": (C.CORRECT, None),
    "changed my mind": (C.CORRECT, None), "i changed my mind": (C.CORRECT, None), "i've changed my mind": (C.CORRECT, None),
    "let me change that": (C.CORRECT, None), "let me correct that": (C.CORRECT, None),
    "let me correct myself": (C.CORRECT, None), "correcting myself": (C.CORRECT, None),
    "let me try again": (C.CORRECT, None), "to rephrase": (C.CORRECT, None), "i'll rephrase": (C.CORRECT, None),
    "rephrasing": (C.CORRECT, None), "let me say that again": (C.CORRECT, None), "change that": (C.CORRECT, None),
    "change of plan": (C.CORRECT, None), "change of plans": (C.CORRECT, None), "thinking about it": (C.CORRECT, None),
    # a chat message's edit mark, and a slip said plainly ("Edit: the robot does the corners", "forget that")
    "edit": (C.CORRECT, None), "edited": (C.CORRECT, None), "forget that": (C.CORRECT, None),
    "ignore that": (C.CORRECT, None), "disregard that": (C.CORRECT, None),
    "i mean it": (C.FILLER, None), "i really mean it": (C.FILLER, None),  # emphasis: it takes nothing back
    # the team as it is today, said without naming anyone ("with whatever is left", "whoever is around"): no rule
    # (an agent out today is a rule of its own, unavailable.py)
    **{f"{who} {verb}": (C.FILLER, None) for who in ("whatever", "whoever") for verb in (
        "is left", "'s left", "remains", "is around", "is available", "'s available", "is here", "'s here")},
    "with what's left of the team": (C.FILLER, None),
    # what is left to us, said of a part or of the rest: no rule ("the rest doesn't matter")
    "doesn't matter": (C.FILLER, None), "does not matter": (C.FILLER, None), "don't matter": (C.FILLER, None),
    "is fine": (C.FILLER, None), "are fine": (C.FILLER, None), "is up to you": (C.FILLER, None),
    "are up to you": (C.FILLER, None), "don't care": (C.FILLER, None), "do not care": (C.FILLER, None),
    "no rush": (C.FILLER, None), "no hurry": (C.FILLER, None), "no pressure": (C.FILLER, None),
    "no worries": (C.FILLER, None), "no problem": (C.FILLER, None), "nothing fancy": (C.FILLER, None),
    "further to": (C.FILLER, None), "as per": (C.FILLER, None), "pursuant to": (C.FILLER, None),
    "with reference to": (C.FILLER, None), "in reference to": (C.FILLER, None),
    "long story short": (C.FILLER, None), "funny story": (C.FILLER, None), "true story": (C.FILLER, None),
    "fun fact": (C.FILLER, None), "quick story": (C.FILLER, None), "story time": (C.FILLER, None), "have a good one": (C.FILLER, None), "have a nice day": (C.FILLER, None),
    "have a good day": (C.FILLER, None), "long day": (C.FILLER, None), "busy day": (C.FILLER, None),
    # what was just said called wrong, in the words people use for a slip ("that should have been an L", "I got
    # that backwards", "I mixed them up", "hold on, ..."): a correction, the last request wins
    "that should have been": (C.CORRECT, None), "it should have been": (C.CORRECT, None),
    "should have been": (C.CORRECT, None), "that should be": (C.CORRECT, None), "i got that backwards": (C.CORRECT, None),
    "i got it backwards": (C.CORRECT, None), "got that backwards": (C.CORRECT, None), "i got that wrong": (C.CORRECT, None),
    "i got it wrong": (C.CORRECT, None), "got that wrong": (C.CORRECT, None), "i mixed that up": (C.CORRECT, None),
    "i mixed it up": (C.CORRECT, None), "i mixed them up": (C.CORRECT, None), "i mixed up": (C.CORRECT, None),
    "i had it backwards": (C.CORRECT, None), "i had that backwards": (C.CORRECT, None),
    "i had that wrong": (C.CORRECT, None), "i had it wrong": (C.CORRECT, None), "that was wrong": (C.CORRECT, None),
    "that's wrong": (C.CORRECT, None), "that is wrong": (C.CORRECT, None), "hold on": (C.CORRECT, None),
    "hang on": (C.CORRECT, None), "i misspoke": (C.CORRECT, None), "slip of the tongue": (C.CORRECT, None),
    "typo": (C.CORRECT, None), "i meant to say": (C.CORRECT, None),
    "i mean to say": (C.CORRECT, None), "i should say": (C.CORRECT, None), "i should have said": (C.CORRECT, None),
    "take part": (C.JOIN, None), "takes part": (C.JOIN, None), "taking part": (C.JOIN, None),
    "work together": (C.JOIN, None), "working together": (C.JOIN, None), "team up": (C.JOIN, None),
    "join in": (C.JOIN, None), "pitch in": (C.JOIN, None), "have a go": (C.JOIN, None),
    "of your choice": (C.VAGUE, None), "of your choosing": (C.VAGUE, None),
    "have to": (C.MODAL, None), "has to": (C.MODAL, None), "had to": (C.MODAL, None), "need to": (C.MODAL, None),
    "needs to": (C.MODAL, None),
    "lower case": (C.FILLER, None), "upper case": (C.FILLER, None),
    "to cut a long story short": (C.FILLER, None), "to make a long story short": (C.FILLER, None),
    "at most": (C.LIMIT, None), "at the most": (C.LIMIT, None), "no more than": (C.LIMIT, None),
    "not more than": (C.LIMIT, None), "no more then": (C.LIMIT, None), "up to": (C.LIMIT, None),
    "a maximum of": (C.LIMIT, None), "maximum of": (C.LIMIT, None), "a max of": (C.LIMIT, None),
    "never more than": (C.LIMIT, None), "not over": (C.LIMIT, None), "no over": (C.LIMIT, None),
    "fewer than": (C.FEWER, None), "less than": (C.FEWER, None), "more than": (C.LIMIT, "more"),
    # "3 blocks or fewer", "two or less": a limit said after its number
    "or fewer": (C.LIMIT, "after"), "or less": (C.LIMIT, "after"), "or under": (C.LIMIT, "after"),
    # "three quarters of the blocks or more", "3 or above": the least said after its number
    "or more": (C.ATLEAST, "after"), "or above": (C.ATLEAST, "after"), "or greater": (C.ATLEAST, "after"),
    "or higher": (C.ATLEAST, "after"),
    "at all": (C.FILLER, None), "whatsoever": (C.FILLER, None),
    # "the robot places the stem and nothing else": only that part
    "nothing else": (C.ONLY, "else"), "nothing more": (C.ONLY, "else"), "no other part": (C.ONLY, "else"),
    "no other parts": (C.ONLY, "else"), "no other blocks": (C.ONLY, "else"), "nothing besides": (C.ONLY, "else"),
    "all the way": (C.FILLER, None),
    "safety distance": (C.APART, None), "safety margin": (C.APART, None), "safety gap": (C.APART, None),
    "at least": (C.ATLEAST, None), "no less than": (C.ATLEAST, None), "not less than": (C.ATLEAST, None),
    "a minimum of": (C.ATLEAST, None), "minimum of": (C.ATLEAST, None), "no fewer than": (C.ATLEAST, None),
    "most of": (C.MOST, None), "the majority of": (C.MOST, None), "the bulk of": (C.MOST, None),
    "majority of": (C.MOST, None), "the lion's share of": (C.MOST, None), "most": (C.LIMIT, None),
    # the share said without what it is of ("the arm doing the majority", "the person does the bulk")
    "the majority": (C.MOST, None), "the bulk": (C.MOST, None), "the lion's share": (C.MOST, None),
    "the greater part": (C.MOST, None), "the larger share": (C.MOST, None), "the biggest share": (C.MOST, None),
    "in under": (C.WITHIN, None), "in less than": (C.WITHIN, None), "in no more than": (C.WITHIN, None),
    "in at most": (C.WITHIN, None), "no longer than": (C.WITHIN, None), "not longer than": (C.WITHIN, None),
    "longer than": (C.WITHIN, None), "any longer than": (C.WITHIN, None),
    "no later than": (C.WITHIN, None), "not later than": (C.WITHIN, None), "from now": (C.FILLER, None),
    "time limit": (C.WITHIN, None), "time limit of": (C.WITHIN, None), "deadline of": (C.WITHIN, None),
    "in fewer than": (C.WITHIN, None), "under": (C.WITHIN, None), "not exceeding": (C.WITHIN, None),
    "prior to": (C.BEFORE, None), "ahead of": (C.BEFORE, None), "in time for": (C.BEFORE, None), "earlier than": (C.BEFORE, None),
    "in front of": (C.BEFORE, None),
    "later than": (C.AFTER, None), "after that": (C.THEN, None), "after this": (C.THEN, None),
    "followed by": (C.THEN, None), "and then": (C.THEN, None), "and after that": (C.THEN, None),
    "to begin with": (C.FIRST, None), "to start with": (C.FIRST, None), "first of all": (C.FIRST, None),
    "at first": (C.FIRST, None), "to start": (C.FIRST, None), "to begin": (C.FIRST, None),
    "at the start": (C.FIRST, None), "at the beginning": (C.FIRST, None), "before anything else": (C.FIRST, None),
    "before everything else": (C.FIRST, None), "first thing": (C.FIRST, None),
    "at the end": (C.LAST, None), "in the end": (C.LAST, None), "at last": (C.LAST, None),
    "for last": (C.LAST, None), "for the end": (C.LAST, None), "until the end": (C.LAST, None),
    "after everything else": (C.LAST, None), "last of all": (C.LAST, None), "at the very end": (C.LAST, None),
    "one after the other": (C.SWEEP, "top_to_bottom"), "one after another": (C.SWEEP, "top_to_bottom"),
    "in that order": (C.SWEEP, "as_listed"), "in this order": (C.SWEEP, "as_listed"),
    "in that sequence": (C.SWEEP, "as_listed"), "one by one in that order": (C.SWEEP, "as_listed"),
    "and a half": (C.NUMBER, 0.5), "and a quarter": (C.NUMBER, 0.25), "and three quarters": (C.NUMBER, 0.75),
    "from top to bottom": (C.SWEEP, "top_to_bottom"), "top to bottom": (C.SWEEP, "top_to_bottom"),
    "from the top down": (C.SWEEP, "top_to_bottom"), "top down": (C.SWEEP, "top_to_bottom"),
    "top-down": (C.SWEEP, "top_to_bottom"), "downwards": (C.SWEEP, "top_to_bottom"),
    "going down": (C.SWEEP, "top_to_bottom"), "working down": (C.SWEEP, "top_to_bottom"),
    "going up": (C.SWEEP, "bottom_to_top"), "working up": (C.SWEEP, "bottom_to_top"),
    "from the top to the bottom": (C.SWEEP, "top_to_bottom"), "row by row": (C.SWEEP, "top_to_bottom"),
    "from bottom to top": (C.SWEEP, "bottom_to_top"), "bottom to top": (C.SWEEP, "bottom_to_top"),
    "from the bottom up": (C.SWEEP, "bottom_to_top"), "bottom up": (C.SWEEP, "bottom_to_top"),
    "bottom-up": (C.SWEEP, "bottom_to_top"), "upwards": (C.SWEEP, "bottom_to_top"),
    "from the bottom to the top": (C.SWEEP, "bottom_to_top"),
    # the edge row or column named where the sweep starts: "from the bottom row up", "from the left column across"
    **{f"from the {start} {line} {way}": (C.SWEEP, sweep)
       for start, lines, ways, sweep in (
           ("bottom", ("row", "line", "edge", "layer"), ("up", "upwards", "to the top"), "bottom_to_top"),
           ("top", ("row", "line", "edge", "layer"), ("down", "downwards", "to the bottom"), "top_to_bottom"),
           ("left", ("column", "side", "edge"), ("to the right", "across", "rightwards"), "left_to_right"),
           ("right", ("column", "side", "edge"), ("to the left", "across", "leftwards"), "right_to_left"))
       for line in lines for way in ways},
    "from left to right": (C.SWEEP, "left_to_right"), "left to right": (C.SWEEP, "left_to_right"),
    "column by column": (C.SWEEP, "left_to_right"), "from the left to the right": (C.SWEEP, "left_to_right"),
    "from right to left": (C.SWEEP, "right_to_left"), "right to left": (C.SWEEP, "right_to_left"),
    "from the right to the left": (C.SWEEP, "right_to_left"),
    "top left": (C.CORNER_POS, "top_left"), "top-left": (C.CORNER_POS, "top_left"),
    "upper left": (C.CORNER_POS, "top_left"), "left top": (C.CORNER_POS, "top_left"),
    "top right": (C.CORNER_POS, "top_right"), "top-right": (C.CORNER_POS, "top_right"),
    "upper right": (C.CORNER_POS, "top_right"), "right top": (C.CORNER_POS, "top_right"),
    "bottom left": (C.CORNER_POS, "bottom_left"), "bottom-left": (C.CORNER_POS, "bottom_left"),
    "down left": (C.CORNER_POS, "bottom_left"), "down right": (C.CORNER_POS, "bottom_right"),
    "up left": (C.CORNER_POS, "top_left"), "up right": (C.CORNER_POS, "top_right"),
    "lower left": (C.CORNER_POS, "bottom_left"), "left bottom": (C.CORNER_POS, "bottom_left"),
    "bottom right": (C.CORNER_POS, "bottom_right"), "bottom-right": (C.CORNER_POS, "bottom_right"),
    "lower right": (C.CORNER_POS, "bottom_right"), "right bottom": (C.CORNER_POS, "bottom_right"),
    "robot arm": (C.ROBOT, None), "robotic arm": (C.ROBOT, None), "robot arms": (C.ROBOT, None),
    "robotic arms": (C.ROBOT, None), "the machine": (C.ROBOT, None), "robot's arm": (C.ROBOT, None),
    "by hand": (C.HUMAN, "by_hand"), "manually": (C.HUMAN, "by_hand"), "by hands": (C.HUMAN, "by_hand"),
    "by itself": (C.ONLY, None), "by himself": (C.ONLY, None), "by herself": (C.ONLY, None),
    "by themselves": (C.ONLY, None), "on its own": (C.ONLY, None), "on his own": (C.ONLY, None),
    "on her own": (C.ONLY, None), "on their own": (C.ONLY, None), "all by itself": (C.ONLY, None),
    "all alone": (C.ONLY, None), "all on its own": (C.ONLY, None), "single handedly": (C.ONLY, None),
    "alone": (C.ONLY, None),
    "the whole thing": (C.ALL, None), "the entire thing": (C.ALL, None), "all of it": (C.ALL, None),
    "the whole letter": (C.ALL, None), "the entire letter": (C.ALL, None), "the whole word": (C.ALL, None),
    "the whole shape": (C.ALL, None), "every block": (C.ALL, None), "all the blocks": (C.ALL, None),
    "all blocks": (C.ALL, None), "all of the blocks": (C.ALL, None), "all the work": (C.ALL, None),
    "it all": (C.ALL, None), "all of them": (C.ALL, None), "the lot": (C.ALL, None),
    "every single block": (C.ALL, None), "each block": (C.ALL, None), "all the placing": (C.ALL, None),
    "everything else": (C.REST, None), "all the others": (C.REST, None), "all the rest": (C.REST, None),
    "the others": (C.REST, None), "what's left": (C.REST, None), "what is left": (C.REST, None),
    "the other blocks": (C.REST, None), "the other cells": (C.REST, None), "the other parts": (C.REST, None),
    "all other blocks": (C.REST, None), "the remaining blocks": (C.REST, None), "every other block": (C.REST, None),
    "take care of": (C.DO, None), "takes care of": (C.DO, None), "taking care of": (C.DO, None),
    "work on": (C.DO, None), "works on": (C.DO, None), "working on": (C.DO, None),
    "be responsible for": (C.DO, None), "is responsible for": (C.DO, None), "are responsible for": (C.DO, None),
    "responsible for": (C.DO, None), "in charge of": (C.DO, None), "deal with": (C.DO, None),
    "deals with": (C.DO, None), "look after": (C.DO, None), "looks after": (C.DO, None),
    "go near": (C.DO, None), "come near": (C.DO, None), "lay down": (C.DO, None), "put down": (C.DO, None),
    "pick up": (C.DO, None), "picks up": (C.DO, None), "help with": (C.DO, None), "helps with": (C.DO, None),
    "assist with": (C.DO, None), "take over": (C.DO, None), "takes over": (C.DO, None),
    "put together": (C.BUILD, None), "lay out": (C.BUILD, None), "set up": (C.BUILD, None),
    "give me": (C.WANT, None), "show me": (C.WANT, None), "get me": (C.WANT, None), "make me": (C.BUILD, None),
    "build me": (C.BUILD, None), "i want": (C.WANT, None), "i need": (C.WANT, None), "i'd like": (C.WANT, None),
    "i would like": (C.WANT, None), "we need": (C.WANT, None), "we want": (C.WANT, None),
    "we'd like": (C.WANT, None), "i'd love": (C.WANT, None), "i would love": (C.WANT, None),
    "i'd love to see": (C.WANT, None), "i would love to see": (C.WANT, None), "i'd like to see": (C.WANT, None),
    "i want to see": (C.WANT, None), "i'd like to have": (C.WANT, None), "i want to have": (C.WANT, None),
    "i'd like to get": (C.WANT, None), "we'd love": (C.WANT, None), "i'd love to have": (C.WANT, None),
    "how about": (C.WANT, None), "what about": (C.WANT, None), "let's have": (C.WANT, None),
    "let's see": (C.WANT, None), "let's try": (C.WANT, None), "lets try": (C.WANT, None),
    "let's do": (C.WANT, None), "let's go with": (C.WANT, None), "let's make": (C.BUILD, None), "can i get": (C.WANT, None), "can i have": (C.WANT, None),
    "could i get": (C.WANT, None), "could i have": (C.WANT, None),
    "go for": (C.WANT, None), "i'm after": (C.WANT, None), "looking for": (C.WANT, None),
    "spell out": (C.SPELL, None),
    "side by side": (C.JOINED, None), "next to each other": (C.JOINED, None),
    "next to one another": (C.JOINED, None), "beside each other": (C.JOINED, None),
    "beside one another": (C.JOINED, None), "as one word": (C.JOINED, None), "as a word": (C.JOINED, None),
    "in a row": (C.JOINED, None), "one next to the other": (C.JOINED, None),
    "could you": (C.FILLER, None), "can you": (C.FILLER, None), "would you": (C.FILLER, None),
    "will you": (C.FILLER, None), "would you mind": (C.FILLER, None), "i want you to": (C.FILLER, None),
    "i'd like you to": (C.FILLER, None), "i would like you to": (C.FILLER, None), "go ahead and": (C.FILLER, None),
    "make sure": (C.FILLER, None), "make sure that": (C.FILLER, None), "be sure to": (C.FILLER, None),
    # "Control that the human places ...": what follows is the request, said as something to see to
    "ensure that": (C.FILLER, None), "see to it that": (C.FILLER, None), "control that": (C.FILLER, None),
    "check that": (C.FILLER, None), "take care that": (C.FILLER, None), "pay attention that": (C.FILLER, None),
    # "the right hand side": a side, not a person's hand
    "right hand side": (C.POS, "right"), "left hand side": (C.POS, "left"), "right hand": (C.POS, "right"),
    "left hand": (C.POS, "left"),
    "if you can": (C.FILLER, None), "if possible": (C.FILLER, None), "if you don't mind": (C.FILLER, None),
    "when you can": (C.FILLER, None), "when you get a chance": (C.FILLER, None), "thank you": (C.FILLER, None),
    # a free choice left to us: no rule ("you choose the colours", "the size is up to you")
    **{p: (C.FILLER, None) for p in FREE_CHOICE},
    "thanking you": (C.FILLER, None), "in advance": (C.FILLER, None), "many thanks": (C.FILLER, None),
    # sign-offs, and what a person says of the result rather than asks of it ("a photo of it", "stand out")
    "best regards": (C.FILLER, None), "kind regards": (C.FILLER, None), "warm regards": (C.FILLER, None),
    "best wishes": (C.FILLER, None), "all the best": (C.FILLER, None), "do the favour": (C.FILLER, None),
    "do me a favour": (C.FILLER, None), "do us a favour": (C.FILLER, None), "do me a favor": (C.FILLER, None),
    "do the favor": (C.FILLER, None), "stand out": (C.FILLER, None), "stands out": (C.FILLER, None),
    "much appreciated": (C.FILLER, None),
    # well-wishes and a formal letter's set phrases, wherever they stand ("..., and good luck, you've got this!", "To
    # whom it may concern,", "Yours faithfully"); requests wrapped in a courtesy of another English ("Kindly do the
    # needful and build an E", "you make me the favour to build a T")
    **{p: (C.FILLER, None) for p in (
        "good luck", "best of luck", "you've got this", "you got this", "you can do it", "fingers crossed",
        "have fun", "break a leg", "to whom it may concern", "dear sir or madam", "dear sir", "dear madam",
        "yours faithfully", "yours sincerely", "yours truly", "sincerely yours", "do the needful",
        "kindly do the needful", "please do the needful", "make me the favour", "make me the favor",
        "make us the favour", "make us the favor", "do me the favour", "do me the favor", "do us the favour",
        "do us the favor", "be so kind as to", "would be most grateful", "we would be most grateful",
        "i would be most grateful", "at your earliest convenience",
        # what the message is, said before it ("quick one - C on the left", "quick question:"): no pace asked
        "quick one", "a quick one", "quick question", "a quick question", "quick request", "a quick request",
        )},
    # a greeting passed on from someone ("My colleague Jenny from accounting says hi"; context.py: its statement is
    # the story's)
    **dict.fromkeys(RELAYED_GREETINGS, (C.FILLER, None)),
    # a mail program's footer ("Sent from my phone", "Sent from my iPhone")
    **{f"sent {via} {whose} {device}": (C.FILLER, None) for via in ("from", "via", "with") for whose in ("my", "a")
       for device in ("phone", "iphone", "ipad", "android", "mobile", "tablet", "laptop", "smartphone", "samsung",
                      "blackberry", "galaxy")},
    # a tolerance: "the same number of blocks, give or take one" (compare.py reads it beside an even split)
    "give or take": (C.FILLER, "tolerance"), "more or less": (C.FILLER, "tolerance"),
    "roughly": (C.FILLER, "tolerance"), "approximately": (C.FILLER, "tolerance"),
    # please and thank you in the languages a visitor may slip into: a pleasantry, never a request
    **{p: (C.FILLER, None) for p in ("por favor", "s'il vous plaît", "s'il vous plait", "s'il te plaît",
                                     "s'il te plait", "per favore", "bitte schön", "bitte sehr", "danke schön",
                                     "danke sehr", "merci beaucoup", "muchas gracias", "mille grazie",
                                     "muito obrigado", "muito obrigada", "dank je", "dank u", "tack så mycket")},
    "at all times": (C.FILLER, None), "all the time": (C.FILLER, None), "the whole time": (C.FILLER, None),
    "for me": (C.FILLER, None), "for us": (C.FILLER, None), "right now": (C.FILLER, None),
    "right away": (C.FILLER, None), "out of blocks": (C.FILLER, None), "with blocks": (C.FILLER, None),
    "with the blocks": (C.FILLER, None), "using blocks": (C.FILLER, None), "using the blocks": (C.FILLER, None),
    "any size": (C.FILLER, None), "whatever size": (C.FILLER, None),
    # the glyph said to be on or inside the grid, where it always is (looks.py: understood, listed as read, no rule)
    **{f"{where} {the} {surface}": (C.FILLER, "on_grid")
       for where in ("on", "in", "within", "inside", "onto", "into", "somewhere on", "anywhere on", "somewhere in",
                     "anywhere in", "somewhere within", "anywhere within", "inside of")
       for the in ("the", "this", "our", "your")
       for surface in ("grid", "board", "table", "table grid", "tabletop", "workspace", "mat", "field",
                       "grid's bounds", "grid bounds", "bounds of the grid", "limits of the grid", "grid area",
                       "work area")},
    "let me know": (C.FILLER, None), "when you are done": (C.FILLER, None), "when you're done": (C.FILLER, None),
    "when done": (C.FILLER, None), "when finished": (C.FILLER, None), "once you're done": (C.FILLER, None),
    "would be great": (C.FILLER, None), "would be nice": (C.FILLER, None), "that would be great": (C.FILLER, None),
    "i'm tired": (C.TIRED, None), "i am tired": (C.TIRED, None), "im tired": (C.TIRED, None),
    "go easy on": (C.SPARE, None), "take it easy on": (C.SPARE, None), "be gentle with": (C.SPARE, None),
    "easy on": (C.SPARE, None), "as little as possible": (C.SPARE, "little"),
    "as few as possible": (C.SPARE, "little"),
    "even split": (C.BALANCE, None), "the same amount": (C.BALANCE, None), "fair share": (C.BALANCE, None),
    "equal share": (C.BALANCE, None), "equal shares": (C.BALANCE, None),
    "in the middle": (C.CENTRED, None), "in the centre": (C.CENTRED, None), "in the center": (C.CENTRED, None),
    "dead centre": (C.CENTRED, None), "dead center": (C.CENTRED, None), "bang in the middle": (C.CENTRED, None),
    "high up": (C.POS, "top"), "up high": (C.POS, "top"), "low down": (C.POS, "bottom"), "down low": (C.POS, "bottom"),
    # a side said as an idiom ("Put a Y up top", "an H down below")
    "up top": (C.POS, "top"), "way up top": (C.POS, "top"), "down below": (C.POS, "bottom"),
    "in the middle of": (C.CENTRED, None), "in the centre of": (C.CENTRED, None),
    "in the center of": (C.CENTRED, None), "at the centre": (C.CENTRED, None), "at the center": (C.CENTRED, None),
    "at the middle": (C.CENTRED, None), "centred on": (C.CENTRED, None), "centered on": (C.CENTRED, None),
    "time limit is": (C.WITHIN, None), "has to be done within": (C.WITHIN, None), "you have": (C.WITHIN, None),
    "you've got": (C.WITHIN, None), "you get": (C.WITHIN, None), "there are": (C.WITHIN, None),
    "cross bar": (C.PART, "crossbar"), "cross stroke": (C.PART, "crossbar"), "cross-bar": (C.PART, "crossbar"),
    "vertical bar": (C.PART, "vertical_bar"), "horizontal bar": (C.PART, "horizontal_bar"),
    "as well as": (C.AND, None), "along with": (C.AND, None), "together with": (C.AND, None),
    "anywhere but": (C.NEG, None), "anywhere except": (C.NEG, None), "anywhere other than": (C.NEG, None),
    "not even": (C.NEG, None), "not with": (C.WITHOUT, None),  # "an L, but not with the robot"
    # an agent said not to be needed ("no need for the person", "no call for the arm"): without it
    "no need for": (C.WITHOUT, None), "no need of": (C.WITHOUT, None), "no use for": (C.WITHOUT, None),
    "no call for": (C.WITHOUT, None), "no need to involve": (C.WITHOUT, None),
    "a single": (C.NUMBER, 1), "just one": (C.NUMBER, 1), "one single": (C.NUMBER, 1),
    "a couple of": (C.NUMBER, 2), "a pair of": (C.NUMBER, 2), "a dozen": (C.NUMBER, 12),
    "half a": (C.NUMBER, 0.5), "half an": (C.NUMBER, 0.5), "half of a": (C.NUMBER, 0.5), "half of an": (C.NUMBER, 0.5),
    # "a quarter of an hour", "three quarters of a minute": a fraction of the unit that follows
    "a quarter of a": (C.NUMBER, 0.25), "a quarter of an": (C.NUMBER, 0.25), "quarter of an": (C.NUMBER, 0.25),
    "quarter of a": (C.NUMBER, 0.25), "three quarters of a": (C.NUMBER, 0.75),
    "three quarters of an": (C.NUMBER, 0.75), "three-quarters of a": (C.NUMBER, 0.75),
}.items()}


# Words in more than one list above, and the meaning each one has here. The rules read the other
# meanings from context where they need them: "arm" is a robot but a part after "the top" or before
# "of the E"; "second" is an ordinal and, after a number, a unit; "left" a side, not "what is left".
_AMBIGUOUS: dict[str, Entry] = {
    # wholes and quantities
    "all": (C.ALL, None), "both": (C.ALL, None), "each": (C.ALL, None), "whole": (C.ALL, None),
    "everybody": (C.ALL, None), "complete": (C.ALL, None), "one": (C.NUMBER, 1), "itself": (C.ONLY, None),
    "tops": (C.LIMIT, None), "any": (C.DET, None), "this": (C.DET, None), "that": (C.DET, None),
    "maximal": (C.LIMIT, None),  # "the human makes maximal 3 pieces", as 'maximum' is ('maximal size' is the size)
    # verbs: building, doing (placed, done ... also as passives), finishing, saving for last
    "make": (C.BUILD, None), "made": (C.BUILD, None), "built": (C.BUILD, None), "assembled": (C.BUILD, None),
    "drawing": (C.BUILD, None), "shapes": (C.BUILD, None), "lay": (C.BUILD, None), "lays": (C.BUILD, None),
    "laying": (C.BUILD, None), "laid": (C.PASSIVE, None), "done": (C.PASSIVE, None),
    **{w: (C.DO, None) for w in ("do", "does", "did", "get", "gets", "got", "put", "set", "placed", "handled",
                                 "covered", "completed", "filled", "positioned")},
    **{w: (C.END, None) for w in ("end", "finish", "finishes", "finished", "finishing")},
    **{w: (C.GIVE, None) for w in ("save", "saves", "saved", "saving")},
    "let": (C.LET, None), "lets": (C.LET, None), "help": (C.HELP, None), "using": (C.USE, None),
    "like": (C.WANT, None), "needs": (C.WANT, None), "allowed": (C.MODAL, None), "ll": (C.MODAL, None),
    "form": (C.SHAPE, None), "shape": (C.SHAPE, None), "shaped": (C.SHAPE, None),
    # agents
    "arm": (C.ROBOT, None), "arms": (C.ROBOT, None), "hand": (C.HUMAN, None), "hands": (C.HUMAN, None),
    # parts and places
    **{w: (C.PART, "cell") for w in ("block", "blocks", "brick", "bricks", "cube", "cubes")},
    **{w: (C.UNIT_CELL, 1) for w in ("cell", "cells", "square", "squares", "tile", "tiles", "position", "positions")},
    "ends": (C.PART, "corner"), "half": (C.PART, "half"), "ones": (C.PART, "part"), "rows": (C.PART, "row"),
    "upright": (C.PART, "stem"), "left": (C.POS, "left"), "right": (C.POS, "right"), "remaining": (C.REST, None),
    "tall": (C.TALL, None), "first": (C.FIRST, None), "second": (C.ORDINAL, 1), "last": (C.LAST, None),
    "then": (C.THEN, None), "thing": (C.VAGUE, None), "away": (C.AWAY, None), "even": (C.BALANCE, None),
    # grammar words and filler
    "'s": (C.BE, None), "capital": (C.FILLER, None), "work": (C.FILLER, None), "also": (C.STOP, None),
    "here": (C.STOP, None), "if": (C.STOP, None), "own": (C.STOP, None), "so": (C.STOP, None),
    "there": (C.STOP, None),
}


def _build() -> dict[str, Entry]:
    """One entry per word: a word listed with two meanings must be decided in _AMBIGUOUS."""
    candidates: dict[str, set[Entry]] = {}
    for concept, words in _WORDS.items():
        for word in words:
            candidates.setdefault(word, set()).add((concept, None))
    for word, part in _PARTS.items():
        candidates.setdefault(word, set()).add((C.PART, part))
    for word, entry in _VALUES.items():
        candidates.setdefault(word, set()).add(entry)
    for word, n in NUMBER_WORDS.items():
        candidates.setdefault(word, set()).add((C.NUMBER, n))
    # known words, never typos of others ("offline" is no "outline", "lunch" no "launch"); the everyday nouns of
    # CLOCK_WORDS stay unknown, so that "and book a meeting room" is still a request of its own
    for word in UNAVAILABLE | (CLOCK_WORDS - {"meeting", "class", "visitors", "lesson", "shift", "closing", "dinner",
                                              "breakfast", "supper", "weekend"}):
        candidates.setdefault(word, {(C.FILLER, None)})
    undecided = sorted(w for w, entries in candidates.items() if len(entries) > 1 and w not in _AMBIGUOUS)
    if undecided:
        raise ValueError(f"lexicon words with two meanings, to decide in _AMBIGUOUS: {undecided}")
    table = {word: next(iter(entries)) for word, entries in candidates.items()}
    table.update(_AMBIGUOUS)
    return table


_LEXICON = _build()
# Words that only occur in phrases are no typos of another word ("least" in "at least" is not
# "last"); alone they are unknown.
_PHRASE_WORDS = frozenset(w for phrase in PHRASES for w in phrase if w not in _LEXICON)
_PHRASE_HEADS: dict[str, int] = {}
for _phrase in PHRASES:
    _PHRASE_HEADS[_phrase[0]] = max(_PHRASE_HEADS.get(_phrase[0], 0), len(_phrase))

# Fuzzy candidates: content words of four letters or more, grouped by length; of the grammar words only
# those a rule turns on ("from the top dwon" is the top-to-bottom sweep).
_FUZZY_STOPS = frozenset({"down"})
_BY_LENGTH: dict[int, list[str]] = {}
for _word, (_concept, _) in _LEXICON.items():
    if len(_word) >= 4 and _word.isalpha() and (_concept is not C.STOP or _word in _FUZZY_STOPS):
        _BY_LENGTH.setdefault(len(_word), []).append(_word)


def lookup(word: str) -> Entry | None:
    """The exact entry of a normalised word, or None."""
    return _LEXICON.get(word)


def phrase_starts(word: str) -> int:
    """The length of the longest phrase that begins with this word (0 if none)."""
    return _PHRASE_HEADS.get(word, 0)


_TWO_EDITS_SHORTER = 7  # two edits apart: the shorter of the two words has at least this many letters


@lru_cache(maxsize=8192)
def closest(word: str) -> str | None:
    """The lexicon word a typo most likely stands for, or None when none is close enough."""
    n = len(word)
    if n < 4 or n > 20 or not word.isalpha() or word in _PHRASE_WORDS:
        return None
    # the budget goes by the stem: an inflection is not a typo's room ("learning" is not "leaving")
    stem = n - 3 if word.endswith("ing") else n - 2 if word.endswith("ed") else n
    allowed = 1 if stem <= 6 else 2
    best: tuple[int, float, str] | None = None
    for length in range(n - allowed, n + allowed + 1):
        for candidate, dist, _ in process.extract(word, _BY_LENGTH.get(length, ()), scorer=distance.OSA.distance,
                                                  score_cutoff=allowed, limit=None):
            if n == 4 and not (_swapped(word, candidate) or len(candidate) == 5):
                continue  # four letters: "robt" is the robot and "fomr" form, but "bake" is not "make"
            if dist > 1 and candidate[0] != word[0]:
                continue  # two edits and another first letter is another word: "trouble" is not "double"
            if dist > 1 and min(n, len(candidate)) < _TWO_EDITS_SHORTER:
                continue  # two edits to a word of six letters or fewer leave too little of it: "sparkles" is not
                # "spares", nor "sprinkles" "spines"; a long word keeps room for two slips ("horizntl")
            # the fewest edits first; among those, two neighbouring letters swapped, the commonest slip ("eigth"
            # is eight, not eighth); then the most letters in common ("leter" is a letter, not later)
            key = (int(dist), not _swapped(word, candidate), -fuzz.ratio(word, candidate), candidate)
            if best is None or key < best:
                best = key
    if best is not None and _everyday(word) and not _inflection(word, best[3]):
        return None  # "on purpose" is no "purple", "stack" no "stalk", "the late request" no "later"
    return best[3] if best else None


# A word this common in written English is a word of its own, not a slip for a lexicon word (pyspellchecker's
# English word frequencies: "purpose" 39585, "stack" 10855; the slips people make, "bloks", "robto", "leter",
# are not there, and a rare real word typed for a lexicon one, "gird" for grid (252), is still read as a slip).
EVERYDAY_FREQUENCY = 1000
_SUFFIXES = ("", "s", "es", "d", "ed", "ing", "ly", "er", "est", "n", "en")


@lru_cache(maxsize=1)
def _frequencies():
    from spellchecker import WordFrequency  # loaded on the first unknown word, not at import

    frequencies = WordFrequency()
    frequencies.load_dictionary(_english_dictionary())
    return frequencies


def _english_dictionary() -> str:
    from importlib.resources import files

    return str(files("spellchecker") / "resources" / "en.json.gz")


def _everyday(word: str) -> bool:
    return _frequencies()[word] >= EVERYDAY_FREQUENCY


def _inflection(word: str, candidate: str) -> bool:
    """Another form of the same word ("loves" of love, "missions" of mission, "broke" of broken): read as it."""
    stems = {word[:len(word) - len(x)] for x in _SUFFIXES if word.endswith(x) and len(word) - len(x) >= 3}
    return any(candidate[:len(candidate) - len(x)] in stems for x in _SUFFIXES if candidate.endswith(x)) \
        or candidate.startswith(word) and candidate[len(word):] in ("s", "es", "d", "ed", "n", "en", "ly", "ing")


def last_letter_dropped(word: str) -> str | None:
    """Three letters: the colour of four letters it is with its last letter left off, when no other word of
    four or five letters starts so ("blu" is blue; "gre" could be grey or green). The tokens ask it only where
    a colour is expected ("blu blocks", "in blu"), so "a pin" stays a pin."""
    if len(word) != 3 or not word.isalpha() or word in _PHRASE_WORDS:
        return None
    found = [w for n in (4, 5) for w in _BY_LENGTH.get(n, ()) if w.startswith(word)]
    found = [w for w in found if not (w.endswith("s") and w[:-1] in found)]  # "blues" is blue too
    if len(found) == 1 and len(found[0]) == 4 and _LEXICON[found[0]][0] is C.COLOUR:
        return found[0]
    return None


def _swapped(a: str, b: str) -> bool:
    """b is a with two neighbouring letters swapped."""
    if len(a) != len(b) or a == b:
        return False
    diff = [i for i in range(len(a)) if a[i] != b[i]]
    return len(diff) == 2 and diff[1] == diff[0] + 1 and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]]


# Word sets the rules read (moved here from the rules, so that what words a rule turns on is the lexicon's
# to say): each named for what the words are, with the rule that reads it.

STORY_OWNERS = frozenset({"my", "our", "his", "her", "their"})  # (meaning.py)
# Adverbs that say what someone does as a habit ("Sam usually handles this", "our intern normally does these"): what
# happens on other days, a story, when what is done is only pointed at (context.py)
# What opens a reference to an earlier event in a letter ("following our meeting with the three supervisors", "further
# to my email of Monday", "as per our call"): the story's, before the request (context.py)
REFERENCE_OPENERS = frozenset({"following", "further to", "as per", "per", "regarding", "re", "pursuant to",
                               "as discussed in", "as agreed in", "in reference to", "with reference to"})
HABITUAL = frozenset({"usually", "normally", "typically", "generally", "always", "often", "regularly", "ordinarily"})
POINTED = frozenset({"this", "that", "it", "these", "those", "them", "stuff", "job", "jobs", "task", "tasks", "things"})
# Verbs that report what someone else claims ("my colleague bet me 5 euros that the arm can't keep up", "my boss
# thinks the robot is faster"): the claim is theirs, a story, when it asks nothing of the team (meaning.py)
REPORT_VERBS = frozenset({"bet", "bets", "thinks", "thought", "claims", "claimed", "reckons", "reckoned", "believes",
                          "believed", "swears", "swore", "insists", "insisted", "argues", "argued", "doubts", "doubted"})
# ... unless what they claim says what should be done: a request relayed ("my boss says the robot should ...")
RELAYED_MODALS = frozenset({"should", "must", "shall", "has to", "have to", "needs to", "need to", "ought", "ought to"})
TELLERS = frozenset({"we", "we're", "we've", "we'd", "they", "they're", "they've", "i'm", "i've", "he", "she",
                     "he's", "she's", "everyone", "everybody", "it's", "there's", "here's"})
GREETINGS = frozenset({"yo", "hey", "hi", "hello", "hiya", "dear", "morning", "evening", "greetings"})
# Verbs that change the blocks themselves ("paint the blocks yellow"): the planner places blocks as they are.
CHANGE_VERBS = frozenset({"paint", "repaint", "spray", "spraypaint", "dye", "varnish", "coat"})
# The room around the grid, which no agent changes ("Move the table to the other side of the room") (meaning.py).
ROOM_OBJECTS = frozenset({"table", "tables", "room", "chair", "chairs", "desk", "desks", "furniture", "wall", "walls",
                          "door", "doors", "window", "windows", "lights", "light", "floor", "camera", "cameras"})
# Undoing the build once it stands ("then take it apart again", "knock it down after", "dismantle the L"): no
# agent removes a block, so a span that asks it is asked back (meaning.py), never planned past. A verb that undoes
# on its own, and the verbs that undo with a particle after what they act on ("take it apart", "tear the H down").
UNDO_VERBS = frozenset({"dismantle", "disassemble", "demolish", "deconstruct", "destroy", "unbuild", "undo", "remove",
                        "topple", "smash", "wreck", "scatter", "unstack", "disband", "dismount", "unmake"})
UNDO_PHRASAL = frozenset({"take", "knock", "tear", "pull", "break", "put", "tip", "clear", "pack", "bring", "push"})
UNDO_PARTICLES = frozenset({"apart", "down", "away", "over", "back", "up", "off"})
BRICK_BRANDS = frozenset({"lego", "duplo", "jenga", "megabloks", "k'nex", "knex"})  # other bricks than the team's (meaning.py)
BLOCK_NOUNS = frozenset({"blocks", "block", "cubes", "cube", "bricks", "brick", "pieces", "tiles"})
# Surfaces one draws on, not the grid the blocks are laid on ("on the whiteboard", "onto a sheet of paper"): after
# 'on'/'onto', the glyph would be drawn, not built (meaning.py asks it back).
DRAWING_SURFACES = frozenset({"whiteboard", "whiteboards", "blackboard", "chalkboard", "paper", "canvas", "easel",
                              "poster", "sheet", "page", "notebook", "napkin", "fridge", "ceiling", "screen", "wall",
                              "walls", "floor", "window", "door", "pavement", "sidewalk"})
# Tools that draw or write ("with a marker", "using chalk"): the team places blocks, it holds no pen.
DRAWING_TOOLS = frozenset({"marker", "markers", "pen", "pens", "pencil", "pencils", "brush", "brushes", "paintbrush",
                           "chalk", "crayon", "crayons", "sharpie", "felt-tip", "ink", "spraycan", "stencil", "stamp"})
# What blocks could be but the team's are not ("glow-in-the-dark blocks", "magnetic cubes"): said before a block
# noun, another kind of block than the world has (meaning.py asks it back, as a material).
BLOCK_PROPERTIES = frozenset({"glow-in-the-dark", "glow", "luminous", "fluorescent", "neon", "transparent",
                              "translucent", "magnetic", "metallic", "metal", "glass", "glittery",
                              "glitter", "light-up", "led", "foam", "rubber", "inflatable", "edible", "chocolate"})
# Words the fifteenth round's families turn on (tokens.py, spoken.py, context.py).
OTHER_MACHINES = frozenset({"machine", "machines"})  # after a noun of its own ("the coffee machine"), not the arm
MACHINE_ADJECTIVES = frozenset({"new", "old", "other", "second", "first", "big", "small", "little", "only"})
CENTRE_VERBS = frozenset({"centre", "center"})  # said as a verb ("Centre a K"), the glyph is placed in the middle
# before a part's noun, after an article ("the up part", "the down line", "the under row", "the over bar"): where it
# lies, as non-native English says 'top' and 'bottom'
# A form's label for who builds ("who: person", "agent: robot", "worker - the arm"): that agent alone (who.py).
WHO_LABELS = frozenset({"who", "agent", "agents", "worker", "by", "done by", "built by",
                        "placed by", "executor", "operator", "assignee", "assigned to", "resource"})
# An agent said as an emoji, as chat writes it ("7 🤖 only", "🧑 does the top"): read as its word.
AGENT_EMOJI = {"🤖": "robot", "🦾": "robot", "🧑": "person", "👤": "person", "🙋": "person", "👷": "person",
               "👩": "person", "👨": "person", "🧍": "person"}
UP_DOWN = {"up": "top", "down": "bottom", "under": "bottom", "over": "top", "below": "bottom", "above": "top"}
GOES_TO_SIGNS = frozenset({"→", "->", "=>", "⇒", "="})  # between a part and an agent: a label ("corners → human")
ORDER_ARROWS = frozenset({"→", "->", "=>", "⇒", "➡", "➔", "⟶"})  # between two parts: the one, then the other
LOOKALIKES = {"o": "0", "0": "O", "i": "1", "1": "I"}  # a letter and a digit drawn alike ("an O (the digit)")
WRITERS = frozenset({"i", "i'd", "we", "we'd", "me", "us", "you", "you'd", "let's", "lets"})  # who writes, or is asked
CANNOT_STAND_ALONE = frozenset({"the", "a", "an", "only", "just", "no", "not", "with", "by", "of"})  # no sentence alone
GLYPH_PRONOUNS = ("it", "them")  # "make it glow": the glyph, after a verb that makes it
STATE_VERBS = frozenset({"is", "are", "was", "'s", "'re", "be", "been", "being", "has", "have", "had", "got", "gone"})
NOT_TODAY = frozenset({"due", "scheduled", "tomorrow", "later", "soon", "will", "going", "was", "were", "yesterday", "ago",
                       "fixed", "again", "last"})  # not today's state: it will be, or it was and is no more
# ... unless today is said outright ("the arm will be offline today"): then 'will' and 'going' say today's state
TODAY_WORDS = frozenset({"today", "now", "tonight", "currently", "atm"})  # also "this morning", "this afternoon"
FUTURE_MODALS = frozenset({"will", "going"})
# An absence said to last until a time ("offline until tomorrow", "away till Monday", "off for the rest of the day"):
# the time is when it ends, so the agent is out now; what follows them is no deadline and no day to come.
UNTIL_WORDS = frozenset({"until", "till", "til", "'til", "through", "untill"})
FORGET_WORDS = frozenset({"forget", "drop", "skip", "ignore", "never mind", "nevermind", "scrap", "cancel", "ditch",
                          "nix", "disregard"})  # (retract.py): "scrap the 3 and do a 5"
# Colours wished for without naming one ("a colourful H"; meaning.py): asked which, unless colours are named
COLOURFUL_WORDS = frozenset({"colourful", "colorful", "multicoloured", "multicolored", "multicolour", "multicolor",
                             "rainbow", "multi-coloured", "multi-colored"})
# The nouns of a share said with 'a' ("under a quarter", "below a third"; tokens.py)
SHARE_NOUNS = frozenset({"quarter", "third", "half", "fifth", "tenth", "fourth"})
# Liking, after 'the way' ("the way Maria likes it"; meaning.py): a look someone has in mind, asked
LIKING_VERBS = frozenset({"like", "likes", "liked", "prefer", "prefers", "love", "loves", "wants", "want"})
# Compass points (meaning.py): a place, but which side of a table is north is the room's; asked back
COMPASS_WORDS = frozenset({"north", "south", "east", "west", "northeast", "northwest", "southeast", "southwest",
                           "northern", "southern", "eastern", "western"})
# A count said as exact ("the robot places exactly 3 blocks"; who.py): at most and at least it
EXACTLY = frozenset({"exactly", "precisely", "exact"})
# Leaving a part of the glyph out ("skip the crossbar", "omit the foot"; meaning.py): the team builds every cell
OMIT_WORDS = frozenset({"skip", "omit", "drop", "exclude", "remove"})  # ("except the corners" selects the rest)
# The noun of colour ("mix the colours", "each row a different colour"; meaning.py), which the lexicon reads as the
# verb ("colour an L")
COLOUR_NOUNS = frozenset({"colour", "colours", "color", "colors", "hue", "hues", "shade", "shades"})
# Words that leave a choice to us ("any colour is fine", "never mind the colour", "whatever colours")
WAIVER_WORDS = frozenset({"any", "whatever", "whichever", "fine", "matter", "matters", "mind", "care", "ok", "okay",
                          "irrelevant", "important", "choose", "pick", "decide", "choice"})
WAIVER_PHRASES = ("is fine", "are fine", "doesn't matter", "does not matter", "don't care", "do not care")
TAKE_BACK_OPENERS = frozenset({"no", "sorry", "actually", "hmm", "oops", "wait", "whoops"})  # ", " after them: a correction
# The sounds of hesitation dictation writes out: before a take-back opener with no mark between ("an ex um sorry an
# oh"), the two are a correction as "sorry," is (retract.py); between a letter said by name and its replacement, a
# letter is still what comes (spoken.py)
HESITATIONS = frozenset({"um", "uh", "er", "erm", "uhm", "umm", "hm", "hmm", "ah", "eh", "uhh", "ehm"})
# After a correction, words that say the order just said is to be reversed ("no, the other way round"): with the
# order said again after them, the statement before is taken back; alone, its two parts swap places (retract.py).
REVERSAL_PHRASES = (("the", "other", "way", "round"), ("the", "other", "way", "around"), ("other", "way", "round"),
                    ("other", "way", "around"), ("the", "other", "way"), ("vice", "versa"), ("the", "reverse"),
                    ("the", "opposite"), ("reverse", "it"), ("reverse", "that"), ("swap", "them"), ("swap", "it"),
                    ("swap", "that"), ("flip", "it"), ("flip", "that"), ("reversed",), ("backwards",))
WISH_VERBS = frozenset({"hope", "hoping", "trust", "guess", "bet", "reckon", "imagine"})  # "I'd rather the arm stayed away": a wish, read as one
PREFER_WORDS = frozenset({"rather", "prefer", "preferably"})  # (context.py)
# An apology opening a statement ("sorry for the rambling", "Apologies for the late request"): it asks nothing.
APOLOGIES = frozenset({"sorry", "apologies", "apology", "apologise", "apologize", "pardon", "excuse"})
POLITE_WORDS = frozenset({"wondering", "wonder", "hoping", "possible"})  # (context.py)
TIME_OPENERS = frozenset({"last", "next", "this", "all", "every"})  # "last time", "next week", "all morning"
TIME_WORDS = frozenset({"yesterday", "tomorrow", "tonight", "week", "weekend", "month", "year", "morning", "afternoon",
                        "evening", "monday", "tuesday", "wednesday", "thursday", "friday", "saturday", "sunday",
                        "earlier", "lately", "recently", "soon", "night", "semester",
                        "season", "summer", "autumn", "winter"})
# The writer has not settled what to ask (meaning.py): asked back, never planned on a guess
UNDECIDED = frozenset({"unsure", "undecided", "indecisive", "dunno", "can't decide", "cannot decide", "haven't decided",
                       "not decided", "torn between", *THINKING_IT_OVER})
NOT_KNOWN = frozenset({"sure", "decided", "certain", "know", "idea"})  # after a 'not': "I don't know", "no idea"
# Who a story is about, said with a name after it ("my son Max is 7"): the name is a person of the story, even when
# it is a word of the lexicon ('Max' is no limit there) (tokens.py)
KIN_NOUNS = frozenset({"son", "daughter", "kid", "kids", "child", "children", "nephew", "niece", "grandson",
                       "granddaughter", "grandkid", "brother", "sister", "cousin", "friend", "boy", "girl", "baby",
                       "toddler", "husband", "wife", "partner", "dog", "cat", "neighbour", "neighbor", "student",
                       "pupil", "boss", "mum", "mom", "dad", "father", "mother", "uncle", "aunt"})
# Words that sign a message off; a capitalised name after them and a comma ends the message ("Thanks, Leo")
SIGN_OFFS = frozenset({"thanks", "thank", "thx", "ty", "cheers", "regards", "best", "best regards", "kind regards",
                       "warm regards", "sincerely", "love", "yours", "tia", "ta", "bye", "later", "xx", "xoxo",
                       "faithfully", "truly", "yours faithfully", "yours sincerely", "yours truly"})
# After something said vaguely, words that say it is not what was said ("something else", "something different"):
# what to build is not settled (meaning.py)
OTHER_THAN_SAID = frozenset({"else", "different", "other"})
# A build copied from an earlier one the planner never saw ("the same size as last time", "like yesterday", "same as
# before", "the usual letter"; meaning.py): a word of likeness, then a time before today within a few words
# a likeness to an earlier build, or a comparison with it ("nicer than last time"): the planner never saw it
LIKENESS_WORDS = frozenset({"same", "like", "identical", "similar", "usual", "as", "than"})
EARLIER_WORDS = frozenset({"before", "yesterday", "yesterday's", "previously", "earlier", "last time", "the other day",
                           "again"})
# Blocks stacked on blocks ("two layers high", "a second layer", "in three tiers"; meaning.py): the team places one
# layer, flat on the table
LAYER_WORDS = frozenset({"layer", "layers", "tier", "tiers", "storey", "storeys", "levels", "stacked", "on top of each other"})
# The choice put off to later ("which one I will say you later", "I'll tell you which later", "I'll decide later"):
# a verb of telling or choosing shortly before 'later' (context.py)
LATER_WORDS = frozenset({"later", "afterwards", "tomorrow"})
DEFER_VERBS = frozenset({"tell", "say", "decide", "confirm", "choose", "pick", "know", "let", "inform",
                         "specify", "announce", "reveal", "get back"})
UNDECIDED_AFTER = frozenset({"which", "yet", "whether", "if", "what", "about", "between", "one", "now", "anymore"})
# A label before ':' that names what to build ("Goal: H", "**Target:** the letter T", "Glyph: 7") (goal.py)
GOAL_LABELS = frozenset({"goal", "target", "glyph", "task", "mission", "request", "build", "todo", "to-do", "what", "action",
                         "letter", "digit", "number", "word", "shape", "character", "objective"})
PLACE_LABELS = frozenset({"where", "place", "position", "location", "placement", "spot", "anchor", "positioning"})
PAST_WORDS = frozenset({"was", "were", "wasn't", "weren't", "did", "didn't", "had", "hadn't", "got", "went", "came",
                        "fell", "broke", "hurt", "knocked", "dropped", "said", "told", "forgot", "saw", "tried", "ago",
                        "worked", "spent", "lived", "grew", "taught", "retired", "served", "ran",
                        "took", "lasted"})  # ("yesterday's T took 40 seconds": how long an earlier build took)
# A subject that is no one ("nobody could stop talking about it", "no one would believe"): what follows its modal is no
# plan of anybody's, the story's (context.py)
NO_ONE = frozenset({"nobody", "no one", "noone", "none of us", "none of them"})
# The third persons a story is told of ("he doesn't want a cake", "she's not fast", "they loved it"): what they want or
# do is told, not asked of us (reading.py)
THIRD_PERSONS = frozenset({"he", "she", "they", "he's", "she's", "they're", "they've", "he'd", "she'd", "they'd"})
# The modals of what someone can or could do: a claim of ability ("that a robot couldn't write a letter faster than
# her") is the claimant's, no request relayed (context.py)
ABILITY_MODALS = frozenset({"can", "can't", "cannot", "could", "couldn't", "would", "wouldn't", "will", "won't"})
STORY_SUBJECTS = frozenset({"we", "we're", "we've", "we'd", "we'll", "they", "they're", "they've", "he", "she", "he's",
                            "she's", "it", "it's", "this", "that's", "there's", "here's", "everyone", "everybody", "i'm",
                            "i've", "i"})
SEGMENT_CUTS = frozenset({"because", "since", "while", "so", "but", "cause", "'cause", "coz"})  # (context.py)
REASON_OPENERS = frozenset({"because", "since", "cause", "'cause", "coz"})   # a reason: never a request
GOES_TO = ("goes", "go", "belongs", "belong", "falls", "fall", "up")  # (who.py)
JOB_NOUNS = ("job", "jobs", "task", "tasks", "work", "responsibility", "responsibilities", "duty", "duties", "business",
             "remit", "part")
PART_PRONOUNS = ("those", "these", "them", "that")  # (who.py)
AGENT_NOUNS = ("agent", "agents", "worker", "workers", "one", "of them", "of us", "member", "participant")
NOBODY = ("nobody", "none", "no one", "no-one", "noone")  # (who.py)
# Said after a rule of several agents, or of a count, for each of them: "may each place at most 3", "at least 3 blocks
# apiece" (who.py); and the nouns after 'per' that say the same ("at least 2 blocks per agent")
EACH_WORDS = ("each", "both", "apiece", "individually")
PER_AGENT = ("agent", "person", "worker", "head", "member", "participant", "teammate")
# A subject said of some of the team by a quantifier (unavailable.py): "neither of the two people", "both robots",
# "one of the two": none of them, all of them, or one that the words do not say
NONE_OF = ("neither", *NOBODY)
ALL_OF = ("both", "all", "each", "every")
SOME_OF = ("one", "either", "some", "1")
KEEP_TO = ("to", "at", "within", "under", "below")  # (who.py)
# An agent present for a number of blocks only ("the human can only stay for three blocks", "the person is around
# for 2 blocks"): at most that many (who.py)
STAY_WORDS = ("stay", "stays", "remain", "remains", "here", "around", "available", "present", "free", "there")
EDGE_ADJECTIVES = {"flush", "aligned", "level", "even", "lined"}  # (entities.py)
EDGE_VERBS = {"touching", "touches", "touch", "hugging", "hugs", "meeting", "meets", "reaching", "reaches"}
OWN_POSSESSIVES = ("its", "their", "his", "her", "your")  # (entities.py)
QUANTIFIERS = ("no", "each", "every", "neither", "any", "all")  # (entities.py)
SURFACES = {"grid", "table", "board", "field", "workspace", "tabletop", "area", "mat", "surface"}  # (entities.py)
INTENSIFIERS = {"very", "far", "extreme", "absolute", "utmost", "exact", "outermost", "furthest", "farthest"}
# Verbs that say the glyph takes a place of the grid ("an R using the leftmost columns of the grid", "occupying the
# top rows of the board"): a place only when the grid is named (entities.py)
PLACE_VERBS = {"using", "occupying", "filling", "spanning", "taking"}
# What says a glyph centred on one axis only ("up top, centred left to right"): with a side named it says no more
CENTRED_AXES = {"left to right": "horizontal", "horizontally": "horizontal", "side to side": "horizontal",
                "top to bottom": "vertical", "vertically": "vertical"}
PLACE_PREPOSITIONS = {"in", "at", "on", "to", "towards", "toward", "near", "into", "onto", "along", "against"}
LENGTHS = {"tall": "vertical", "high": "vertical", "long": "vertical", "longer": "vertical", "longest": "vertical",
           "short": "horizontal", "shorter": "horizontal", "shortest": "horizontal"}
WHOSE = ("its", "the", "their", "his", "her", "these", "those")  # (entities.py)
LABEL_NOUNS = ("task", "tasks", "job", "jobs", "work", "duty", "duties", "responsibility", "share")  # (clauses.py)
GETS_TO = frozenset({"get", "gets", "got", "has", "have", "had", "needs", "need", "wants", "want"})  # (clauses.py)
CLAUSE_BREAKS = {"but", "while", "whereas", "although", "though", "however", "otherwise"}  # (clauses.py)
MADE_WORDS = ("built", "made", "drawn", "assembled", "formed", "laid")  # (goal.py)
NAME_POSSESSIVES = ("my", "our", "her", "his", "their", "your")  # (goal.py)
WHOLE_WORDS = ("whole", "entire", "complete", "full", "the whole letter", "the entire letter", "the whole word",
               "the whole shape")
# The words that say a letter's case (goal.py): a capital is what I draw; a lower-case letter is another shape (a g
# has a tail, an l is one stroke), which my fonts do not have, so it is asked back offering the capital, never drawn
# as the capital in silence ("a lowercase g", "hello in lower case", "a small letter g", "in small letters")
LOWER_CASE_WORDS = ("lowercase", "lower-case", "lower case", "small-case", "minuscule", "minuscules", "lowercased")
CASE_NOUNS = ("letter", "letters", "case", "caps", "characters", "character")  # "small letters", "small case"
CAPITAL_WORDS = ("capital", "uppercase", "upper-case", "upper case", "block-letter", *LOWER_CASE_WORDS)
RECIPIENTS = ("us", "him", "her", "them")  # "build us an A": whom the goal is for
WH_WORDS = ("what", "what's", "where", "when", "why", "how", "who", "which", "whose")  # (reading.py)
SUBJECT_POSSESSIVES = ("my", "our", "her", "his", "their")  # "my daughter ...": a noun after one is a subject
OWNERS = frozenset({"its", "their", "his", "her", "your", "my", "our"})  # (pronouns.py)
SUBJECT_PRONOUNS = frozenset({"it", "they", "he", "she"})  # (pronouns.py)
PRONOUNS_FOR_PERSON = frozenset({"him", "her", "he", "she"})  # (pronouns.py)
PRONOUNS_FOR_ANY = frozenset({"it", "them", "they"})  # (pronouns.py)
TIME_NOUNS = ("time", "duration", "total", "overall", "completion", "build", "building", "construction")
TEAM_NOUNS = ("agents", "workers", "members", "participants")  # "both agents" (looks.py)
WORK_VERBS = ("work", "works", "working", "contribute", "contributes", "participate", "participates", "help", "helps")
# One agent said to help or take part ("the human helps a little", "human is help him little", "the arm should pitch
# in"): it places at least one block (looks.py); what may follow the verb and say no more than whom it helps, and the
# words that say its share is small (then the other kind places most of the blocks).
# What a message calls itself ("quick background:", "a quick question", "quick note"): 'quick' before one is about the
# message, no speed for the plan (tokens.py)
MESSAGE_NOUNS = frozenset({"background", "question", "questions", "note", "notes", "update", "favour", "favor",
                           "request", "heads-up", "heads", "reminder", "context", "intro", "introduction", "message",
                           "thing", "one", "summary", "recap", "follow-up", "followup", "ask", "hello", "hi", "word"})
# Words that point back at what the message said of the work ("we agreed the operator would place the corners. Please
# build an H accordingly", "as agreed", "like we discussed"): understood when the message gave a rule, else asked back
# (nothing said to point at) (__init__.py)
# What the writer says was agreed or decided for this build ("we agreed the human operator would place the corner
# blocks", "we decided that the robot does the stem", "it was agreed that ..."): the agreement is the request, read by
# the rules, its opening words listed (context.py); what was decided of anything else stays the story's.
AGREED_VERBS = frozenset({"agreed", "decided", "settled", "arranged", "concluded", "confirmed", "chose", "planned"})
AGREED_AFTER = frozenset({"that", "on", "upon"})
# Someone else's request passed on in a story, when the message asks for nothing else ("Today they asked for an O",
# "my son wants a 7"): the glyph they asked for is the one to build (said as read), and their wish about the build
# that follows ("they want to see the top row go down first") is read as a rule (__init__.py)
RELAYED_ASKS = frozenset({"asked", "requested", "wants", "want", "wanted", "chose", "picked", "ordered", "like",
                          "would like", "'d like", "asking"})
POINTING_BACK = frozenset({"accordingly", "correspondingly", "likewise"})
POINTED_BACK_AFTER_AS = frozenset({"agreed", "discussed", "planned", "arranged", "described", "above", "outlined",
                                   "specified", "requested", "mentioned", "said", "explained", "noted", "stated"})
ONLY_SAID = frozenset({"only", "alone", "just", "solely", "itself", "himself", "herself", "themselves", "exclusively"})
HELP_VERBS = frozenset({"pitch in", "pitches in", "chip in", "chips in", "lend a hand", "lends a hand", "join in",
                        "joins in"})
HELP_OBJECTS = frozenset({"him", "her", "it", "them", "out", "too", "also", "as well"})
HELP_LITTLE = frozenset({"little", "a little", "bit", "a bit", "slightly", "a little bit", "somewhat", "some"})
EVERYONE_WORDS = ("both", "everyone", "everybody", "all", "all of them")  # (looks.py)
TOGETHER_WORDS = ("together", "jointly", "both")  # (looks.py)
# what makes a count of agents one group, counted as a whole ("the 2 people combined", "the two arms between them",
# "the people as a team"): said right after the count, or before it ("together, the two people"); (compare.py)
GROUP_WORDS = (("together",), ("combined",), ("jointly",), ("altogether",), ("collectively",), ("between", "them"),
               ("as", "a", "team"), ("as", "a", "group"), ("in", "total"), ("all", "together"), ("taken", "together"),
               ("added", "up"), ("put", "together"))
GOES_WORDS = ("goes", "go", "comes", "come", "placed", "done", "built", "happens", "to", "has", "have", "had", "need",
              "needs", "got", "in", "down", "get", "gets", "put", "laid", "set", "installed")  # "go in", "get put down"
# An upper bound on time that a 'not' before it turns into a least time ("not under 30 seconds", "no faster than a
# minute", "not in less than 30 s", "no sooner than"): never a deadline (amounts.py). 'longer than', 'more than'
# and 'over' are not here: "must not take longer than 30 seconds" is the deadline it says.
EARLY_BOUNDS = frozenset({"under", "within", "in under", "in less than", "less than", "fewer than", "below", "before",
                          "inside", "faster", "quicker", "sooner", "earlier", "shorter", "shorten", "quick", "fast"})
# Said with a 'not' beside a word of speed, what says speed is no aim ("speed doesn't matter", "I don't care about
# speed", "no need to be quick", "not too fast"): the default objective, never 'as fast as possible' (looks.py).
INDIFFERENT = frozenset({"matter", "matters", "care", "important", "priority", "concern", "need", "needed", "to", "be",
                         "about", "too", "so", "very", "as", "it", "have", "has", "worry", "bother", "in", "a"})
# Phrases that say something does not count ("speed doesn't matter", "I don't care about speed"), read as filler
# elsewhere; beside a word of speed they take it back (looks.py).
DISMISSALS = frozenset({"doesn't matter", "does not matter", "don't care", "do not care", "dont care", "doesnt matter",
                        "not important", "no matter", "not a priority", "not a concern"})
# Before a colour, what leaves it out ("avoid the red ones", "skip red", "red excluded", besides 'no', 'not',
# 'without', 'except'): the blocks are not to be of that colour (looks.py).
COLOUR_EXCLUDERS = frozenset({"avoid", "avoiding", "avoids", "skip", "skipping", "exclude", "excluding", "other than",
                              "apart from", "besides", "instead of", "rather than", "leave out", "leaving out",
                              "nothing", "none", "zero", "non", "ban", "forbid", "minus"})
# After a colour, what says it is left out ("red is forbidden", "red not allowed", "no red please").
COLOUR_BANS = frozenset({"forbidden", "banned", "prohibited", "excluded", "off-limits", "off limits", "not allowed",
                         "is not allowed", "isn't allowed", "not wanted", "unwanted", "not ok", "not okay", "is out"})
# "anything but red", "any colour but red", "everything except red": what the 'but' or 'except' follows (looks.py).
ANY_OTHER = frozenset({"anything", "any", "everything", "all", "colour", "color", "colours", "colors", "whatever"})
# Around a count of blocks for the whole glyph ("exactly 11 blocks in total", "18 blocks altogether") (totals.py).
TOTAL_WORDS = frozenset({"exactly", "total", "altogether", "overall", "precisely", "just", "only", "all", "in all",
                         "made", "out"})
# The subject of a statement that gives a part to both agents or to either ("both place the corners", "each of them
# does the top bar", "either places the stem", "the two of them do the corners") (either.py).
SHARED_SUBJECTS = frozenset({"both", "either", "each", "two"})
# Between a glyph and the participle that says it is built ("the 7 is built", "should be made", "gets built", "needs
# to be assembled") (goal.py, who.py).
PASSIVE_AUX = frozenset({"is", "are", "be", "gets", "get", "will", "should", "must", "can", "could", "would", "shall",
                         "has", "to", "been", "being", "getting", "needs", "need", "needs to", "need to", "has to",
                         "have to", "ought to", "going to", "is to", "is going to", "will be", "should be", "must be"})
# Before a time, what makes it a least time ("minimum 30 seconds", "min 2 minutes") (amounts.py).
LEAST_BEFORE = frozenset({"minimum", "min", "minimally", "minimum of"})
# After a part and 'is', what says both agents place it ("the corners are shared", "the stem is split") (either.py).
SHARED_WORDS = frozenset({"shared", "split", "divided", "joint", "common", "both"})
# After a colour and a 'not', what says it may not be used ("red not allowed", "red is not welcome") (looks.py).
PERMITTED = frozenset({"allowed", "wanted", "ok", "okay", "welcome", "permitted", "acceptable", "fine"})
