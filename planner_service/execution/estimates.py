"""Asking the live agents, over the bus, what they think of the options grounding gives them; and
keeping what they said.

One `estimate_request` per (agent, source, cell) on `tessera/agents/{agent}/estimate`. All the
questions of a round go out at once and the round waits at most `timeout_s` (the protocol's 0.5 s)
for all of them together: an agent that never answers costs one time-out per round, not one per
question. An agent that left questions unanswered is reported `silent`, so that its planning does
not wait on it again in a later round. A question stays open longer than the round waits
(`answer_window_s`, 5 s): an agent slower than that (an arm working through 80 questions of a
cold start one after another) is not lost, its late answers are kept for the next plan.

Answers are kept for as long as they hold, across missions: one gatherer serves the whole
service. An answer depends on the agent as it is now, the table, and the two positions of its
question, so it is kept under
- the agent's *session*: forgotten when its liveliness token drops or comes up (whoever comes back
  under that id may be another arm, with another body);
- the fingerprint of the agent's *scope* (EstimateScope): the table's layout (grid, stock areas,
  blocks, the agent's own place, reach and motion model in it) and the profile the agent reports;
  a changed table, or a profile that changed, asks again;
- the question's block and cell positions (EstimateQuery.key): a block that moved is a new question.

Questions that are being asked already (another mission, planned at the same time, needs the same
answer) are not asked twice: the second asker waits for the first one's answer, within its own
time-out. Grounding gets the answers as a plain EstimateTable.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
import time
from collections import OrderedDict
from collections.abc import Iterable, Mapping
from concurrent.futures import Future
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass, field

from pydantic import ValidationError

from agents.bus import Bus
from agents.protocol import AgentProfile, EstimateReply, EstimateRequest, Keys, encode, read
from planner_service.domain.world import World
from planner_service.grounding.estimates import AgentEstimate, EstimateQuery, EstimateTable, Estimator

from .world_layout import world_layout

__all__ = ["ESTIMATE_TIMEOUT_S", "EstimateGatherer", "EstimateScope", "Gathered"]

ESTIMATE_TIMEOUT_S = 0.5
ANSWER_WINDOW_S = 5.0  # how long a question stays open: a late answer is kept for the next plan
MAX_KEPT = 50_000  # answers kept (the oldest go first): a few hundred per table and team in practice


@dataclass(frozen=True)
class EstimateScope:
    """What each agent's answers depend on besides the question: a fingerprint per agent id."""

    fingerprints: Mapping[str, str]

    @classmethod
    def of(cls, world: World, profiles: Mapping[str, AgentProfile | None] | None = None) -> EstimateScope:
        """The scope of planning on `world` with these profiles (agent id -> the profile it reported,
        None when it did not answer)."""
        layout = world_layout(world)
        shared = json.dumps(layout.model_dump(mode="json", exclude={"table", "agents", "protocol_versions"}),
                            sort_keys=True)
        prints = {}
        for agent in layout.agents:
            profile = (profiles or {}).get(agent.id)
            own = json.dumps([agent.model_dump(mode="json"), profile.model_dump(mode="json") if profile else None],
                             sort_keys=True)
            prints[agent.id] = hashlib.sha256(f"{shared}\n{own}".encode()).hexdigest()[:16]
        return cls(prints)


@dataclass(frozen=True)
class Gathered:
    """One round's outcome: the answers (asked now, or kept), and who stayed silent."""

    table: EstimateTable
    asked: int = 0  # questions sent in this round (not kept, not being asked by another round)
    answered: int = 0  # of those, answered in time
    silent: frozenset[str] = frozenset()  # agents with a question of this round unanswered
    seconds: float = 0.0


@dataclass(eq=False)
class _Pending:
    """A question being asked: its answer to come, and the session of the agent asked."""

    session: int
    future: Future = field(default_factory=Future)


