"""docs/grammar.md, generated from the rule table:

    .venv/bin/python -m planner_service.interpret.grammar.docs    # rewrites docs/grammar.md

tests/test_docs.py checks that the file is in sync and that every example means what it says.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import RULES, parse_mission
from .table import CLASSES, Example, GrammarRule

__all__ = ["DOC", "render"]

DOC = Path(__file__).resolve().parents[3] / "docs" / "grammar.md"

_INTRO = """\
# The offline interpreter's grammar

<!-- Generated from the rule table (planner_service/interpret/grammar/table.py and the rules that
register in it) by `python -m planner_service.interpret.grammar.docs`. Do not edit by hand:
tests/test_docs.py fails when this file and the table disagree, and checks that every example
below means what its row says. -->

The `offline` adapter (the default, and the one every test uses) turns a mission into a
MissionSpec with a deterministic parser (`planner_service/interpret/grammar/`). It needs no
network, answers the same way every time, and runs in linear time: every stage is one pass over
the words with a bounded look-ahead, so no input can make it backtrack. Network LLM adapters
produce the same MissionSpec, and every answer, whoever made it, goes through the same
validation against the world.

How it reads a mission:

1. **Tokens.** The text is cut into words, numbers, `[c, r]` cell pairs and quoted text, lower-cased
   and normalised: number words become numbers ("twenty five" is 25), fixed phrases become one
   word ("as fast as possible", "at most"). A word missing from the lexicon is matched to the
   lexicon's words with rapidfuzz (a swap or one missing letter for four-letter words, one edit
   for five or six letters, two for longer ones that start with the right letter), and the plan
   says so ("read 'robto' as 'robot'"). Nothing else is corrected: "bake a cake" stays unknown.
   Spoken forms are read as what they stand for: punctuation said as words ("comma", "full stop"),
   letters said by their names where a letter is expected ("the letter el"), signs ("robot <= 4").
   A self-correction ("a T, no wait, an L") replaces what it takes back before anything else reads
   the words, and the plan says so; a time on the wall clock ("by 5pm") is asked back.
2. **Goal.** The letter, digit or word to build, from a building verb or a noun ("the letter L",
   "the number nine", "spell hello"). A number followed by its noun is a count ("the three bars",
   "two robots"), never a digit.
3. **Entities.** Agents (the human, the robot arm, r1), parts (the top bar, the corners, the top of
   the T, the O of OK, row 3), counts, durations, places (in the top left corner), colours.
4. **Relations.** The mission is cut into clauses (at `.`, `;`, commas that do not separate a list,
   "but", and an "and" that starts a new statement). In each clause the rules below run in order,
   each one claiming the words that say its relation.
5. **What is left.** Words no rule claimed are either filler or a story ("please", "within the
   grid", "Hope your day is going well", "my daughter loves the letter M"): they are ignored and
   listed under `understood` in `tessera plan` (plain and `--json`) and in the chat reply. Or they
   speak of the mission, of its agents, blocks, parts, colours, places, glyphs, counts, timing, or
   take back what came before: then the answer is a question that quotes them and offers the
   readings the grammar can do ("Did you mean to limit the robot to 3 blocks?"); a plan never goes
   past them (`interpret/grammar/meaning.py`; a number, a negation or a time in a story about people who are
   not agents does not count). So are what the planner cannot do with the glyph or its blocks,
   said anywhere ("an F, mirrored", "with a drop shadow", "glue the blocks together", "and then
   photograph it", "with the blocks stacked two high", "paint the blocks yellow", "send me a photo of
   it"), a tool or machine the team does not have ("use the forklift to bring the blocks over"), a
   person who is not in the team ("Pedro will place the corners", "Tom is off
   today") and an unclaimed "not" before what a rule read ("an L, not in red": which colour, then?). An unknown word in a
   clause that says nothing else, or where a verb expects its object ("make coffee"), makes the
   mission not understood. Anything that could be read two ways is asked back. A word of everyday
   English ("on purpose", "stack") is a word of its own, never read as a typo of a lexicon word.

Cells are `[col, row]`: col 0 is the leftmost column, row 0 the top row as seen from the front of
the table. Selectors are taken relative to the bounding box of the glyph's cells.

What the plan does with it (grounding): unless the mission fixes the size, the glyph is the largest
that fits the grid and the blocks the rules allow (with "only red blocks", the red ones; with "only
the robot", the blocks within the arm's reach). When the blocks do not go round, the answer says so
physically: "'only the robot places blocks': the arm reaches only the 17 blocks of its stock; the
word HI needs 20".

Every number a mission carries is checked against a sane range, and a number outside it is an
`invalid` mission that says the range: blocks 0-4096, deadlines above 0 s and up to 86400 s,
separations 1-16 cells, teams up to 64 agents of each kind, heights 1-64 cells, scales 1-8, and
at most 16 characters to build. "1e3" is a number (1000), and so are "1e308", "NaN" and "infinity",
which no range holds: "scale NaN" is an invalid mission that says so, never a plan at the default.
"""


def _meaning(example: Example) -> str:
    if example.asks:
        return f"question: {_ask(example)}"
    if example.refuses:
        return f"refused: {_refusal(example)}"
    text = "; ".join(example.means)
    if example.read_as:
        text += "; read " + ", ".join(f"'{a}' as '{b}'" for a, b in example.read_as.items())
    if example.ignored:
        text += "; ignored " + ", ".join(f"'{w}'" for w in example.ignored)
    return text


def _ask(example: Example) -> str:
    spec = parse_mission(example.mission)
    return spec.clarification or ""


def _refusal(example: Example) -> str:
    try:
        parse_mission(example.mission)
    except Exception as exc:  # the message shown is the one the parser gives
        message = getattr(exc, "message", str(exc))
        return message.split("; I can build")[0]
    return ""


def _escape(text: str) -> str:
    return text.replace("|", "\\|")


def _rule(r: GrammarRule) -> list[str]:
    lines = [f"### {r.name}", "", f"You say: {r.says}.", "", f"It means: {r.does}.", ""]
    if r.priority is not None:
        lines += [f"Priority {r.priority}: it reads a clause after the rules of lower priority have claimed their words.", ""]
    lines += ["| example | understood |", "|---|---|"]
    lines += [f"| `{_escape(e.mission)}` | {_escape(_meaning(e))} |" for e in r.examples]
    return lines + [""]


def render() -> str:
    out = [_INTRO]
    for cls, title in CLASSES.items():
        rules = [r for r in RULES if r.cls == cls]
        if not rules:
            continue
        out.append(f"## {title}\n")
        for r in rules:
            out += _rule(r)
    return "\n".join(out).rstrip() + "\n"


if __name__ == "__main__":
    DOC.write_text(render())
    print(f"wrote {DOC}", file=sys.stderr)
