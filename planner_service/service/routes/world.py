"""The world: `GET /v1/world`, the table the service plans for (grid, blocks, stocks, agents, as
the protocol's WorldLayout that the workers simulate), the clock of its workers, and the table as
it stands (every block where the live table puts it); `GET /v1/world/events`, the table live;
`POST /v1/world/reset`, the table read again from the table's sensing (`tessera world reset`)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request
from pydantic import BaseModel, ConfigDict, Field
from sse_starlette.sse import EventSourceResponse

from agents.protocol import WorldLayout
from planner_service.execution.world_layout import world_layout

from ..deps import authorize, known_query, manager_of, settings_of
from ..http_errors import ERROR_RESPONSES, ApiError
from ..missions import MissionManager, MissionStateError, NoSensing
from ..route import ServiceRoute
from ..table_view import TableView, table_view
from ..world_stream import table_events

__all__ = ["WorldView", "router"]

router = APIRouter(tags=["world"], route_class=ServiceRoute,
                   dependencies=[Depends(authorize), Depends(known_query)], responses=ERROR_RESPONSES)

STREAM = {200: {"description": "SSE: `table` (a TableView) once, then `pose` (a BlockMoved) for each block that moves",
                "content": {"text/event-stream": {"schema": {"type": "string"}}}}}


class WorldView(BaseModel):
    model_config = ConfigDict(extra="forbid")

    layout: WorldLayout = Field(description="the configured world: where the blocks start, not where they are")
    worker_speed: float = Field(description="actual task times are the workers' clock: wall seconds times this "
                                            "factor (0: flat out, and then plain wall seconds)")
    table: TableView = Field(description="the table as it stands: every block where its last accepted pose puts it")


@router.get("/v1/world", response_model=WorldView)
async def world(request: Request, settings=Depends(settings_of),
                manager: MissionManager = Depends(manager_of)) -> WorldView:
    return WorldView(layout=world_layout(request.app.state.world), worker_speed=settings.worker_speed,
                     table=table_view(manager.table.copy()))


@router.get("/v1/world/events", response_class=EventSourceResponse, responses=STREAM)
async def world_events(manager: MissionManager = Depends(manager_of)):
    """SSE: the table once, then every pose the table takes, whether a mission executes or not."""
    return EventSourceResponse(table_events(manager), ping=15)


class TableReset(BaseModel):
    model_config = ConfigDict(extra="forbid")

    sensed: int = Field(description="blocks the sensing reported")
    changed: list[str] = Field(description="blocks whose pose the table took from the sensing (it had them elsewhere)")
    refused: list[str] = Field(description="blocks whose sensed pose no table can hold (logged, not taken)")
    version: int = Field(description="the live table's version after the reset")


@router.post("/v1/world/reset", response_model=TableReset,
             responses={409: {"description": "a mission is executing: its dispatcher keeps the table until it ends"},
                        503: {"description": "no table sensing answered tessera/world/sensing"}})
def reset_world(manager: MissionManager = Depends(manager_of)) -> TableReset:
    """Read the whole table again from the table's sensing (the `observer`'s queryable,
    tessera/world/sensing), and take every block where the sensing has it: what an operator does
    after the table was poisoned, or moved by hand while the service was down."""
    try:
        return TableReset(**manager.reset_table())
    except MissionStateError as exc:
        raise ApiError(409, "conflict", str(exc)) from None
    except NoSensing as exc:
        raise ApiError(503, "no_sensing", str(exc)) from None
