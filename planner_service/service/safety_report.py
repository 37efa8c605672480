"""What the safety monitor measured over one mission of the service (docs/safety.md), for its
stream and the console: the `safety_summary` event.

The monitor counts from the moment it started (`tessera/safety/summary`), and a service runs
many missions on one monitor. So the service asks it before a mission and after, and the mission's
figures are the difference: violations, protective stops, time slowed and stopped. The least
separation is a minimum over the monitor's life, not a count: it is the mission's only when it fell
during the mission (else None, and the event says so). A monitor that restarted in between (another
session, or another start time) counts from its start, which came after the mission's.
"""

from __future__ import annotations

import logging

from agents.bus import Bus
from agents.protocol import Keys, SafetySummary, read

__all__ = ["ASK_TIMEOUT_S", "ask_summary", "over_mission"]

log = logging.getLogger("tessera.service")

ASK_TIMEOUT_S = 2.0  # wall s; with no monitor on the bus the router answers at once, with none


def ask_summary(bus: Bus, timeout_s: float = ASK_TIMEOUT_S) -> SafetySummary | None:
    """The monitor's summary now; None if no monitor answers (none runs: flat out, `--no-safety`)."""
    for reply in bus.query(Keys.SAFETY_SUMMARY, timeout_s=timeout_s):
        try:
            return read(SafetySummary, reply)
        except ValueError as exc:  # pydantic's ValidationError is one
            log.warning("a safety summary that is not one: %s", exc)
    return None


def over_mission(before: SafetySummary | None, after: SafetySummary) -> dict:
    """The `safety_summary` event's data: `after` less `before`, when both are one monitor's life."""
    same = before is not None and (before.monitor, before.since_wall_s) == (after.monitor, after.since_wall_s)
    base = before if same else None

    def less(name: str) -> float:
        return getattr(after, name) - (getattr(base, name) if base is not None else 0)

    fell = after.min_separation_m is not None and (base is None or base.min_separation_m is None or after.min_separation_m < base.min_separation_m)
    return {
        "monitor": after.monitor,
        "counted_from": "mission" if base is not None else "monitor start",
        "violations_s": round(max(0.0, less("violations_s")), 4),
        "stops": max(0, int(less("stops"))),
        "reduced_speed_s": round(max(0.0, less("reduced_speed_s")), 3),
        "stopped_s": round(max(0.0, less("stopped_s")), 3),
        "min_separation_m": after.min_separation_m if fell else None,
        "protective_distance_m": after.protective_distance_m if fell else None,
        "min_separation_arm": after.min_separation_arm if fell else None,
        "min_separation_person": after.min_separation_person if fell else None,
        "monitor_p99_ms": after.monitor_p99_ms,  # over the monitor's life: a latency is no count
    }
