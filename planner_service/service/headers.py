"""Security headers on every answer: no page of this service may be framed by another site
(clickjacking: `X-Frame-Options` and CSP's `frame-ancestors`), no answer is sniffed as another
type, and no URL leaks in a Referer. The console's page (routes/console.py) adds its own full
Content-Security-Policy: everything from this origin only, no inline script or style.

A plain ASGI middleware that edits the response's start message, so streamed answers (SSE) pass
through untouched. /docs and /redoc keep only `frame-ancestors`: FastAPI's Swagger UI page starts
with an inline script.
"""

from __future__ import annotations

from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

__all__ = ["CONSOLE_CSP", "SecurityHeaders"]

# The console: its HTML, CSS, JS and icon come from /console/, its data from the API (fetch).
CONSOLE_CSP = ("default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; connect-src 'self'; "
               "base-uri 'none'; form-action 'none'; frame-ancestors 'none'")
_ALWAYS = {"X-Frame-Options": "DENY", "X-Content-Type-Options": "nosniff", "Referrer-Policy": "no-referrer"}
_FRAMES = "frame-ancestors 'none'"


class SecurityHeaders:
    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = MutableHeaders(scope=message)
                for name, value in _ALWAYS.items():
                    headers.setdefault(name, value)
                headers.setdefault("Content-Security-Policy", _FRAMES)
            await send(message)

        await self.app(scope, receive, with_headers)
