"""Pronouns that stand for an agent: "The arm is being serviced, so build an H without it", "the arm is
better at long runs, so let it do the stem", "the person is tired; build an L without them".

One pass over the words, before the goal and the rules read them: a pronoun where only an agent can
stand (after 'without', between 'let' or 'have' and a verb of doing, or as the subject of such a verb)
stands for the last agent named before it, even in a sentence that is otherwise context ('he', 'she',
'him' and 'her' for the last person). It is then read as that agent, and said so (`read_as`). When no
agent was named before it, nothing is guessed: 'without it' is asked back, and the other places stay as
they were read before.

Pronouns for parts ("the person can do those") are resolved by the rules, which know the parts a
clause named (who.assign).
"""

from __future__ import annotations

from .lexicon import KEEP_TO, OWNERS, PRONOUNS_FOR_ANY, PRONOUNS_FOR_PERSON, SUBJECT_PRONOUNS, C
from .tokens import Word

__all__ = ["resolve_agents"]


def _is_agent(words: list[Word], i: int) -> bool:
    w = words[i]
    if w.concept not in (C.HUMAN, C.ROBOT) or w.is_mark:
        return False
    prev = words[i - 1] if i > 0 else None
    if w.norm in ("hand", "hands") and prev is not None and (prev.norm in OWNERS or prev.norm.endswith("'s")):
        return False  # "the robot's hands": the robot's own
    return not (w.norm in ("arm", "arms") and (prev is not None and prev.concept in (C.POS, C.ORIENT, C.NUMBER,
                                                                                     C.ORDINAL, C.ALL, C.CROSS)
                                               or i + 1 < len(words) and words[i + 1].concept is C.OF))


def _doing(words: list[Word], j: int) -> bool:
    """An active verb of doing at j, after at most a modal and a 'not' ("can do", "should place")."""
    while j < len(words) and words[j].concept in (C.MODAL, C.NEG) and not words[j].is_mark:
        j += 1
    if j >= len(words):
        return False
    w = words[j]
    return w.concept is C.DO and not w.norm.endswith("ed") and w.norm not in ("done", "did", "got", "took", "put")


def _agent_slot(words: list[Word], i: int) -> bool:
    """Only an agent can stand at i: 'without it', 'let it do', 'it can place'."""
    prev = words[i - 1] if i > 0 else None
    if prev is not None and prev.concept is C.WITHOUT:
        return True
    if prev is not None and prev.concept is C.LET and _doing(words, i + 1):
        return True
    nxt = words[i + 1] if i + 1 < len(words) else None
    after = words[i + 2] if i + 2 < len(words) else None
    if prev is not None and prev.concept is C.GIVE and nxt is not None and nxt.concept is C.DET and after is not None \
            and after.concept is C.PART:
        return True  # "give it the stem"
    if words[i].norm != "it" and prev is not None and nxt is not None and (
            prev.concept is C.KEEP and nxt.concept is C.AWAY  # "keep them out of it", "keep him away"
            or prev.concept is C.KEEP and nxt.norm in KEEP_TO and after is not None and after.concept is C.NUMBER
            # "keep them to 2 blocks at most", "hold her under 3": a limit for the agent named before
            or prev.concept is C.GIVE and nxt.concept in (C.LIMIT, C.NUMBER, C.DET, C.ONLY)):  # "give him max two"
        return True
    return words[i].norm in SUBJECT_PRONOUNS and (prev is None or prev.is_mark or prev.concept in (C.AND, C.STOP)) \
        and _doing(words, i + 1)


def resolve_agents(words: list[Word]) -> list[str]:
    """Read each pronoun that stands for an agent as the last agent named before it; the questions to ask
    back where none was named ('without it')."""
    last: Word | None = None
    last_person: Word | None = None
    questions: list[str] = []
    for i, w in enumerate(words):
        if _is_agent(words, i):
            last = w
            if w.concept is C.HUMAN:
                last_person = w
            continue
        if w.used or w.norm not in PRONOUNS_FOR_ANY | PRONOUNS_FOR_PERSON or not _agent_slot(words, i):
            continue
        meant = last_person if w.norm in PRONOUNS_FOR_PERSON else last
        if meant is None:
            if i > 0 and (words[i - 1].concept is C.WITHOUT or words[i - 1].concept is C.KEEP and w.norm != "it"):
                questions.append(f"Who do you mean by '{w.text}': the human or the robot?")
            continue
        w.concept, w.value = meant.concept, meant.value
        w.read_as = ("the " + meant.norm.removesuffix("'s")) if not isinstance(meant.value, str) else meant.norm
    return questions
