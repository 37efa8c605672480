"""A mission's tasks as its log tells them: the last repaired plan (or the first plan), each task's
status from the events of its current attempt. What `GET /v1/missions/{id}` shows of a run."""

from __future__ import annotations

from typing import Any

from agents.protocol import TaskRef

__all__ = ["mission_tasks"]

_STATUS_OF_EVENT = {"accepted": "accepted", "started": "started", "done": "done", "failed": "failed"}


def mission_tasks(assignments: list[dict], plan_updates: list[dict], task_events: list[dict], *,
                  ended: bool) -> list[dict[str, Any]]:
    """One entry per task: id, kind, agent, block, cell, planned times, attempt and status (done,
    cancelled or failed once the mission `ended`)."""
    if plan_updates:
        tasks = [{k: t[k] for k in ("task_id", "kind", "agent_id", "block_id", "cell", "planned_start_s",
                                    "planned_end_s", "status", "attempt")} for t in plan_updates[-1]["tasks"]]
    else:
        tasks = [{"task_id": a["task_id"], "kind": _kind(a["task_id"]), "agent_id": a["agent_id"],
                  "block_id": a.get("block_id"),
                  "cell": a.get("cell"), "planned_start_s": a["start_s"], "planned_end_s": a["end_s"],
                  "status": "waiting", "attempt": 1} for a in assignments]
    latest: dict[tuple[str, str], str] = {}
    for e in task_events:
        latest[(e["task_id"], e["agent_id"])] = _STATUS_OF_EVENT.get(e["event"], "waiting")
    for task in tasks:
        ref = TaskRef.parse_or_none(task["task_id"])
        wire = TaskRef(ref.kind, ref.cell, ref.block, ref.round, task["attempt"]).wire if ref else task["task_id"]
        if task["status"] not in ("done", "cancelled"):
            task["status"] = latest.get((wire, task["agent_id"]), task["status"])
        if ended and task["status"] not in ("done", "failed"):
            task["status"] = "cancelled"
    return tasks


def _kind(task_id: str) -> str:
    ref = TaskRef.parse_or_none(task_id)
    return ref.kind if ref is not None else "place"
