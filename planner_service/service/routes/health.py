"""Liveness and readiness: answered on the event loop at once, never behind other work."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request
from fastapi.responses import JSONResponse

from ..deps import check_token, known_query
from ..http_errors import ApiError, error_responses
from ..route import ServiceRoute

__all__ = ["router"]

router = APIRouter(tags=["health"], route_class=ServiceRoute, dependencies=[Depends(known_query)],
                   responses=error_responses(422, always=(), e422="an unknown query parameter"))


@router.get("/healthz")
async def healthz():
    return {"status": "ok"}


@router.get("/readyz", responses={503: {"description": "still starting: the Zenoh session and store, or (with "
                                                     "--spawn-workers) the spawned team"}})
async def readyz(request: Request):
    """Ready: the store and the Zenoh session are up and, with --spawn-workers, every agent of the
    spawned team is alive. Agent ids only with the API token (when the service has one); the
    counts for anyone, so that a health check can say what it waits for."""
    state = request.app.state
    if not state.ready:
        return JSONResponse({"status": "starting"}, status_code=503)
    world = {a.id for a in state.world.agents}  # a token for another id is no agent of ours
    alive = state.manager.alive() & world
    missing = sorted(state.running.team - alive)
    body: dict = {"status": "starting" if missing else "ready", "agents_alive": len(alive)}
    if state.running.team:
        body["agents_missing"] = len(missing)
        body["message"] = (f"waiting for {len(missing)} of the {len(state.running.team)} spawned agents" if missing
                           else "the spawned team is alive")
    try:
        check_token(request)
    except ApiError:
        pass  # who is connected is for the token's holders
    else:
        body["agents"] = sorted(alive)
        if state.running.team:
            body["missing"] = missing
    return JSONResponse(body, status_code=503 if missing else 200)
