"""Failover between real replica processes: one Zenoh router (`tessera router`) on loopback, two
`tessera serve --replica` on one PostgreSQL database of the session's throwaway cluster, and a
simulated worker per agent (`tessera worker`, MuJoCo). The replica that dispatches the mission is
killed with SIGKILL in the middle of it: the other takes the lease once it expires, resumes the
mission from the stored log, the stored table and the agents' progress, and finishes it verified,
every task done exactly once (the workers' own count: each finished task ran once). The time from
the kill until the survivor holds the lease, and until an agent accepted its first assignment, is
printed. The processes and the checks are bench/replica_harness.py's, which `python -m bench
failover` repeats at random moments."""

from __future__ import annotations

from bench.replica_harness import (
    AGENTS,
    LEASE_TTL_S,
    Api,
    Deployment,
    Host,
    free_port,
    outcome,
    progress,
    start_mission,
    take_over,
    wait_done,
    wait_lease,
    wait_ready,
)
from planner_service.service.store import open_store


def test_the_dispatching_replica_killed_mid_mission_another_finishes_it_every_task_once(postgres_url, tmp_path):
    here = Host()
    with Deployment(tmp_path) as deployment:
        endpoint = deployment.router("router", here, free_port())
        apis = {name: Api(deployment.replica(name, here, postgres_url, endpoint, free_port())) for name in ("a", "b")}
        for agent, kind in AGENTS:
            deployment.worker(agent, kind, here, endpoint)
        for api in apis.values():
            wait_ready(api)
        store = open_store(postgres_url)
        mission, _ = start_mission(apis["a"], apis["b"], "Build the letter L within the grid")
        wait_done(apis["b"], mission, 2)
        lease = wait_lease(store, mission)
        victim = deployment.holder_of(lease.holder)
        survivor = "b" if victim == "a" else "a"
        failover = take_over(store, mission, lease, deployment.kill(victim))
        assert deployment.holder_of(failover["holder"]) == survivor and failover["epoch"] == lease.epoch + 1
        assert failover["first_accepted_s"] is not None, "the new holder sent nothing"
        print(
            f"\nfailover: lease taken {failover['took_lease_s']:.2f} s after the kill (ttl {LEASE_TTL_S:g} s), "
            f"the new holder's first assignment accepted {failover['first_accepted_s']:.2f} s after the kill"
        )
        result = outcome(apis[survivor], mission, lambda: progress((), endpoint))
        assert result["ok"], result
        assert store.lease(mission).holder == "", "let go when the mission ended"
        store.close()
        said = deployment.said(survivor)
    assert "Traceback" not in said and "took the lease of mission" in said, said[-3000:]
