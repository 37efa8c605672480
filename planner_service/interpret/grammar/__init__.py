"""The offline interpreter's grammar: plain English missions -> MissionSpec, deterministically and in
linear time (no backtracking: each stage is one pass over the words with bounded look-ahead).

  tokens    the mission as words: lower case, number words, cell pairs, typos matched to the lexicon
            (spoken: dictated punctuation, letter names, signs; word: one word)
  retract   self-corrections: what a correction takes back is replaced, the last request wins
  clock     times on the wall clock ("by 5pm"): asked back, the planner keeps a mission clock
  context   the story around the request (unavailable: an agent that cannot work today is a rule)
  goal      which letter, digit or word to build
  entities  agents, parts, counts, durations, places, colours
  clauses   where one statement ends and the next begins
  rules     (who, compare, order, amounts, looks, corrections) relations: assignment, exclusion, limit,
            comparison, order, deadline, separation, colour, size, anchor, objective, team; each registered
            in the rule table with its priority, documentation and examples (table.py; docs/grammar.md is
            generated from it)
  reading   what was understood, what was ignored, and what makes the mission not understood
  meaning   a span left over that speaks of the mission: asked back, never planned past

Documented in docs/grammar.md.
"""

from __future__ import annotations

from dataclasses import dataclass

from pydantic import ValidationError

from planner_service.domain.spec import (
    MAX_MISSION_CHARS,
    AssignRule,
    BlockRule,
    DeadlineRule,
    GlyphGoal,
    MinBlocksRule,
    MissionSpec,
    MostRule,
    ObjectiveWeights,
    Rule,
    Selector,
    ShareRule,
)
from planner_service.errors import ClarificationNeeded, InvalidMission, NotUnderstood

from . import amounts, compare, corrections, looks, order, totals, who  # noqa: F401 (they register their rules)
from .clauses import Clause, span_text, split_clauses
from .clock import clock_times
from .clock import question as clock_question
from .context import background, claims_told, things_told
from .either import shared_parts
from .entities import Agent, Part, chunk
from .goal import MAX_TEXT, WHAT, GoalFinding, find_goal, lower_case, named_marks
from .lexicon import FALLBACK_WORDS, GLYPH_PRONOUNS, ONLY_SAID, POINTED_BACK_AFTER_AS, POINTING_BACK, RELAYED_ASKS, C
from .looks import ON_GRID
from .meaning import absence_question, kind_said, unclaimed_meaning
from .pronouns import resolve_agents
from .reading import Reading
from .retract import retract
from .table import RULES, Example, clause_rules, document
from .tokens import Word, tokenise

__all__ = ["CAPABILITIES", "Fragment", "RULES", "Reading", "parse_fragment", "parse_mission", "read", "too_long"]

CAPABILITIES = (
    "I can build letters (A-Z), digits (0-9) and short words from blocks on the grid, "
    "with rules such as 'only the robot', 'the human places the corners', 'keep the human away "
    "from the top', 'the vertical stroke first', 'the human places at most 2 blocks', colours "
    "('in red'), size and placement ('small', 'in the top left'), and 'as fast as possible'"
)
MAX_WORDS = 4000  # past this many words a text is not a mission; the rest is not read
_DRAWABLE = set("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-+!?. ")

_CLAUSE_RULES = clause_rules()  # each rule's priority is in its registration (@rule)

document("goal", "goal", "build / make / draw / assemble / create / spell / write ... a letter, digit or word; "
         "'I want an L-shaped figure', 'could you build an X for me?', 'the letters H and I', 'H and I side by "
         "side', 'build the whole L', a mark named with it ('HI with an exclamation mark'); with no verb, a capital "
         "letter opening the message with what describes it "
         "('T in under a minute'), or after an adjective ('red X in the corner', 'the biggest T you can do'); "
         "in the passive ('the 7 is built by the robot', 'so the H should be made with the robot')",
         "that letter, digit or word (at most 16 characters; typed in lower case it is built in capitals, but a lower-case "
         "letter asked for, 'a lowercase g', 'in small letters', is asked back offering the capital: my fonts have "
         "capitals only, and a g has a tail)",
         Example("Build the letter L within the grid", ("build the letter L",), ignored=(),
                 read_as={"within the grid": ON_GRID}),
         Example("The person is out today, so the 7 is built with the robot",
                 ("build the digit 7", "only the robot places blocks"), ignored=()),
         Example("Could you build an X for me?", ("build the letter X",)),
         Example("I want an L-shaped figure", ("build the letter L",)),
         Example("Spell HI", ("build the word HI",)),
         Example("Build the letters H and I", ("build the word HI",)),
         Example("Build H and I side by side", ("build the word HI",)),
         Example("Have the person build the whole L", ("build the letter L", "only the human places blocks")),
         Example("write the word 'ok'", ("build the word OK",)),
         Example("A blue 7 at the bottom of the grid", ("build the digit 7", "anchored bottom", "all blocks in blue")),
         Example("T out of the blue blocks only", ("build the letter T", "all blocks in blue")),
         Example("I'd like one T", ("build the letter T",)),
         Example("One H please", ("build the letter H",), ignored=("please",)),
         Example("Por favor, build an H", ("build the letter H",), ignored=("Por favor",)),
         Example("so build us an A please", ("build the letter A",), ignored=("please",)),
         Example("The whole E has to be finished in 100 seconds", ("build the letter E", "everything done within 100 s")),
         Example("red X in the bottom left corner", ("build the letter X", "anchored bottom left", "all blocks in red")),
         Example("the biggest T you can do, red only", ("build the letter T", "all blocks in red"), ignored=()),
         Example("T in under a minute", ("build the letter T", "everything done within 60 s")),
         Example("T in the middle pls", ("build the letter T", "centred"), ignored=("pls",)),
         Example("H top left", ("build the letter H", "anchored top left")),
         Example("Build two Ls next to each other", ("build the word LL",)),
         Example("build a T and then an L to its right", ("build the word TL",)),
         Example("Write the two words HI and LO", ("build the word HI LO",)),
         Example("Build HI and HO", ("build the word HI HO",)),
         Example("Build 3 letters H and I", asks="You said 3 letters but named 2: H and I"),
         Example("Make a lowercase g", asks="My fonts have capital letters only"),
         Example("Spell HI! with the exclamation mark", ("build the word HI!",)),
         Example("Spell HI with a heart", asks="My fonts have no heart"))
