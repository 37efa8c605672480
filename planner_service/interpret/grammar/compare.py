"""Comparisons and shares between the two kinds of agent: "the robot places more than the person", "the arm
does less than the person", "the person should do at least as many blocks as the robot", "the robot places
twice as many blocks as the person", "robot half as many as the person", "robot and human the same number of
blocks".

With the two kinds, each is a share of the glyph's blocks (counted by grounding once it has picked the size):
A more than B is A placing most of them; A at least as many as B is B placing at most half; A k times as many
as B is B placing at most 1/(k+1); A half as many as B is A placing at most a third; the same number is each at
most half. A comparison said with 'not' or 'no' is the other way round: not more than B is at most as many as B, no
fewer than B at least as many. Said of agents named by id (the world may have others), the shares would not be
exact: asked back.
"""

from __future__ import annotations

from planner_service.domain.spec import MostRule, ShareRule

from .clauses import LOOK, Clause, is_, predicate
from .entities import Agent, Count, Item, Part
from .lexicon import GROUP_WORDS, C
from .reading import Reading
from .table import Example, rule
from .tokens import Word

__all__ = ["comparison"]


def _words(item: Item) -> list[Word]:
    return [item] if isinstance(item, Word) else item.words


def _norms(items: list[Item]) -> list[str]:
    return [w.norm for x in items for w in _words(x)]


def _factor(items: list[Item]) -> float | None:
    """'twice', 'three times', 'half' before 'as many': how many times the other's blocks."""
    for k, x in enumerate(items):
        if isinstance(x, Word) and x.concept is C.TIMES:
            return float(x.value)
        if isinstance(x, Count) and x.noun is None and k + 1 < len(items) and "times" in _norms(items[k + 1:k + 2]):
            return float(x.value)
        if isinstance(x, Part) and x.head == "half" or isinstance(x, Word) and x.norm == "half":
            return 0.5
    return None


def _ratio(between: list[Item]) -> float | None:
    """'two blocks for every one', '3 for each block', 'two for every single one': a ratio of blocks, the first agent's
    count for each of the other's (None: no ratio said)."""
    for k, x in enumerate(between[:-1]):
        if not (isinstance(x, Count) and x.value > 0 and x.noun in ("blocks", None) and is_(between[k + 1], C.FOR)):
            continue
        rest = between[k + 2:]
        if rest and isinstance(rest[0], Part) and [w.norm for w in rest[0].words] in (["each block"], ["every block"]):
            return float(x.value)  # "2 blocks for each block the person places"
        if len(rest) >= 2 and is_(rest[0], C.ALL) and rest[0].norm in ("every", "each") and isinstance(rest[1], Count) \
                and rest[1].value > 0:
            return x.value / rest[1].value  # "two blocks for every one"
    return None


def _relation(between: list[Item]) -> tuple[str, float] | None:
    """What the words between the two agents say: ('more' | 'fewer' | 'at_least' | 'at_most' | 'same', factor)."""
    ratio = _ratio(between)
    if ratio is not None and ratio != 1:
        return ("at_least", ratio) if ratio > 1 else ("at_most", ratio)  # (A = k B is read as at least k times)
    norms = _norms(between)
    concepts = {w.concept for x in between for w in _words(x)}
    if "than" in norms or "more than" in norms or C.FEWER in concepts:
        if "more than" in norms or "more" in norms:
            return "more", 1.0
        if C.FEWER in concepts or "less" in norms or "fewer" in norms:
            return "fewer", 1.0
        return None
    factor = _factor(between)
    if factor is not None and factor > 1 and "as" not in norms and norms and norms[-1] in ("what", "the", "times", "double",
                                                                                   "twice"):
        return "at_least", factor  # "double what the person does", "three times the person's number of blocks"
    if norms.count("as") >= 1 and ("many" in norms or "much" in norms) or "same" in norms:
        factor = _factor(between)
        if C.ATLEAST in concepts or factor is not None and factor > 1:
            return "at_least", factor or 1.0
        if C.LIMIT in concepts or factor is not None and factor < 1:
            return "at_most", factor or 1.0
        return "same", 1.0
    return None


def _share(r: Reading, kind: str, share: float, *items: Item | None) -> None:
    r.add(ShareRule(agent_kind=kind, max_share=share, strict=False), *items)