class EstimateGatherer:
    """The service's memory of what the agents said, and the one way to ask them more."""

    def __init__(self, bus: Bus, *, timeout_s: float = ESTIMATE_TIMEOUT_S, answer_window_s: float = ANSWER_WINDOW_S,
                 max_kept: int = MAX_KEPT):
        self.bus, self.timeout_s, self.max_kept = bus, timeout_s, max_kept
        self.answer_window_s = max(answer_window_s, timeout_s)
        self._answers: OrderedDict[tuple, AgentEstimate] = OrderedDict()
        self._pending: dict[tuple, _Pending] = {}
        self._sessions: dict[str, int] = {}  # agent id -> how many times its liveliness changed
        self._lock = threading.Lock()

    def _key(self, scope: EstimateScope, query: EstimateQuery) -> tuple:
        agent = query.agent_id
        return (self._sessions.get(agent, 0), scope.fingerprints.get(agent, ""), *query.key)

    def known(self, scope: EstimateScope) -> EstimateTable:
        """Every kept answer that holds in this scope (to hand to a planning that cannot ask)."""
        with self._lock:
            found = {key[2:]: answer for key, answer in self._answers.items()
                     if key[0] == self._sessions.get(key[2], 0) and key[1] == scope.fingerprints.get(key[2], "")}
        return EstimateTable(found, timeout_s=self.timeout_s)

    def estimator(self, scope: EstimateScope, silent: Iterable[str] = ()) -> Estimator:
        """Grounding's Estimator for one planning in this scope: it asks what is not kept, and
        does not ask again an agent that stayed silent earlier in that planning (`silent`: before
        its first round)."""
        silent = set(silent)

        def ask(queries: list[EstimateQuery]) -> EstimateTable:
            gathered = self.gather(scope, queries, skip=silent)
            silent.update(gathered.silent)
            return gathered.table

        return ask

    def gather(self, scope: EstimateScope, queries: Iterable[EstimateQuery],
               skip: Iterable[str] = ()) -> Gathered:
        """Answers to `queries`: kept ones at once, the others asked now, all at once, waiting at most
        `timeout_s`. Agents in `skip` are not asked (they stayed silent earlier in this planning)."""
        started = time.monotonic()
        deadline = started + self.timeout_s
        found, mine, theirs = self._claim(scope, queries, set(skip))
        for query, key, pending in mine:
            self._send(query, key, pending)
        silent: set[str] = set()
        answered = 0
        # This round's questions, and those another round asked first: all waited for until this
        # round's deadline, no longer.
        for query, pending, own in [(q, p, True) for q, _, p in mine] + [(q, p, False) for q, p in theirs]:
            try:
                answer = pending.future.result(timeout=max(0.0, deadline - time.monotonic()))
            except FutureTimeout:  # still open: the answer, if it comes, is kept for the next plan
                answer = None
            if answer is None:
                silent.add(query.agent_id)
            else:
                found[query.key] = answer
                answered += own
        return Gathered(EstimateTable(found, timeout_s=self.timeout_s), asked=len(mine), answered=answered,
                        silent=frozenset(silent), seconds=time.monotonic() - started)

    def _claim(self, scope: EstimateScope, queries: Iterable[EstimateQuery], skipped: set[str]):
        """Sort the questions: answered already (found), to ask now (mine: claimed, so that another
        round waits for them rather than asking them again), or being asked by another round."""
        found: dict[tuple, AgentEstimate] = {}
        mine: list[tuple[EstimateQuery, tuple, _Pending]] = []
        theirs: list[tuple[EstimateQuery, _Pending]] = []
        with self._lock:
            for query in {q.key: q for q in queries}.values():
                key = self._key(scope, query)
                if key in self._answers:
                    found[query.key] = self._answers[key]
                    self._answers.move_to_end(key)
                elif query.agent_id in skipped:
                    continue
                elif key in self._pending:
                    theirs.append((query, self._pending[key]))
                else:
                    pending = self._pending[key] = _Pending(session=self._sessions.get(query.agent_id, 0))
                    mine.append((query, key, pending))
        return found, mine, theirs

    def _send(self, query: EstimateQuery, key: tuple, pending: _Pending) -> None:
        request = EstimateRequest(block_position_m=query.block_position_m, cell_position_m=query.cell_position_m)
        try:
            self.bus.query_nowait(Keys.estimate(query.agent_id), encode(request),
                                  lambda replies: self._settle(query, key, pending, replies),
                                  timeout_s=self.answer_window_s)
        except Exception:  # a bus that fails to ask is no answer: the built-in model stands
            self._settle(query, key, pending, [])

    def _settle(self, query: EstimateQuery, key: tuple, pending: _Pending, replies: list[bytes]) -> None:
        """The question ended (on the bus's thread): keep its answer, and hand it to the rounds
        waiting for it."""
        answer = _answer(query, replies)
        with self._lock:
            if self._pending.get(key) is pending:
                del self._pending[key]
            # An answer from a session that ended meanwhile is not kept: it may be another agent's.
            if answer is not None and self._sessions.get(query.agent_id, 0) == pending.session:
                self._answers[key] = answer
                while len(self._answers) > self.max_kept:
                    self._answers.popitem(last=False)
        if not pending.future.done():
            pending.future.set_result(answer)

    def forget(self, agent_id: str) -> None:
        """The agent's liveliness changed (it left, or came back: perhaps another arm under its id):
        its answers no longer hold, and an answer from its old session arriving now is not kept."""
        with self._lock:
            session = self._sessions.get(agent_id, 0)
            self._sessions[agent_id] = session + 1
            for key in [k for k in self._answers if k[2] == agent_id]:
                del self._answers[key]

    def sessions(self, agent_ids: Iterable[str]) -> tuple[tuple[str, int], ...]:
        """Which session of each agent the kept answers are from: it changes when its liveliness does."""
        with self._lock:
            return tuple((a, self._sessions.get(a, 0)) for a in sorted(agent_ids))

    def kept(self) -> int:
        with self._lock:
            return len(self._answers)


def _answer(query: EstimateQuery, payloads: list[bytes]) -> AgentEstimate | None:
    """The first valid reply from the agent asked (one from another id, or malformed, is none)."""
    for payload in payloads:
        try:
            reply = read(EstimateReply, payload)
        except ValidationError:
            continue
        if reply.agent_id != query.agent_id or not math.isfinite(reply.duration_s):
            continue
        return AgentEstimate(feasible=reply.feasible, duration_s=max(0.0, reply.duration_s), reason=reply.reason)
    return None
