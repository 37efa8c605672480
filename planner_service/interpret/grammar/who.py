"""Who does what: the team, one kind of agent for everything, parts for an agent, parts an agent
must not touch, limits on how many blocks an agent places, and who does most of the work."""

from __future__ import annotations

from dataclasses import dataclass, field

from planner_service.domain.spec import AssignRule, MaxBlocksRule, MinBlocksRule, MostRule, Selector, ShareRule

from .clauses import LABEL_MARKS, LOOK, Clause, Predicate, is_, is_part_label, parts_at, predicate, skip
from .entities import Agent, Count, GlyphRef, Item, Part
from .lexicon import (
    AGENT_NOUNS,
    EACH_WORDS,
    EXACTLY,
    GOES_TO,
    JOB_NOUNS,
    KEEP_TO,
    NOBODY,
    PART_PRONOUNS,
    PASSIVE_AUX,
    PER_AGENT,
    STAY_WORDS,
    TOGETHER_WORDS,
    WHO_LABELS,
    WORK_VERBS,
    C,
)
from .reading import Reading
from .table import Example, rule
from .tokens import Word

__all__ = ["assign", "exclusion", "limit", "most", "only_kind", "team"]

_OTHER = {"human": "manipulator", "manipulator": "human"}


def _other(agent: Agent) -> dict | None:
    return {"agent_kind": _OTHER[agent.kind]} if agent.id is None and agent.kind else None


def _whole(r: Reading, agent: Agent, *items: Item | None) -> None:
    r.add(AssignRule(**agent.who(), selector=Selector(), mode="only"), agent, *items)


def _not_at_all(r: Reading, agent: Agent, *items: Item | None) -> None:
    """The agent places nothing: the other kind does everything (an agent id: that one never)."""
    other = _other(agent)
    if other is not None:
        r.add(AssignRule(**other, selector=Selector(), mode="only"), agent, *items)
    else:
        r.add(AssignRule(**agent.who(), selector=Selector(), mode="never"), agent, *items)


@rule("team", "objective", "with N robots and M people, using two arms; the two people build it (together)",
      "the mission needs that team; the world must have it (extra agents stay idle); counted as who builds ('could the "
      "two people build an O together?'), that kind places every block, and 'together' or 'as a team' says each takes "
      "part (the workload-balance term)",
      Example("Build a U with two robots and one person", ("build the letter U", "with 1 person and 2 arms")),
      Example("Make an L using 2 arms", ("build the letter L", "with 2 arms")),
      Example("Build a U with the two robots only", ("build the letter U", "only the robot places blocks", "with 2 arms")),
      Example("Could the two people build an O together?", ("build the letter O", "only the human places blocks",
                                                            "balance the work", "with 2 people")),
      priority=20, needs=(Count,))
def team(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Count) and item.noun in ("human", "manipulator") and not item.used:
            if not r.number(item.value, "team", r.source(item)):
                item.claim()
                continue
            r.team[item.noun] = int(item.value)
            before = items[i - 1] if i > 0 else None
            after = items[i + 1] if i + 1 < len(items) else None
            if is_(after, C.ONLY) and after.norm in ("only", "alone") and not after.used:
                # "with the two robots only": that kind places every block
                r.add(AssignRule(agent_kind=item.noun, selector=Selector(), mode="only"), after)
            elif (only := _only_the(items, i)) is not None:
                # "using only the two robots", "with just the two people": that kind places every block ('only one
                # person' counts the team)
                r.add(AssignRule(agent_kind=item.noun, selector=Selector(), mode="only"), *only)
            led = is_(before, C.WITH, C.USE) or is_(before, C.DET) and i > 1 and is_(items[i - 2], C.WITH, C.USE)
            if not led and (builds := _counted_subject(items, i)) is not None:
                _counted_builders(r, items, i, builds)
                continue
            r.claim(item, before if is_(before, C.WITH, C.USE, C.ONLY) else None)
            joint = items[i + 1] if i + 1 < len(items) else None
            other = items[i + 2] if i + 2 < len(items) else None
            if is_(joint, C.AND) and isinstance(other, Agent) and not other.used and other.kind != item.noun \
                    and other.id is None and not other.me:
                if item.words[0].norm in ("both", "all"):
                    # "with both arms and the person": every agent named takes part (the workload-balance term)
                    r.team.setdefault(other.kind, 1)
                    r.objective["balance"] = 1.0
                    r.claim(joint, other)
                elif led:
                    # "with the three robots and the person": the team, one of the kind named without a count
                    r.team.setdefault(other.kind, 1)
                    r.claim(joint, other, *items[max(0, i - 2):i])
            elif (first := _agent_before(items, i)) is not None and first.kind != item.noun:
                # "with the person and the three robots"
                r.team.setdefault(first.kind, 1)
                r.claim(*items[max(0, _index(items, first) - 2):i])


def _counted_subject(items: list[Item], i: int) -> list[Item] | None:
    """'Could the two people build an O', 'the two robots should build the U together', 'let both arms make an H': the
    count of agents at i is the subject of a building verb (after up to two modal or joint words, or 'to'): the words
    between (None: it is no subject)."""
    between: list[Item] = []
    j = i + 1
    if j + 1 < len(items) and is_(items[j], C.AND) and isinstance(items[j + 1], Agent):
        j += 2  # "the two humans and the robot build an L together"
    for x in items[j:j + 3]:
        if isinstance(x, Word) and x.concept in (C.BUILD, C.SPELL):
            return between
        if not (isinstance(x, Word) and (x.concept in (C.MODAL, C.NEG) or x.norm in TOGETHER_WORDS or x.norm == "to")):
            return None
        between.append(x)
    return None


def _counted_builders(r: Reading, items: list[Item], i: int, between: list[Item]) -> None:
    """The agents counted at i build the glyph: with another kind joined by 'and', both kinds are the team; alone,
    that kind places every block; 'together', 'as a team', 'both', 'jointly' say every agent takes part (the
    workload-balance term)."""
    count: Count = items[i]  # type: ignore[assignment]
    joined = items[i + 2] if i + 2 < len(items) and is_(items[i + 1], C.AND) and isinstance(items[i + 2], Agent) \
        else None
    word = [x for x in [*between, *items[i + 3:]] if isinstance(x, Word) and not x.used and x.norm in TOGETHER_WORDS]
    for k, x in enumerate(items[:-2]):  # "as a team"
        if is_(x, C.STOP) and x.norm == "as" and is_(items[k + 1], C.DET) and isinstance(items[k + 2], Word) \
                and items[k + 2].concept is C.TEAM and not items[k + 2].used:
            word += items[k:k + 3]
    if any(is_(x, C.NEG) for x in between):
        # "the two people should not build the O": the other kind builds it
        if joined is None and count.noun in ("human", "manipulator"):
            other = "manipulator" if count.noun == "human" else "human"
            r.add(AssignRule(agent_kind=other, selector=Selector(), mode="only"), count, *between)
        return
    if isinstance(joined, Agent) and joined.kind and joined.kind != count.noun and joined.id is None:
        r.team.setdefault(joined.kind, 1)  # "the two humans and the robot build an L": the team, all of it
        r.claim(count, items[i + 1], joined, *between)
    else:
        # "Could the two people build an O": they build it, that kind places every block
        r.add(AssignRule(agent_kind=count.noun, selector=Selector(), mode="only"), count, *between)
    if word or count.words[0].norm in ("both", "all"):
        r.objective["balance"] = 1.0
        r.claim(*word)


def _index(items: list[Item], x: Item) -> int:
    return next(k for k, y in enumerate(items) if y is x)


def _agent_before(items: list[Item], i: int) -> Agent | None:
    """'with the person and (the) three robots': an agent with no count named before the team's count at i, after
    'with' or 'using', joined to it by 'and'; None if none."""
    k = i - 1
    if k >= 0 and is_(items[k], C.DET):
        k -= 1
    if not (k >= 1 and is_(items[k], C.AND)):
        return None
    agent = items[k - 1]
    if not (isinstance(agent, Agent) and not agent.used and agent.kind and agent.id is None and not agent.me):
        return None
    j = k - 2
    if j >= 0 and is_(items[j], C.DET):
        j -= 1
    return agent if j >= 0 and is_(items[j], C.WITH, C.USE) else None


def _only_the(items: list[Item], i: int) -> list[Item] | None:
    """'only the two robots' before the team's count at i: the words that say it (with 'using' or 'with' before)."""
    k = i - 1
    the = items[k] if k >= 0 and is_(items[k], C.DET) and items[k].norm == "the" else None
    k -= 1 if the is not None else 0
    only = items[k] if k >= 0 and is_(items[k], C.ONLY) and items[k].norm in ("only", "just", "solely") else None
    if the is None or only is None or only.used:
        return None
    lead = items[k - 1] if k > 0 and is_(items[k - 1], C.WITH, C.USE) else None
    return [x for x in (lead, only, the) if x is not None]


@rule("with-the-only", "who", "with the robot, using the arm, when the rules already give that kind every block "
      "(an agent said to be out today, 'only the robot')",
      "nothing more: the words say again who builds (alone, 'build a 7 with the robot' is asked: only the robot, or "
      "with its help?)",
      Example("Nobody's at the table this morning, build a 7 with the robot",
              ("build the digit 7", "only the robot places blocks")),
      Example("The person is off sick today. Make an L using the arm", ("build the letter L", "only the robot places blocks")),
      priority=155, needs=(Agent,))
def with_the_only(clause: Clause, r: Reading) -> None:
    items = clause.items
    for k, x in enumerate(items[:-1]):
        agent = items[k + 1]
        if is_(x, C.WITH, C.USE) and isinstance(agent, Agent) and not agent.used and agent.id is None and any(
                isinstance(rule, AssignRule) and rule.mode == "only" and rule.selector == Selector()
                and rule.agent_kind == agent.kind and rule.agent is None for rule in r.rules):
            r.claim(x, agent)


@rule("who-label", "who", "who: person, agent: robot, worker - the arm, done by: human (a form's label for who "
      "builds, then one agent alone)",
      "every block is placed by that kind (or agent)",
      Example("goal: U | who: person", ("build the letter U", "only the human places blocks")),
      Example("T\nagent: the robot", ("build the letter T", "only the robot places blocks")),
      priority=85, needs=(Agent,))
def who_label(clause: Clause, r: Reading) -> None:
    said = [x for x in clause.items if not (isinstance(x, Word) and (x.is_mark or x.concept is C.FILLER))]
    if len(said) != 1 or not isinstance(said[0], Agent) or said[0].used:
        return  # the label's agent stands alone in its statement (a form's field)
    agent = said[0]
    k = agent.words[0].pos - 1
    mark = r.words[k] if k >= 1 else None
    label = r.words[k - 1] if k >= 1 else None
    if mark is None or label is None or not mark.is_mark or mark.norm not in LABEL_MARKS \
            or label.norm not in WHO_LABELS:
        return
    label.used = mark.used = True
    r.add(AssignRule(**agent.who(), selector=Selector(), mode="only"), agent, label, mark,
          source=r.source(label, agent))


