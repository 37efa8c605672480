"""The web console at `GET /`: one page of plain HTML, CSS and JavaScript shipped in the package
(service/console/), talking to the same HTTP API as any client. Nothing is fetched from elsewhere.
The page carries the package's version in its header, filled in here."""

from __future__ import annotations

from functools import cache
from html import escape
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

from planner_service import package_version

from ..headers import CONSOLE_CSP
from ..route import ServiceRoute

__all__ = ["ASSETS", "assets", "router"]

ASSETS = Path(__file__).resolve().parent.parent / "console"

router = APIRouter(route_class=ServiceRoute, include_in_schema=False)


VERSION_MARK = "{{version}}"


@cache
def _page() -> str:
    return (ASSETS / "index.html").read_text().replace(VERSION_MARK, escape(package_version()))


@router.get("/")
async def console():
    return HTMLResponse(_page(), headers={"Content-Security-Policy": CONSOLE_CSP})


def assets() -> StaticFiles:
    return StaticFiles(directory=ASSETS)