@rule("comparison", "limits", "the robot places more than the person, the arm does less than the person, the person "
      "should do at least as many blocks as the robot, the robot places twice as many blocks as the person, three "
      "times as many, robot half as many as the person, robot and human the same number of blocks",
      "a share of the glyph's blocks for the two kinds: more than the other is most of the blocks, at least as many "
      "as the other leaves the other at most half, k times as many leaves the other at most 1/(k+1), half as many is "
      "at most a third, the same number is each at most half (with a tolerance, 'give or take one', 'more or less': the "
      "work balanced); said of agents named by id it is asked back",
      Example("the robot places more than the person. L", ("build the letter L", "the robot places most of the blocks")),
      Example("X: arm does less than the person", ("build the letter X", "the human places most of the blocks")),
      Example("the person should do at least as many blocks as the robot, build an H",
              ("build the letter H", "the robot places at most half of the blocks")),
      Example("O, and the robot places twice as many blocks as the person",
              ("build the letter O", "the human places at most a third of the blocks")),
      Example("letter I. robot half as many as the person pls",
              ("build the letter I", "the robot places at most a third of the blocks")),
      Example("The human must not place more blocks than the robot. Letter X.",
              ("build the letter X", "the human places at most half of the blocks")),
      Example("Build an I; the person places no fewer blocks than the arm.",
              ("build the letter I", "the robot places at most half of the blocks")),
      Example("the person should place more pieces than the arm, build an H",
              ("build the letter H", "the human places most of the blocks")),
      Example("Build a 7; the robot and the human place the same number of blocks, give or take one",
              ("build the digit 7", "balance the work")),
      Example("Build a 7, the robot doing double what the person does, or more",
              ("build the digit 7", "the human places at most a third of the blocks")),
      Example("Build an O; the 2 people combined place more than the robot",
              ("build the letter O", "the human places most of the blocks", "with 2 people")),
      Example("robot and human the same number of blocks. build an O",
              ("build the letter O", "the robot places at most half of the blocks",
               "the human places at most half of the blocks")),
      priority=55, needs=(Agent,))
def comparison(clause: Clause, r: Reading) -> None:
    items = list(clause.items)
    for n, x in enumerate(items):
        if isinstance(x, Part) and not x.used and len(x.words) >= 2 and x.words[-1].norm in _ARMS \
                and x.words[-2].concept is C.NUMBER and x.words[-2].value >= 2 and _group_at(items, n + 1):
            # "the two arms together should place more than the person": the arms of the team, not of the glyph
            group = _group_at(items, n + 1)
            items[n] = Agent([*x.words, *group], kind="manipulator")
            items = [y for y in items if not any(y is g for g in group)]
            break
        if isinstance(x, Count) and x.noun in ("human", "manipulator") and x.value >= 2:
            group = _group_at(items, n + 1) or _group_before(items, n)
            if group:
                # "the two people together should do more than the robot", "the robot places more than the 2 people
                # combined", "between them the two arms do more": the kind, counted by the team rule, as one
                items[n] = Agent([*x.words, *group], kind=x.noun)
                items = [y for y in items if not any(y is g for g in group)]
                break
    for i, a in enumerate(items):
        if not (isinstance(a, Agent) and not a.used):
            continue
        if i + 2 < len(items) and is_(items[i + 1], C.AND) and isinstance(items[i + 2], Agent):
            _same_of_both(r, items, i)
            return
        pred = predicate(items, i + 1, (C.DO, C.BUILD))
        k = next((k for k in range(pred.end, min(len(items), pred.end + LOOK)) if isinstance(items[k], Agent)), None)
        if k is None:
            continue
        b, between = items[k], items[pred.end:k]
        if any(is_(x, C.AND) for x in between):
            continue  # "the robot won't place more than 5 blocks and the human ...": the other agent says its own
        relation = _relation(between)
        if relation is None or b.used or any(isinstance(x, Part) and x.head not in ("cell", "half", "part") for x in between):
            continue
        if a.kind == b.kind or a.id or b.id:
            r.ask("I can compare the human's blocks with the robot's; say a number for one agent, for example "
                  "'the robot places at most 4 blocks'.")
            r.claim(a, *pred.words, *between, b)
            return
        how, factor = relation
        said = (a, *pred.words, *between, b, *_tail(items, k))
        if how in ("more", "fewer") and (pred.neg or any(is_(x, C.NEG) for x in between)):
            # "must not place more blocks than the robot": at most as many; "no fewer blocks than": at least as many
            how = "at_most" if how == "more" else "at_least"
        if how in ("more", "fewer") and any(isinstance(x, Count) for x in between):
            r.ask(f"I can't plan '{r.source(*said)}' as a difference of blocks; I can plan that one agent places most "
                  "of them ('the robot places most of the blocks') or a number for one agent ('the human places at "
                  "most 3 blocks').")
            r.claim(*said)
            return
        if how == "more":
            r.add(MostRule(agent_kind=a.kind), *said)
        elif how == "fewer":
            r.add(MostRule(agent_kind=b.kind), *said)
        elif how == "at_least":
            _share(r, b.kind, 1 / (factor + 1), *said)  # A >= k B: B is at most 1/(k+1) of the blocks
        elif how == "at_most":
            _share(r, a.kind, factor / (factor + 1), *said)  # A <= B/2: A is at most a third
        else:
            _share(r, a.kind, 0.5, *said)
            _share(r, b.kind, 0.5, *said)
        return


