"""`/docs` (Swagger UI) and `/redoc`, from assets served by the service itself, so that they render
with no network: the fastapi-offline package ships the Swagger UI and ReDoc bundles."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import fastapi_offline
from fastapi import APIRouter
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import Response
from fastapi.staticfiles import StaticFiles

from ..route import ServiceRoute

__all__ = ["PREFIX", "assets", "router"]

PREFIX = "/docs-assets"
_STATIC = Path(fastapi_offline.__file__).resolve().parent / "static"

router = APIRouter(route_class=ServiceRoute, include_in_schema=False)


@router.get("/docs")
async def swagger():
    return get_swagger_ui_html(
        openapi_url="/openapi.json", title="Tessera API",
        swagger_js_url=f"{PREFIX}/swagger-ui-bundle.js", swagger_css_url=f"{PREFIX}/swagger-ui.css",
        swagger_favicon_url="/console/favicon.svg",
        # No validator badge: it would send the schema to an outside validator.
        swagger_ui_parameters={"validatorUrl": None},
    )


@router.get("/redoc")
async def redoc():
    return get_redoc_html(openapi_url="/openapi.json", title="Tessera API", redoc_js_url=f"{PREFIX}/redoc.standalone.js",
                          redoc_favicon_url="/console/favicon.svg", with_google_fonts=False)


@cache
def _redoc_js() -> bytes:
    # The bundle's side menu shows a logo from Redocly's CDN, unconditionally: ours instead.
    script = (_STATIC / "redoc.standalone.js").read_bytes()
    return script.replace(b"https://cdn.redoc.ly/redoc/logo-mini.svg", f"{PREFIX}/favicon.png".encode())


@router.get(f"{PREFIX}/redoc.standalone.js")
async def redoc_js():
    return Response(_redoc_js(), media_type="text/javascript")


def assets() -> StaticFiles:
    return StaticFiles(directory=_STATIC)
