"""A request's work stops when its client leaves.

Starlette runs an endpoint to its end even when the client has closed the connection: a chat
request that plans for a minute keeps its worker processes busy for that minute, for nobody.
`unless_disconnected` runs the work beside a watch on the connection (ASGI's `http.disconnect`,
which the server sends when the socket closes) and cancels the work when the client goes first.
Cancelling reaches the worker process: offload.py's calls stop their worker (pebble kills it), and
the plan memo lets whoever waited for that plan make it (plan_memo.py).
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Awaitable
from typing import TypeVar

from starlette.requests import Request
from starlette.types import Receive

from .http_errors import ApiError

__all__ = ["ClientLeft", "unless_disconnected"]

T = TypeVar("T")
log = logging.getLogger("tessera.service")


class ClientLeft(ApiError):
    """The client closed the connection before the answer was ready (nginx's 499: nobody reads it)."""

    def __init__(self, what: str):
        super().__init__(499, "client_closed", f"the client closed the connection; {what} was stopped")


async def _disconnected(receive: Receive) -> None:
    while (await receive())["type"] != "http.disconnect":
        pass  # the body was read already: nothing else comes before the disconnect


async def unless_disconnected(request: Request, work: Awaitable[T], what: str) -> T:
    """`work`'s result, or ClientLeft once the client has gone (the work cancelled by then)."""
    task = asyncio.ensure_future(work)
    watch = asyncio.ensure_future(_disconnected(request.receive))
    started = time.monotonic()
    try:
        await asyncio.wait({task, watch}, return_when=asyncio.FIRST_COMPLETED)
    finally:  # this request cancelled itself (the server shutting down): both go with it
        if not task.done() and not watch.done():
            task.cancel()
        watch.cancel()
    if task.done():
        return task.result()
    task.cancel()
    await asyncio.gather(task, return_exceptions=True)  # cancelled all the way down before answering
    log.info("the client of %s %s left after %.1f s: %s stopped", request.method, request.url.path,
             time.monotonic() - started, what)
    raise ClientLeft(what)
