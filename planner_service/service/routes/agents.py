"""`GET /v1/agents`: the world's agents alive now (Zenoh liveliness) with their profiles; `unknown`
lists any other id that holds a liveliness token (a stray or forged one), which the planner ignores.
`GET /v1/agents/{agent_id}`: one agent of the world, alive or not, with what the store learned of
it: `{"id", "kind", "model": {"prior", "posterior", "observations", ...}, "preferences"}`
(service/people.py)."""

from __future__ import annotations

import asyncio
import time

from fastapi import APIRouter, Depends

from ..deps import authorize, known_query, manager_of
from ..http_errors import ERROR_RESPONSES, ApiError, error_responses
from ..missions import MissionManager
from ..people import agent_view
from ..route import ServiceRoute

__all__ = ["router"]

router = APIRouter(tags=["agents"], route_class=ServiceRoute, dependencies=[Depends(authorize), Depends(known_query)], responses=ERROR_RESPONSES)


@router.get("/v1/agents")
async def agents(manager: MissionManager = Depends(manager_of)):
    profiles = await asyncio.to_thread(manager.profiles)  # Zenoh queries: off the event loop
    return {**profiles, "checked_at": time.time()}


@router.get("/v1/agents/{agent_id}", responses=error_responses(404, e404="no such agent in the world"))
async def agent(agent_id: str, manager: MissionManager = Depends(manager_of)):
    view = await asyncio.to_thread(agent_view, manager.world, manager.store, agent_id)  # SQLite: off the loop
    if view is None:
        known = ", ".join(a.id for a in manager.world.agents)
        raise ApiError(404, "not_found", f"no agent {agent_id} in the world (its agents: {known})")
    return view