document("filler", "filler", "please, thanks, pls, could you, out of blocks on the table, be fast about it; a "
         "sentence that asks for nothing ('Good luck everyone!', 'No pressure, take your time.', 'I'm new here, so bear "
         "with me'), an adverb ('honestly'), an intensifier ('teeny tiny', 'right at the top')",
         "ignored, and listed as ignored in what was understood; a sentence with a verb and an object of its own "
         "('Bake a cake.', 'Please water the plants.') is a request, refused",
         Example("Please build an H out of blocks on the table, thanks", ("build the letter H",),
                 ignored=("Please", "out of blocks on the table", "thanks")),
         Example("pls make an L", ("build the letter L",), ignored=("pls",)),
         Example("Build the letter I. Good luck everyone!", ("build the letter I",), ignored=("Good luck everyone",)),
         Example("Build a T. No rush, take it easy.", ("build the letter T",), ignored=("No rush", "take it easy")),
         Example("whenever you get a sec, build a T", ("build the letter T",), ignored=("whenever you get a sec",)),
         Example("Build an E. My daughter is learning her alphabet.", ("build the letter E",)),
         Example("My son's name starts with a K, please build a K", ("build the letter K",)),
         Example("Build an L, you choose the colour", ("build the letter L",), ignored=("you choose the colour",)),
         Example("Build an L. Thanking you in advance.", ("build the letter L",), ignored=("Thanking you in advance",)),
         Example("ok so my daughter loves the letter U and I promised her one... can we build a U? thx",
                 ("build the letter U",)),
         Example("As part of today's lesson on shapes I would like my class to watch you build the letter O",
                 ("build the letter O",)))
document("context", "filler", "the story, reasons and introductions around a request: a sentence or clause in the past "
         "('When we did this last time, the foot got knocked over'), a reason ('because the stem went down first', 'since "
         "the foot is the reference'), a time ('next week', 'on Saturday', 'for the next half hour'), a statement about "
         "someone who is not an agent ('It's my daughter's birthday', 'this is Marta from the front office'), a sign-off "
         "('Best regards, Marta'), a wish about the result ('I'd love a photo of it'), another machine ('the coffee "
         "machine is broken'), a visitor who is not an agent ('a colleague from accounting is visiting'), a question "
         "reported ('he asks what the robot can do'), what someone else wants said vaguely ('the poster team wants "
         "something built'), a role intro ('Shift lead here:'), a formal letter's opening and titled sign-off ('I am "
         "writing to request ...', 'Kind regards, Dr. Okafor'), a story of someone's working life ('my grandfather "
         "worked 40 years in a brick factory'), a story told on after 'and' ('last time our arm did everything and the "
         "person just watched')",
         "ignored and listed, before the goal and the rules read anything: a part, an agent or an order word in it makes "
         "no rule ('the stem went down first' in a story is no order); a request stays a request wherever it is (an "
         "imperative, 'can you', 'I'd like', 'I was wondering whether ... spell'), and a plan outside the domain ('we "
         "would bake a cake') or a request for one is refused; a wish that says 'rather' is read as a rule when it is "
         "one, else listed; what the writer says was agreed for the build ('we agreed the human operator would place "
         "the corner blocks') is a rule, and 'accordingly', 'as agreed' point at it; with no request of the writer's, a "
         "glyph someone asked for in the story ('Today they asked for an O') is the request passed on, and their wish "
         "about the build ('they want to see the top row go down first') a rule",
         Example("Hello, this is Marta from the front office. Please build an H. Best regards, Marta",
                 ("build the letter H",), ignored=("Hello", "this is Marta from the front office", "Please",
                                                   "Best regards", "Marta")),
         Example("Last time the crossbar fell over because the stem went first. Build a T, the top bar first",
                 ("build the letter T", "the top bar first"),
                 ignored=("Last time the crossbar fell over", "because the stem went first")),
         Example("Everyone is in a briefing for the next half hour. Build an H with the robot only",
                 ("build the letter H", "only the robot places blocks"),
                 ignored=("Everyone is in a briefing for the next half hour",)),
         Example("I'd rather the robot stayed away from the top row. Build an E",
                 ("build the letter E", "the robot never places the top row")),
         Example("It's my son's birthday on Saturday. Bake a cake.", refuses="I can't understand 'Bake a cake'"),
         Example("I promised the kids we would bake a cake. Build an L.", refuses="I can't understand"),
         Example("Apologies for the late request. Build an O. (Typing on my phone, sorry for any typos.)",
                 ("build the letter O",)),
         Example("Long day, three meetings and no coffee. Build an L.", ("build the letter L",)),
         Example("A colleague from the lab is visiting this week. Build an O.", ("build the letter O",)),
         Example("My niece always asks what the arm can do. Build a K.", ("build the letter K",)),
         Example("Marketing wants something for the lobby. Build an M.", ("build the letter M",)),
         Example("I am writing on behalf of the lab. Build a U.\nSent from my phone", ("build the letter U",),
                 ignored=("writing on behalf of the lab", "Sent from my phone")),
         Example("Last time our arm did everything and the person just watched. Build a U.", ("build the letter U",)),
         Example("We agreed the human operator would place the corner blocks. Please build an H accordingly.",
                 ("build the letter H", "the human places the corners")),
         Example("The kids loved yesterday's letter. Today they asked for an O, and they want to see the top row go "
                 "down first.", ("build the letter O", "the top row first")))
