"""Orders: "X before Y", "Y after X", "first X, then Y", "begin with X", "X goes last", "finish with
X", "then the bars from top to bottom", "once the stem is done, the foot".

Steps named one after the other make a chain, kept open across clauses ("First the stem. Then the
foot."). A chain of two parts is an order rule; a longer one, or one with a sweep ("from top to
bottom"), is a sequence rule, in which a cell shared by two steps belongs to the first: parts that
share cells make an order between the parts, not a cycle. Separate order rules that chain up
("the stem before the top bar; the top bar before the middle bar") are joined the same way.
"""

from __future__ import annotations

from planner_service.domain.spec import OrderRule, Selector, SequenceRule, SequenceStep

from .clauses import LOOK, Clause, is_, parts_at, parts_ending_at, skip
from .entities import Agent, Item, Part
from .lexicon import GOES_WORDS, C
from .reading import Reading
from .table import Example, rule
from .tokens import Word

__all__ = ["OPEN_ORDER", "close_chain", "join_orders", "order"]

OPEN_ORDER = "open order"  # a clause follows an order still open ("first the stem," ... "then the foot")

_BETWEEN = (C.MODAL, C.BE, C.PASSIVE, C.DO, C.FILLER, C.STOP, C.NEG, C.ONLY, C.END, C.BEGIN)


def _parts_before(items: list[Item], i: int) -> tuple[list[Part], list[Item]]:
    """The parts a word at i is about, looking back over 'has to be done', 'goes', 'should come'."""
    j = i - 1
    between: list[Item] = []
    stop = max(-1, i - LOOK)
    while j > stop and isinstance(items[j], Word) and not items[j].is_mark \
            and (items[j].concept in _BETWEEN or items[j].norm in GOES_WORDS) and not items[j].used:
        between.append(items[j])
        j -= 1
    if j <= stop or not isinstance(items[j], Part):
        return [], []
    # a part an agent was given may be ordered too: "the robot does the stem first"
    return parts_ending_at(items, j, reuse=True), between


def _parts_after(items: list[Item], i: int) -> tuple[list[Part], int, list[Item]]:
    if i < len(items) and isinstance(items[i], Word) and items[i].is_mark and items[i].norm == ",":
        i += 1  # "First, lay the foot": the comma after an opening order word
    # "before you start on the I", "first is top row": a subject, a verb of starting or a copula before the part
    j = i
    while j < min(len(items), i + 5) and (is_(items[j], C.DO, C.BUILD, C.PRON, C.DET, C.FILLER, C.STOP, C.WITH, C.BY,
                                               C.BEGIN, C.BE) or is_(items[j], C.PREP) and items[j].norm == "on"):
        j += 1
    between = [x for x in items[i:j] if isinstance(x, Word)]
    parts, end = parts_at(items, j)
    return parts, end, between


def _sweep_after(items: list[Item], j: int) -> Word | None:
    k = skip(items, j, C.FILLER, C.STOP, limit=2)
    return items[k] if k < len(items) and is_(items[k], C.SWEEP) else None


def _step(r: Reading, parts: list[Part], sweep: Word | None) -> SequenceStep | None:
    selector = r.selector(parts) if parts else Selector()
    if selector is None:
        return None
    return SequenceStep(selector=selector, sweep=sweep.value if sweep is not None else None)


def _steps(r: Reading, parts: list[Part], sweep: Word | None) -> list[SequenceStep]:
    """One step, or with 'in that order' one step per part named."""
    if sweep is not None and sweep.value == "as_listed" and len(parts) > 1:
        steps = [_step(r, [p], None) for p in parts]
        return [s for s in steps if s is not None] if all(steps) else []
    if sweep is not None and sweep.value == "as_listed":
        sweep = None
    step = _step(r, parts, sweep)
    return [step] if step is not None else []


def _start(r: Reading, step: SequenceStep, *items: Item | None) -> None:
    close_chain(r)
    r.chain = [step]
    r.claim(*items)
    r.chain_words = [w for x in items if x is not None for w in (x.words if not isinstance(x, Word) else [x])]


