"""A restarted service goes on counting a mission's plan revisions where the killed one stopped.

Found by the soak's observer (bench/plan_observer.py): two repairs, kill -9, restart, a third
repair. Real processes on loopback: `tessera serve --spawn-workers` (2 arms, 2 people, workers
flat out), a `drop` sim_fault to each arm from a peer of the test's own, the observer on the
service's router. It is also the suite's soak restart (bench/soak.py's `restart` scenario, with
repairs on both sides of the kill): every revision passes the observer's checks and no task runs
twice."""

from __future__ import annotations

import time

from bench.soak import Service, agent_runs, free_port, observe, sim_fault


def _drop_each_arm(observer, arms, heard_within_s: float = 0.0) -> None:
    for arm in arms:
        heard = observer.publish(f"tessera/sim/faults/{arm}", sim_fault(arm), heard_within_s=heard_within_s)
        assert heard or not heard_within_s, f"{arm}'s worker never came back to the router"


def test_revisions_go_on_counting_across_a_restart(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    service = Service(tmp_path, ["--zenoh-listen", endpoint])
    observer = None
    heard: list[tuple[int, str]] = []
    try:
        service.start()
        observer = observe(endpoint, service.alive)
        assert observer is not None and service.wait_ready(), "the service never became ready with its four agents"
        check = observer.checker.plan

        def plan(update, at=None):
            heard.append((update.get("revision"), update["replan"]["reason"]))
            return check(update, at)

        observer.checker.plan = plan
        mission, chat = service.chat_and_go("Build the letter L within the grid")
        arms = sorted({a["agent_id"] for a in chat["plan"]["schedule"]["assignments"] if a["agent_id"].startswith("r")})
        assert len(arms) == 2, chat["plan"]["schedule"]["assignments"]
        _drop_each_arm(observer, arms)   # each arm's next grasp fails: a task_failed repair each
        deadline = time.monotonic() + 30
        while len(heard) < 2 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert [r for r, _ in heard] == [1, 2], heard
        service.kill9()
        deadline = time.monotonic() + 10
        while observer.connected():  # the router went with the service: the observer notices first
            assert time.monotonic() < deadline, "the observer still sees the killed service's router"
            time.sleep(0.02)
        service.start()
        # Each drop goes out as soon as its arm's worker (and the observer) are back on the new router,
        # while the restarted service is still waiting for its team: it strikes the arm's first grasp
        # after the restart. Sent later, it could come after an arm's last grasp (no third repair);
        # sent before they are back, it would reach nobody.
        _drop_each_arm(observer, arms, heard_within_s=60)
        assert service.wait_ready()
        view = service.wait_end(mission, 120)
        time.sleep(0.5)  # the last plan_update reaches the observer
        runs = agent_runs(observer, mission)  # what each agent says it did, asked before the workers stop
        problems = observer.summary()["problems"]
    finally:
        service.stop()
        if observer is not None:
            observer.close()
    assert view is not None and view["status"] == "done", view
    revisions = [r for r, _ in heard]
    assert len(heard) >= 3 and revisions == list(range(1, len(heard) + 1)), f"revisions heard in order: {revisions}"
    # Every repair the bus carried is in the mission's record too, and no other.
    assert len(view["replans"]) == len(heard), ([r["at_s"] for r in view["replans"]], heard)
    # The soak's verdicts on the run: every revision passed the observer's checks (no agent booked
    # twice, no waiting task before the repair, the makespan right, no false failure), and the agents
    # that answered ran each task once.
    assert problems == [], problems
    assert set(runs["agents_answered"]) >= {"r1", "r2"} and runs["finished"] > 0 and runs["ran_twice"] == [], runs