_ARMS = ("arms", "robot arms", "robotic arms")  # a count of them before a group word: the team's arms


def _group_at(items: list[Item], k: int) -> list[Word]:
    """The words of a group phrase (lexicon GROUP_WORDS) starting at k, unclaimed ([] when none)."""
    for phrase in GROUP_WORDS:
        said = items[k:k + len(phrase)]
        if len(said) == len(phrase) and all(isinstance(w, Word) and not w.used and not w.is_mark
                                            and w.norm == p for w, p in zip(said, phrase, strict=True)):
            return [w for w in said if isinstance(w, Word)]
    return []


def _group_before(items: list[Item], n: int) -> list[Word]:
    """A group phrase before the count at n, with at most an article and a comma between ('between them, the two
    people', 'together the two arms')."""
    k = n - 1
    while k >= 0 and (is_(items[k], C.DET) or isinstance(items[k], Word) and items[k].is_mark and items[k].norm == ","):
        k -= 1
    for size in (1, 2, 3):
        start = k - size + 1
        if start >= 0 and (group := _group_at(items, start)) and len(group) == size:
            return group
    return []


_DOES = ("does", "do", "did", "'s", "places", "place", "handles", "handle", "puts", "builds", "makes")  # its verb again
_TAIL = ("does", "do", "did", "places", "handles", "handle", "puts", "builds", "makes", "'s", "number", "count", "of", "blocks", "share", "amount")


def _tail(items: list[Item], k: int) -> list[Item]:
    """What says the other agent's count after it ("double what the person does", "three times the person's number
    of blocks", "..., or more": a least count, as 'at least twice as many')."""
    out: list[Item] = []
    for x in items[k + 1:k + 1 + LOOK]:
        if isinstance(x, Word) and not x.used and (x.norm in _TAIL or x.is_mark and x.norm == ","
                                                   or x.concept is C.ATLEAST and x.value == "after"):
            out.append(x)
        elif isinstance(x, Part) and x.head == "cell" and not x.named_beyond_cells:
            out.append(x)
        else:
            break
    while out and isinstance(out[-1], Word) and out[-1].is_mark:
        out.pop()
    return out if any(isinstance(x, Word) and (x.norm in _DOES or x.concept is C.ATLEAST)
                      for x in out) else []


def _same_of_both(r: Reading, items: list[Item], i: int) -> None:
    """'robot and human the same number of blocks', 'the robot and the person place as many as each other'."""
    a, b = items[i], items[i + 2]
    tail = items[i + 3:i + 3 + LOOK]
    norms = _norms(tail)
    if not ("same" in norms or "each other" in " ".join(norms) or "equally" in norms) or a.kind == b.kind \
            or a.id or b.id:
        return
    end = max(k for k, x in enumerate(tail) if isinstance(x, Word) and x.norm in ("same", "number", "amount", "other",
                                                                                   "equally", "of")
              or isinstance(x, Part) and x.head == "cell") + 1
    said = (a, items[i + 1], b, *[x for x in tail[:end]])
    loose = _tolerance(r, said)
    if loose:
        # "the same number of blocks, give or take one": no exact split (an odd count has none), the work balanced
        r.objective["balance"] = 1.0
        r.claim(*said, *loose)
        return
    _share(r, a.kind, 0.5, *said)
    _share(r, b.kind, 0.5, *said)


def _tolerance(r: Reading, said: tuple[Item, ...]) -> list[Word]:
    """The words of a tolerance said in the same sentence as an even split ('give or take one', 'roughly the same',
    'more or less'), with the count it allows ('one', 'a block'); [] when none is said."""
    first = min(x.words[0].pos if not isinstance(x, Word) else x.pos for x in said)
    last = max(x.words[-1].pos if not isinstance(x, Word) else x.pos for x in said)
    k = first
    while k > 0 and not (r.words[k - 1].is_mark and r.words[k - 1].norm in ".;!?"):
        k -= 1
    end = last
    while end + 1 < len(r.words) and not (r.words[end + 1].is_mark and r.words[end + 1].norm in ".;!?"):
        end += 1
    for n in range(k, end + 1):
        w = r.words[n]
        if w.concept is C.FILLER and w.value == "tolerance" and not w.used:
            out = [w]
            m = n + 1
            while m < len(r.words) and m <= n + 3 and (r.words[m].concept in (C.NUMBER, C.DET) or r.words[m].value in (
                    "cell", "part")) and not r.words[m].is_mark:
                out.append(r.words[m])  # "give or take one", "give or take a block"
                m += 1
            return out
    return []