def _extend(r: Reading, step: SequenceStep, *items: Item | None) -> None:
    if r.chain and r.chain[-1] == step:
        return
    r.chain.append(step)
    r.claim(*items)
    r.chain_words += [w for x in items if x is not None for w in (x.words if not isinstance(x, Word) else [x])]


def close_chain(r: Reading) -> None:
    """The open chain as rules: one step, first; two, an order; more (or sweeps), a sequence."""
    chain, words = r.chain, r.chain_words
    r.chain, r.chain_words = [], []
    if not chain:
        return
    source = r.source(*words)
    if len(chain) == 1 and chain[0].sweep is None:
        rule_ = OrderRule(first=chain[0].selector)
    elif len(chain) == 2 and not any(s.sweep for s in chain):
        rule_ = OrderRule(first=chain[0].selector, then=chain[1].selector)
    else:
        rule_ = SequenceRule(steps=chain)
    r.add(rule_, source=source)


def _last(r: Reading, parts: list[Part], *items: Item | None) -> None:
    if r.chain:
        step = _step(r, parts, None)
        if step is not None:
            _extend(r, step, *parts, *items)
        return
    selector = r.selector(parts)
    if selector is not None:
        r.add(OrderRule(first=selector.model_copy(update={"negate": not selector.negate}), then=selector),
              *parts, *items)


@rule("order", "order", "X before Y, X has to be done before Y, Y after X, first X then Y, begin with X, X first, "
      "X goes last, finish with X, once X is done Y, then the bars from top to bottom, build it from the bottom up, "
      "don't start Y until X is finished, Y must not come before X, the robot does the stem first (an agent's part "
      "ordered too), the corners go in before anything else, X → Y",
      "every cell of the first part (but not the second) is placed before any cell of the second (but not the "
      "first), and negated ('don't start Y until X is done') the other way round; 'first' and 'last' set a part "
      "against all the others. Three steps or more, a sweep ('from top to "
      "bottom', 'in that order') or order rules that chain up make a sequence, in which a cell shared by several "
      "steps belongs to the first: parts that share cells make an order between the parts, not a cycle",
      Example("Build a T. Place the top bar before the stem.", ("build the letter T", "the top bar before the stem")),
      Example("Build a T; the stem has to be done after the top bar", ("build the letter T", "the top bar before the stem")),
      Example("Build an L, starting with the vertical stroke", ("build the letter L", "the vertical strokes first")),
      Example("Build a T, first the top bar, then the stem", ("build the letter T", "the top bar before the stem")),
      Example("Build an L, stem → foot", ("build the letter L", "the stem before the bottom bar")),
      Example("Build an L, the corners go last", ("build the letter L", "the corners last")),
      Example("Build an L and finish with the bottom row", ("build the letter L", "the bottom row last")),
      Example("Build an E: first the stem, then the bars from top to bottom",
              ("build the letter E", "in order: the stem, then the horizontal strokes top to bottom")),
      Example("Build an H from the bottom up", ("build the letter H", "in order: everything bottom to top")),
      Example("Build an E: the top, middle and bottom bars in that order",
              ("build the letter E", "in order: the top bar, then the middle bar, then the bottom bar")),
      Example("Build an E; the stem before the top bar; the top bar before the middle bar",
              ("build the letter E", "in order: the stem, then the top bar, then the middle bar")),
      Example("Build a T; once the top bar is done, place the stem", ("build the letter T", "the top bar before the stem")),
      Example("Build an L; don't start the foot until the stem is finished",
              ("build the letter L", "the stem before the bottom bar")),
      Example("Build an L; the foot must not come before the stem", ("build the letter L", "the stem before the bottom bar")),
      Example("Build an L. Before anything else, lay down the bottom row.", ("build the letter L", "the bottom row first")),
      Example("Build an L. Finally, the stem.", ("build the letter L", "the stem last")),
      Example("Build an L and leave the foot for the very end.", ("build the letter L", "the bottom bar last")),
      Example("Make C. First is top row, last is bottom row.", ("build the letter C", "the top row before the bottom row")),
      Example("Spell HI and finish the H before you start on the I", ("build the word HI", "letter 1 before letter 2")),
      Example("Build an L; the robot does the stem first", ("build the letter L", "the robot places the stem", "the stem first")),
      Example("Build an L; the corner blocks go in before anything else", ("build the letter L", "the corners first")),
      Example("Build the letter E. First the vertical bar, then the top and bottom bars.",
              ("build the letter E", "the vertical strokes before the top bar and the bottom bar")),
      priority=110, needs=(C.BEFORE, C.AFTER, C.ONCE, C.FIRST, C.BEGIN, C.THEN, C.LAST, C.END, C.SWEEP, C.FROM,
                           OPEN_ORDER))
