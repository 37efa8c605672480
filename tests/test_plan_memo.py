"""Identical requests planned once (planner_service/service/plan_memo.py): concurrent ones share one
planning, a kept plan answers later ones, a refusal is shared, a cancelled planning is taken over."""

from __future__ import annotations

import asyncio

import pytest

from planner_service.errors import InfeasibleMission
from planner_service.service.plan_memo import PlanMemo


class Planner:
    """A planning that takes `seconds` and counts its runs."""

    def __init__(self, value="plan", keep=True, seconds=0.05, error: Exception | None = None):
        self.value, self.keep, self.seconds, self.error = value, keep, seconds, error
        self.runs = 0

    async def __call__(self):
        self.runs += 1
        await asyncio.sleep(self.seconds)
        if self.error is not None:
            raise self.error
        return self.value, self.keep


def test_concurrent_identical_requests_share_one_planning_and_a_kept_plan_answers_later_ones():
    async def main():
        memo, planner = PlanMemo(), Planner()
        values = await asyncio.gather(*(memo.plan("k", planner) for _ in range(10)))
        assert values == ["plan"] * 10 and planner.runs == 1
        assert await memo.plan("k", planner) == "plan" and planner.runs == 1
        other = Planner("other plan")
        assert await memo.plan("another key", other) == "other plan" and other.runs == 1
        assert memo.hits == 10

    asyncio.run(main())


def test_a_plan_a_new_planning_might_not_make_again_is_shared_but_not_kept():
    async def main():
        memo, planner = PlanMemo(), Planner(keep=False)
        assert await asyncio.gather(memo.plan("k", planner), memo.plan("k", planner)) == ["plan", "plan"]
        assert planner.runs == 1
        await memo.plan("k", planner)
        assert planner.runs == 2

    asyncio.run(main())


def test_a_refusal_is_shared_with_the_requests_waiting_for_it():
    async def main():
        memo = PlanMemo()
        planner = Planner(error=InfeasibleMission("no plan can satisfy the mission"))
        results = await asyncio.gather(*(memo.plan("k", planner) for _ in range(3)), return_exceptions=True)
        assert planner.runs == 1 and all(isinstance(r, InfeasibleMission) for r in results)
        with pytest.raises(InfeasibleMission):  # not kept: asked again, planned again
            await memo.plan("k", planner)
        assert planner.runs == 2

    asyncio.run(main())


def test_when_the_first_request_is_cancelled_a_waiting_one_plans_in_its_place():
    async def main():
        memo, planner = PlanMemo(), Planner(seconds=0.2)
        first = asyncio.create_task(memo.plan("k", planner))
        await asyncio.sleep(0.01)
        second = asyncio.create_task(memo.plan("k", planner))
        await asyncio.sleep(0.01)
        first.cancel()
        assert await second == "plan" and planner.runs == 2
        with pytest.raises(asyncio.CancelledError):
            await first

    asyncio.run(main())


def test_a_waiting_request_that_is_cancelled_leaves_the_planning_to_the_others():
    async def main():
        memo, planner = PlanMemo(), Planner(seconds=0.1)
        first = asyncio.create_task(memo.plan("k", planner))
        await asyncio.sleep(0.01)
        waiting = asyncio.create_task(memo.plan("k", planner))
        await asyncio.sleep(0.01)
        waiting.cancel()
        assert await first == "plan" and planner.runs == 1
        with pytest.raises(asyncio.CancelledError):
            await waiting

    asyncio.run(main())