document("unavailable", "who", "an agent that cannot work today, in the words people use for a machine or a person: "
         "'the arm is broken today', 'arm offline', 'the robot is down for maintenance', 'the gripper on the arm "
         "snapped', 'the person is off sick', 'our operator went home', 'the human is on holiday this week'; said of "
         "some of the team ('neither of the two people is around', 'both arms are down', 'one of the two is off')",
         "the other kind places every block (an agent named by its id, 'r1', 'Person 2', 'robot #1', never does, and 'with "
         "the others' after it is the team left; one of several not named is asked "
         "back; work given to the agent said to be out, 'with the robot', 'the human does the top bar', is asked back, "
         "quoting both); said of the past ('was serviced "
         "yesterday and works fine again') or the future ('is due for maintenance'), no rule",
         Example("the arm is broken today. build an L", ("build the letter L", "only the human places blocks")),
         Example("arm offline. C pls", ("build the letter C", "only the human places blocks"), ignored=("pls",)),
         Example("Sam (the person who usually works next to the arm) is off sick today. Build an H please.",
                 ("build the letter H", "only the robot places blocks")),
         Example("the person is away and the robot is limited to 5 blocks; build an L",
                 ("build the letter L", "only the robot places blocks", "the robot places at most 5 blocks")),
         Example("Our robot was serviced yesterday and it works fine again. Build an L.", ("build the letter L",)),
         Example("the robot wont work today (firmware update). letter I",
                 ("build the letter I", "only the human places blocks")),
         Example("The person cannot work today. Build an A.", ("build the letter A", "only the robot places blocks")),
         Example("The coffee machine is broken again. Build an L.", ("build the letter L",)),
         Example("Build an O. Tom is off today.", asks="Who is 'Tom' in 'Tom is off today'"),
         Example("Site manager here: build an F, robot only", ("build the letter F", "only the robot places blocks")),
         Example("Priya is off sick, so only the arm builds the E.", ("build the letter E", "only the robot places blocks")),
         Example("The manipulator has a fault. Build a 4.", ("build the digit 4", "only the human places blocks")),
         Example("Build an X, the robot is not need.", ("build the letter X", "only the human places blocks")),
         Example("Build a T. None of the humans can come in today.", ("build the letter T", "only the robot places blocks")),
         Example("Build an L, one of the two is off today.", asks="Which one is out"),
         Example("Person 2 has gone home; build an O with the others", ("build the letter O", "h2 places no blocks")),
         Example("The robot is broken today, build a 7 with the robot",
                 asks="You said 'The robot is broken today', but 'with the robot' gives the robot work"))
document("clock", "time", "a time on the wall clock or a date after 'by', 'before', 'until' or 'at': 'by 5pm', 'before "
         "lunch', 'until monday', 'by half past ten', 'by end of day', 'before my meeting at 14:00'; an hour after "
         "'at', 'for' or 'around' ('ready at 14:30'), or with a part of the day ('by 3 this afternoon'); an hour on "
         "its own ('14:30 latest'); a day to come said of the building with no 'by' ('Build a 1 on Friday', 'the letter C "
         "tomorrow morning', 'an L this evening'); a day of the calendar ('by 24 December', 'on the 3rd of May', 'in "
         "June', 'by Christmas')",
         "the planner has a mission clock, which starts when the plan does, not a wall clock: asked back, offering a "
         "duration; beside a duration ('within 90 seconds') the duration is the deadline and the clock time is listed; "
         "in a sentence that asks nothing or tells the past ('Quick one before I leave for the weekend', 'I only got "
         "in at 10am') it is the story's, listed",
         Example("Build an L by 5pm", asks="'by 5pm' is a time on the clock"),
         Example("I need an H ready at 14:30", asks="'at 14:30' is a time on the clock"),
         Example("build a T by 3 this afternoon", asks="'by 3 this afternoon' is a time on the clock"),
         Example("Quick one before I leave for the weekend. Build an X.", ("build the letter X",)),
         Example("need a T before lunch pls", asks="'before lunch' is a time on the clock"),
         Example("Make an H on Monday", asks="'on Monday' is a day or a time to come"),
         Example("Build a K by 3 March", asks="'by 3 March' is a time on the clock"),
         Example("My sister's wedding is on Saturday. Build an L.", ("build the letter L",)),
         Example("We have visitors at noon. Build an L before lunch, within 90 seconds.",
                 ("build the letter L", "everything done within 90 s"),
                 ignored=("We have visitors at noon", "before lunch")))