@rule("only-kind", "who", "only the robot, the robot alone, robot only, by hand, without the human, "
      "no human involvement, the robot does everything, the robot builds the L, the arm stays out of it, keep the "
      "robot out of this one",
      "every block is placed by that kind (or agent)",
      Example("Build the letter E using only the robot", ("build the letter E", "only the robot places blocks")),
      Example("Build an E, robot arm only", ("build the letter E", "only the robot places blocks")),
      Example("Build an F by hand", ("build the letter F", "only the human places blocks")),
      Example("Build an H with no human involvement", ("build the letter H", "only the robot places blocks")),
      Example("make an E without the robot", ("build the letter E", "only the human places blocks")),
      Example("The robot should build an L by itself", ("build the letter L", "only the robot places blocks")),
      Example("Build a T and let the person do everything", ("build the letter T", "only the human places blocks")),
      Example("Build an L; the robot should not do anything", ("build the letter L", "only the human places blocks")),
      Example("have the robot handle the whole L", ("build the letter L", "only the robot places blocks")),
      Example("Build an L; the human just watches", ("build the letter L", "only the robot places blocks")),
      Example("I'd like one T, built by the robot only", ("build the letter T", "only the robot places blocks")),
      Example("A T made by the person", ("build the letter T", "only the human places blocks")),
      Example("The human shouldn't place a single block. Build an X.", ("build the letter X",
                                                                        "only the robot places blocks")),
      Example("Only the people build the O, the arm stays out of it", ("build the letter O",
                                                                      "only the human places blocks")),
      Example("Build an L; keep the robot out of it", ("build the letter L", "only the human places blocks")),
      Example("okay build an L and I don't want the human involved at all", ("build the letter L",
                                                                           "only the robot places blocks")),
      Example("have the person handle the number 7 alone", ("build the digit 7", "only the human places blocks")),
      Example("The arm is being serviced this afternoon, so build an H without it.",
              ("build the letter H", "only the human places blocks"), ignored=(), read_as={"it": "the arm"}),
      Example("Build an L without it.", asks="Who do you mean by 'it'"),
      priority=90, needs=(Agent,))
def only_kind(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Agent) and not item.used:
            said = _Said(items, i, item)
            any(form(said, r) for form in _ONE_KIND)  # the first form the words take says it


@dataclass
class _Said:
    """An agent of a clause and the words around it, as the forms of 'one kind does everything' read them."""

    items: list[Item]
    i: int
    agent: Agent
    before: Item | None = field(init=False)
    pred: Predicate = field(init=False)
    after: Item | None = field(init=False)
    lead: list[Item] = field(init=False)

    def __post_init__(self) -> None:
        items, i = self.items, self.i
        self.before = items[i - 1] if i > 0 else None
        self.pred = predicate(items, i + 1, (C.DO, C.BUILD, C.USE, C.HELP))
        self.after = items[self.pred.end] if self.pred.end < len(items) else None
        self.lead = _only_before(items, i) or _let_before(items, i)

    @property
    def acts(self) -> bool:
        """A verb of doing or building after the agent ("does", "builds", "places")."""
        return self.pred.verb is not None and self.pred.verb.concept in (C.DO, C.BUILD)


def _by_hand(s: _Said, r: Reading) -> bool:
    """'by hand', 'manually'."""
    if s.agent.by_hand:
        _whole(r, s.agent)
    return s.agent.by_hand


def _idle(s: _Said, r: Reading) -> bool:
    """'the human just watches (the robot)': the other kind places every block."""
    idle = predicate(s.items, s.i + 1, (C.IDLE,))
    if idle.verb is None or idle.neg:
        return False
    watched = s.items[idle.end] if idle.end < len(s.items) else None
    seen = [watched] if isinstance(watched, Agent) and not watched.used and watched.kind != s.agent.kind else []
    _not_at_all(r, s.agent, *idle.words, *seen)
    return True


def _stays_out(s: _Said, r: Reading) -> bool:
    """'the arm stays out of it', 'keep the robot out of this one': the other kind does everything."""
    stays = predicate(s.items, s.i + 1, (C.KEEP,))
    out = _out_of_it(s.items, stays.end) if stays.verb is not None and not stays.neg else []
    if out or is_(s.before, C.KEEP) and (out := _out_of_it(s.items, s.i + 1)):
        _not_at_all(r, s.agent, *(stays.words if stays.verb is not None else [s.before]), *out)
        return True
    return False


def _without(s: _Said, r: Reading) -> bool:
    """'without the robot', 'no human involvement', 'with no help from the arm'."""
    without = _without_before(s.items, s.i)
    if without:
        _not_at_all(r, s.agent, *without, *_help_words(s.items, s.i + 1))
    return bool(without)


def _not_used(s: _Said, r: Reading) -> bool:
    """'don't use the robot'."""
    if is_(s.before, C.USE) and s.i > 1 and is_(s.items[s.i - 2], C.NEG):
        _not_at_all(r, s.agent, s.items[s.i - 2], s.before)
        return True
    return False


def _not_wanted(s: _Said, r: Reading) -> bool:
    """'I don't want the human involved (at all)'."""
    unwanted = _unwanted(s.items, s.i)
    if unwanted:
        _not_at_all(r, s.agent, *unwanted)
    return bool(unwanted)


def _by_the_agent(s: _Said, r: Reading) -> bool:
    """'a T built by the robot', 'make an L by the person'."""
    by_goal = _built_by(s.items, s.i)
    if by_goal:
        _whole(r, s.agent, *by_goal, *_alone_after(s.items, s.i + 1))
    return bool(by_goal)


def _left_out(s: _Said, r: Reading) -> bool:
    """'leave the robot out'."""
    nxt = s.items[s.i + 1] if s.i + 1 < len(s.items) else None
    if is_(nxt, C.AWAY) and is_(s.before, C.GIVE):
        _not_at_all(r, s.agent, s.before, nxt)
        return True
    return False


def _builds_the_goal(s: _Said, r: Reading) -> bool:
    """'the robot should build an L', 'let the robot build an L': the subject of the goal's verb."""
    if _subject_of_goal(s.pred):
        _whole(r, s.agent, *s.lead, *s.pred.words, *_alone_after(s.items, s.pred.end))
        return True
    return False


def _does_not_do_anything(s: _Said, r: Reading) -> bool:
    """'the robot should not do anything'."""
    if s.pred.verb is not None and s.pred.neg and _everything(s.after):
        _not_at_all(r, s.agent, *s.pred.words, s.after)
        return True
    return False


def _nothing_but(s: _Said, r: Reading) -> bool:
    """'places nothing but the top bar': an assignment of that part alone, which assign reads."""
    k = s.pred.end + 1
    return s.pred.verb is not None and is_(s.after, C.NEG) and s.after.norm in ("nothing", "none") \
        and k < len(s.items) and isinstance(s.items[k], Word) and s.items[k].norm in ("but", "except", "besides")


def _does_nothing(s: _Said, r: Reading) -> bool:
    """'the robot does nothing', 'places none (of the blocks)'; 'none of the corners' is an exclusion."""
    if not (s.acts and is_(s.after, C.NEG) and s.after.norm in ("nothing", "none")):
        return False
    end = s.pred.end
    of = s.items[end + 1:end + 3]
    tail = of if len(of) == 2 and is_(of[0], C.OF) and _blocks(of[1]) else []
    if len(of) == 2 and is_(of[0], C.OF) and isinstance(of[1], Part) and not tail:
        _never_after(r, s.items, end + 2, s.agent, [*s.pred.words, s.after, of[0]])
    else:
        _not_at_all(r, s.agent, *s.lead, *s.pred.words, s.after, *tail)
    return True


def _does_everything(s: _Said, r: Reading) -> bool:
    """'let the person do everything'; 'don't let the human do anything' is the other kind's."""
    if not (s.acts and _everything(s.after) and not is_(s.after, C.NEG)):
        return False
    if s.lead and is_(s.lead[0], C.LET) and s.i > 1 and is_(s.items[s.i - 2], C.NEG):
        _not_at_all(r, s.agent, s.items[s.i - 2], *s.lead, *s.pred.words, s.after)
    else:
        _whole(r, s.agent, *s.lead, *s.pred.words, s.after, *_alone_after(s.items, s.pred.end + 1))
    return True


def _does_not_help(s: _Said, r: Reading) -> bool:
    """'the robot doesn't help'."""
    if s.pred.verb is not None and s.pred.neg and s.pred.verb.concept in (C.HELP, C.USE) and (
            s.after is None or is_(s.after, C.FILLER, C.STOP)):
        _not_at_all(r, s.agent, *s.pred.words)
        return True
    return False


def _alone(s: _Said, r: Reading) -> bool:
    """'only the robot', 'the robot alone', 'robot only', 'handle the number 7 alone'."""
    alone = _alone_after(s.items, s.i + 1) or _goal_alone(s.items, s.pred) or _works_alone(s.items, s.pred)
    if (_only_before(s.items, s.i) or alone) and not _names_parts(s.items, s.pred):
        _whole(r, s.agent, *s.lead, *(s.pred.words if s.pred.verb is not None else []), *alone)
        return True
    return False


# The forms of "one kind does everything", as data: tried in this order, the first that fits reads the agent.
_ONE_KIND = (_by_hand, _idle, _stays_out, _without, _not_used, _not_wanted, _by_the_agent, _left_out,
             _builds_the_goal, _does_not_do_anything, _nothing_but, _does_nothing, _does_everything, _does_not_help,
             _alone)


def _works_alone(items: list[Item], pred: Predicate) -> list[Item]:
    """'the robot working alone', 'the arm works by itself': 'alone' right after a verb of working, no object."""
    if pred.verb is None or pred.neg or pred.verb.norm.split(" ")[0] not in WORK_VERBS or pred.end >= len(items):
        return []
    after = items[pred.end]
    return [after] if is_(after, C.ONLY) and after.norm not in ("just", "only") else []


def _goal_alone(items: list[Item], pred: Predicate) -> list[Item]:
    """'have the person handle the number 7 alone': 'alone' after the goal that the agent's verb takes."""
    if pred.verb is None or pred.neg or not (pred.end < len(items) and isinstance(items[pred.end], Word)
                                             and items[pred.end].used):
        return []
    return _alone_after(items, pred.end)


def _unwanted(items: list[Item], i: int) -> list[Item]:
    """'(I) don't want the human involved', 'I do not want the robot helping': the words, or []."""
    if not (i > 1 and is_(items[i - 1], C.WANT) and is_(items[i - 2], C.NEG)):
        return []
    j = skip(items, i + 1, C.PREP, C.BE, limit=2)  # "to be involved", "to help"
    if not (j < len(items) and is_(items[j], C.USE, C.HELP)):
        return []
    k = i - 3
    do = [items[k]] if k >= 0 and is_(items[k], C.DO) and items[k].norm in ("do", "does", "did") else []
    k -= len(do)
    me = [items[k]] if k >= 0 and isinstance(items[k], Agent) and items[k].me else []
    tail = [x for x in items[j + 1:j + 3] if is_(x, C.FILLER) or is_(x, C.PREP) and x.norm == "in"
            or isinstance(x, GlyphRef)]  # "at all", "in it"
    return [*me, *do, items[i - 2], items[i - 1], *items[i + 1:j + 1], *tail]


