"""Which bus session holds each agent id: the planner gives an agent's work to one process only.

Two processes can claim one agent id: a worker restarted by hand while the one a service spawned is
still reconnecting, say. Before protocol 4 both subscribed to the same tasks key and both carried
out every task. From protocol 4 an agent's liveliness token carries its session
(`tessera/agents/{agent}/alive/{session}`), the first session seen holds the id, and its tasks go to
that session's own key. Any other session claiming the id is told on its own key that it is refused
(`session_refused`); a worker that reads it stops. When the holder goes, the next live session (one
that did not stop) holds the id, and listeners see the agent go down and come back: it is another
process, with nothing in hand.

An agent of protocol 2 or 3 declares the bare token `tessera/agents/{agent}/alive` and reads the bare
tasks key; it is one more session here, with the session chunk "" (two of those cannot be told apart,
as before).

One registry per planner process: the service's missions share it, so they agree on the holder.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

from agents.bus import Bus, Handle
from agents.protocol import Keys, SessionRefused, encode

__all__ = ["AgentSessions", "SessionListener"]

log = logging.getLogger("tessera.sessions")

SessionListener = Callable[[str, bool], None]  # (agent id, up): the agent has a holder, or none


class AgentSessions:
    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self._lock = threading.Lock()
        self._live: dict[str, dict[str, None]] = {}  # agent -> its live sessions, first seen first
        self._listeners: list[SessionListener] = []
        self._watch: Handle | None = None
        self.refused: dict[str, int] = {}  # agent -> sessions refused so far (for the operator)

    def start(self) -> AgentSessions:
        if self._watch is None:
            self._watch = self.bus.watch_liveliness(Keys.ALIVE_ALL, self._on_token)
        return self

    def close(self) -> None:
        if self._watch is not None:
            self._watch.close()
            self._watch = None

    def listen(self, listener: SessionListener) -> Callable[[], None]:
        """Call `listener` for each agent that has a holder now (as liveliness history does), then on
        every change. Returns the function that stops it."""
        with self._lock:
            self._listeners.append(listener)
            present = [agent for agent, sessions in self._live.items() if sessions]
        for agent in present:
            listener(agent, True)

        def stop() -> None:
            with self._lock:
                if listener in self._listeners:
                    self._listeners.remove(listener)

        return stop

    # --- what the planner asks ------------------------------------------------------------------

    def holder(self, agent_id: str) -> str | None:
        """The session the agent's work goes to ("" for an agent of protocol 2 or 3), None if none."""
        with self._lock:
            return next(iter(self._live.get(agent_id, {})), None)

    def tasks_key(self, agent_id: str) -> str:
        return Keys.tasks(agent_id, self.holder(agent_id) or "")

    def alive(self) -> set[str]:
        with self._lock:
            return {agent for agent, sessions in self._live.items() if sessions}

    # --- the tokens -----------------------------------------------------------------------------

    def _on_token(self, key: str, up: bool) -> None:
        agent, session = Keys.agent_of(key), Keys.session_of(key)
        if not agent:
            return
        with self._lock:
            sessions = self._live.setdefault(agent, {})
            before = next(iter(sessions), None)
            if up:
                sessions.setdefault(session, None)
            else:
                sessions.pop(session, None)
            after = next(iter(sessions), None)
            listeners = list(self._listeners)
            if up and after != session:
                self.refused[agent] = self.refused.get(agent, 0) + 1
        if up and after is not None and after != session:
            self._refuse(agent, session, after)
        if before != after:
            changes = ([(agent, False)] if before is not None else []) + ([(agent, True)] if after is not None else [])
            for listener in listeners:
                for change in changes:
                    listener(*change)

    def _refuse(self, agent: str, session: str, holder: str) -> None:
        reason = (f"agent {agent} is already connected in session {holder or '(protocol 3)'}; this session "
                  f"({session or '(protocol 3)'}) gets no work while that one is alive")
        log.warning("refused a second session of %s: %s", agent, reason)
        if not session:  # an agent of protocol 2 or 3 cannot be told apart on its bare key
            return
        self.bus.publish(Keys.tasks(agent, session),
                         encode(SessionRefused(agent_id=agent, session=session, held_by=holder, reason=reason)))