def order(clause: Clause, r: Reading) -> None:
    items = clause.items
    if r.pending_after is not None:
        parts, _, between = _parts_after(items, 0)
        if parts:
            first = r.selector(r.pending_after)
            then = r.selector(parts)
            if first is not None and then is not None:
                r.add(OrderRule(first=first, then=then), *r.pending_after, *between, *parts)
        r.pending_after = None
    leading = skip(items, 0, C.FILLER, C.STOP, C.AND)
    for i, item in enumerate(items):
        if not isinstance(item, Word) or item.used:
            continue
        c = item.concept
        if c in (C.BEFORE, C.AFTER):
            _before_after(r, items, i, leading)
        elif c is C.ONCE:
            parts, end, between = _parts_after(items, i + 1)
            done = [x for x in items[end:end + 3] if is_(x, C.BE, C.PASSIVE, C.END, C.MODAL)
                    or (isinstance(x, Part) and x.all and not x.named)]  # "is done", "is complete"
            before, before_words = _parts_before(items, i)
            if parts and i == leading:
                r.pending_after = parts  # "once the stem is done, the foot"
                r.claim(item, *between, *parts, *done)
            elif parts and before:
                # "place the foot (only) once the stem is complete"
                first, then = r.selector(parts), r.selector(before)
                if first is not None and then is not None:
                    r.add(OrderRule(first=first, then=then), *before, *before_words, item, *between, *parts, *done)
        elif c in (C.FIRST, C.BEGIN) and not (c is C.BEGIN and _negated_at(items, i)):
            _first(r, items, i)  # "don't start the foot until ...": not a beginning, an order
        elif c is C.THEN or (c is C.LAST and r.chain and item.norm in ("finally", "lastly")):
            _then(r, items, i)
        elif c is C.ORDINAL and isinstance(item.value, int) and item.value >= 1 and r.chain:
            parts, between = _parts_before(items, i)  # "the stem first and the foot second"
            step = _step(r, parts, None) if parts else None
            if step is not None:
                _extend(r, step, *parts, *between, item)
        elif c in (C.LAST, C.END):
            _ending(r, items, i)
        elif c is C.SWEEP:
            _sweep(r, items, i)
        elif c is C.FROM:
            _from_end(r, items, i)
    if r.chain and not _mentions_order(items):
        close_chain(r)


def _mentions_order(items: list[Item]) -> bool:
    return any(isinstance(x, Word) and x.used and (x.concept in (C.FIRST, C.THEN, C.BEGIN, C.SWEEP)
                                                   or x.concept is C.AFTER and x.norm == "after") for x in items)


_LEAD = (C.NEG, C.DO, C.BEGIN, C.MODAL, C.FILLER, C.STOP, C.BE)


def _negated_at(items: list[Item], i: int) -> list[Item]:
    """The negation and verbs before i ("don't start", "never place", "do not begin with"), or []."""
    out: list[Item] = []
    j = i - 1
    while j >= max(0, i - 4) and isinstance(items[j], Word) and not items[j].is_mark and not items[j].used \
            and items[j].concept in _LEAD:
        out.append(items[j])
        j -= 1
    return out[::-1] if any(is_(x, C.NEG) for x in out) else []


