"""The table's SSE stream: the table once on connect, then every pose it takes, mission or not.

The live table is the source. The stream subscribes to the manager's table notifications before
it takes its first snapshot, so nothing falls between the two; a notification only says "the table
took a pose": the stream takes a new snapshot and sends each block whose pose differs from the one
it sent last. So a client always ends with the table as it is, and no pose goes out twice; two
poses of one block that come faster than the stream reads may go out as the second alone. Nothing
polls: the stream sleeps until the manager tells it something (sse-starlette sends the pings).

Events: `table` once, a TableView `{"version", "blocks": [...]}`; then `pose`, a BlockMoved
`{"version", "block"}`, for each block that moved. The stream never ends by itself; a client that
reconnects gets the whole table again.
"""

from __future__ import annotations

from collections.abc import AsyncIterator

from .missions import MissionManager
from .table_view import BlockMoved, block_view, table_view

__all__ = ["table_events"]


async def table_events(manager: MissionManager) -> AsyncIterator[dict]:
    live = manager.listen_table()
    try:
        snapshot = manager.table.copy()
        yield {"event": "table", "data": table_view(snapshot).model_dump_json()}
        sent, version = dict(snapshot.poses), snapshot.version
        while True:
            await live.get()
            while not live.empty():  # poses that came together: one snapshot for them all
                live.get_nowait()
            snapshot = manager.table.copy()
            if snapshot.version <= version:
                continue
            version = snapshot.version
            for block_id, pose in snapshot.poses.items():
                if pose == sent.get(block_id):
                    continue
                sent[block_id] = pose
                if (view := block_view(snapshot, block_id)) is not None:
                    yield {"event": "pose", "data": BlockMoved(version=version, block=view).model_dump_json()}
    finally:
        manager.unlisten_table(live)
