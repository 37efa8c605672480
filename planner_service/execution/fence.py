"""The fence a dispatcher runs under when several replicas share one database: the epoch of its
dispatch lease (service/dispatch_lease.py holds and renews it), which every assignment and cancel
carries (protocol 6, docs/protocol.md), and whether the lease is still held. A dispatcher whose
fence is down sends nothing more and stops at its next turn: another replica carries the mission on.
A dispatcher with no fence (one service alone, the demo, the tests) sends no epoch.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["Fence"]


@runtime_checkable
class Fence(Protocol):
    epoch: int

    def held(self) -> bool:
        """Still the mission's dispatcher: the lease was renewed, by this process's own clock, less
        than its time to live ago (so never later than the database lets another take it)."""