def _before_after(r: Reading, items: list[Item], i: int, leading: int) -> None:
    """X before Y, Y after X; negated, the other way round: "don't start the foot until the stem is
    finished", "the foot must not come before the stem" (an 'until' says nothing without a negation)."""
    word = items[i]
    left, between = _parts_before(items, i)
    at = next((k for k in range(i - 1, max(-1, i - 6 * LOOK), -1) if items[k] is left[0]), None) if left else None
    lead = _negated_at(items, at) if at is not None else []  # (a bounded look back: linear in the clause)
    k = at - 1 if at is not None else -1
    while k >= 0 and k >= (at or 0) - 5 and isinstance(items[k], Word) and not items[k].used \
            and items[k].concept in _LEAD:
        k -= 1
    # "the robot must not place the foot before the stem": an order for everyone holds for that agent too
    subject = [items[k]] if lead and k >= 0 and isinstance(items[k], Agent) and not items[k].used else []
    negated = bool(lead) or any(is_(x, C.NEG) for x in between)
    # "finish the H before ...": the verb of the first part
    verb = [items[at - 1]] if at and not lead and is_(items[at - 1], C.END) else []
    if word.norm == "until" and not negated:
        return
    if word.concept is C.AFTER and word.norm in ("afterwards", "afterward", "later", "after") and _postfix(r, items, i):
        return
    nxt = items[i + 1] if i + 1 < len(items) else None
    if word.norm == "after" and r.chain and is_(nxt, C.PRON, C.DET) and nxt.norm in ("it", "that", "this", "them"):
        right, _, after_words = _parts_after(items, i + 2)  # "after it the bars": the next step of the order
        step = _step(r, right, None) if right else None
        if step is not None:
            _extend(r, step, word, nxt, *after_words, *right)
        return
    j = i + 1
    if word.norm.startswith("wait"):  # "the stem waits for the top bar", "must wait until the bar is done"
        while j < len(items) and isinstance(items[j], Word) and items[j].norm in ("for", "until", "till") and j < i + 3:
            j += 1
    right, end, after_words = _parts_after(items, j)
    # "... until the top bar is done": the words that only say the part is finished
    tail = [x for x in items[end:end + 3] if is_(x, C.BE, C.PASSIVE, C.END, C.BEGIN, C.MODAL)
            or (isinstance(x, Part) and x.all and not x.named)]  # "is done", "is complete"
    after_words = [*items[i + 1:j], *after_words, *tail]
    if left and right:
        a, b = r.selector(left), r.selector(right)
        if a is not None and b is not None:
            first, then = (a, b) if (word.concept is C.BEFORE) != negated else (b, a)
            r.add(OrderRule(first=first, then=then), *subject, *verb, *lead, *left, *between, word, *after_words,
                  *right)
    elif right and word.concept is C.AFTER and (i == leading or _joined_on(items, i)) and r.chain \
            and word.norm in ("after", "afterwards"):
        # "first the long part, after the short part", "begin with the stem and after the foot": the next step
        step = _step(r, right, None)
        if step is not None:
            _extend(r, step, *([items[i - 1]] if i != leading else []), word, *after_words, *right)
    elif right and word.concept is C.AFTER and i == leading:
        r.pending_after = right  # "After the stem, the foot": the next clause says what follows
        r.claim(word, *after_words, *right)


def _joined_on(items: list[Item], i: int) -> bool:
    """'... and after the foot': the word at i follows an 'and' that joins it to the order said before it."""
    return i > 0 and is_(items[i - 1], C.AND) and not items[i - 1].is_mark and not items[i - 1].used


def _first(r: Reading, items: list[Item], i: int) -> None:
    word = items[i]
    j = i + 1
    assigned: list[Part] = []
    if word.concept is C.BEGIN:
        if i > 0 and is_(items[i - 1], C.WORD):
            return  # "my son's name starts with a K": what a name is like, a story, not an order
        j = skip(items, j, C.FILLER, C.STOP, limit=2)
        if j < len(items) and (is_(items[j], C.WITH, C.BY, C.FROM) or (is_(items[j], C.PREP) and items[j].norm == "at")):
            j += 1
        elif not (j < len(items) and isinstance(items[j], Part)):
            return
    elif j < len(items) and isinstance(items[j], Agent):
        # "first the robot does the top line, after the rest": the part the agent does is the first step (who does
        # it is the assignment's)
        k = j + 1
        while k < min(len(items), j + 4) and isinstance(items[k], Word) and not items[k].is_mark \
                and items[k].concept in (C.MODAL, C.DO, C.BE, C.ONLY, C.FILLER):
            k += 1  # (the verb the assignment read is used by it: still the verb here)
        if k > j + 1 and k < len(items) and isinstance(items[k], Part):
            assigned = parts_ending_at(items, k, reuse=True)  # (read by the assignment too)
    parts, end, between = (assigned, k + 1, []) if assigned else _parts_after(items, j)
    words: list[Item] = [word, *items[i + 1:j], *between]
    if not parts:
        parts, between = _parts_before(items, i)
        words = [word, *between]
    if not parts:
        return
    steps = _steps(r, parts, _sweep_after(items, end))
    if steps:
        _start(r, steps[0], *words, *parts, _sweep_after(items, end))
        for step in steps[1:]:
            _extend(r, step)