def _out_of_it(items: list[Item], j: int) -> list[Item]:
    """'out of it', 'out of this one', 'clear of the whole thing', 'away from it': out of the whole job (the words;
    [] if not: 'out of the top row', 'away from the top' name a part)."""
    if not (is_(items[j] if j < len(items) else None, C.AWAY) and items[j].norm in ("out", "clear", "away")):
        return []
    nxt = items[j + 1] if j + 1 < len(items) else None
    if isinstance(nxt, GlyphRef):
        return [items[j], nxt]  # "out of it", "out of the letter"
    if not (is_(nxt, C.OF) and items[j].norm != "away" or is_(nxt, C.FROM) and items[j].norm == "away") \
            or j + 2 >= len(items):
        return []
    what = items[j + 2]
    if is_(what, C.PRON) and what.norm in ("it", "this", "that") or _everything(what) and not is_(what, C.NEG):
        return [items[j], nxt, what]
    if is_(what, C.DET) and what.norm == "this" and j + 3 < len(items) and isinstance(items[j + 3], Count) \
            and items[j + 3].value == 1 and items[j + 3].noun is None:
        return [items[j], nxt, what, items[j + 3]]  # "out of this one"
    return []


def _built_by(items: list[Item], i: int) -> list[Item]:
    """'by' before the agent at i after the goal, or after a building verb that follows it ("a T built by
    the person", "Build a T by the robot", "one T, made by the human"): the words; [] if none."""
    if i < 1 or not is_(items[i - 1], C.BY):
        return []
    k = i - 2
    if k >= 1 and is_(items[k], C.ONLY) and items[k].norm in ("only", "just", "solely"):
        k -= 1  # "built only by the human"
    if k >= 0 and isinstance(items[k], Word) and items[k].concept in (C.BUILD, C.PASSIVE) and not items[k].is_mark:
        k -= 1  # the participle: "built", "made", "done" (the goal may have taken it: "T built")
        while k >= 1 and isinstance(items[k], Word) and items[k].used and items[k].norm in PASSIVE_AUX:
            k -= 1  # "the 7 is built by the robot", "should be made by": the goal's, with its participle
        if k < 0:
            return items[:i]  # "I'd like one T, built by the robot": the participle opens its clause
    if k >= 0 and isinstance(items[k], Word) and items[k].is_mark and items[k].norm == ",":
        k -= 1
    if k < 0 or not isinstance(items[k], Word) or not items[k].used or isinstance(items[k], Part) \
            or not (items[k].is_letter or items[k].concept in (C.LETTER, C.DIGIT, C.WORD, C.NUMBER) or items[k].upper):
        return []  # "the stem is placed by the person" is an assignment of the stem
    return [x for x in items[k + 1:i] if not (isinstance(x, Word) and x.is_mark)]


def _only_before(items: list[Item], i: int) -> list[Item]:
    """'only', 'using only', 'with just', 'only with' before an agent."""
    k = i - 1
    if k > 0 and is_(items[k], C.USE) or k > 0 and is_(items[k], C.WITH, C.BY) and is_(items[k - 1], C.ONLY):
        k -= 1  # "only use the robot", "only with the robot", "only by the person"
    if k >= 0 and is_(items[k], C.ONLY) and items[k].norm in ("only", "just", "solely", "exclusively"):
        if k > 0 and is_(items[k - 1], C.WITH, C.USE, C.BY):
            k -= 1
        return items[k:i]
    return []


def _let_before(items: list[Item], i: int) -> list[Item]:
    return [items[i - 1]] if i > 0 and is_(items[i - 1], C.LET) else []


def _without_before(items: list[Item], i: int) -> list[Item]:
    """'without the robot', 'no robot', 'without any help from the robot', 'with no help from the human'."""
    out: list[Item] = []
    j = i - 1
    while j >= max(0, i - 5):
        x = items[j]
        if is_(x, C.WITHOUT) or (is_(x, C.NEG) and x.norm in ("no", "without")):
            return [x, *out]
        if isinstance(x, Word) and not x.used and (x.concept in (C.FROM, C.USE, C.HELP, C.DET, C.OF, C.BY)
                                                   or x.norm in ("any", "help", "assistance", "input")):
            out.append(x)
            j -= 1
            continue
        return []
    return []


def _help_words(items: list[Item], i: int) -> list[Item]:
    """'no robot help', 'without any robot assistance': the words that go with the agent."""
    out = []
    for j in range(i, min(i + 2, len(items))):
        if is_(items[j], C.USE, C.HELP) or (isinstance(items[j], Word) and items[j].norm in ("involvement", "help")):
            out.append(items[j])
    return out


def _alone_after(items: list[Item], i: int) -> list[Item]:
    """'alone', 'only', 'by itself' after an agent or after the goal it builds."""
    for j in range(i, min(len(items), i + 6)):
        item = items[j]
        if is_(item, C.ONLY) and item.norm not in ("just",):
            return [item]
        if isinstance(item, Word) and (item.used or item.concept in (C.FILLER, C.STOP, C.DET)):
            continue
        if isinstance(item, GlyphRef):
            continue
        break
    return []


def _everything(item: Item | None) -> bool:
    if is_(item, C.ALL, C.PRON) and item.norm not in ("them", "they", "one", "ones", "you", "we", "us"):
        return True
    if isinstance(item, Part) and not item.used and item.all and not (item.head or item.pos or item.orient):
        return True
    if isinstance(item, Part) and not item.used and item.head == "cell" and not (item.pos or item.orient or item.corner
                                                                                 or item.cells):
        return True
    if isinstance(item, Word) and not item.used and item.norm in ("anything", "everything", "any"):
        return True
    if isinstance(item, Count) and not item.used and item.noun == "blocks" and item.value == 1 \
            and any(w.norm in ("a single", "single", "one single", "even one") for w in item.words):
        return True  # "shouldn't place a single block": after a negation, none at all
    return is_(item, C.NEG) and item.norm in ("nothing", "none", "no")


def _names_parts(items: list[Item], pred: Predicate) -> bool:
    if pred.verb is None:
        return False
    parts, _ = parts_at(items, pred.end)
    return bool(parts) and not all(p.all or (p.head == "cell" and not p.pos) for p in parts)


def _subject_of_goal(pred: Predicate) -> bool:
    """'The robot should build an L', 'let the robot build an L': the subject of the goal's verb."""
    verb = pred.verb
    return verb is not None and verb.used and verb.concept in (C.BUILD, C.DO) and not pred.neg


@rule("limit", "limits", "the human places at most 2 blocks, no more than two for the person, limit the person "
      "to 2, the human may place only one, the robot places fewer than 4, Human: max 3 blocks, Person - at most 2, "
      "at most one block placed by the person, fewer than half of the blocks, the robot and the human may each place at "
      "most 3, neither the robot nor the person more than 5, don't make the human place more than two, nobody may "
      "place any blocks, with zero blocks placed by the robot, keep the person to 3 blocks or fewer, with the person placing "
      "no blocks at all, the robot does nothing, the person can only do 2, limit the arm to 3 and the human to 3, one "
      "block for the robot, at most 2 blocks and all the corners, limit the robot to half of the blocks, limit human=3, "
      "not more of 4 blocks, the human places at least 2 blocks, at least 3 blocks each, each of them places 3 or more",
      "agents of that kind (or that agent) place at most N blocks in total (parts named after the limit are that "
      "agent's too, and then 'the rest' for another agent adds no rule); at least N blocks is a least count, which "
      "grounding holds as a cap on the others, for every kind when said 'each' or 'per agent'; a share of the blocks ('at most half', "
      "'fewer than a third', 'at least 40%') is a share rule, counted on the glyph's blocks once grounding has "
      "picked its size; fewer than half of the blocks is the other kind placing most of them, and more than or at "
      "least a share is the other kind's share of the rest",
      Example("Build the letter E; the human places at most 2 blocks",
              ("build the letter E", "the human places at most 2 blocks")),
      Example("Build an E; no more than three blocks for the robot",
              ("build the letter E", "the robot places at most 3 blocks")),
      Example("Build an E, limit the person to two blocks", ("build the letter E", "the human places at most 2 blocks")),
      Example("Build an L, the human may place only one", ("build the letter L", "the human places at most 1 block")),
      Example("The robot gets to place just one block. Build a C.", ("build the letter C", "the robot places at most 1 block")),
      Example("Build an L; the human should not place more than 2 blocks",
              ("build the letter L", "the human places at most 2 blocks")),
      Example("Build an H; the robot places fewer than 5 blocks",
              ("build the letter H", "the robot places at most 4 blocks")),
      Example("Build a C. Human: max 3 blocks.", ("build the letter C", "the human places at most 3 blocks")),
      Example("Build the number 4 with at most one block placed by the person",
              ("build the digit 4", "the human places at most 1 block")),
      Example("Build an L; the human places fewer than half of the blocks",
              ("build the letter L", "the robot places most of the blocks")),
      Example("Build an L; the person places no more than half of the blocks",
              ("build the letter L", "the human places at most half of the blocks")),
      Example("Build a T, limit the robot to a third of the work",
              ("build the letter T", "the robot places at most a third of the blocks")),
      Example("Build an H; the robot places at least 40% of the blocks",
              ("build the letter H", "the human places at most 60% of the blocks")),
      Example("Build an F; neither the robot nor the person should place more than 5 blocks",
              ("build the letter F", "the human places at most 5 blocks", "the robot places at most 5 blocks")),
      Example("Build a T; the robot and the human may each place at most 6 blocks",
              ("build the letter T", "the human places at most 6 blocks", "the robot places at most 6 blocks")),
      Example("Build an I. Don't make the human place more than two.",
              ("build the letter I", "the human places at most 2 blocks")),
      Example("Build an O with zero blocks placed by the robot", ("build the letter O", "only the human places blocks")),
      Example("limit human=3. letter: L", ("build the letter L", "the human places at most 3 blocks")),
      Example("Letter: T\nMax for the robot: 2 blocks", ("build the letter T", "the robot places at most 2 blocks")),
      Example("Build an L; the person can only stay for 2 blocks", ("build the letter L", "the human places at most 2 blocks")),
      Example("Build an L; the human places at least 2 blocks",
              ("build the letter L", "the human places at least 2 blocks")),
      Example("Build an X; the robot and the human should each place at least 3 blocks",
              ("build the letter X", "the human places at least 3 blocks", "the robot places at least 3 blocks")),
      Example("Build a T; at least 2 blocks per agent",
              ("build the letter T", "the human places at least 2 blocks", "the robot places at least 2 blocks")),
      Example("Build an H; a minimum of 4 blocks for the person", ("build the letter H", "the human places at least 4 blocks")),
      Example("Build an H, the robot places more than 8 blocks", ("build the letter H", "the robot places at least 9 blocks")),
      Example("Build an H, robot >= 8", ("build the letter H", "the robot places at least 8 blocks")),
      Example("Build an L, the robot places exactly 3 blocks",
              ("build the letter L", "the robot places at most 3 blocks", "the robot places at least 3 blocks")),
      Example("Build an L, between 3 and 5 blocks for the robot",
              ("build the letter L", "the robot places at most 5 blocks", "the robot places at least 3 blocks")),
      Example("Make me the number 7, the human must do not more of 4 blocks",
              ("build the digit 7", "the human places at most 4 blocks")),
      Example("Build an L. Nobody places more than 4 blocks.",
              ("build the letter L", "the human places at most 4 blocks", "the robot places at most 4 blocks")),
      Example("Build a T where neither agent may place more than 2 blocks",
              ("build the letter T", "the human places at most 2 blocks", "the robot places at most 2 blocks")),
      Example("Build an L. No worker places more than four blocks.",
              ("build the letter L", "the human places at most 4 blocks", "the robot places at most 4 blocks")),
      Example("Build a T but nobody may place any blocks",
              ("build the letter T", "the human places at most 0 blocks", "the robot places at most 0 blocks")),
      Example("Build an L and keep the person to 3 blocks or fewer", ("build the letter L", "the human places at most 3 blocks")),
      Example("Build an O with the person placing no blocks at all", ("build the letter O", "only the robot places blocks")),
      Example("the person can only do 2, the robot does the rest. Build an I.",
              ("build the letter I", "the human places at most 2 blocks")),
      Example("Build an F and limit the arm to 3 blocks and the human to 3",
              ("build the letter F", "the robot places at most 3 blocks", "the human places at most 3 blocks")),
      Example("Build a T; one block for the robot", ("build the letter T", "the robot places at most 1 block")),
      Example("Build an L; the person places at most 2 blocks and all the corners",
              ("build the letter L", "the human places at most 2 blocks", "the human places the corners")),
      Example("I want an X where the robot does 2 at most", ("build the letter X", "the robot places at most 2 blocks")),
      Example("Build a T, and the robot shouldn't place over four of its blocks.",
              ("build the letter T", "the robot places at most 4 blocks")),
      priority=60, needs=(Agent, C.NEG, Count))
