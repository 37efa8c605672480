"""A replica's hold on a mission's dispatch lease (store/interface.py, LeaseStore): renewed in a
thread of its own every third of its time to live, and the fence its dispatcher runs under
(execution/fence.py).

`held()` goes by this process's monotonic clock from the moment it *asked* for the last renewal
(not when the answer came), less a margin: the database's expiry is later than that, so this
replica stops before the database lets another take the lease, however slow the answer, and
whatever the two machines' wall clocks say. A renewal refused (expired, or taken), or a database
that does not answer before the lease runs out, loses it for good: `on_lost` is told once, and
the mission is another replica's (this one may take it again later, under a new epoch, like any
other). A database that does not answer for a moment, within the lease, costs nothing.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from .store import Lease, LeaseStore, StoreError

__all__ = ["LEASE_TTL_S", "DispatchLease"]

log = logging.getLogger("tessera.lease")

LEASE_TTL_S = 3.0  # how long a dead replica's lease blocks its mission: "a few seconds"
# The part of the time to live this process counts on: its clock may run a little slower than the
# database's (NTP slews at most 0.05 %), and a send begun just before the end must land before it.
SAFETY = 0.8


class DispatchLease:
    def __init__(
        self,
        store: LeaseStore,
        lease: Lease,
        ttl_s: float,
        *,
        asked_at: float,
        on_lost: Callable[[str], None],
        on_renewed: Callable[[], None] | None = None,
    ):
        self.store, self.ttl_s = store, ttl_s
        self.lease = lease
        self.epoch = lease.epoch
        self.on_lost, self.on_renewed = on_lost, on_renewed or (lambda: None)
        self._valid_until = asked_at + ttl_s * SAFETY
        self._lost = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._renew, daemon=True, name=f"lease-{lease.mission_id}")
        self._thread.start()

    def held(self) -> bool:
        return not self._lost.is_set() and time.monotonic() < self._valid_until

    def _renew(self) -> None:
        while not self._stop.wait(self.ttl_s / 3):
            asked = time.monotonic()
            try:
                renewed = self.store.renew_lease(self.lease, self.ttl_s)
            except StoreError as exc:  # the database away a moment: the lease holds until its end
                if time.monotonic() >= self._valid_until:
                    self._lose(f"the database did not renew its lease in time ({exc})")
                    return
                continue
            if renewed is None:
                self._lose("its lease expired, or another replica took it")
                return
            self.lease, self._valid_until = renewed, asked + self.ttl_s * SAFETY
            try:
                self.on_renewed()
            except Exception:  # the renewal is what matters; a failing check must not end it
                log.exception("mission %s: a check after renewing its lease failed", self.lease.mission_id)

    def _lose(self, why: str) -> None:
        self._lost.set()
        self.on_lost(why)

    def release(self) -> None:
        """The mission ended here (or the service stops): let go at once, so that another replica
        need not wait for the lease to expire."""
        self._stop.set()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout=self.ttl_s)
        if not self._lost.is_set():
            self._lost.set()
            try:
                self.store.release_lease(self.lease)
            except StoreError as exc:  # it expires by itself
                log.warning("mission %s: its lease was not let go (%s); it expires in %.0f s", self.lease.mission_id, exc, self.ttl_s)
