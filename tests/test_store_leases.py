"""The dispatch lease's contract (service/store/interface.py, LeaseStore), the same tests on both
backends: a real SQLite file and a real PostgreSQL database of the session's throwaway cluster.
One holder at a time, the epoch only growing, a lease lost for good once it expired, and one
winner when replicas race for it, each on a connection of its own."""

from __future__ import annotations

import threading
import time

import pytest

from planner_service.service.store import Lease, LeaseStore, open_store


@pytest.fixture(params=["sqlite", "postgresql"])
def where(request, tmp_path) -> str:
    if request.param == "sqlite":
        return str(tmp_path / "tessera.db")
    return request.getfixturevalue("postgres_url")


@pytest.fixture
def store(where):
    s = open_store(where)
    yield s
    s.close()


def test_one_holder_at_a_time_and_the_epoch_grows_at_every_take(store):
    assert isinstance(store, LeaseStore)
    assert store.lease("m1") is None
    a = store.take_lease("m1", "replica-a", 5.0)
    assert a is not None and (a.mission_id, a.holder, a.epoch) == ("m1", "replica-a", 1)
    assert a.expires == pytest.approx(store.clock() + 5.0, abs=1.0), "the database's clock"
    assert store.take_lease("m1", "replica-b", 5.0) is None, "held: refused"
    assert store.take_lease("m1", "replica-a", 5.0) is None, "a take is never a renewal, even by the holder"
    renewed = store.renew_lease(a, 10.0)
    assert renewed is not None and renewed.epoch == 1 and renewed.expires > a.expires
    assert store.renew_lease(Lease("m1", "replica-b", 1, 0.0), 5.0) is None, "only the holder renews"
    assert store.renew_lease(Lease("m1", "replica-a", 2, 0.0), 5.0) is None, "of its own epoch"
    assert store.take_lease("m2", "replica-b", 5.0).epoch == 1, "each mission its own lease"
    assert store.release_lease(renewed)
    assert not store.release_lease(renewed), "let go once"
    assert store.lease("m1").holder == ""
    b = store.take_lease("m1", "replica-b", 5.0)
    assert b is not None and b.epoch == 2, "a lease let go keeps its epoch: the next take is newer"
    assert store.renew_lease(renewed, 5.0) is None, "the old holder lost it"


def test_an_expired_lease_is_lost_even_before_another_takes_it(store):
    a = store.take_lease("m1", "replica-a", 0.3)
    time.sleep(0.5)
    assert store.renew_lease(a, 5.0) is None, "expired: the holder stopped, and must take it again"
    b = store.take_lease("m1", "replica-b", 5.0)
    assert b is not None and b.epoch == 2
    assert store.take_lease("m1", "replica-a", 5.0) is None
    assert store.lease("m1") == b


def test_the_lease_outlives_a_reopen_and_its_epoch_is_never_handed_out_again(where):
    first = open_store(where)
    try:
        for holder in ("a", "b", "c"):
            lease = first.take_lease("m1", holder, 5.0)
            assert first.release_lease(lease)
    finally:
        first.close()
    again = open_store(where)
    try:
        assert again.lease("m1").epoch == 3
        assert again.take_lease("m1", "d", 5.0).epoch == 4
    finally:
        again.close()


def test_replicas_racing_for_a_lease_get_one_winner_per_epoch(where):
    """Six connections take the same short lease over and over: every epoch had one holder."""
    open_store(where).close()  # migrated once, before the race
    stores = [open_store(where) for _ in range(6)]
    won: list[Lease] = []
    lock, start = threading.Lock(), threading.Barrier(len(stores))

    def race(n: int) -> None:
        start.wait()
        deadline = time.monotonic() + 1.5
        while time.monotonic() < deadline:
            lease = stores[n].take_lease("m1", f"replica-{n}", 0.05)
            if lease is not None:
                with lock:
                    won.append(lease)
            time.sleep(0.01)

    threads = [threading.Thread(target=race, args=(n,)) for n in range(len(stores))]
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=30)
    finally:
        for s in stores:
            s.close()
    epochs = [lease.epoch for lease in won]
    assert len(won) >= 3, "the lease changed hands"
    assert sorted(epochs) == list(range(1, len(won) + 1)), "each epoch taken by exactly one replica"