def limit(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Agent) and not item.used and is_(items[i + 1] if i + 1 < len(items) else None, C.KEEP) \
                and (k := _kept_under(items, i + 2)) is not None:
            # "human keeps it under 4 blocks", "the robot keeps to 3 blocks": the agent keeps its own count
            _cap(r, item, items[k + 1], fewer=items[k].norm in ("under", "below"), words=[*items[i + 1:k + 1]])
        elif isinstance(item, Agent) and not item.used and (k := _stays_for(items, i)) is not None:
            only = [x for x in items[k + 1:k + 2] if is_(x, C.ONLY) and not x.used]  # "for 2 blocks only"
            _cap(r, item, items[k], fewer=False, words=[*items[i + 1:k], *only])  # "can only stay for three blocks"
        elif isinstance(item, Agent) and not item.used:
            group, last = _coordinated(items, i)
            before = len(r.rules)
            neg_words = _neg_before(items, i) or _neither_word(items, i)
            _agent_limit(r, items, last, neg=bool(neg_words))
            added = [x for x in r.rules[before:] if isinstance(x, (MaxBlocksRule, MinBlocksRule, ShareRule))]
            if added and (neg_words or len(group) > 1):
                start = i - len(neg_words)
                r.claim(*items[start:last], *_each_after(items, last), *_apiece(items, last))
                source = r.source(*items[start:last + 1]) + (added[0].source or "")[len(r.source(items[last])):]
                r.rules[before:] = [x.model_copy(update={"source": source}) for x in r.rules[before:]]
                for agent in group[:-1]:  # "the robot and the human may each place at most 3": each of them
                    for cap in added:
                        r.add(cap.model_copy(update={**agent.who(), "source": source}), agent, source=source)
        elif (isinstance(item, Count) and item.value == 0 and item.noun == "blocks"
              or is_(item, C.NEG) and item.norm == "no" and i + 1 < len(items) and isinstance(items[i + 1], Part)
              and items[i + 1].head == "cell" and not items[i + 1].named_beyond_cells) and _none_by(r, items, i):
            continue
        elif (is_(item, C.NEG) and item.norm in NOBODY or _anyone(items, i)) and _nobody_places(r, items, i):
            continue
        elif is_(item, C.ATLEAST) and _some_of_us(r, items, i):
            continue
        elif is_(item, C.ATLEAST) and item.value is None and _least_first(r, items, i):
            continue
        elif is_(item, C.LIMIT, C.FEWER) and item.value != "more" and _and_limit(r, items, i):
            continue
        elif is_(item, C.LIMIT, C.FEWER) and item.value != "more" and (tail := _limit_of_subject(r, items, i)):
            # "the human helps a little, maximum two block": a limit said alone after a clause about one agent is its
            r.add(MaxBlocksRule(**r.subject.who(), max_blocks=int(tail[0].value) - (item.concept is C.FEWER)),
                  item, *tail, source=f"{r.source(r.subject)}: {r.source(item, *tail)}")
        elif is_(item, C.LIMIT, C.FEWER) and item.value != "more" and (label := _limit_label(items, i)) is not None:
            agent, k = label  # "Max for the person: 3", "max person - 3": a form's label, the limit said first
            _cap(r, agent, items[k], fewer=item.concept is C.FEWER, words=[item, *items[i + 1:k]])
        elif (is_(item, C.LIMIT, C.FEWER) and item.value != "more") or (is_(item, C.ONLY) and item.norm in (
                "only", "just")):
            count = items[i + 1] if i + 1 < len(items) else None
            share = _share_of_blocks(items, i + 1) if item.concept is not C.ONLY else None
            if share is not None:
                # "no more than half of the blocks for the robot", "at most a third of them by the person"
                j = skip(items, share[1] + 1, C.MODAL, C.BE, C.PASSIVE, C.DO, limit=4)
                prep = items[j] if j < len(items) else None
                agent = items[j + 1] if j + 1 < len(items) else None
                if is_(prep, C.FOR, C.BY, C.FROM, C.PREP) and isinstance(agent, Agent):
                    _add_share(r, agent, item, share[0], False, [item, *items[i + 1:j + 1]])
                continue
            if isinstance(count, Count) and count.noun in ("blocks", None) and i + 2 < len(items):
                # "at most 2 blocks for the human", "at most one block (should be) placed by the person"
                j = skip(items, i + 2, C.MODAL, C.BE, C.PASSIVE, C.DO, limit=4)
                prep = items[j] if j < len(items) else None
                agent = items[j + 1] if j + 1 < len(items) else None
                if is_(prep, C.FOR, C.BY, C.FROM, C.PREP) and isinstance(agent, Agent):
                    _cap(r, agent, count, fewer=item.concept is C.FEWER, words=[item, *items[i + 2:j], prep])
                continue
            if item.concept is C.ONLY:
                continue
            _limit_to(r, items, i + 1, [item])
        elif isinstance(item, Count) and item.noun == "blocks" and not item.used and i + 2 < len(items) \
                and is_(items[i + 1], C.FOR) and isinstance(items[i + 2], Agent) and not items[i + 2].used:
            # "one block for the robot", "two blocks for the person and the rest for the robot": a limit
            _cap(r, items[i + 2], item, fewer=False, words=[items[i + 1]])
            if i > 0 and isinstance(items[i - 1], Word) and items[i - 1].norm in EXACTLY:
                _at_least(r, items[i + 2].who(), item, [items[i - 1]])  # "exactly 3 blocks for the robot"
            low = items[i - 2] if i >= 3 and is_(items[i - 1], C.AND) and is_(items[i - 3], C.BETWEEN) else None
            if isinstance(low, Count) and not low.used and low.noun is None and low.value <= item.value:
                # "between 3 and 5 blocks for the robot": at least the first, at most the second
                _at_least(r, items[i + 2].who(), low, [items[i - 3], items[i - 1]])
        elif is_(item, C.KEEP) and i + 3 < len(items) and isinstance(items[i + 1], Agent) \
                and isinstance(items[i + 3], Count) and items[i + 3].noun in ("blocks", None) \
                and isinstance(items[i + 2], Word) and items[i + 2].norm in KEEP_TO:
            # "keep the person to 3 blocks or fewer", "hold the robot under 4 blocks"
            _cap(r, items[i + 1], items[i + 3], fewer=items[i + 2].norm in ("under", "below"),
                 words=[item, items[i + 2], *_limit_after(items, i + 4)])


_LABEL_MARKS = (":", "-", "–", "=")  # between a label and its value


def _limit_label(items: list[Item], i: int) -> tuple[Agent, int] | None:
    """'Max for the person: 3', 'limit per robot = 4', 'max person - 2': a limit word, the agent it is for, a
    label's mark and the number (the agent, and where the number is); None for any other words."""
    j = i + 1
    if j < len(items) and (is_(items[j], C.FOR, C.OF) or isinstance(items[j], Word) and items[j].norm == "per"):
        j += 1
    agent = items[j] if j < len(items) else None
    if not isinstance(agent, Agent) or agent.used:
        return None
    j += 1
    if not (j < len(items) and isinstance(items[j], Word) and items[j].is_mark and items[j].norm in _LABEL_MARKS):
        return None
    j += 1
    count = items[j] if j < len(items) else None
    if not isinstance(count, Count) or count.used or count.noun not in ("blocks", None):
        return None
    return agent, j


def _stays_for(items: list[Item], i: int) -> int | None:
    """'the human can only stay for three blocks', 'the person is around for 2 blocks': the agent at i is present
    for that many blocks (where the count is), None for other words."""
    j = skip(items, i + 1, C.MODAL, C.ONLY, C.BE, limit=3)
    if not (j + 2 < len(items) and isinstance(items[j], Word) and items[j].norm in STAY_WORDS and not items[j].used
            and is_(items[j + 1], C.FOR)):
        return None
    count = items[j + 2]
    return j + 2 if isinstance(count, Count) and count.noun == "blocks" and not count.used else None


def _kept_under(items: list[Item], k: int) -> int | None:
    """Where the 'under' of 'keeps (it) under 4 blocks' is, after 'keeps', when a count of blocks follows it."""
    if k < len(items) and is_(items[k], C.PRON) and items[k].norm in ("it", "that", "things"):
        k += 1
    ok = k + 1 < len(items) and isinstance(items[k], Word) and items[k].norm in KEEP_TO \
        and isinstance(items[k + 1], Count) and items[k + 1].noun in ("blocks", None) and not items[k + 1].used
    return k if ok else None


def _limit_to(r: Reading, items: list[Item], k: int, words: list[Item]) -> None:
    """'limit the robot to 3 blocks' (or 'to half of the blocks'), and the limits elided after it: '... and
    the human to three'."""
    limit_word = words[0]
    while k + 2 < len(items) and isinstance(items[k], Agent) and is_(items[k + 1], C.PREP, C.WITH):
        share = _share_of_blocks(items, k + 2)
        if share is not None:
            _add_share(r, items[k], limit_word, share[0], False, [*words, *items[k + 1:share[1] + 1]])
            k = share[1] + 1
        elif isinstance(items[k + 2], Count) and items[k + 2].noun in ("blocks", None):
            after = _limit_after(items, k + 3)
            _cap(r, items[k], items[k + 2], fewer=False, words=[*words, items[k + 1], *after])
            k += 3 + len(after)
        else:
            return
        if not (k + 1 < len(items) and is_(items[k], C.AND)):
            return
        words = [items[k]]
        k += 1


def _limit_after(items: list[Item], k: int) -> list[Item]:
    """'or fewer', 'or less' after a number of blocks; 'at most', 'max' after it ('keep them to 2 blocks at most')."""
    return [items[k]] if k < len(items) and is_(items[k], C.LIMIT) and items[k].value in ("after", None) else []


