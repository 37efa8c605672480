"""The soak's independent plan checker (bench/plan_observer.py) on hand-made plan_update dicts:
what the protocol documents is what it holds the planner to."""

from __future__ import annotations

import ast
import copy
from pathlib import Path

from bench.plan_observer import PlanChecker, check_update, on_cell

ROOT = Path(__file__).resolve().parent.parent

LAYOUT = {"type": "world_layout", "cols": 8, "rows": 8, "cell_pitch_m": 0.08, "origin_m": [0, 0],
          "blocks": [{"id": "b01", "size_m": 0.04}, {"id": "b02", "size_m": 0.04}, {"id": "b03", "size_m": 0.04}]}


def task(task_id, agent, start, end, status="waiting", *, block="b01", cell=(1, 0), attempt=1, kind="place"):
    return {"schema_version": "2", "type": "planned_task", "task_id": task_id, "kind": kind, "agent_id": agent,
            "block_id": block, "cell": list(cell), "destination_m": None, "planned_start_s": start,
            "planned_end_s": end, "status": status, "attempt": attempt}


def update(revision=1, tasks=None, *, makespan=None, reason="late", plan_time_s=None, mission="m-1"):
    tasks = tasks if tasks is not None else [
        task("place_1_0", "r1", 0.0, 5.4, "done", block="b01", cell=(1, 0)),
        task("place_1_1", "r1", 5.4, 10.8, "started", block="b02", cell=(1, 1)),
        task("place_1_2", "r1", 10.8, 16.2, block="b03", cell=(1, 2)),
        task("place_2_6", "h1", 0.0, 4.7, "done", block="b04", cell=(2, 6)),
        task("place_3_6", "h1", 4.7, 9.7, "started", block="b05", cell=(3, 6)),
        task("place_5_6", "h1", 9.7, 14.0, block="b07", cell=(5, 6)),
        # Withdrawn work holds no agent's time: overlapping it is no double-booking.
        task("place_4_6", "h1", 5.0, 30.0, "cancelled", block="b06", cell=(4, 6)),
    ]
    replan = {"schema_version": "2", "type": "replan", "at_s": 9.8, "reason": reason, "decision": "shift",
              "makespan_before_s": 15.0, "makespan_after_s": 16.2 if makespan is None else makespan,
              "solve_time_s": 0.0, "handled_in_s": 0.01, "tasks_changed": 1, "detail": ""}
    if plan_time_s is not None:
        replan["plan_time_s"] = plan_time_s
    return {"schema_version": "2", "type": "plan_update", "mission_id": mission, "revision": revision,
            "replan": replan, "tasks": tasks}


def checks(problems) -> list[str]:
    return [p.check for p in problems]


def test_a_good_update_passes_every_check():
    problems, checkable = check_update(update(plan_time_s=9.0), None)
    assert problems == [] and checkable


def test_without_plan_time_s_the_waiting_check_cannot_be_made():
    problems, checkable = check_update(update(), None)
    assert problems == [] and not checkable


def test_a_double_booking_is_caught():
    bad = update()
    bad["tasks"][2]["planned_start_s"] = 10.0   # place_1_2 starts while place_1_1 still holds r1 until 10.8
    problems, _ = check_update(bad, None)
    assert checks(problems) == ["double_booking"] and problems[0].among == "live"
    assert "r1 is double-booked: place_1_1" in problems[0].message and "place_1_2" in problems[0].message


def test_a_done_task_counts_for_double_booking_and_2_ms_are_tolerated():
    tasks = [task("a", "r1", 0.0, 5.0, "done"), task("b", "r1", 4.999, 9.0)]
    assert check_update(update(tasks=tasks, makespan=9.0), None)[0] == []
    tasks[1]["planned_start_s"] = 4.99
    problems = check_update(update(tasks=tasks, makespan=9.0), None)[0]
    assert checks(problems) == ["double_booking"] and problems[0].among == "done"


