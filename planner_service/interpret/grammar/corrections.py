"""Self-corrections: "the person puts down the foot... I mean the bottom of the letter", "the robot does
the stem, sorry, I mean the top bar", "the robot places the stem, or rather the person". What follows
'I mean' replaces what came just before it: the part (or the agent) of the last rule said, in the
clause before. 'I mean it' names nothing to replace and is only emphasis."""

from __future__ import annotations

from planner_service.domain.spec import AssignRule, BlockRule, Rule, Selector

from .clauses import Clause, is_, parts_at, skip
from .entities import Agent, Colour
from .lexicon import C
from .reading import Reading
from .table import Example, rule

__all__ = ["correction"]


@rule("correction", "parts", "I mean, I meant, or rather, sorry I mean, no wait, scratch that, correction, I was "
      "wrong, make that, actually: 'the robot does the stem... I mean the foot', 'build a T, no wait, an L', 'human max "
      "4 - no sorry, 3', 'in the top left, I mean top right', 'a 7 in red... scratch that, make it blue', 'the person "
      "alone builds the T.. hmm no, let both of them work on it', 'forget the colour', 'let me change that: only the "
      "robot', 'scratch that: at most 2', 'with the human, er, I mean without the human', 'Wait, no, just an I'",
      "the last request wins: what follows replaces the glyph, number, colour, place, agent or part of the same kind "
      "said just before (retract.py, before anything else reads the words), or the whole statement before it but for "
      "what it builds; the answer says it read the correction; 'I mean it' replaces nothing",
      Example("Build an L: the robot does the stem... I mean the foot", ("build the letter L",
                                                                         "the robot places the bottom bar")),
      Example("Build a T, the person places the stem, sorry, I mean the top bar",
              ("build the letter T", "the human places the top bar")),
      Example("Build an L; the robot places the corners, or rather the person",
              ("build the letter L", "the human places the corners")),
      Example("Build an L in red, I mean blue", ("build the letter L", "all blocks in blue")),
      Example("Build an E. I mean it, the robot does the stem.", ("build the letter E", "the robot places the stem")),
      Example("build a T, no wait, an L", ("build the letter L",), read_as={"T, no wait, an L": "L"}),
      Example("T. human max 4 - no sorry, 3", ("build the letter T", "the human places at most 3 blocks")),
      Example("put the H in the top left, I mean top right", ("build the letter H", "anchored top right"),
              read_as={"top left, I mean top right": "top right"}),
      Example("a 7 in red... scratch that, make it blue", ("build the digit 7", "all blocks in blue")),
      Example("the person alone builds the T.. hmm no, let both of them work on it",
              ("build the letter T", "balance the work")),
      Example("Build an H, human at most 4 blocks. Correction: at most 3.",
              ("build the letter H", "the human places at most 3 blocks")),
      Example("build an O with the robot, um, I mean without the robot",
              ("build the letter O", "only the human places blocks")),
      Example("Only the robot builds the T. Let me change that: only the person.",
              ("build the letter T", "only the human places blocks")),
      Example("Make an L in blue. Nah, forget the colour.", ("build the letter L",)),
      Example("Build a C. Wait, not a C, an O.", ("build the letter O",)),
      Example("The person places the corners of the L. I take that back, the robot places the corners.",
              ("build the letter L", "the robot places the corners")),
      Example("Build the number 7, I mean the letter T", ("build the letter T",)),
      Example("Build an L with the foot first, then the stem. Sorry, the other way round.",
              ("build the letter L", "the stem before the bottom bar")),
      priority=10, needs=(C.CORRECT,))
def correction(clause: Clause, r: Reading) -> None:
    items = clause.items
    start = skip(items, 0, C.FILLER, C.STOP, C.AND, C.NEG, limit=3)  # "sorry,", "no,", "and"
    if not (start < len(items) and is_(items[start], C.CORRECT)) or not r.last_said:
        return
    marker = [x for x in items[:start + 1] if not (isinstance(x, Agent) or getattr(x, "is_mark", False))]
    k = skip(items, start + 1, C.FILLER, C.STOP, limit=2)
    parts, _ = parts_at(items, k)
    agent = items[k] if k < len(items) and isinstance(items[k], Agent) and not items[k].used else None
    if isinstance(items[k] if k < len(items) else None, Colour) and not items[k].used:
        colour = items[k].colour  # "in red, I mean blue"
        if _replace(r, lambda old: old.model_copy(update={"color": colour}) if isinstance(old, BlockRule) else None):
            r.claim(*marker, *items[start + 1:k], items[k])
    elif parts:
        selector = r.selector(parts)
        if selector is not None and _replace(r, lambda old: _with_selector(old, selector)):
            r.claim(*marker, *items[start + 1:k], *parts)
    elif agent is not None and not agent.me:
        if _replace(r, lambda old: AssignRule.model_validate(old.model_dump() | agent.who() | _other_who(agent))
                    if isinstance(old, AssignRule) else None):
            r.claim(*marker, *items[start + 1:k], agent)


def _other_who(agent: Agent) -> dict:
    """The field the new agent does not set, cleared: an id replaces a kind and the other way round."""
    return {"agent_kind": None} if agent.id else {"agent": None}


def _with_selector(old: Rule | BlockRule, selector: Selector) -> Rule | BlockRule | None:
    if not hasattr(old, "selector") or old.selector == Selector():
        return None  # "only the robot": no part was said to replace
    chosen = selector.model_copy(update={"negate": old.selector.negate})
    return type(old).model_validate(old.model_dump() | {"selector": chosen.model_dump()})


def _replace(r: Reading, change) -> bool:
    """Replace the last rule (or colour) the previous clause said that `change` applies to."""
    for where, index in reversed(r.last_said):
        store = r.rules if where == "rules" else r.blocks
        if index >= len(store):
            continue
        old = store[index]
        new = change(old)
        if new is None:
            continue
        if hasattr(old, "selector") and old.selector in r.mentioned and old.selector != new.selector:
            r.mentioned.remove(old.selector)
        store[index] = new
        if where == "rules":
            r.rule_keys.discard(old.model_dump_json(exclude={"source"}))
            r.rule_keys.add(new.model_dump_json(exclude={"source"}))
        r.last_said = []
        return True
    return False

