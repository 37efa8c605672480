"""Telling an agent that died from a router that went away, and catching up after the router's back.

When the planner is a client of an external router and that router stops, every liveliness token
drops at once, and messages sent meanwhile are lost. That is not the team disappearing: a router
back within `outage_wait_s` (30 s) must not fail the mission. So a dropped token is judged only
after `settle_s`, by when the session knows whether it still has its router:

- still connected: the agent is gone (the dispatcher fails, or re-plans, as before);
- not connected: an outage. Wait for the router, then for the agents with work left, then ask
  them their `progress` (what they finished while nobody heard) and resume, as a restarted
  planner does.

An outage longer than `outage_wait_s`, or agents that do not come back within it, end the wait.

In a router mesh the planner's router can stay while the agents' goes (their cell's router
restarted, its link cut): every agent of the team drops, the session still connected. That is
waited out the same way: the team all gone at once is their router more likely than each of them
dying, and failing at once is the only other way (nobody is left to re-plan to), while judging them
lost and re-planning as they come back would have a task done twice (one still at work, unheard).
One agent dropping while another of the team is there is that agent gone, as before.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass, field
from enum import Enum

from pydantic import ValidationError

from agents.bus import Bus
from agents.protocol import AgentProgress, Keys, decode

__all__ = ["OUTAGE_WAIT_S", "SETTLE_S", "Link", "LinkVerdict", "LinkWatch", "ask_progress"]

SETTLE_S = 1.0        # a dropped token is judged this long after it dropped
OUTAGE_WAIT_S = 30.0  # how long a router outage may last, agents' return included


class Link(Enum):
    STEADY = "steady"          # connected; `lost` holds the agents confirmed gone
    OUTAGE = "outage"          # no router, or agents not back yet after it returned: wait
    RECONNECTED = "reconnected"  # the router and every agent asked for are back: catch up now
    GAVE_UP = "gave_up"        # the outage outlasted outage_wait_s


@dataclass(frozen=True)
class LinkVerdict:
    state: Link
    lost: list[str] = field(default_factory=list)
    message: str = ""


class LinkWatch:
    def __init__(self, connected: Callable[[], bool], *, settle_s: float = SETTLE_S,
                 outage_wait_s: float = OUTAGE_WAIT_S, clock: Callable[[], float] = time.monotonic):
        self.connected, self.settle_s, self.outage_wait_s, self.clock = connected, settle_s, outage_wait_s, clock
        self.down_since: dict[str, float] = {}
        self.outage_since: float | None = None
        self.theirs = False  # the outage is the agents' router's (a mesh), not this session's
        self.outages = 0
        self.lasted_s: list[float] = []  # each outage, from the tokens dropping to the catch-up

    def agent_down(self, agent: str) -> None:
        self.down_since.setdefault(agent, self.clock())

    def agent_up(self, agent: str) -> None:
        self.down_since.pop(agent, None)

    def poll(self, missing: Collection[str] = (), *, anyone_left: bool = True) -> LinkVerdict:
        """Where the link stands; `missing` are the agents with work left that are not alive,
        `anyone_left` whether any agent of the team is."""
        now = self.clock()
        if not self.connected():
            if self.outage_since is None:
                self.outage_since, self.outages, self.theirs = min([now, *self.down_since.values()]), self.outages + 1, False
            self.down_since.clear()  # with the router gone every token drops: none of that is news
        elif (self.outage_since is None and missing and not anyone_left
              and all(now - self.down_since.get(a, now) >= self.settle_s for a in missing)):
            # The whole team dropped, this session's router still here: theirs went.
            self.outage_since, self.outages, self.theirs = min(self.down_since[a] for a in missing), self.outages + 1, True
            self.down_since.clear()
        if self.outage_since is None:
            return LinkVerdict(Link.STEADY, lost=sorted(a for a, t in self.down_since.items() if now - t >= self.settle_s))
        waited = now - self.outage_since
        if self.connected() and not missing:
            return LinkVerdict(Link.RECONNECTED)
        if waited > self.outage_wait_s:
            what = (f"agents {', '.join(sorted(missing))} did not come back" if self.connected()
                    else "the router did not come back")
            lost = (f"every agent of the team dropped {waited:.0f} s ago (their router, or all of them?)" if self.theirs
                    else f"lost the Zenoh router {waited:.0f} s ago")
            return LinkVerdict(Link.GAVE_UP, message=f"{lost} and {what} within {self.outage_wait_s:g} s")
        return LinkVerdict(Link.OUTAGE)

    def recovered(self) -> float:
        """The catch-up is done; how long the outage lasted, in seconds."""
        lasted = self.clock() - (self.outage_since or self.clock())
        self.lasted_s.append(lasted)
        self.outage_since = None
        self.down_since.clear()
        return lasted


def ask_progress(bus: Bus, agents: Iterable[str], *, timeout_s: float = 2.0, attempts: int = 3) -> list[AgentProgress]:
    """Each agent's `agent_progress`. An agent that just reconnected may not have its queryable
    declared again yet, so an empty answer is asked again, `attempts` times."""
    reports = []
    for agent in agents:
        for _ in range(attempts):
            replies = bus.query(Keys.progress(agent), timeout_s=timeout_s)
            found = [m for m in map(_progress_or_none, replies) if m is not None and m.agent_id == agent]
            if found:
                reports.append(found[0])
                break
            time.sleep(0.2)
    return reports


def _progress_or_none(payload: bytes) -> AgentProgress | None:
    try:
        message = decode(payload)
    except ValidationError:
        return None
    return message if isinstance(message, AgentProgress) else None
