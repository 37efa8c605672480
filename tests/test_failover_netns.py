"""Failover across real network boundaries: the hosts are network namespaces on veth pairs
(bench/failover_lab.py has the picture), a Zenoh router in each of the workers' cell and the two
replicas' hosts, meshed with `tessera router --connect`; the workers in the cell, a `serve
--replica` in each of the other two, bound to its own address with an API token; the bus under a
users file, each router's links signed in as that router, so nothing runs --insecure; PostgreSQL
in a namespace of its own, on a network of its own, reached by both replicas with its password. The dispatching replica is
killed with SIGKILL mid-mission: the other takes its lease and ends the mission verified, every task
done exactly once (the workers' own count). The link cut and the router restart are the bench's
(`python -m bench failover --failover-netns`). Skipped, with the reason, without root or `ip`."""

from __future__ import annotations

import random

import pytest
from outside_network import on_this_machine

from bench.netns import unavailable as no_namespaces
from bench.pg_cluster import unavailable as no_postgres


@pytest.mark.skipif(bool(no_namespaces() or no_postgres()), reason=str(no_namespaces() or no_postgres()))
def test_the_dispatching_replica_killed_on_another_host_the_mission_ends_verified_every_task_once(tmp_path):
    from bench.failover_lab import NETWORKS, FailoverLab
    from bench.netns import _namespaces
    from planner_service.service.store import open_store

    # The lab's addresses exist only in the namespaces it makes: this machine, for the network guard.
    with on_this_machine(*NETWORKS), FailoverLab(tmp_path) as lab, lab.ops():
        names = [n for n in _namespaces() if n.startswith(lab.net.name(""))]
        assert len(names) == 6, names  # the switch and the five hosts
        store = open_store(lab.db)
        try:
            row = lab.scenario("kill", "Build the letter L within the grid", store, random.Random(0))
        finally:
            store.close()
        said = lab.deployment.said(row["took_over"])
    print(
        f"\nfailover across namespaces: lease taken {row['took_lease_s']:.2f} s after the kill, "
        f"first assignment accepted {row['first_accepted_s']} s after"
    )
    assert row["ok"], row
    assert row["took_over"] != row["dispatcher"] and row["lease_epochs"] == 2
    assert "took the lease of mission" in said and "Traceback" not in said, said[-3000:]
    assert not [n for n in _namespaces() if n in names], "the namespaces are gone"