def _postfix(r: Reading, items: list[Item], i: int) -> bool:
    """'stem first, top bar after that', 'the foot later', 'the rest afterwards': the next step of an open
    order, said after its part at the end of the statement."""
    if not r.chain or any(not (isinstance(x, Word) and (x.is_mark or x.concept in (C.FILLER, C.STOP)))
                          for x in items[i + 1:]):
        return False
    parts, between = _parts_before(items, i)
    step = _step(r, parts, None) if parts else None
    if step is None:
        return False
    _extend(r, step, *parts, *between, items[i])
    return True


def _then(r: Reading, items: list[Item], i: int) -> None:
    word = items[i]
    parts, end, between = _parts_after(items, i + 1)
    sweep = _sweep_after(items, end)
    if not parts and sweep is None:
        _postfix(r, items, i)
        return
    if not r.chain:
        left, left_between = _parts_before(items, i)
        if not left and r.previous_parts:
            left, left_between = r.previous_parts, []  # "the top bar, then the stem": the clause before
        if left:
            previous = _step(r, left, None)
        elif r.mentioned:
            previous = SequenceStep(selector=r.mentioned[-1])
        elif sweep is not None and sweep.value != "as_listed":
            # "then the bars from top to bottom" with nothing before: the sweep alone orders
            steps = _steps(r, parts, sweep)
            if steps:
                _start(r, steps[0], word, *between, *parts, sweep)
            return
        else:
            return
        if previous is None:
            return
        _start(r, previous, *left, *left_between)
    steps = _steps(r, parts, sweep)
    for k, step in enumerate(steps):
        _extend(r, step, *((word, *between, *parts, sweep) if k == 0 else ()))


def _ending(r: Reading, items: list[Item], i: int) -> None:
    word = items[i]
    if word.concept is C.END:
        j = skip(items, i + 1, C.FILLER, C.STOP, limit=2)
        if j < len(items) and is_(items[j], C.WITH, C.BY):
            parts, _, between = _parts_after(items, j + 1)
            if parts:
                _last(r, parts, word, items[j], *between)
                return
        if word.norm != "end":
            return  # "finish", "complete": a verb; "the end" is a time, as 'last' is
    parts, between = _parts_before(items, i)
    if parts:
        _last(r, parts, *between, word)
        return
    if i == skip(items, 0, C.FILLER, C.STOP, C.AND) and word.concept is C.LAST:
        parts, _, between = _parts_after(items, i + 1)  # "Finally, the stem", "Last of all, lay the foot"
        if parts:
            _last(r, parts, word, *between)
            return
    # "leave the stem for last", "save the foot for the very end", "the corners at the end"
    k = i - 1
    while k > 0 and is_(items[k], C.DET, C.FILLER) and i - k <= 3:
        k -= 1
    if k > 0 and k < i and isinstance(items[k], Word) and (items[k].norm in ("for", "until", "till")
                                                           or items[k].norm == "at" and word.concept is C.END):
        parts, between = _parts_before(items, k)
        verb = [x for x in items[max(0, k - LOOK):k] if is_(x, C.GIVE, C.KEEP) or is_(x, C.UNKNOWN)
                and x.norm in ("save", "saving", "saves", "reserve", "hold")]
        if parts:
            _last(r, parts, *between, *verb, *items[k:i], word)


