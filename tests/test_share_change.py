"""A re-allocation said in words: who lost and who gained how many of the tasks left, and the
makespan before and after (the repair's detail, and the chat's reply to a follow-up)."""

from __future__ import annotations

from agents.protocol import TaskRef
from planner_service.domain.status import TaskStatus
from planner_service.execution.share_change import Shares, describe_change
from planner_service.execution.tasks import TaskRecord


def task(agent: str, status: TaskStatus = TaskStatus.WAITING, *, cell=(1, 0), clear: str | None = None) -> TaskRecord:
    ref = TaskRef.clear(clear) if clear else TaskRef.place(cell)
    return TaskRecord(ref, agent, clear or "b01", cell, 0.0, 1.0, 1.0, status=status)


def test_a_person_who_gives_everything_up_and_the_arm_that_takes_it():
    before = [task("h1", TaskStatus.STARTED), task("h1"), task("h1"), task("r1"), task("r1", TaskStatus.DONE)]
    after = [task("h1", TaskStatus.STARTED), task("r1"), task("r1"), task("r1"), task("r1", TaskStatus.DONE)]
    words = describe_change(Shares.of(before), Shares.of(after), 31.42, 53.46)
    assert words == "h1 places no more blocks after the one in hand; r1 takes 2 more (all 3 left); makespan 31.4 → 53.5 s"


def test_a_share_that_shrinks_and_one_that_starts_from_nothing_and_clears_apart():
    before = [task("h1"), task("h1"), task("h1"), task("r1", clear="b07")]
    after = [task("h1"), task("r2"), task("r2"), task("r2", clear="b07")]
    words = describe_change(Shares.of(before), Shares.of(after), 20.0, 18.0)
    assert words == ("h1 places 1 block (was 3); r1 clears no more blocks; r2 takes 2 (2 in all); "
                     "r2 takes 1 clear (all 1 left); makespan 20.0 → 18.0 s")


def test_a_repair_that_moved_nobody_says_so():
    same = [task("h1"), task("r1")]
    assert describe_change(Shares.of(same), Shares.of(same), 10.0, 10.0) == \
        "nobody's share of the tasks left changed; makespan 10.0 → 10.0 s"


def test_a_repair_with_nothing_left_to_move_says_so():
    gone = [task("h1", TaskStatus.DONE), task("r1", TaskStatus.STARTED)]
    assert describe_change(Shares.of(gone), Shares.of(gone), 10.0, 9.5) == \
        "no task was left to re-allocate; makespan 10.0 → 9.5 s"