document("typos", "typos", "buidl, lettr, robto: a misspelt word of the lexicon",
         "read as the lexicon word (and said so); a word close to no lexicon word stays unknown, and so does a word "
         "two edits from one when either has fewer than seven letters ('sparkles' is no 'spares')",
         Example("Buidl the lettr L with the robto only", ("build the letter L", "only the robot places blocks"),
                 read_as={"Buidl": "build", "lettr": "letter", "robto": "robot"}),
         Example("Make the leter C, the robot shoud not place more then 3 bloks",
                 ("build the letter C", "the robot places at most 3 blocks"),
                 read_as={"leter": "letter", "shoud": "should", "more then": "more than", "bloks": "blocks"}),
         Example("Build the leter T, first the top bar and than the stem",
                 ("build the letter T", "the top bar before the stem"), read_as={"leter": "letter", "and than": "and then"}),
         Example("can you build the digit eigth", ("build the digit 8",), read_as={"eigth": "eight"}),
         Example("build the T from the top dwon", ("build the letter T", "in order: everything top to bottom"),
                 read_as={"from the top dwon": "from the top down"}),
         Example("Only use blu blocks. Build the number 7.", ("build the digit 7", "all blocks in blue"),
                 read_as={"blu": "blue"}),
         Example("letter i finished inside 60 seconds pls", ("build the letter I", "everything done within 60 s"),
                 ignored=("pls",)),
         Example("Build an H with sparkles", asks="I'm not sure what 'sparkles' asks of the plan"),
         Example("Bake a cake", refuses="I can't understand 'Bake a cake'"))
document("numbers", "numbers", "the number nine, a zero, at most two blocks, the three bars",
         "number words are numbers; after 'number' or a building verb a number is a digit to build, followed by "
         "its noun it is a count",
         Example("Build the number nine", ("build the digit 9",)),
         Example("Make a zero", ("build the digit 0",)),
         Example("Build an E and the human places the three bars", ("build the letter E",
                                                                    "the human places the horizontal strokes")))
document("parts", "parts", "the stem, the bar, the crossbar (a T's top bar, an H's or A's middle bar), the foot, "
         "the arms, the top / bottom / left / right, the top of the T, the vertical part, the corners, the top "
         "half, row 3, column 2, cells (1, 2) and (3, 4), the O (a letter of the word), the second letter, the rest",
         "the cells of that part of the glyph; a letter's one bar is named where it lies (an H's bar is its middle bar, an "
         "L's its bottom bar); a name that means two things here (the bar of an E), or a count that picks some of its "
         "pieces without saying which (two corners of an L, a blue corner of an X), is asked back",
         Example("Build a T; the robot places the crossbar", ("build the letter T", "the robot places the top bar")),
         Example("Build an H; the robot places the crossbar", ("build the letter H", "the robot places the middle bar")),
         Example("Build an F; the robot places the top crossbar", ("build the letter F", "the robot places the top bar")),
         Example("Build an H; the robot places the bar", ("build the letter H", "the robot places the middle bar")),
         Example("Build an H; the human places a leg", asks="Which leg do you mean? The H has 2 legs"),
         Example("Build a T, the worker does the top bar", asks="Which do you mean by 'worker': the human or the robot?"),
         Example("Build an L; the human places the top of the L", ("build the letter L", "the human places the top row")),
         Example("Build an L; the robot does the stem and the human the rest",
                 ("build the letter L", "the robot places the stem", "the human places everything but the stem")),
         Example("Build an E; the robot places the bar", asks="The E has 3 bars"),
         Example("Build an L; the human places two corners", asks="Which corners do you mean? The L has 3 corners"),
         Example("Build the letter O; the robot places the four corners", ("build the letter O", "the robot places the corners")),
         Example("Build an X with a blue corner", asks="Which corner do you mean? The X has 4 corners"),
         Example("H please, person does the two uprights", ("build the letter H", "the human places the vertical strokes"),
                 ignored=("please",)),
         Example("H: both uprights before the crossbar", ("build the letter H", "the vertical strokes before the middle bar")))
document("questions", "questions", "build a letter, build something nice, can you help?, build; and anything that "
         "could be read two ways: two things to build, a number without its unit, two colours without parts, a "
         "colour that could be a part or a place ('red on the left'), 'the corner', the bar of an E, two of the L's "
         "three corners, the L of HELLO, a share that is no share ('at most 150% of the blocks')",
         "a question back (error kind clarification), never a guess",
         Example("Build a letter", asks="Which letter"),
         Example("Build something nice", asks="What should I build"),
         Example("can you help?", asks="What should I build"),
         Example("Build an L and a T", asks="I build one thing at a time"),
         Example("Build an L within 30", asks="Within 30 what"),
         Example("Build an L with red at the top", asks="Do you mean the top of the L in red"),
         Example("Build an L; the robot places at most 150% of the blocks",
                 asks="150% of the blocks is not a share I can plan"),
         Example("Spell HELLO; the robot places the L", asks="HELLO has 2 Ls"),
         Example("Spell a word for me", asks="Which word"),
         Example("Build a letter of your choice", asks="Which letter"),
         Example("can you bulid me a letter?", asks="Which letter"),
         Example("Spell a word for the visitors", asks="Which word"),
         Example("Surprise me with the blocks", asks="What should I build"),
         Example("put some blokcs on the grid", asks="What should I build"),
         Example("i want to make a leter but im not sure which one", asks="What should I build"),
         Example("Build a digit, any size", asks="Which digit should I build"),
         Example("hi, I've got a job for you, are you free?", asks="What should I build"))
document("refusals", "refusals", "bake a chocolate cake, build an L and make coffee, fly to the moon, build an L and "
         "then clean the kitchen (an unrelated request after 'and' or 'then' is never dropped silently)",
         "'I can't understand ...', naming the words, and what I can do (error kind not_understood); numbers out "
         "of range are invalid and say the range",
         Example("Bake a chocolate cake", refuses="I can't understand 'Bake a chocolate cake'"),
         Example("Build an L, and make coffee", refuses="I can't understand 'make coffee'"),
         Example("Build the letter L and then clean the kitchen", refuses="I can't understand 'clean the kitchen'"),
         Example("Build an L within 0 seconds", refuses="a deadline must be more than 0 s"),
         Example("Build an L. Please bake a cake.", refuses="I can't understand 'Please bake a cake'"),
         Example("Build an L with 1000 robots", refuses="at most 64"))


