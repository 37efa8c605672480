"""A mission picked up again (a new lease holder, a restarted planner) hears what its agents send
from the moment it asks them their progress, not only once its run has started.

Found by tests/test_replicas.py (issue 26) in a fresh-clone CI run: the new holder asked h1 its
progress while h1 had place_2_6 in hand, so the task stayed `started`; h1 finished it a moment
later, before the new dispatcher subscribed to the mission's events (and a `done` heard while the
run waited for its team was dropped too). Nobody logged that `done`, h1 sat idle, and the mission
waited for a task that had ended, until its deadline. In-process here: the agent's answer and its
`done` are sent in that order, before the run starts."""

from __future__ import annotations

import pytest
from test_dispatcher import PARAMS, L, run

from agents.bus import InMemoryBus
from agents.protocol import AgentProgress, BlockPose, Keys, TaskEvent, encode
from planner_service.domain.status import ExecutionOutcome, TaskStatus
from planner_service.domain.world import default_world
from planner_service.pipeline import plan

SPEED = 8.0


@pytest.fixture(scope="module")
def lab():
    """The world, the plan, and h1's first task: in h1's hand when the mission is picked up."""
    world = default_world()
    result = plan(L, world, parameters=PARAMS)
    first = min((a for a in result.schedule.assignments if a.agent_id == "h1"), key=lambda a: a.start_s)
    return world, result, first


@pytest.mark.parametrize("speed", [SPEED, 0.0], ids=["paced", "flat-out"])
def test_a_task_its_agent_ends_right_after_answering_the_progress_is_done_once_and_the_mission_ends(lab, speed):
    world, result, first = lab
    asked = []

    def picked_up(d) -> None:
        record = d.records[first.task_id]
        # The previous holder's log: h1 accepted and started its first task.
        events = [TaskEvent(mission_id=d.mission_id, task_id=record.wire_id, agent_id="h1", event=e) for e in ("accepted", "started")]
        h1 = InMemoryBus(d.bus.hub)  # h1's worker, as it reports: on its own keys

        def progress() -> list[AgentProgress]:
            asked.append(d.mission_id)
            answer = [AgentProgress(agent_id="h1", current=f"{d.mission_id}/{record.wire_id}"), AgentProgress(agent_id="r1")]
            # h1 ends the task the moment after it answered: its block's pose, then its `done`.
            pose = BlockPose(
                block_id=first.block_id,
                position_m=(*world.grid.cell_center_m(first.cell), 0.02),
                quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
                moved_by="h1",
                cell=first.cell,
            )
            h1.publish(Keys.block(first.block_id, "h1"), encode(pose))
            h1.publish(
                Keys.events(d.mission_id, "h1"), encode(TaskEvent(mission_id=d.mission_id, task_id=record.wire_id, agent_id="h1", event="done"))
            )
            return answer

        d.resume(events, [], progress)
        assert record.status == TaskStatus.STARTED, "h1 had it in hand when it answered"

    r = run(result=result, speed=speed, before_run=picked_up, deadline_s=20.0)
    assert asked, "the agents were asked their progress"
    assert r.report.outcome == ExecutionOutcome.VERIFIED, r.report.message
    task = next(t for t in r.report.tasks if t.task_id == first.task_id)
    assert task.status == TaskStatus.DONE
    done = [t for w in r.workers.values() for t in w.done]
    assert first.task_id not in {t.split("/")[-1] for t in done} and len(done) == len(set(done)), (
        "the task h1 ended before the pick-up was not sent again, and no task was done twice"
    )
