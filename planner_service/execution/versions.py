"""Which protocol version the planner speaks to each agent: the highest both know (agents list
theirs in `agent_profile`; one that lists none speaks 2). An agent's profile is asked when its
liveliness token appears, off the loop; until it answers, it is spoken to in version 2, which
every agent reads."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable

from agents.bus import Bus
from agents.protocol import AgentProfile, Keys, common_version, read

__all__ = ["AgentVersions"]


class AgentVersions:
    def __init__(self, bus: Bus) -> None:
        self.bus = bus
        self._spoken: dict[str, str] = {}
        self._lock = threading.Lock()

    def ask(self, agent_id: str, deliver: Callable[[str, tuple[str, ...]], None]) -> None:
        """Query the agent's profile on a thread of its own; hand the versions it lists to `deliver`."""
        def query() -> None:
            for reply in self.bus.query(Keys.profile(agent_id), timeout_s=1.0):
                try:
                    profile = read(AgentProfile, reply)
                except ValueError:
                    continue
                if profile.agent_id == agent_id:
                    deliver(agent_id, tuple(profile.protocol_versions))
                    return
        threading.Thread(target=query, daemon=True, name=f"profile-{agent_id}").start()

    def learned(self, agent_id: str, versions: Iterable[str]) -> None:
        with self._lock:
            self._spoken[agent_id] = common_version(list(versions))

    def forget(self, agent_id: str) -> None:
        """Whoever comes back under that id may be another agent."""
        with self._lock:
            self._spoken.pop(agent_id, None)

    def known(self) -> set[str]:
        with self._lock:
            return set(self._spoken)

    def of(self, agent_id: str) -> str:
        with self._lock:
            return self._spoken.get(agent_id, "2")

    def lowest(self, agents: Iterable[str]) -> str:
        """The version every one of `agents` reads: for what goes to all of them at once."""
        return min((self.of(a) for a in agents), key=int, default="2")
