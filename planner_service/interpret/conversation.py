"""Conversations: what a chat message asks for, and how a follow-up edits the current mission.

A message is a command ("go", "status", "cancel"), a new mission ("Build the letter H"), or a
follow-up that edits the current one ("make it bigger", "only the robot", "now a T", "the human
should do the bottom row", "I'm tired"). Follow-ups are read by the grammar as fragments and merged:
the latest word wins where two rules would contradict each other.
"""

from __future__ import annotations

import re

from planner_service.domain import glyphs
from planner_service.domain.spec import AssignRule, BlockRule, GlyphGoal, MissionSpec, ObjectiveWeights
from planner_service.domain.targets import glyph_name
from planner_service.errors import InvalidMission

from .grammar import Fragment, parse_fragment

__all__ = ["classify", "merge_followup", "size_step"]

_COMMANDS = {
    "execute": {"go", "go ahead", "execute", "run", "run it", "start", "start it", "do it", "build it", "let's go",
                "lets go", "begin", "proceed"},
    "status": {"status", "progress", "how is it going", "how far along", "where are we", "what's the status",
               "whats the status", "are you done"},
    "cancel": {"cancel", "stop", "abort", "cancel it", "stop it", "never mind", "nevermind"},
}
_POLITE_FIRST = {"please", "ok", "okay", "now", "then"}
_POLITE_LAST = {"please", "now"}


def classify(message: str) -> str:
    """'execute', 'status', 'cancel', or 'mission' (a new mission or a follow-up).

    Word by word, not by pattern: a long message costs one pass (a pattern ending in an optional
    word once took seconds on a message of spaces)."""
    words = [w.strip(".!?,") for w in message.lower().split()]
    words = [w for w in words if w]
    if len(words) > 6:
        return "mission"
    if words and words[0] in _POLITE_FIRST:
        words = words[1:]
    if words and words[-1] in _POLITE_LAST:
        words = words[:-1]
    text = " ".join(words)
    return next((command for command, phrases in _COMMANDS.items() if text in phrases), "mission")


_BIGGER = re.compile(r"\b(?:make\s+it\s+|a\s+bit\s+|much\s+)?(?:bigger|larger)\b", re.IGNORECASE)
_SMALLER = re.compile(r"\b(?:make\s+it\s+|a\s+bit\s+|much\s+)?smaller\b", re.IGNORECASE)
_NOW_A = re.compile(
    r"^\s*(?:now|instead|and\s+now|change\s+it\s+to|switch\s+to|make\s+it)\s+(?:an?\s+|the\s+)?"
    r"(?:(?:letter|digit|number|word)\s+)?(?P<tok>[\"'][^\"']+[\"']|[A-Za-z0-9]+)(?P<rest>\W.*)?$",
    re.IGNORECASE,
)


def size_step(message: str) -> tuple[int, str]:
    """(+1 bigger, -1 smaller, 0) and the message without those words."""
    if _BIGGER.search(message):
        return 1, _BIGGER.sub(" ", message)
    if _SMALLER.search(message):
        return -1, _SMALLER.sub(" ", message)
    return 0, message


def _sizes(text: str) -> list[tuple[str, int]]:
    """Every (font, scale) by height, smallest first."""
    options = [(f, s) for f in ("3x5", "5x7") for s in range(1, 9)]
    return sorted(options, key=lambda fs: (glyphs.FONTS[fs[0]].height * fs[1], fs[0]))


def merge_followup(spec: MissionSpec, message: str, current_size: tuple[str, int] | None = None) -> MissionSpec:
    """The current mission edited by a follow-up; NotUnderstood if the follow-up makes no sense,
    InvalidMission if it asks for a size past the smallest or the largest there is.
    `current_size` is the (font, scale) the current plan chose, for "bigger" and "smaller"."""
    step, rest = size_step(message)
    m = _NOW_A.match(rest)
    if m and (len(m.group("tok")) == 1 or m.group("tok")[0] in "\"'" or m.group("tok").isupper()):
        rest = f"build {m.group('tok')}{m.group('rest') or ''}"
    context = spec.goal.text if isinstance(spec.goal, GlyphGoal) else None
    fragment = parse_fragment(rest, context) if rest.strip(" ,.!?") else Fragment(None, {}, [], [], {}, {})
    goal = spec.goal
    if fragment.goal is not None:
        goal = fragment.goal
    if isinstance(goal, GlyphGoal):
        if fragment.size:
            goal = goal.model_copy(update=fragment.size)
        if step and current_size is not None:
            sizes = _sizes(goal.text)
            here = current_size
            height = glyphs.FONTS[here[0]].height * here[1]
            taller = [fs for fs in sizes if glyphs.FONTS[fs[0]].height * fs[1] > height]
            shorter = [fs for fs in sizes if glyphs.FONTS[fs[0]].height * fs[1] < height]
            pick = (taller[0] if taller else None) if step > 0 else (shorter[-1] if shorter else None)
            if pick is None:  # the same plan again would say nothing: say why nothing changes
                extreme = "largest" if step > 0 else "smallest"
                raise InvalidMission(f"{glyph_name(goal.text)[0].upper()}{glyph_name(goal.text)[1:]} is already "
                                     f"the {extreme} there is (the {here[0]} font at scale {here[1]})")
            goal = goal.model_copy(update={"font": pick[0], "scale": pick[1], "height_cells": None})
    rules = list(spec.rules)
    for rule in fragment.rules:
        rules = [r for r in rules if not _superseded(r, rule)]
        rules.append(rule)
    blocks: list[BlockRule] = [b for b in spec.blocks if all(b.selector != n.selector for n in fragment.blocks)]
    blocks += fragment.blocks
    objective = spec.objective.model_copy(update=fragment.objective) if fragment.objective else spec.objective
    team = {**(spec.team or {}), **fragment.team} or None
    return MissionSpec(goal=goal, blocks=blocks, rules=rules, objective=ObjectiveWeights(**objective.model_dump()),
                       team=team)


def _superseded(old, new) -> bool:
    """Does the follow-up rule `new` replace the earlier rule `old`? The latest word on who does a
    part wins; a whole-letter 'only X' drops earlier whole-letter 'only' rules for someone else; a
    new cap, least count, deadline or separation replaces the earlier one of its kind for the same agent."""
    if isinstance(new, AssignRule):
        if not isinstance(old, AssignRule):
            return False
        same_part = old.selector == new.selector
        other_owner = (old.agent, old.agent_kind) != (new.agent, new.agent_kind)
        whole = old.selector.kind == "all" and old.mode == "only" and new.mode == "only"
        return same_part or (whole and other_owner)
    if new.type in ("max_blocks", "min_blocks", "deadline", "separation") and old.type == new.type:
        return getattr(old, "agent", None) == getattr(new, "agent", None) and \
            getattr(old, "agent_kind", None) == getattr(new, "agent_kind", None)
    return False
