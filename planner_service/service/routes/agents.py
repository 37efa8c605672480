"""`GET /v1/agents`: the world's agents alive now (Zenoh liveliness) with their profiles; `unknown`
lists any other id that holds a liveliness token (a stray or forged one), which the planner ignores."""

from __future__ import annotations

import asyncio
import time

from fastapi import APIRouter, Depends

from ..deps import authorize, known_query, manager_of
from ..http_errors import ERROR_RESPONSES
from ..missions import MissionManager
from ..route import ServiceRoute

__all__ = ["router"]

router = APIRouter(tags=["agents"], route_class=ServiceRoute,
                   dependencies=[Depends(authorize), Depends(known_query)], responses=ERROR_RESPONSES)


@router.get("/v1/agents")
async def agents(manager: MissionManager = Depends(manager_of)):
    profiles = await asyncio.to_thread(manager.profiles)  # Zenoh queries: off the event loop
    return {**profiles, "checked_at": time.time()}