def test_a_waiting_task_before_the_repair_is_caught():
    problems, checkable = check_update(update(plan_time_s=10.0), None)   # place_5_6 waits from 9.7
    assert checkable and checks(problems) == ["before_repair"]
    assert "place_5_6 of h1" in problems[0].message and "plan_time_s 10.0" in problems[0].message
    # A task under way started before the repair, rightly: only waiting ones are held to it.
    assert check_update(update(plan_time_s=9.7), None)[0] == []


def test_a_wrong_makespan_is_caught():
    problems, _ = check_update(update(makespan=15.0), None)
    assert checks(problems) == ["makespan"]
    assert "16.200" in problems[0].message
    # Failed and cancelled tasks do not count towards it.
    tasks = update()["tasks"] + [task("place_5_6", "h1", 20.0, 40.0, "failed")]
    assert check_update(update(tasks=tasks), None)[0] == []


def test_a_skipped_revision_is_caught():
    checker = PlanChecker()
    assert checker.plan(update(1), at=1.0) == []
    problems = checker.plan(update(3), at=2.0)
    assert checks(problems) == ["revision"] and "revision 3 came after revision 1 (expected 2)" in problems[0].message
    assert checker.revisions == 2 and checker.revisions_failed == 1


def test_a_revision_that_goes_back_or_repeats_is_caught_and_counted_once():
    checker = PlanChecker()
    for revision, at in ((1, 1.0), (2, 2.0), (3, 3.0)):
        assert checker.plan(update(revision), at=at) == []
    assert checks(checker.plan(update(2), at=4.0)) == ["revision"]    # e.g. a restarted planner counting anew
    assert checker.plan(update(3), at=5.0) == []                       # judged from the one received before
    assert checks(checker.plan(update(3), at=6.0)) == ["revision"]
    assert checker.revisions_failed == 2


def test_the_first_revision_heard_must_be_1():
    assert checks(PlanChecker().plan(update(2), at=1.0)) == ["revision"]


def test_a_gap_is_excused_only_across_the_observers_own_outage():
    checker = PlanChecker()
    checker.plan(update(1), at=1.0)
    checker.outages.append((1.5, 2.5))
    assert checker.plan(update(3), at=3.0) == [] and checker.excused_gaps == 1
    assert checks(checker.plan(update(5), at=4.0)) == ["revision"]     # no outage between these two
    checker.outages.append((4.5, 5.0))
    assert checks(checker.plan(update(5), at=6.0)) == ["revision"]     # an outage never excuses going back


def test_updates_of_two_missions_are_counted_apart():
    checker = PlanChecker()
    assert checker.plan(update(1, mission="m-a"), at=1.0) == []
    assert checker.plan(update(1, mission="m-b"), at=2.0) == []
    assert checker.plan(update(2, mission="m-a"), at=3.0) == []


def _pose(block, xy, z=0.02, q=(1.0, 0.0, 0.0, 0.0), cell=None):
    return {"type": "block_pose", "block_id": block, "position_m": [xy[0], xy[1], z], "quaternion_wxyz": list(q),
            "moved_by": "r1", "cell": cell}


def _retry_after_done(checker: PlanChecker, pose: dict | None, *, agent_said_failed=False) -> list:
    """place_1_0 (b01 to [1, 0]) reported done, then a task_failed repair retries it as attempt 2."""
    checker.plan(update(1, tasks=[task("place_1_0", "r1", 0.0, 5.4, "started")], makespan=5.4), at=1.0)
    checker.event({"type": "task_event", "mission_id": "m-1", "task_id": "place_1_0", "agent_id": "r1",
                   "event": "failed" if agent_said_failed else "done", "reason": ""}, at=2.0)
    if pose is not None:
        checker.pose(pose, at=2.1)
    retried = [task("place_1_0", "r1", 6.0, 11.4, "released", attempt=2)]
    return checker.plan(update(2, tasks=retried, makespan=11.4, reason="task_failed"), at=3.5)