def _sweep(r: Reading, items: list[Item], i: int) -> None:
    word = items[i]
    if word.used:
        return
    if word.value == "as_listed":
        # "the top, middle and bottom bars in that order": each named part is a step
        parts, between = _parts_before(items, i)
        steps = _steps(r, parts, word) if len(parts) > 1 else []
        for k, step in enumerate(steps):
            if k == 0 and not r.chain:
                _start(r, step, *parts, *between, word)
            else:
                _extend(r, step, *((*parts, *between, word) if k == 0 else ()))
        return
    parts, between = _parts_before(items, i)
    # "row by row from the top": the start says the direction
    j = skip(items, i + 1, C.FILLER, C.STOP, limit=2)
    if j + 1 < len(items) and is_(items[j], C.FROM, C.BEGIN) and isinstance(items[j + 1], Part) \
            and items[j + 1].pos and items[j + 1].head in (None, "part"):  # "from the top (one)"
        start = items[j + 1].pos[0]
        direction = {"top": "top_to_bottom", "bottom": "bottom_to_top", "left": "left_to_right",
                     "right": "right_to_left"}.get(start)
        if direction is not None:
            word.value = direction
            between = [*between, items[j], items[j + 1]]
    if not parts and r.chain and r.chain[-1].sweep is None and r.chain[-1].selector != Selector():
        # "after it the bars, going down from the top one": the step just said, swept
        r.chain[-1] = r.chain[-1].model_copy(update={"sweep": word.value})
        r.claim(*between, word)
        return
    step = _step(r, parts, word)
    if step is None:
        return
    if r.chain:
        _extend(r, step, *parts, *between, word)
    else:
        r.add(SequenceRule(steps=[step]), *parts, *between, word)


_UPWARDS = {"up": ("bottom", "bottom_to_top"), "upwards": ("bottom", "bottom_to_top"),
            "down": ("top", "top_to_bottom"), "downwards": ("top", "top_to_bottom")}


def _from_end(r: Reading, items: list[Item], i: int) -> None:
    """'from the bottom of the stem up', 'from the top of the E down': a part (or the glyph) swept from one
    end to the other."""
    end = items[i + 1] if i + 1 < len(items) else None
    if not (isinstance(end, Part) and not end.used and len(end.pos) == 1 and end.head in (None, "part")):
        return
    k = i + 2
    of = [items[k]] if k < len(items) and is_(items[k], C.OF) else []
    what = items[k + 1] if of and k + 1 < len(items) and isinstance(items[k + 1], Part) else None
    k += 2 if what is not None else 0
    way = items[k] if k < len(items) and isinstance(items[k], Word) and not items[k].used else None
    if way is None or way.norm not in _UPWARDS or _UPWARDS[way.norm][0] != end.pos[0]:
        return
    sweep = Word(way.text, way.norm, C.SWEEP, _UPWARDS[way.norm][1])
    step = _step(r, [what] if what is not None else [], sweep)
    if step is None:
        return
    words = [items[i], end, *of, *([what] if what is not None else []), way]
    if r.chain:
        _extend(r, step, *words)
    else:
        _start(r, step, *words)


def join_orders(r: Reading) -> None:
    """Order rules that chain up (A before B, B before C) become one sequence A, B, C."""
    orders = [x for x in r.rules if isinstance(x, OrderRule) and x.then is not None and not x.first.negate]
    by_first = {}
    for o in orders:
        by_first.setdefault(o.first.model_dump_json(), []).append(o)
    thens = {o.then.model_dump_json() for o in orders}
    merged_any = False
    for start in orders:
        if start.first.model_dump_json() in thens:
            continue
        chain = [start]
        seen = {start.first.model_dump_json()}
        while len(chain) < 16:
            nxt = by_first.get(chain[-1].then.model_dump_json(), [])
            if len(nxt) != 1 or nxt[0].then.model_dump_json() in seen:
                break
            seen.add(chain[-1].then.model_dump_json())
            chain.append(nxt[0])
        if len(chain) > 1:
            steps = [SequenceStep(selector=chain[0].first)] + [SequenceStep(selector=o.then) for o in chain]
            source = "; ".join(o.source for o in chain if o.source)
            gone = {id(o) for o in chain}
            r.rules = [x for x in r.rules if id(x) not in gone]
            r.rules.append(SequenceRule(steps=steps, source=source or None))
            merged_any = True
    del merged_any
