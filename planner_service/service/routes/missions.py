"""Missions as resources: list, read, execute, cancel, and the SSE event stream."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from fastapi import APIRouter, Depends, Header, Query, Request
from sse_starlette.sse import EventSourceResponse

from planner_service.domain.status import MissionStatus

from ..deps import authorize, caller_of, known_query, manager_of, store_of
from ..event_stream import mission_events
from ..http_errors import ERROR_RESPONSES, ApiError, error_responses
from ..missions import MissionManager, MissionStateError, UnknownMission
from ..route import ServiceRoute
from ..store import Store

__all__ = ["router"]

NOT_FOUND = error_responses(404, e404="no such mission")
ACTION = error_responses(404, 409, e404="no such mission")

router = APIRouter(tags=["missions"], route_class=ServiceRoute,
                   dependencies=[Depends(authorize), Depends(known_query)], responses=ERROR_RESPONSES)


async def _view(manager: MissionManager, mission_id: str) -> dict[str, Any]:
    try:
        return await asyncio.to_thread(manager.view, mission_id)
    except UnknownMission:
        raise ApiError(404, "not_found", f"no mission {mission_id}") from None


def _for_caller(views: list[dict[str, Any]], store: Store, request: Request) -> list[dict[str, Any]]:
    """The views as this caller may see them: a conversation's id drives it (POST /v1/chat), so it
    is shown only to the conversation's owner, and only when the service has an API token (without
    one, every caller looks alike and the id is the conversation's only key: routes/chat.py)."""
    ids = sorted({v["conversation_id"] for v in views if v.get("conversation_id")})
    owners = store.conversation_owners(ids) if ids and request.app.state.token is not None else {}
    me = caller_of(request, None)
    return [v if v.get("conversation_id") is None or owners.get(v["conversation_id"]) == me
            else {**v, "conversation_id": None} for v in views]


async def _shown(manager: MissionManager, store: Store, request: Request, mission_id: str) -> dict[str, Any]:
    view = await _view(manager, mission_id)
    return (await asyncio.to_thread(_for_caller, [view], store, request))[0]


def _page(manager: MissionManager, store: Store, request: Request, limit: int,
          offset: int) -> tuple[list[dict[str, Any]], int]:
    rows, total = store.mission_page(limit, offset)
    views = []
    for row in rows:
        try:
            views.append(manager.view(row.id))
        except UnknownMission:  # deleted by the retention rule meanwhile
            total -= 1
    return _for_caller(views, store, request), total


@router.get("/v1/missions")
async def missions(request: Request, limit: int = Query(50, ge=1, le=500, description="missions per page"),
                   offset: int = Query(0, ge=0, le=1_000_000_000, description="missions to skip, newest first"),
                   manager: MissionManager = Depends(manager_of), store: Store = Depends(store_of)):
    """The missions, newest first, one page at a time; `next` is the next page's URL (null at the end).
    `conversation_id` only for the caller's own conversations (null otherwise), with an API token."""
    views, total = await asyncio.to_thread(_page, manager, store, request, limit, offset)
    more = offset + limit < total
    return {"missions": views, "total": total, "limit": limit, "offset": offset,
            "next": f"/v1/missions?limit={limit}&offset={offset + limit}" if more else None}


@router.get("/v1/missions/{mission_id}", responses=NOT_FOUND)
async def mission(mission_id: str, request: Request, manager: MissionManager = Depends(manager_of),
                  store: Store = Depends(store_of)):
    return await _shown(manager, store, request, mission_id)


async def _act(manager: MissionManager, mission_id: str, act: Callable[[str], str]) -> str:
    """Execute or cancel: 404 for no such mission, 409 when it cannot do that now."""
    await _view(manager, mission_id)
    try:
        return await asyncio.to_thread(act, mission_id)
    except MissionStateError as exc:
        raise ApiError(409, "conflict", str(exc)) from None
    except UnknownMission:  # removed by the retention setting since the check above
        raise ApiError(404, "not_found", f"no mission {mission_id}") from None


@router.post("/v1/missions/{mission_id}/execute", status_code=202, responses=ACTION)
async def execute(mission_id: str, manager: MissionManager = Depends(manager_of)):
    state = await _act(manager, mission_id, manager.execute)
    return {"id": mission_id, "status": MissionStatus.QUEUED, "message": state,
            "events": f"/v1/missions/{mission_id}/events"}


@router.post("/v1/missions/{mission_id}/cancel", responses=ACTION)
async def cancel(mission_id: str, manager: MissionManager = Depends(manager_of)):
    return {"id": mission_id, "message": await _act(manager, mission_id, manager.cancel)}


@router.get("/v1/missions/{mission_id}/events", responses=NOT_FOUND)
async def events(mission_id: str, manager: MissionManager = Depends(manager_of), store: Store = Depends(store_of),
                 last_event_id: int = Header(0, ge=0, le=2**62, description="SSE: go on after this sequence number")):
    """SSE: the log so far (after Last-Event-ID, if sent), the blocks' last poses, then live, then the final status."""
    await _view(manager, mission_id)
    return EventSourceResponse(mission_events(manager, store, mission_id, after=last_event_id), ping=15)