def _coordinated(items: list[Item], i: int) -> tuple[list[Agent], int]:
    """The agents joined by 'and', 'or', 'nor' from i ("the robot and the human"), and the index of the last."""
    group, k = [items[i]], i
    while k + 2 < len(items) and is_(items[k + 1], C.AND, C.OR, C.NEG) and items[k + 1].norm in ("and", "or", "nor") \
            and isinstance(items[k + 2], Agent) and not items[k + 2].used and items[k + 2].kind != group[0].kind:
        k += 2
        group.append(items[k])
    return group, k


def _neither_word(items: list[Item], i: int) -> list[Item]:
    return [items[i - 1]] if i > 0 and is_(items[i - 1], C.NEG) and items[i - 1].norm == "neither" else []


def _neg_before(items: list[Item], i: int) -> list[Item]:
    """'Don't make the human place more than two', 'don't let the robot place more than 3': the words."""
    k = i - 1
    if k >= 1 and (is_(items[k], C.LET) or (is_(items[k], C.BUILD) and items[k].norm in ("make", "force"))) \
            and is_(items[k - 1], C.NEG) and items[k - 1].norm != "neither":
        return items[k - 1:i]
    return []


def _none_by(r: Reading, items: list[Item], i: int) -> bool:
    """'with zero blocks placed by the robot': that agent places nothing."""
    j = skip(items, i + 1 if isinstance(items[i], Count) else i + 2, C.MODAL, C.BE, limit=3)
    if j + 2 < len(items) and is_(items[j], C.DO, C.PASSIVE) and is_(items[j + 1], C.BY) \
            and isinstance(items[j + 2], Agent) and not items[j + 2].used:
        _not_at_all(r, items[j + 2], *items[i:j + 2])
        return True
    return False


def _each_after(items: list[Item], k: int) -> list[Item]:
    """'each', 'both' after the agents: each of them has the limit."""
    return [x for x in items[k + 1:k + 4] if isinstance(x, Word) and not x.used and x.norm in EACH_WORDS]


def _apiece(items: list[Item], k: int) -> list[Item]:
    """'the robot and the human place at least 3 blocks apiece': 'apiece', 'individually' after the rule of the agents
    before k (the rule is each of theirs already)."""
    return [x for x in items[k + 1:k + LOOK] if isinstance(x, Word) and not x.used and x.norm in ("apiece", "individually")][:1]


def _anyone(items: list[Item], i: int) -> list[Item]:
    """'neither agent', 'no worker', 'each agent', 'neither of them': every agent, said without naming a kind."""
    if not (is_(items[i], C.NEG) and items[i].norm in ("neither", "no") or is_(items[i], C.ALL) and items[i].norm in (
            "each", "every", "both")):
        return []
    out: list[Item] = [items[i]]
    j = i + 1
    if j < len(items) and is_(items[j], C.OF) and j + 1 < len(items) and is_(items[j + 1], C.PRON):
        return [*out, items[j], items[j + 1]]  # "neither of them"
    if j < len(items) and isinstance(items[j], Word) and not items[j].used and items[j].norm in AGENT_NOUNS:
        return [*out, items[j]]
    if j < len(items) and isinstance(items[j], Count) and not items[j].used and items[j].noun is None \
            and [w.norm for w in items[j].words] == ["one"]:
        return [*out, items[j]]  # "each one max 6 blocks"
    if items[i].norm in ("neither", "both", "each") and j < len(items) and is_(items[j], C.MODAL, C.DO) \
            and not (i > 0 and is_(items[i - 1], C.DO)):
        return out  # "neither should place more than 6", "both place at most 6": the two agents, as a subject
    return []


def _nobody_places(r: Reading, items: list[Item], i: int) -> bool:
    """'nobody may place any blocks': no agent places a block (so nothing can be built); 'nobody places more
    than 4 blocks', 'neither agent may place more than 2', 'each agent places at most 3': each kind at most N."""
    subject = _anyone(items, i) or [items[i]]
    negated = is_(items[i], C.NEG)
    pred = predicate(items, i + len(subject))
    j = skip(items, pred.end, C.DET, C.FILLER, C.STOP, limit=2)
    what = items[j] if j < len(items) else None
    count = items[j + 1] if j + 1 < len(items) else None
    if isinstance(what, Count) and is_(count, C.LIMIT) and count.value in (None, "after") and not negated:
        what, count = count, what  # "each of them places 6 blocks max": the limit after its count
    least = what if is_(what, C.ATLEAST) and what.value is None else count if is_(count, C.ATLEAST) else None
    if least is not None and not negated and pred.verb is not None and subject[0].concept is C.ALL:
        number = count if least is what else what  # "each agent places at least 2", "both of them 3 blocks or more"
        if isinstance(number, Count) and number.noun in ("blocks", None) and number.value > 0:
            for kind in ("human", "manipulator"):
                _at_least(r, {"agent_kind": kind}, number, [*subject, *pred.words, *items[pred.end:j + 2]])
            return True
    if (pred.verb is not None or subject[0].concept is C.ALL) and is_(what, C.LIMIT, C.FEWER) \
            and isinstance(count, Count) and count.noun in ("blocks", None) and negated == (what.value == "more"):
        value = count.value - 1 if what.concept is C.FEWER else count.value
        if not r.number(value, "blocks", r.source(count)):
            count.claim()
            return True
        for kind in ("human", "manipulator"):
            r.add(MaxBlocksRule(agent_kind=kind, max_blocks=int(value)), *subject, *pred.words,
                  *items[pred.end:j + 2])
        return True
    if not negated or pred.verb is None or not (
            isinstance(what, Count) and what.noun == "blocks"
            or isinstance(what, Part) and what.head == "cell" and not what.named_beyond_cells):
        return False
    for kind in ("human", "manipulator"):
        r.add(MaxBlocksRule(agent_kind=kind, max_blocks=0), *subject, *pred.words, *items[pred.end:j + 1])
    return True


def _some_of_us(r: Reading, items: list[Item], i: int) -> bool:
    """'at least two of you should place blocks', 'at least 2 of them take part': more than one agent places
    blocks, which the workload-balance term gives (as 'both take part'; the spec has no least share)."""
    count = items[i + 1] if i + 1 < len(items) else None
    of, who = (items[i + 2] if i + 2 < len(items) else None), (items[i + 3] if i + 3 < len(items) else None)
    if not (isinstance(count, Count) and count.noun is None and count.value >= 2 and is_(of, C.OF)
            and is_(who, C.PRON) and who.norm in ("you", "them", "us")):
        return False
    pred = predicate(items, i + 4, (C.DO, C.JOIN, C.HELP, C.USE))
    if pred.verb is None or pred.neg:
        return False
    tail = [x for x in items[pred.end:pred.end + 1] if isinstance(x, Part) and x.head == "cell" and not x.named_beyond_cells]
    r.objective["balance"] = 1.0
    r.claim(items[i], count, of, who, *pred.words, *tail)
    return True


def _agent_limit(r: Reading, items: list[Item], i: int, *, neg: bool = False) -> None:
    """A limit said after the agent at i ("the human places at most 2 blocks", "the robot: max 3")."""
    item = items[i]
    # "the human makes at most 3 pieces", "the robot builds 4 blocks max": a verb of building says placing here
    pred = predicate(items, i + 1, (C.DO, C.BUILD))
    j = skip(items, pred.end, C.FILLER, C.STOP, limit=2)
    word = items[j] if j < len(items) else None
    neg = neg or bool(pred.neg)
    nxt = items[j + 1] if j + 1 < len(items) else None
    if pred.verb is not None and not neg and (is_(word, C.NEG) and word.norm == "no" and _blocks(nxt)
                                              or isinstance(word, Count) and word.value == 0 and word.noun == "blocks"):
        # "the person placing no blocks (at all)", "the robot places zero blocks": the other kind does everything
        _not_at_all(r, item, *_let_before(items, i), *pred.words, word, *([nxt] if is_(word, C.NEG) else []))
        return
    if _no_limit(items, pred.end):
        r.claim(item, *pred.words, *items[pred.end:pred.end + 1])  # "robot: no limit": said, and no rule
        return
    if is_(word, C.NEG) and not pred.neg:
        neg, j = True, j + 1
        word = items[j] if j < len(items) else None
    if is_(word, C.LIMIT) and word.norm in ("limited", "capped", "restricted") and j + 1 < len(items) \
            and is_(items[j + 1], C.PREP) and items[j + 1].norm in ("to", "at"):
        pred.words.append(items[j + 1])  # "the robot is limited to six blocks": a limit said as a passive
        items = [*items[:j + 1], *items[j + 2:]]
    count = items[j + 1] if j + 1 < len(items) else None
    if is_(word, C.LIMIT, C.FEWER, C.ATLEAST) and _share(r, item, word, items, j + 1, [*pred.words], neg):
        return
    exact = _share_of_blocks(items, j) if (pred.verb is not None or _share_label(items, j)) and not neg and (
        not isinstance(word, Count) or _fraction(items, j) is not None) else None  # ("three quarters of the blocks")
    after = items[exact[1] + 1] if exact is not None and exact[1] + 1 < len(items) else None
    if exact is not None and is_(after, C.ATLEAST, C.LIMIT) and after.value == "after":
        # "the robot does three quarters of the blocks or more", "half of them or fewer": the bound said after it
        _add_share(r, item, after, exact[0], False, [*pred.words, *items[j:exact[1] + 2]])
        return
    if exact is not None and 0 < exact[0] < 1 and _other(item) is not None:
        # "the human does a third of it", "the robot places half the blocks": that share, the other kind the rest
        r.claim(item, *pred.words, *items[j:exact[1] + 1])
        r.add(ShareRule(**item.who(), max_share=exact[0], strict=False), item, *pred.words, *items[j:exact[1] + 1])
        r.add(ShareRule(**_other(item), max_share=1 - exact[0], strict=False), item, *pred.words, *items[j:exact[1] + 1])
        return
    least = is_(word, C.ATLEAST) and isinstance(count, Count) and count.noun in ("blocks", None) and count.value > 0 \
        or isinstance(word, Count) and word.noun in ("blocks", None) and is_(count, C.ATLEAST) and count.value == "after"
    more_than = is_(word, C.LIMIT) and word.value == "more" and isinstance(count, Count) \
        and count.noun in ("blocks", None) and isinstance(count.value, int) and count.value >= 0
    if more_than and not neg and (pred.verb is not None or pred.label or _ends_clause(items, j + 2)):
        # "the robot places more than 8 blocks", "robot > 8": a least count one above it
        _at_least(r, item.who(), count, [item, *pred.words, *items[j:j + 2]], above=True)
        return
    if least and not neg and (pred.verb is not None or pred.label or _ends_clause(items, j + 2)):
        # "each place at least 3 blocks", "3 blocks or more": the count is the word's neighbour; "Robot: at least 8",
        # "robot >= 8", "human 3 blocks or more": a label or a fragment says it as a cap's fragment is said
        _at_least(r, item.who(), count if is_(word, C.ATLEAST) else word, [item, *pred.words, *items[j:j + 2]])
        return
    if is_(word, C.LIMIT, C.FEWER, C.ONLY) and isinstance(count, Count) and count.noun in ("blocks", None):
        if word.value == "more" and not neg:
            return
        _cap(r, item, count, fewer=word.concept is C.FEWER, words=[*_let_before(items, i), *pred.words, word])
        _and_parts(r, items, j + 2, item)
    elif (pred.verb is not None or pred.label or _limit_next(items, j) or _under_limit_header(r, item)) \
            and not pred.neg and isinstance(word, Count) and word.noun in ("blocks", None):
        # "3 blocks at most", "Robot: 4 max", "the person can only do 2", "the robot does 2 at most", "robot 4 blocks
        # max", "Limit: robot 4 blocks"
        tail = [x for x in items[j + 1:j + 2] if is_(x, C.LIMIT) and x.value != "more"]
        headed = _under_limit_header(r, item)
        # a label says the limit with its count: "Person: 2 blocks", "person cap: 4" (not "Robot: 4", a part?)
        labelled = pred.label and (word.noun == "blocks" or any(isinstance(x, Word) and x.concept is C.LIMIT
                                                                 for x in pred.words))
        if (tail or pred.verb is not None or labelled or headed) and (word.noun == "blocks" or pred.label or pred.only
                                                                    or tail):
            _cap(r, item, word, fewer=False, words=[*pred.words, *tail])
            exactly = items[j - 1] if j > 0 and isinstance(items[j - 1], Word) and items[j - 1].norm in EXACTLY else None
            if exactly is not None and not tail:
                _at_least(r, item.who(), word, [exactly])  # "the robot places exactly 3 blocks": no fewer either
            _and_parts(r, items, j + 1 + len(tail), item)


