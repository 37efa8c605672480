"""A mission's SSE stream: the log so far, the blocks' last poses, then live, then the final status.

The event log in the store is the source. The stream subscribes to the mission manager's
notifications before it reads the history, so nothing falls between the two; a notification that
the log grew makes it read the log after the last sequence number it sent, so every logged event
goes out exactly once, in order, however notifications and history overlap. Nothing polls: the
stream sleeps until the manager tells it something (sse-starlette sends the keep-alive pings).
On a replica (`--replica`) the manager also tells it what other replicas stored (PostgreSQL's
LISTEN/NOTIFY); a replica on SQLite, which has no notifications, reads the log every second.

Events: one per log entry, named by its kind (`task`, and any kind the log gains, e.g.
`plan_update`), with `id` its sequence number; `pose` for a block's pose (on connect, the table's
pose of each block this mission moved last; then each pose as the mission's dispatcher takes it;
the whole table, mission or not, is the world's stream, world_stream.py); and last
`status` with `{"status", "message"}` once the mission has ended. A client that reconnects with
`Last-Event-ID` gets the log from there on, not again from the start.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator

from planner_service.domain.status import MissionStatus

from .missions import MissionManager
from .store import Store

__all__ = ["mission_events"]


async def mission_events(manager: MissionManager, store: Store, mission_id: str, after: int = 0) -> AsyncIterator[dict]:
    """`after`: the last sequence number the client has (SSE's Last-Event-ID), to go on from there."""
    live = manager.listen(mission_id)
    last = after

    async def logged_since() -> list[dict]:
        nonlocal last
        items = await asyncio.to_thread(store.events, mission_id, last)
        if items:
            last = items[-1]["seq"]
        return [{"event": item["kind"], "id": str(item["seq"]), "data": json.dumps(item)} for item in items]

    def final(status: str, message: str) -> dict:
        return {"event": "status", "data": json.dumps({"status": status, "message": message})}

    try:
        for event in await logged_since():
            yield event
        for stored in (await asyncio.to_thread(store.table_poses, mission_id)).values():
            yield {"event": "pose", "data": json.dumps(stored.pose)}
        row = await asyncio.to_thread(store.mission, mission_id)
        if row is None or row.status.terminal:
            for event in await logged_since():
                yield event
            yield final(row.status if row else MissionStatus.FAILED, row.message if row else "the mission is gone")
            return
        while True:
            if manager.streams_poll:  # a replica that hears only its own writes: the log read every second
                try:
                    item = await asyncio.wait_for(live.get(), 1.0)
                except TimeoutError:
                    row = await asyncio.to_thread(store.mission, mission_id)
                    item = {"kind": "logged", "seq": last + 1} if row is None or not row.status.terminal else {
                        "kind": "status", "status": row.status, "message": row.message}
            else:
                item = await live.get()
            if item["kind"] == "pose":
                yield {"event": "pose", "data": json.dumps({k: v for k, v in item.items() if k != "kind"})}
            elif item["kind"] == "logged" and item["seq"] > last:
                for event in await logged_since():
                    yield event
            elif item["kind"] == "status" and MissionStatus(item["status"]).terminal:
                for event in await logged_since():  # whatever was logged before the end
                    yield event
                yield final(item["status"], item.get("message", ""))
                return
    finally:
        manager.unlisten(mission_id, live)