def test_a_task_failed_for_a_block_the_bus_showed_in_place_is_a_false_failure():
    checker = PlanChecker(LAYOUT)
    problems = _retry_after_done(checker, _pose("b01", (-0.2, 0.28)))   # the centre of [1, 0]
    assert checks(problems) == ["false_failure"] and len(checker.false_failures) == 1
    assert "place_1_0 was failed by revision 2" in problems[0].message
    assert checker.revisions_failed == 0   # counted apart from the plan checks


def test_a_real_failure_is_not_a_false_one():
    assert _retry_after_done(PlanChecker(LAYOUT), _pose("b01", (-0.38, 0.1))) == []          # back in the stock
    assert _retry_after_done(PlanChecker(LAYOUT), None) == []                                 # no pose ever came
    assert _retry_after_done(PlanChecker(LAYOUT), _pose("b01", (-0.2, 0.28), q=(0.92, 0.38, 0, 0))) == []  # tipped over
    assert _retry_after_done(PlanChecker(LAYOUT), _pose("b01", (-0.2, 0.28)), agent_said_failed=True) == []


def test_on_cell_follows_the_protocols_completion_rule():
    assert on_cell(_pose("b01", (-0.2, 0.28)), [1, 0], LAYOUT)
    assert on_cell(_pose("b01", (-0.2 + 0.019, 0.28)), [1, 0], LAYOUT)          # within a quarter pitch
    assert not on_cell(_pose("b01", (-0.2 + 0.021, 0.28)), [1, 0], LAYOUT)
    assert not on_cell(_pose("b01", (-0.2, 0.28), z=0.04), [1, 0], LAYOUT)       # not resting on the table
    assert on_cell(_pose("b01", (0, 0), cell=[1, 0]), [1, 0], None)               # no layout: the pose's own cell


def test_the_checker_shares_no_code_with_the_planner():
    tree = ast.parse((ROOT / "bench" / "plan_observer.py").read_text())
    imported = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module}
    assert not imported & {"planner_service", "cp_models", "agents", "sim", "bench"}, imported


def test_the_checker_does_not_change_what_it_is_given():
    given = update(plan_time_s=9.0)
    kept = copy.deepcopy(given)
    PlanChecker().plan(given, at=1.0)
    assert given == kept


def _router(endpoint: str):
    import json

    import zenoh

    conf = zenoh.Config()
    conf.insert_json5("mode", '"router"')
    conf.insert_json5("listen/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


def test_the_observer_hears_and_checks_what_a_real_zenoh_router_carries():
    import json
    import socket
    import time

    from bench.plan_observer import BusObserver

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        endpoint = f"tcp/127.0.0.1:{s.getsockname()[1]}"
    router = _router(endpoint)
    heard = []
    try:
        with BusObserver(endpoint, open_timeout_s=10) as observer:
            observer.hooks.append(heard.append)
            time.sleep(0.5)  # the subscriptions reach the router
            router.put("tessera/missions/m-1/plan", json.dumps(update(1)))
            router.put("tessera/missions/m-1/events/r1", json.dumps(
                {"type": "task_event", "mission_id": "m-1", "task_id": "place_1_1", "agent_id": "r1", "event": "done"}))
            router.put("tessera/world/blocks/b02", json.dumps(_pose("b02", (-0.2, 0.2))))
            router.put("tessera/missions/m-1/plan", b"not json")
            router.put("tessera/missions/m-1/plan", json.dumps(update(3)))
            deadline = time.monotonic() + 5
            while observer.summary()["revisions"] < 2 and time.monotonic() < deadline:
                time.sleep(0.05)
            seen = observer.summary()
    finally:
        router.close()
    assert seen["revisions"] == 2 and seen["revisions_failed"] == 1 and seen["unreadable"] == 1
    assert seen["events"] == 1 and seen["poses"] == 1 and heard[0]["task_id"] == "place_1_1"
    assert [p["check"] for p in seen["problems"]] == ["revision"]