def _at_least(r: Reading, who: dict, count: Count, words: list[Item], above: bool = False) -> None:
    """'the robot places at least 3 blocks', '3 blocks or more', 'a minimum of 3 blocks': a least count for that agent
    or kind, which grounding holds as a cap on the others (every block is placed by someone); `above`: more than
    the count ('more than 3': at least 4)."""
    least = count.value + 1 if above else count.value
    if not r.number(least, "blocks", r.source(count)):
        count.claim()
        return
    r.add(MinBlocksRule(**who, min_blocks=int(least)), *words, count, *_in_total(r, count))


def _least_first(r: Reading, items: list[Item], i: int) -> bool:
    """The least count said first: 'at least 3 blocks for the human', 'a minimum of 2 blocks by the robot' (that
    agent's), 'at least 3 blocks each', 'no fewer than 2 blocks per agent', 'at least 3 blocks for each of them' (every
    kind's)."""
    count = items[i + 1] if i + 1 < len(items) else None
    if not (isinstance(count, Count) and count.noun in ("blocks", None) and count.value > 0 and not count.used):
        return False
    j = skip(items, i + 2, C.MODAL, C.BE, C.PASSIVE, C.DO, limit=4)
    prep = items[j] if j < len(items) else None
    agent = items[j + 1] if j + 1 < len(items) else None
    if is_(prep, C.FOR, C.BY, C.FROM, C.PREP) and isinstance(agent, Agent) and not agent.used:
        _at_least(r, agent.who(), count, [items[i], *items[i + 2:j], prep, agent])
        return True
    each = _each_agent(items, i + 2)
    if each:
        for kind in ("human", "manipulator"):
            _at_least(r, {"agent_kind": kind}, count, [items[i], *each])
        return True
    return False


def _each_agent(items: list[Item], k: int) -> list[Item]:
    """'each', 'apiece', 'per agent', 'for each of them', 'for every worker' at k: said of every agent; the words."""
    w = items[k] if k < len(items) else None
    nxt = items[k + 1] if k + 1 < len(items) else None
    if isinstance(w, Word) and not w.used and w.norm in EACH_WORDS:
        return [w]
    if isinstance(w, Word) and not w.used and w.norm == "per" and isinstance(nxt, Word) and not nxt.used \
            and nxt.norm.removesuffix("s") in PER_AGENT:
        return [w, nxt]
    if is_(w, C.FOR) and (anyone := _anyone(items, k + 1)):
        return [w, *anyone]
    return []


def _limit_next(items: list[Item], j: int) -> bool:
    """'robot 4 blocks max': a limit word right after the count."""
    nxt = items[j + 1] if j + 1 < len(items) else None
    return j < len(items) and isinstance(items[j], Count) and items[j].noun == "blocks" and is_(nxt, C.LIMIT) and nxt.value != "more"


def _under_limit_header(r: Reading, agent: Agent) -> bool:
    """'Limit: robot 4 blocks', 'Max - human 2 blocks': the statement is the value of a limit word said as its
    header, alone before a colon or a dash at the start of a statement."""
    k = agent.words[0].pos
    if k < 2 or not (r.words[k - 1].is_mark and r.words[k - 1].norm in ":-"):
        return False
    header = r.words[k - 2]
    return header.concept is C.LIMIT and header.value != "more" and (k < 3 or r.words[k - 3].is_mark)


def _no_limit(items: list[Item], k: int) -> bool:
    """'no limit', 'no max', 'unlimited' where the predicate ended (its 'no' taken as its negation)."""
    w = items[k] if k < len(items) else None
    before = items[k - 1] if k > 0 else None
    return is_(w, C.LIMIT) and w.value is None and isinstance(before, Word) and before.norm == "no" \
        or isinstance(w, Word) and not w.used and w.norm in ("unlimited", "unrestricted", "uncapped")


def _and_parts(r: Reading, items: list[Item], k: int, agent: Agent) -> None:
    """'the person places at most 2 blocks and all the corners': the parts after the limit are the
    same agent's too."""
    if not (k + 1 < len(items) and is_(items[k], C.AND) and items[k].norm != ","):
        return
    # "... at most 2 blocks and none of the corners", "... and no corners": the parts the same agent never places
    none = _none_of(items, k + 1)
    parts, _ = parts_at(items, k + 1 + len(none))
    if parts and not any(p.rest or _blocks(p) for p in parts):
        selector = r.selector(parts)
        if selector is not None:
            r.add(AssignRule(**agent.who(), selector=selector, mode="never" if none else "only"), agent, items[k],
                  *none, *parts)


def _none_of(items: list[Item], k: int) -> list[Item]:
    """'none of', 'no', 'not any of' at k, before parts: none of them (the words; [] if not said)."""
    w = items[k] if k < len(items) else None
    if is_(w, C.NEG) and w.norm in ("none", "no", "neither", "never"):  # "... 2 blocks at most, never a corner"
        return [w, items[k + 1]] if k + 1 < len(items) and is_(items[k + 1], C.OF) else [w]
    return []


def _blocks(item: Item | None) -> bool:
    """'blocks', 'cells': the glyph's blocks, no part of it named."""
    return isinstance(item, Part) and item.head == "cell" and not item.named_beyond_cells


def _fraction(items: list[Item], k: int) -> tuple[float, int] | None:
    """The share of a whole said at k, and the index of its last word: 'half', 'a third', 'two
    thirds', 'three quarters', '40%'."""
    x = items[k] if k < len(items) else None
    y = items[k + 1] if k + 1 < len(items) else None

    def denominator(w: Item | None) -> int | None:
        if isinstance(w, Word) and w.concept is C.ORDINAL and isinstance(w.value, int) and w.value >= 2:
            return w.value + 1  # 'third' is the ordinal 2 (0-based): a third is 1/3
        return 4 if isinstance(w, Word) and w.norm in ("quarter", "quarters") else None

    if isinstance(x, Part) and x.head == "half" and not x.pos:
        return 0.5, k
    if denominator(x):
        return 1 / denominator(x), k
    if isinstance(x, Count) and x.noun is None and denominator(y):
        return x.value / denominator(y), k + 1
    if isinstance(x, Count) and isinstance(y, Word) and y.norm in ("%", "percent", "per cent"):
        return x.value / 100, k + 1
    return None


def _share_label(items: list[Item], j: int) -> bool:
    """'robot: 60%', 'human 40%', 'arm - two thirds': a share said after the agent as a label, with no verb, the share
    ending its statement."""
    found = _fraction(items, j)
    if found is None:
        return False
    nxt = items[found[1] + 1] if found[1] + 1 < len(items) else None
    return nxt is None or isinstance(nxt, Word) and (nxt.is_mark or nxt.concept in (C.AND, C.FILLER))


def _share_of_blocks(items: list[Item], j: int) -> tuple[float, int] | None:
    """A share of the glyph's blocks said at j ('half of the blocks', 'a third of them', 'half the
    work'), and the index of its last word."""
    k = skip(items, j, C.DET, limit=1)
    found = _fraction(items, k)
    if found is None:
        return None
    share, k = found
    n = k + 1 + is_(items[k + 1] if k + 1 < len(items) else None, C.OF)
    n = skip(items, n, C.DET, limit=1)
    whole = items[n] if n < len(items) else None
    if isinstance(whole, Part) and whole.head == "cell" and not whole.named_beyond_cells or isinstance(whole, GlyphRef) \
            or is_(whole, C.PRON) or isinstance(whole, Word) and whole.norm in ("work", "it"):  # ("a third of it")
        return share, n
    if n == k + 1 and (whole is None or isinstance(whole, Word) and whole.is_mark):
        return share, k  # "places not more than the half", "at most a third": of the blocks, said by the limit
    return None


def _share(r: Reading, agent: Agent, word: Word, items: list[Item], j: int, words: list[Item], neg: bool) -> bool:
    """'the person places no more than half of the blocks': the share after the agent's verb."""
    found = _share_of_blocks(items, j)
    if found is not None:
        _add_share(r, agent, word, found[0], neg, [*words, word, *items[j:found[1] + 1]])
    return found is not None


def _add_share(r: Reading, agent: Agent, word: Word, share: float, neg: bool, span: list[Item]) -> None:
    """At most, fewer than, more than or at least a share of the glyph's blocks for that agent. Its
    count depends on the glyph's size, which grounding picks, so the share itself is the rule. 'More
    than' and 'at least' a share are said as the other kind's share (exact with the two kinds); for
    one agent they are asked back."""
    r.claim(agent, *span)
    more = word.concept is C.ATLEAST or word.value == "more" and not neg
    if not 0 < share < 1:
        who = agent.id or ("the robot" if agent.kind == "manipulator" else "the human")
        r.ask(f"{share * 100:g}% of the blocks is not a share I can plan; say a number of blocks, for example "
              f"'{who} places at most 4 blocks'.")
    elif more and _other(agent) is None:
        r.ask(f"How many blocks at least should {agent.id} place? Say a number, for example 'at least 4 blocks'.")
    elif more and share == 0.5 and word.concept is not C.ATLEAST:
        r.add(MostRule(**agent.who()), agent, *span)  # more than half: most of the blocks
    elif more:
        # at least a share is the other kind's at most the rest; more than a share, fewer than the rest
        r.add(ShareRule(**_other(agent), max_share=1 - share, strict=word.concept is not C.ATLEAST), agent, *span)
    elif share == 0.5 and word.concept is C.FEWER and _other(agent) is not None:
        r.add(MostRule(**_other(agent)), agent, *span)  # fewer than half: the other kind places most
    else:
        r.add(ShareRule(**agent.who(), max_share=share, strict=word.concept is C.FEWER), agent, *span)