def _text_problem(text: str) -> str | None:
    bad = [c for c in dict.fromkeys(text) if c.upper() not in _DRAWABLE or len(c.upper()) != 1]
    if bad:
        return (f"I can't draw {', '.join(repr(c) for c in bad)}; I can draw the letters A-Z, the digits 0-9 "
                f"and - + ! ? .")
    return None


def too_long(text: str) -> NotUnderstood:
    return NotUnderstood(
        f"The mission is {len(text)} characters long; I can't understand that much at once. "
        "Say what to build in a sentence or two, for example 'Build the letter L'."
    )


def read(text: str, context_text: str | None = None) -> Reading:
    """Everything the grammar understands of a text (a mission, or a follow-up to a mission whose
    goal is `context_text`)."""
    words, corrected = retract(tokenise(text)[:MAX_WORDS], text)  # "a T, no wait, an L": the last request wins
    on_the_clock = clock_times(words)  # "by 5pm": no deadline the mission clock can keep
    told, out_today = background(words)  # the story, reasons and greetings around the request: listed, never read
    told += things_told(words)  # "the fire drill is at 11:00": a statement of a thing that is no agent, the story's
    told += claims_told(words)  # "my colleague bet me that the arm can't keep up": their claim, the story's
    unresolved = resolve_agents(words)  # "build an H without it": the agent named before
    found = find_goal(words)
    named_marks(words, found)  # "Spell HI! with the exclamation mark": the mark is built too
    in_story = {w.pos for seg in told for w in seg}  # "the picture book has small letters": the story's, no request
    if found.text is not None and found.question is None:
        found.question = lower_case([w for w in words if w.pos not in in_story], found.text)
    if found.text is None and found.question is None and not found.problems:
        _glyph_told(words, found, told)  # "He asked for an L ... Would you build it?": the L of the story
    if found.text is None and found.question is None and not found.problems and not found.verbs:
        told = _relayed(text, found, told)  # "Today they asked for an O": their request, passed on
    r = Reading(text, words, goal_text=found.text or context_text)
    for question in unresolved:
        r.ask(question)
    r.goal_found = found
    if found.too_long is not None:
        r.invalid.append(f"I can build at most {MAX_TEXT} characters; '{found.too_long}' has "
                         f"{len(found.too_long.replace(' ', ''))}")
    if found.text is not None and (problem := _text_problem(found.text)):
        r.problems.append(problem)
        r.goal_text = None
    r.problems += [f"I can't understand '{p}'" for p in found.problems]
    if found.question:
        r.ask(found.question)
        if found.text is None:
            for w in found.asked:  # "can you build me a letter?": understood, as a question
                w.used = True
    absent_names = [(a, seg) for a, seg in out_today if a.concept not in (C.HUMAN, C.ROBOT)]  # "Tom is off today"
    for agent, segment in out_today:  # "the arm is broken today": the other kind places every block
        if (agent, segment) not in absent_names:
            _cannot_work(r, agent, segment)
    shared_parts(r)  # "both place the corners", "the robot places any of the corners": who places which?
    clauses: list[Clause] = split_clauses(chunk(words, r.goal_text), text)
    for clause in clauses:
        present = {type(x) for x in clause.items} | {x.concept for x in clause.items if isinstance(x, Word)}
        said = (len(r.rules), len(r.blocks))
        for run in _CLAUSE_RULES:
            if r.chain or r.pending_after is not None:
                present.add(order.OPEN_ORDER)
            if not run.needs or run.needs & present:
                run(clause, r)
        if (len(r.rules), len(r.blocks)) != said:  # what a following 'I mean ...' corrects
            r.last_said = [("rules", k) for k in range(said[0], len(r.rules))] + \
                [("blocks", k) for k in range(said[1], len(r.blocks))]
        subjects = _subjects(clause)
        r.subject = subjects[-1] if subjects and (len(r.rules), len(r.blocks)) != said else None
        # a clause that only names parts ("the top bar, then the stem") is what a following 'then' follows
        named = [x for x in clause.items if isinstance(x, Part)]
        r.previous_parts = named if named and not clause.has_meaning() else []
        r.named_parts = named or r.named_parts  # what 'those' in a later clause stands for
    order.close_chain(r)
    order.join_orders(r)
    for agent, segment in absent_names:
        if _one_kind_alone(r) and _so_follows(words, segment):
            told.append(segment)  # "Mark is on holiday, so the robot builds it alone": who Mark is changes nothing
        else:
            _cannot_work(r, agent, segment)
    _avoided(r)
    _works_when_absent(r)
    _with_the_others(r)
    _only_and_the_rest(r)
    _pointing_back(r)
    _helped(r)
    _fallback_colours(r)
    looks.colours_left_out(r)  # "don't use red": agreed with a colour said, or asked back
    if on_the_clock and not any(isinstance(x, DeadlineRule) for x in r.rules):
        r.ask(clock_question(on_the_clock[0], span_text(text, on_the_clock[0])))
    _any_worker(clauses, r)
    runs, read_as = r.leftovers(clauses)
    unclaimed_meaning(r, runs)  # a run that says something of the mission is asked back, never planned past
    in_stories = {w.pos for seg in told for w in seg}
    said = [(seg[0].start, span_text(text, _trimmed(seg))) for seg in told if _trimmed(seg)]
    said += [(seg[0].start, span_text(text, seg)) for seg in on_the_clock if seg[0].pos not in in_stories]
    said += [(run[0].start, span_text(text, run)) for run in runs]
    r.ignored = list(dict.fromkeys(p for _, p in sorted(said, key=lambda x: x[0])))
    r.read_as = {**corrected, **found.read_as, **read_as, **r.said_as}
    return r


