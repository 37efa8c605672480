"""`GET /v1/agents`: the world's agents alive now (Zenoh liveliness) with their profiles; `unknown`
lists any other id that holds a liveliness token (a stray or forged one), which the planner ignores.
`GET /v1/agents/{agent_id}`: one agent of the world, alive or not, with what the store learned of
it: `{"id", "kind", "model": {"prior", "posterior", "observations", ...}, "preferences"}`
(service/people.py).
`DELETE /v1/agents/{agent_id}/preferences`: withdraw every preference of that person that holds;
`DELETE /v1/agents/{agent_id}/preferences/{preference_id}`: that one (service/preferences.py). Both
answer `{"withdrawn": [...], "agent": {...}}`; a mission planned already keeps what it was planned
with (the chat's withdrawal plans the conversation's mission again)."""

from __future__ import annotations

import asyncio
import time

from fastapi import APIRouter, Depends, Path

from ..deps import authorize, known_query, manager_of
from ..http_errors import ERROR_RESPONSES, ApiError, error_responses
from ..missions import MissionManager
from ..people import agent_view
from ..preferences import withdraw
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


def _person(manager: MissionManager, agent_id: str) -> None:
    agent = manager.world.agent(agent_id)
    if agent is None:
        known = ", ".join(a.id for a in manager.world.agents)
        raise ApiError(404, "not_found", f"no agent {agent_id} in the world (its agents: {known})")
    if agent.kind != "human":
        raise ApiError(404, "not_found", f"{agent_id} is an arm: only people have preferences")


def _withdrawn(manager: MissionManager, agent_id: str, ids: list[int] | None) -> dict:
    gone = withdraw(manager.store, agent_id, ids=ids)
    return {"withdrawn": [p.to_json() for p in gone], "agent": agent_view(manager.world, manager.store, agent_id)}


@router.delete("/v1/agents/{agent_id}/preferences", responses=error_responses(404, e404="no such person in the world"))
async def forget_preferences(agent_id: str, manager: MissionManager = Depends(manager_of)):
    _person(manager, agent_id)
    return await asyncio.to_thread(_withdrawn, manager, agent_id, None)


@router.delete("/v1/agents/{agent_id}/preferences/{preference_id}",
               responses=error_responses(404, e404="no such person, or no such preference of theirs that holds"))
async def forget_preference(agent_id: str, preference_id: int = Path(ge=1, le=2**62, description="its id, as listed"),
                            manager: MissionManager = Depends(manager_of)):
    _person(manager, agent_id)
    answer = await asyncio.to_thread(_withdrawn, manager, agent_id, [preference_id])
    if not answer["withdrawn"]:
        raise ApiError(404, "not_found", f"{agent_id} has no preference #{preference_id} that holds")
    return answer