def _limit_of_subject(r: Reading, items: list[Item], i: int) -> list[Item]:
    """'..., the human helps a little, maximum two block', '..., the person the top bar, at most 2 blocks': a clause
    that is only a limit of blocks, no agent in it, right after a clause that gave one agent a rule: the count and
    what closes the clause (empty: it is not one)."""
    if r.subject is None or any(isinstance(x, Agent) for x in items):
        return []
    count = items[i + 1] if i + 1 < len(items) else None
    if not (isinstance(count, Count) and count.noun in ("blocks", None) and not count.used and count.value >= 0
            and isinstance(count.value, int)):
        return []
    rest = items[i + 2:]
    if any(not (isinstance(x, Word) and (x.is_mark or x.concept in (C.FILLER, C.STOP))) for x in rest) \
            or any(not (isinstance(x, Word) and (x.is_mark or x.concept in (C.FILLER, C.STOP))) for x in items[:i]):
        return []
    return [count]


def _cap(r: Reading, agent: Agent, count: Count, *, fewer: bool, words: list[Item]) -> None:
    value = count.value - 1 if fewer else count.value
    if not r.number(value, "blocks", r.source(count)):
        count.claim()
        return
    r.add(MaxBlocksRule(**agent.who(), max_blocks=int(value)), agent, *words, count, *_in_total(r, count))


_TOTAL = ("total", "overall", "altogether", "combined")


def _in_total(r: Reading, count: Count) -> list[Word]:
    """'at most 4 blocks in total', '3 blocks overall', 'in all': the limit counts every block of the agent, as a
    limit does; the words that say so."""
    k = count.words[-1].pos + 1
    w = r.words[k] if k < len(r.words) else None
    nxt = r.words[k + 1] if k + 1 < len(r.words) else None
    if w is not None and not w.used and w.norm in _TOTAL:
        return [w]
    if w is not None and nxt is not None and not w.used and not nxt.used and w.norm == "in" \
            and nxt.norm in ("total", "all"):
        return [w, nxt]
    return []


def _and_limit(r: Reading, items: list[Item], i: int) -> bool:
    """'with the person placing the bottom row and at most 4 blocks in total', 'the robot does the corners and no more
    than 6 blocks': a limit joined by 'and' to the part an agent places, the same agent's (the part is left to the
    assignment, which reads it after)."""
    count = items[i + 1] if i + 1 < len(items) else None
    if not (isinstance(count, Count) and count.noun in ("blocks", None) and not count.used and i >= 3
            and is_(items[i - 1], C.AND) and isinstance(items[i - 2], Part) and not items[i - 2].used):
        return False
    for k in range(i - 3, max(-1, i - 3 - LOOK), -1):
        agent = items[k]
        if isinstance(agent, Agent) and not agent.used:
            pred = predicate(items, k + 1, (C.DO,))
            j = skip(items, pred.end, C.DET, limit=1)
            if pred.verb is None or pred.neg or j != i - 2:
                return False
            value = count.value - 1 if items[i].concept is C.FEWER else count.value
            if r.number(value, "blocks", r.source(count)):
                tail = _in_total(r, count)
                r.add(MaxBlocksRule(**agent.who(), max_blocks=int(value)), items[i - 1], items[i], count, *tail,
                      source=r.source(agent, *pred.words, items[i - 2], items[i], count, *tail))
            return True
        if not isinstance(agent, Word) or agent.is_mark:
            return False
    return False


@rule("most", "who", "the robot does most of the work, mostly the robot",
      "that kind (or agent) places more than half of the blocks",
      Example("Build an H; the robot does most of the work", ("build the letter H", "the robot places most of the blocks")),
      Example("Build an H, mostly the robot", ("build the letter H", "the robot places most of the blocks")),
      priority=70, needs=(Agent,))
def most(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Agent) and not item.used:
            pred = predicate(items, i + 1)
            j = pred.end
            if j < len(items) and is_(items[j], C.MOST) and pred.verb is not None and not pred.neg:
                tail = [x for x in items[j + 1:j + 3] if is_(x, C.DET, C.FILLER, C.PRON) or isinstance(x, Part)]
                r.add(MostRule(**item.who()), *_let_before(items, i), item, *pred.words, items[j], *tail)
            before = items[i - 1] if i > 0 else None
            if isinstance(before, Word) and before.norm == "mostly" and not before.used:
                r.add(MostRule(**item.who()), before, item)


@rule("exclusion", "who", "keep the human away from the top, the robot must not touch the corners, "
      "don't let the human place the left column, the human should avoid the stem, the robot places no corners, the "
      "human places none of the corners",
      "those cells are never placed by that kind (or agent)",
      Example("Build the letter L, and keep the human away from the top of the letter",
              ("build the letter L", "the human never places the top row")),
      Example("Build an L; the robot must not touch the corners", ("build the letter L", "the robot never places the corners")),
      Example("Build an L; don't let the robot touch the foot", ("build the letter L", "the robot never places the bottom bar")),
      Example("Make an L, robot doesn't touch the bottom row", ("build the letter L", "the robot never places the bottom row")),
      Example("Build an L; the robot places no corners", ("build the letter L", "the robot never places the corners")),
      Example("Make an H; the robot must keep its hands off the corners", ("build the letter H",
                                                                         "the robot never places the corners")),
      Example("Build an L; the human places none of the corners", ("build the letter L", "the human never places the corners")),
      Example("Build a T; the stem should not be placed by the person", ("build the letter T", "the human never places the stem")),
      priority=80, needs=(Agent,))
def exclusion(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Word) and item.concept is C.KEEP and not item.used and i + 1 < len(items):
            agent = items[i + 1]
            if isinstance(agent, Agent) and not agent.used:
                _never_after(r, items, i + 2, agent, [item], need_away=True)
        elif is_(item, C.NEG) and i + 2 < len(items) and is_(items[i + 1], C.LET):
            agent = items[i + 2]
            if isinstance(agent, Agent):
                pred = predicate(items, i + 3, (C.DO,))
                near = [x for x in items[pred.end:pred.end + 1] if is_(x, C.PREP) and x.norm == "near"]
                _never_after(r, items, pred.end + len(near), agent, [item, items[i + 1], *pred.words, *near])
        elif is_(item, C.NEG) and item.norm == "no" and i + 2 < len(items) and isinstance(items[i + 1], Agent) \
                and is_(items[i + 2], C.PREP, C.FOR):
            _never_after(r, items, i + 3, items[i + 1], [item, items[i + 2]])  # "no robot on the corners"
        elif isinstance(item, Agent) and not item.used:
            pred = predicate(items, i + 1, (C.DO, C.KEEP))
            no = items[pred.end] if pred.end < len(items) else None
            if pred.verb is not None and not pred.neg and pred.verb.concept is C.DO and is_(no, C.NEG) \
                    and no.norm == "no":
                _never_after(r, items, pred.end + 1, item, [*pred.words, no])  # "the robot places no corners"
            elif pred.verb is not None and (pred.neg or pred.verb.concept is C.KEEP):
                _never_after(r, items, pred.end, item, pred.words, need_away=pred.verb.concept is C.KEEP
                             and pred.verb.norm not in ("avoid", "avoids"))
        elif isinstance(item, Part) and not item.used:
            _never_passive(r, items, i)


def _never_after(r: Reading, items: list[Item], j: int, agent: Agent, words: list[Item], need_away=False) -> None:
    k = j
    if need_away:
        k = skip(items, j, C.FILLER, C.STOP, limit=2)
        if not (k < len(items) and is_(items[k], C.AWAY, C.FROM)):
            return
        words = [*words, *items[j:k + 1]]  # "keep its hands off"
        k += 1
        if k < len(items) and is_(items[k], C.FROM, C.OF):
            words.append(items[k])
            k += 1
    parts, end = parts_at(items, k)
    if not parts or (end < len(items) and is_(items[end], C.BEFORE, C.AFTER)):
        return  # "the robot must not place the foot before the stem" is an order
    selector = r.selector(parts)
    if selector is not None:
        r.add(AssignRule(**agent.who(), selector=selector, mode="never"), agent, *words, *parts)


def _never_passive(r: Reading, items: list[Item], i: int) -> None:
    """'the stem should not be placed by the person'."""
    parts, j = parts_at(items, i)
    k = j
    seen: list[Item] = []
    neg = False
    while k < len(items) and k < j + 6 and isinstance(items[k], Word) and not items[k].used \
            and items[k].concept in (C.MODAL, C.BE, C.NEG, C.PASSIVE, C.DO):
        neg = neg or items[k].concept is C.NEG
        seen.append(items[k])
        k += 1
    if neg and k + 1 < len(items) and is_(items[k], C.BY, C.FOR) and isinstance(items[k + 1], Agent):
        selector = r.selector(parts)
        if selector is not None:
            r.add(AssignRule(**items[k + 1].who(), selector=selector, mode="never"), *parts, *seen, items[k], items[k + 1])


@rule("assign", "who", "the human places the corners, let the robot do the stem, the corners are placed by the "
      "person, give the corners to h1, the robot does the O and the person the K, the human should only do the "
      "bottom row, the robot places the bottom row and nothing else, The robot's task: the top bar; as a label or with an "
      "arrow or '=' between the part and the agent ('corners → human', 'X bottom row = person')",
      "those cells are placed by that kind (or agent) only; 'only do X' keeps the agent out of everything else, and "
      "'X and nothing else' says both. "
      "Parts given to different agents may share cells: a shared cell goes to the part that names it more "
      "precisely (corners, then rows and columns, then strokes); between equals, to the part that runs through it "
      "rather than one that ends there (an H's legs, not its crossbar), then to the part named first",
      Example("Build the letter L; the human places the corner blocks", ("build the letter L", "the human places the corners")),
      Example("Build an L and let the robot handle the stem", ("build the letter L", "the robot places the stem")),
      Example("Build an L. The corners should be placed by the person.", ("build the letter L", "the human places the corners")),
      Example("Build an L; give the corners to h1", ("build the letter L", "h1 places the corners")),
      Example("Spell OK; the robot does the O and the person the K",
              ("build the word OK", "the robot places letter 1", "the human places letter 2")),
      Example("Build an L; the human should only do the bottom row",
              ("build the letter L", "the human places nothing but the bottom row")),
      Example("Build an L, let me do the corners", ("build the letter L", "the human places the corners")),
      Example("Build a U; the robot places the bottom row and nothing else",
              ("build the letter U", "the robot places the bottom row", "the robot places nothing but the bottom row")),
      Example("Build a T. The robot's task: the top bar", ("build the letter T", "the robot places the top bar")),
      Example("Build a T; the stem is the person's job", ("build the letter T", "the human places the stem")),
      Example("Build an L; the stem goes to the robot", ("build the letter L", "the robot places the stem")),
      Example("Build the E; the three bars go to the robot", ("build the letter E",
                                                               "the robot places the horizontal strokes")),
      Example("T: the stem is for the human", ("build the letter T", "the human places the stem")),
      Example("H, corners → human, rest → robot",
              ("build the letter H", "the human places the corners", "the robot places everything but the corners")),
      Example("X bottom row = person", ("build the letter X", "the human places the bottom row")),
      Example("For the letter U, the person make the down line", ("build the letter U", "the human places the bottom bar")),
      Example("Spell HI. I want the arm on the H, and the person on the I.",
              ("build the word HI", "the robot places letter 1", "the human places letter 2")),
      Example("Build a T, the top bar is for the human and the rest make the robot",
              ("build the letter T", "the human places the top bar", "the robot places everything but the top bar")),
      Example("I'd like an H where the person puts in the crossbar and the robot does everything else",
              ("build the letter H", "the human places the middle bar", "the robot places everything but the middle bar")),
      Example("I'll do the corners of the L myself, the robot does the rest",
              ("build the letter L", "the human places the corners", "the robot places everything but the corners")),
      Example("The arm is better at long straight runs, so let it do the stem of the L.",
              ("build the letter L", "the robot places the stem"), read_as={"it": "the arm"}),
      Example("Build an L, keep the robot's hands off the bottom row, the person can do those",
              ("build the letter L", "the robot never places the bottom row", "the human places the bottom row")),
      priority=100, needs=(Agent, C.GIVE))