def _subjects(clause: Clause) -> list[Agent]:
    """The agents a clause's statements are about: each opening the clause or a statement after 'and' or a mark
    ('Robot is make the I and human is help him': the robot, then the human; 'the human does more than the robot':
    the human alone), with a rule read of them."""
    out: list[Agent] = []
    items = clause.items
    for k, x in enumerate(items):
        if not (isinstance(x, Agent) and x.used and x.kind and not x.me):
            continue
        j = k - 1
        while j >= 0 and isinstance(items[j], Word) and items[j].concept in (C.DET, C.FILLER):
            j -= 1
        before = items[j] if j >= 0 else None
        if before is None or isinstance(before, Word) and (before.concept is C.AND or before.is_mark):
            out.append(x)
    return out


def _relayed(text: str, found: GoalFinding, told: list[list[Word]]) -> list[list[Word]]:
    """'The kids loved yesterday's letter. Today they asked for an O, and they want to see the top row go down first':
    with no request of the writer's, a glyph someone asked for in the story (lexicon RELAYED_ASKS, then 'for' or an
    article) is the request, passed on, said as read; and a wish of theirs about the build after it (a part, an order
    word) is read by the rules, no longer the story's. The story left is returned."""
    for seg in told:
        for k, w in enumerate(seg[:-1]):
            if w.norm not in RELAYED_ASKS or w.concept is C.WANT and k == 0:
                continue
            j = k + 1
            while j < len(seg) and j <= k + 3 and (seg[j].concept in (C.FOR, C.DET) or seg[j].norm in ("a", "an")) \
                    and not (seg[j].is_letter and seg[j].upper):
                j += 1
            glyph = seg[j] if j < len(seg) else None
            if glyph is None or not (glyph.is_letter and glyph.upper or glyph.kind == "number" and isinstance(
                    glyph.value, int) and 0 <= glyph.value <= 9) or j == k + 1:
                continue
            found.text = glyph.text.upper()
            found.read_as[span_text(text, seg[max(0, k - 1):j + 1])] = \
                f"a request passed on: build the {found.text}"
            return [s for s in told if s is not seg and not _wish_about_the_build(s, seg)]  # (the request: read)
    return told


def _wish_about_the_build(segment: list[Word], asked: list[Word]) -> bool:
    """'and they want to see the top row go down first', after the request they made: a want with a part or an order
    word, no writer's: read by the rules (its words no longer claimed)."""
    if segment is asked or segment[0].pos < asked[0].pos:
        return False
    content = [w for w in segment if not w.is_mark]
    wish = any(w.concept is C.WANT for w in content) and any(w.concept in (C.PART, C.FIRST, C.LAST, C.BEFORE, C.AFTER,
                                                                           C.THEN, C.HUMAN, C.ROBOT, C.COLOUR)
                                                             for w in content)
    if wish:
        for w in segment:
            w.used = False
    return wish


_PLACING = ("place", "put", "set")  # "we agreed on the letter E. Please place it in the corner": the E, placed


def _glyph_told(words: list[Word], found: GoalFinding, told: list[list[Word]]) -> None:
    """'My son asked for an L, the first letter of his name. Would you build it?': 'it' after a building verb (or
    one of placing: 'place it in the bottom left corner'), with
    no glyph named in the request, is the glyph the story named last (a capital letter after an article or a
    letter's noun); said as a reading ("read 'it' as 'the L'")."""
    verb = next((w for w in words if (w.concept is C.BUILD or w.norm in _PLACING) and not w.used and w.pos + 1 < len(words)
                 and words[w.pos + 1].norm in GLYPH_PRONOUNS and not words[w.pos + 1].used), None)
    if verb is None:
        return
    said = [w for seg in told for w in seg if w.pos < verb.pos and w.is_letter and w.upper and w.pos > 0
            and (words[w.pos - 1].norm in ("a", "an", "the") or words[w.pos - 1].concept is C.LETTER)]
    if not said:
        return
    glyph, pronoun = said[-1], words[verb.pos + 1]
    found.text = glyph.text.upper()
    verb.used = pronoun.used = True
    found.verbs.append(verb)
    found.read_as[pronoun.text] = f"the {found.text}"


def _so_follows(words: list[Word], segment: list[Word]) -> bool:
    """'Mark is on holiday, so ...': the statement after the absence is its consequence (without 'so', 'Pedro is
    off today' beside 'the robot only' may be the robot's name, and is asked back)."""
    k = segment[-1].pos + 1
    while k < len(words) and words[k].is_mark:
        k += 1
    return k < len(words) and words[k].norm in ("so", "therefore", "hence", "thus", "which means")


def _one_kind_alone(r: Reading) -> bool:
    """Does a rule the mission says outright give every block to one kind ('the robot builds the 7 alone')?"""
    return any(isinstance(x, AssignRule) and x.mode == "only" and x.agent_kind is not None and x.agent is None
               and x.selector == Selector() for x in r.rules)


