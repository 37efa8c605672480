"""A replica's hold on a lease (service/dispatch_lease.py), on a real store of each backend: renewed
while it runs, lost at once when another replica has it, let go for the next one at the end."""

from __future__ import annotations

import threading
import time

import pytest

from planner_service.service.dispatch_lease import DispatchLease
from planner_service.service.store import Lease, open_store


@pytest.fixture(params=["sqlite", "postgresql"])
def where(request, tmp_path) -> str:
    if request.param == "sqlite":
        return str(tmp_path / "tessera.db")
    return request.getfixturevalue("postgres_url")


def test_a_held_lease_is_renewed_past_its_time_to_live_and_let_go_at_the_end(where):
    store = open_store(where)
    try:
        lease = store.take_lease("m1", "a", 0.6)
        held = DispatchLease(store, lease, 0.6, asked_at=time.monotonic(), on_lost=lambda why: pytest.fail(why))
        time.sleep(1.5)  # more than twice its time to live
        assert held.held() and store.take_lease("m1", "b", 0.6) is None
        held.release()
        assert not held.held()
        assert store.take_lease("m1", "b", 0.6).epoch == 2, "free at once, for the next replica"
    finally:
        store.close()


def test_a_replica_whose_lease_another_took_stops_at_once(where):
    mine, theirs = open_store(where), open_store(where)
    lost = threading.Event()
    try:
        lease = mine.take_lease("m1", "a", 0.6)
        held = DispatchLease(mine, lease, 0.6, asked_at=time.monotonic(), on_lost=lambda why: lost.set())
        # Another replica let it go for it (as an operator might) and took it: the next renewal fails.
        assert theirs.release_lease(Lease("m1", "a", lease.epoch, 0.0))
        assert theirs.take_lease("m1", "b", 5.0).epoch == 2
        assert lost.wait(2.0), "told at the next renewal"
        assert not held.held()
        held.release()
        assert theirs.lease("m1").holder == "b", "the loser lets go of nothing"
    finally:
        mine.close()
        theirs.close()
