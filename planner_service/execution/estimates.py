"""Asking the live agents, over the bus, what they think of the options grounding gives them.

One `estimate_request` per (agent, source, cell) on `tessera/agents/{agent}/estimate`, all in
parallel, each waiting at most `timeout_s` (0.5 s) for its answer. Answers are kept for the
mission (`EstimateGatherer` is made once per mission), so planning it again, or a follow-up,
asks only what it has not heard; an agent's answers are forgotten when it disconnects, since a
worker that comes back may be another arm. Grounding gets the answers as a plain EstimateTable.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import ThreadPoolExecutor

from pydantic import ValidationError

from agents.bus import Bus
from agents.protocol import EstimateReply, EstimateRequest, Keys, encode, read
from planner_service.grounding.estimates import AgentEstimate, EstimateQuery, EstimateTable

__all__ = ["ESTIMATE_TIMEOUT_S", "EstimateGatherer"]

ESTIMATE_TIMEOUT_S = 0.5
MAX_PARALLEL = 32


class EstimateGatherer:
    """Callable as grounding's `Estimator`: queries in, the table of every answer so far out."""

    def __init__(self, bus: Bus, *, timeout_s: float = ESTIMATE_TIMEOUT_S, parallel: int = MAX_PARALLEL):
        self.bus, self.timeout_s, self.parallel = bus, timeout_s, parallel
        self._answers: dict[tuple, AgentEstimate] = {}
        self._lock = threading.Lock()
        # What the last call cost: for the bench and for notes.
        self.last_asked = 0
        self.last_answered = 0
        self.last_gather_s = 0.0

    def __call__(self, queries: list[EstimateQuery]) -> EstimateTable:
        with self._lock:
            fresh = list({q.key: q for q in queries if q.key not in self._answers}.values())
        started = time.perf_counter()
        answered: dict[tuple, AgentEstimate] = {}
        if fresh:
            with ThreadPoolExecutor(max_workers=min(self.parallel, len(fresh)), thread_name_prefix="estimate") as pool:
                for query, answer in zip(fresh, pool.map(self._ask, fresh)):
                    if answer is not None:
                        answered[query.key] = answer
        with self._lock:
            self._answers.update(answered)
            self.last_asked, self.last_answered = len(fresh), len(answered)
            self.last_gather_s = time.perf_counter() - started
            known = {q.key: self._answers[q.key] for q in queries if q.key in self._answers}
        return EstimateTable(known, timeout_s=self.timeout_s)

    def _ask(self, query: EstimateQuery) -> AgentEstimate | None:
        request = EstimateRequest(block_position_m=query.block_position_m, cell_position_m=query.cell_position_m)
        try:
            replies = self.bus.query(Keys.estimate(query.agent_id), encode(request), timeout_s=self.timeout_s)
        except Exception:  # a bus that fails to ask is no answer: the built-in model stands
            return None
        for payload in replies:
            try:
                reply = read(EstimateReply, payload)
            except ValidationError:
                continue
            if reply.agent_id != query.agent_id or not math.isfinite(reply.duration_s):
                continue
            return AgentEstimate(feasible=reply.feasible, duration_s=max(0.0, reply.duration_s), reason=reply.reason)
        return None

    def forget(self, agent_id: str) -> None:
        """Drop an agent's answers (it disconnected; whoever comes back under its id is asked anew)."""
        with self._lock:
            self._answers = {k: v for k, v in self._answers.items() if k[0] != agent_id}