def _cannot_work(r: Reading, agent: Word, segment: list[Word]) -> None:
    source = span_text(r.text, _trimmed(segment))
    if agent.value == "which":  # "one of the two is off today": which one?
        r.ask(f"Which one is out in '{source}'? Say who, for example 'the robot is off today' or 'h2 is off today'.")
    elif agent.concept not in (C.HUMAN, C.ROBOT):  # "Tom is off today": who is Tom?
        r.ask(f"Who is '{agent.text}' in '{source}': the human or the robot? Say it as one of them, for example "
              "'the robot is off today'.")
    elif isinstance(agent.value, str):  # "r1 is broken": that agent never places a block
        r.add(AssignRule(agent=agent.value, selector=Selector(), mode="never"), source=source)
    else:
        other = "manipulator" if agent.concept is C.HUMAN else "human"
        r.add(AssignRule(agent_kind=other, selector=Selector(), mode="only"), source=source)
        r.absent.append(("human" if agent.concept is C.HUMAN else "manipulator", source))


def _works_when_absent(r: Reading) -> None:
    """'The person is off sick. Build an H, the human does the top bar': a rule that gives blocks to a kind said to
    be out today (a part, a least count, most of the blocks, the whole glyph, a share left to it) contradicts the
    absence: asked back, quoting both (a rule that keeps it away or limits it agrees with it)."""
    absences = {said for _, said in r.absent}
    for kind, absence in r.absent:
        for rule in r.rules:
            if rule.source in absences:
                continue  # ("the robot is broken and the person is off sick": no one can build, which grounding says)
            gives = getattr(rule, "agent_kind", None) == kind and (  # (an order or a deadline gives no one work)
                isinstance(rule, AssignRule) and rule.mode == "only" or isinstance(rule, (MinBlocksRule, MostRule))
            ) or isinstance(rule, ShareRule) and rule.agent_kind not in (None, kind) and rule.max_share < 1
            if gives:
                r.ask(absence_question(r, kind, absence, rule.source or kind_said(kind)))
                return
        if r.team.get(kind) or r.objective.get("balance"):  # "with the person and the robot", "both of them"
            r.ask(absence_question(r, kind, absence, f"{kind_said('human')} and {kind_said('manipulator')}"))
            return


def _pointing_back(r: Reading) -> None:
    """'we agreed the human operator would place the corner blocks. Please build an H accordingly', 'as discussed',
    'like we agreed': the request points back at the rules the message said: understood, said so; with no rule said,
    there is nothing it points at, and it is left for the meaning gate to ask back."""
    if not r.rules:
        return
    for k, w in enumerate(r.words):
        if w.used:
            continue
        span = [w] if w.norm in POINTING_BACK else []
        nxt = r.words[k + 1] if k + 1 < len(r.words) else None
        if w.norm in ("as", "like") and nxt is not None and not nxt.used:
            if nxt.norm in POINTED_BACK_AFTER_AS:
                span = [w, nxt]  # "as agreed"
            elif nxt.norm in ("we", "i") and k + 2 < len(r.words) and r.words[k + 2].norm in POINTED_BACK_AFTER_AS:
                span = r.words[k:k + 3]  # "like we discussed"
        if span:
            for x in span:
                x.used = True
            r.said_as[span_text(r.text, span)] = "by the rules the message gave"


def _helped(r: Reading) -> None:
    """'The robot makes the letter I and the human helps a little': the kind said to make the glyph, when another kind
    helps, places most of the blocks rather than all of them (the two said together are no contradiction)."""
    for kind in r.helpers:
        for k, rule in enumerate(r.rules):
            if isinstance(rule, AssignRule) and rule.mode == "only" and rule.selector == Selector() \
                    and rule.agent_kind not in (None, kind) and rule.agent is None \
                    and not ONLY_SAID & set((rule.source or "").lower().split()):  # ("builds it alone": both said)
                r.rules[k] = MostRule(agent_kind=rule.agent_kind, source=rule.source)
                r.rules = list({x.model_dump_json(exclude={"source"}): x for x in r.rules}.values())
                return


def _only_and_the_rest(r: Reading) -> None:
    """'Human make only the corners of the U, robot make the rest': the part one kind places and nothing else, when the
    other kind is given the rest, is the first kind's (else the corners would be left to either)."""
    for rule in list(r.rules):
        if not (isinstance(rule, AssignRule) and rule.mode == "never" and rule.selector.negate and rule.agent_kind):
            continue
        part = rule.selector.model_copy(update={"negate": False})
        rest = any(isinstance(x, AssignRule) and x.mode == "only" and x.selector == rule.selector
                   and x.agent_kind not in (None, rule.agent_kind) for x in r.rules)
        if rest:
            r.add(AssignRule(agent_kind=rule.agent_kind, selector=part, mode="only"), source=rule.source)


def _with_the_others(r: Reading) -> None:
    """'Person 2 has gone home; build an O with the others': after an agent said to be out, the others are the team
    left, whom the absence's rule already gives the work: understood, said so, no rule of its own."""
    out = [rule for rule in r.rules if isinstance(rule, AssignRule) and rule.mode == "never" and rule.agent is not None
           and rule.selector == Selector()] or None
    if out is None and not r.absent:
        return
    for w in r.words:
        if w.concept is C.REST and not w.used and w.pos > 0 and r.words[w.pos - 1].concept is C.WITH:
            w.used = r.words[w.pos - 1].used = True
            gone = out[0].agent if out else kind_said(r.absent[0][0])
            r.said_as[span_text(r.text, r.words[w.pos - 1:w.pos + 1])] = f"with everyone but {gone}"
            return