def assign(clause: Clause, r: Reading) -> None:
    items = clause.items
    for i, item in enumerate(items):
        if isinstance(item, Agent) and not item.used:
            before = items[i - 1] if i > 0 else None
            pred = predicate(items, i + 1, (C.DO, C.BUILD))
            if item.me and pred.verb is None and not is_(before, C.LET):
                continue
            if pred.label:
                # "Robot: the vertical bar. Human: everything else."
                if _assign_parts(r, items, pred.end, item, pred.words, only=False):
                    r.last_assign = (item, False)
                continue
            if pred.verb is not None and not pred.neg:
                lead = is_(before, C.LET, C.ONLY) or (is_(before, C.BUILD) and before.norm in ("make", "makes"))
                words = [*pred.words, *([before] if lead else [])]
                if _assign_parts(r, items, pred.end, item, words, only=bool(pred.only)):
                    r.last_assign = (item, bool(pred.only))
                    continue
            if pred.verb is None and _possessive(item) and any(x.norm in JOB_NOUNS for x in pred.words):
                # "the person's job is the stem"
                if _assign_parts(r, items, pred.end, item, pred.words, only=False):
                    r.last_assign = (item, False)
                continue
            on = items[pred.end] if pred.end < len(items) else None
            if pred.verb is None and not pred.neg and is_(on, C.PREP) and on.norm == "on" and not item.me \
                    and (is_(before, C.WANT, C.WITH) or r.last_assign is not None or before is None):
                # "I want the arm on the H, and the person on the I": an agent put on a part is given it; so is one
                # that opens its statement ("T, arm on the top bar, ...")
                if _assign_parts(r, items, pred.end + 1, item, [*([before] if is_(before, C.WANT) else []), on],
                                 only=False):
                    r.last_assign = (item, False)
                    continue
            if pred.verb is None and not item.me and (r.last_assign is not None or _limited(r)):
                # "... and the person the K": the verb is the previous one's; "arm max 5, person the rest"
                only = r.last_assign[1] if r.last_assign is not None else False
                _assign_parts(r, items, i + 1, item, [], only=only)
        elif is_(item, C.GIVE) and item.norm not in ("save", "saves", "saved", "saving", "left"):
            _give(r, items, i)
        elif isinstance(item, Part) and not item.used:
            _passive(r, items, i)


def _assign_parts(r: Reading, items: list[Item], j: int, agent: Agent, words: list[Item], *, only: bool) -> bool:
    """'places the corners', 'places only the corners', 'places the corners only', 'places nothing but the
    corners' (nothing else)."""
    if j < len(items) and is_(items[j], C.ONLY) and items[j].norm in ("only", "just"):
        only, words, j = True, [*words, items[j]], j + 1
    elif j + 1 < len(items) and is_(items[j], C.NEG) and items[j].norm in ("nothing", "none") \
            and isinstance(items[j + 1], Word) and items[j + 1].norm in ("but", "except", "besides"):
        only, words, j = True, [*words, items[j], items[j + 1]], j + 2
    parts, end = parts_at(items, j)
    if not parts and _stands_for_parts(items, j) and r.named_parts:
        parts, end, words = r.named_parts, j + 1, [*words, items[j]]  # "the person can do those"
    if not parts:
        return False
    if _rest_of_limit(r, parts, agent):
        r.claim(agent, *words, *parts)
        return True
    if end < len(items) and is_(items[end], C.ONLY) and items[end].norm == "only":
        only, words = True, [*words, items[end]]
    selector = r.selector(parts)
    if selector is None:
        return False
    tail = _nothing_else(items, end)
    if tail and not selector.negate:
        # "places the bottom row and nothing else": that part, and nothing but that part
        r.add(AssignRule(**agent.who(), selector=selector, mode="only"), agent, *words, *parts)
        r.add(AssignRule(**agent.who(), selector=selector.model_copy(update={"negate": True}), mode="never"),
              agent, *words, *parts, *tail)
    elif only and not selector.negate:
        r.add(AssignRule(**agent.who(), selector=selector.model_copy(update={"negate": True}), mode="never"),
              agent, *words, *parts)
    else:
        r.add(AssignRule(**agent.who(), selector=selector, mode="only"), agent, *words, *parts)
    return True


def _stands_for_parts(items: list[Item], j: int) -> bool:
    """'those', 'them', 'that' as the object, at the end of its clause: the parts named before."""
    w = items[j] if j < len(items) else None
    nxt = items[j + 1] if j + 1 < len(items) else None
    return isinstance(w, Word) and not w.used and w.norm in PART_PRONOUNS \
        and (nxt is None or isinstance(nxt, Word) and (nxt.is_mark or nxt.concept in (C.FILLER, C.AND)))


def _limited(r: Reading) -> bool:
    return any(isinstance(x, (MaxBlocksRule, ShareRule)) for x in r.rules)


def _rest_of_limit(r: Reading, parts: list[Part], agent: Item) -> bool:
    """'the person can only do 2, the robot does the rest': with no part named before, the rest is what
    another agent's limit leaves, which says no rule more (not 'the robot places every block')."""
    return isinstance(agent, Agent) and all(p.rest for p in parts) and not r.mentioned and any(
        isinstance(x, (MaxBlocksRule, ShareRule)) and (x.agent_kind, x.agent) != (agent.kind if agent.id is None else None, agent.id)
        for x in r.rules)  # ("the human does a third of it, the robot the rest": the share's rest)


def _nothing_else(items: list[Item], end: int) -> list[Item]:
    """'and nothing else', ', nothing more', 'but no other part' after the parts an agent places."""
    k = end + 1 if end < len(items) and isinstance(items[end], Word) and not items[end].used \
        and items[end].norm in ("and", "but", ",") else end
    if k < len(items) and is_(items[k], C.ONLY) and items[k].value == "else":
        return [x for x in items[end:k + 1]]
    return []


def _give(r: Reading, items: list[Item], i: int) -> None:
    """give the corners to the human; give the human the corners; assign the robot to the stem."""
    verb = items[i]
    j = skip(items, i + 1, C.DET, C.FILLER, limit=2)
    if j < len(items) and isinstance(items[j], Agent):
        agent = items[j]
        k = j + 1
        if k < len(items) and is_(items[k], C.PREP, C.FOR):
            k += 1
        parts, _ = parts_at(items, k)
        selector = r.selector(parts) if parts else None
        if selector is not None:
            r.add(AssignRule(**agent.who(), selector=selector, mode="only"), verb, agent, *items[j + 1:k], *parts)
        return
    parts, k = parts_at(items, j)
    if parts and k + 1 < len(items) and is_(items[k], C.PREP, C.FOR) and isinstance(items[k + 1], Agent):
        selector = r.selector(parts)
        if selector is not None:
            r.add(AssignRule(**items[k + 1].who(), selector=selector, mode="only"), verb, *parts, items[k], items[k + 1])


def _possessive(agent: Item | None) -> bool:
    """'the person's', 'the robots'': an agent that owns what follows."""
    return isinstance(agent, Agent) and any(w.norm.endswith(("'s", "s'")) for w in agent.words)


def _job_after(items: list[Item], k: int) -> list[Item]:
    """'job', 'task', 'responsibility' after a possessive agent ("the person's job")."""
    return [items[k]] if k < len(items) and isinstance(items[k], Word) and not items[k].used \
        and items[k].norm in JOB_NOUNS else []


def _passive(r: Reading, items: list[Item], i: int) -> None:
    """'the corners should be placed by the person', 'the stem by the robot', 'the corners for the human',
    'the stem is the person's job', 'the stem goes to the human'."""
    if i > 0 and isinstance(items[i - 1], Part):
        return
    parts, j = parts_at(items, i)
    k = j
    seen: list[Item] = []
    while k < len(items) and k < j + 6 and isinstance(items[k], Word) and not items[k].used \
            and (items[k].concept in (C.MODAL, C.BE, C.PASSIVE, C.DO, C.ONLY, C.FILLER) or items[k].norm in GOES_TO):
        seen.append(items[k])
        k += 1
    if k + 1 < len(items) and is_(items[k], C.BUILD) and isinstance(items[k + 1], Agent):
        seen.append(items[k])  # "the rest make the robot": the object first, as some write it
        k += 1
    if k >= len(items):
        return
    if _possessive(items[k]) and (_job_after(items, k + 1) or _ends_clause(items, k + 1)) \
            and any(is_(x, C.BE) for x in seen):
        agent, marker = items[k], _job_after(items, k + 1)  # "the stem is the person's (job)"
    elif k + 1 < len(items) and isinstance(items[k + 1], Agent) and (
            is_(items[k], C.BY) or (is_(items[k], C.FOR) and all(is_(x, C.BE, C.MODAL, C.ONLY) for x in seen))
            or (is_(items[k], C.PREP) and items[k].norm == "to" and any(x.norm in GOES_TO for x in seen))
            or (is_(items[k], C.LIMIT) and items[k].norm == "up to" and any(is_(x, C.BE) for x in seen))):
        agent, marker = items[k + 1], [items[k]]  # "... by the person", "... goes to the human"
    elif isinstance(items[k], Agent) and seen and all(is_(x, C.DO, C.BUILD, C.MODAL) for x in seen) \
            and any(is_(x, C.DO, C.BUILD) for x in seen) and _ends_clause(items, k + 1):
        agent, marker = items[k], []  # "the rest make the robot", "the top bar does the person": the agent last
    elif isinstance(items[k], Agent) and not seen and r.last_assign is not None and _ends_clause(items, k + 1):
        agent, marker = items[k], []  # "the bottom part make the human, the rest the robot": the verb elided
    elif not seen and is_part_label(items, k):
        agent, marker = items[k + 1], [items[k]]  # "stem: human. bar: robot."
    else:
        return
    if _rest_of_limit(r, parts, agent):
        r.claim(*parts, *seen, *marker, agent)
        return
    selector = r.selector(parts)
    if selector is not None:
        r.add(AssignRule(**agent.who(), selector=selector, mode="only"), *parts, *seen, *marker, agent)
        r.last_assign = (agent, False)


def _ends_clause(items: list[Item], k: int) -> bool:
    """Nothing but filler and marks from k to the end of the clause."""
    return all(isinstance(x, Word) and (x.is_mark or x.concept in (C.FILLER, C.STOP)) for x in items[k:k + LOOK]) \
        and len(items) - k <= LOOK