def _fallback_colours(r: Reading) -> None:
    """'blue if possible, otherwise red', 'if you can't use only blue blocks, red is fine too': two colours for the
    same blocks, the second said as a fallback (lexicon FALLBACK_WORDS), is either colour: no colour rule, said as
    read (a preference the plan has no way to weigh), its words claimed. Without a fallback word, two colours for the
    same blocks stay a contradiction, which grounding refuses."""
    for k, first in enumerate(r.blocks):
        other = next((b for b in r.blocks[k + 1:] if b.selector == first.selector and b.color != first.color), None)
        if other is None:
            continue
        fallback = [w for w in r.words if not w.used and not w.is_mark and w.norm in FALLBACK_WORDS]
        if not fallback:
            return
        colours = [w for w in r.words if w.concept is C.COLOUR and w.norm in (first.color, other.color)]
        lo = min(w.pos for w in [*colours, *fallback])
        hi = max(w.pos for w in [*colours, *fallback])
        while lo > 0 and r.words[lo - 1].norm in ("if", "you", "we") and not r.words[lo - 1].used:
            lo -= 1  # "if you can't ..."
        while hi + 1 < len(r.words) and r.words[hi + 1].norm in ("too", "as well", "also") and not r.words[hi + 1].used:
            hi += 1
        for w in r.words[lo:hi + 1]:
            if not w.is_mark:
                w.used = True
        r.blocks = [b for b in r.blocks if b.selector != first.selector]
        r.said_as[span_text(r.text, r.words[lo:hi + 1])] = (f"{first.color} or {other.color}, whichever the blocks "
                                                            "allow (I plan with either)")
        return


def _avoided(r: Reading) -> None:
    """'on the left, not in the middle': a place said not to be the glyph's is read beside the one it is; alone,
    the glyph goes where it goes without a place, centred ('anywhere but in a corner'), unless that is the place
    avoided; against the place said, or the centre avoided alone, it is asked back."""
    for where, said in r.avoided:
        if r.size.get("anchor") is None and where != "center" and "offset" not in r.size:
            r.size["anchor"] = "center"  # the default placement, said so: centred exactly, no corner nor side
        elif r.size.get("anchor") in (None, where):
            r.ask(f"Where should the {r.goal_text or 'glyph'} go? '{said}' says only where it should not; say where, "
                  "for example 'in the top left corner' or 'on the left'.")


def _trimmed(segment: list[Word]) -> list[Word]:
    """A context segment without the joints around it ("and", "so")."""
    words = [w for w in segment if not w.is_mark]
    while words and words[0].concept in (C.AND, C.STOP):
        words.pop(0)
    return words


_ANY_AGENT = ("worker", "workers")  # a person or an arm: said of one agent, which of them is meant?


def _any_worker(clauses: list[Clause], r: Reading) -> None:
    """'the worker places the top bar': a worker is any agent, a person or an arm, so a rule about one is
    asked back ('no worker', 'each worker' say every agent and are read as such)."""
    for clause in clauses:
        for x in clause.items:
            said = next((w.text for w in x.words if w.norm in _ANY_AGENT), None) if isinstance(x, Agent) else None
            if said is not None and x.used:
                r.ask(f"Which do you mean by '{said}': the human or the robot?")
                return


def _not_understood(r: Reading, text: str) -> NotUnderstood:
    problem = r.problems[0]
    if problem.startswith(("I can't", "I can build")):
        message = problem
    else:
        shown = problem if len(problem) <= 80 else problem[:77] + "..."
        message = f"I can't understand '{shown}'"
    if not message.startswith("I can't draw"):
        message += f"; {CAPABILITIES}."
    return NotUnderstood(message)


def parse_mission(mission: str) -> MissionSpec:
    """The MissionSpec for a mission, a question back (a spec with `clarification`), or
    NotUnderstood / InvalidMission saying why."""
    text = mission.strip()
    if not text:
        raise NotUnderstood(f"The mission is empty. {CAPABILITIES}.")
    if len(text) > MAX_MISSION_CHARS:
        raise too_long(mission)
    r = read(text)
    if r.invalid:
        raise InvalidMission(r.invalid[0] + ".")
    if r.problems:
        raise _not_understood(r, text)
    if r.questions:
        return MissionSpec(clarification=r.questions[0])
    if r.goal_text is None:
        return MissionSpec(clarification=WHAT)
    try:
        return MissionSpec(
            goal=GlyphGoal(text=r.goal_text, **r.size), blocks=r.blocks, rules=r.rules,
            objective=ObjectiveWeights(**r.objective), team=r.team or None, ignored=r.ignored, read_as=r.read_as,
        )
    except ValidationError as exc:  # a combination the rules let through but the spec refuses
        raise InvalidMission(f"I can't plan that: {exc.errors()[0]['msg'].lower()}") from None


@dataclass(frozen=True)
class Fragment:
    """What a follow-up message says, to be merged into the mission it follows."""

    goal: GlyphGoal | None
    size: dict
    blocks: list[BlockRule]
    rules: list[Rule]
    objective: dict
    team: dict


def parse_fragment(text: str, context_text: str | None = None) -> Fragment:
    """A follow-up such as "only the robot" or "the human should do the bottom row": rules,
    colours, size or placement, with or without a new goal. NotUnderstood for anything else;
    parts are named for the current goal `context_text` ("the crossbar" of a T)."""
    text = text.strip()
    if len(text) > MAX_MISSION_CHARS:
        raise too_long(text)
    r = read(text, context_text)
    if r.invalid:
        raise InvalidMission(r.invalid[0] + ".")
    if r.problems:
        raise _not_understood(r, text)
    if r.questions:
        raise ClarificationNeeded(r.questions[0])
    found = r.goal_found
    goal = GlyphGoal(text=found.text) if found.text else None
    if goal is None and not (r.size or r.blocks or r.rules or r.objective or r.team):
        raise NotUnderstood(f"I can't understand '{text}' as a change to the mission; {CAPABILITIES}.")
    return Fragment(goal, dict(r.size), list(r.blocks), list(r.rules), dict(r.objective), dict(r.team))

