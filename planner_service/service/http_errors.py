"""HTTP errors: one exception for the routes to raise, and the two JSON shapes it is rendered in.

Every error is JSON, never a traceback. The service's own shape is `{"error": {"kind", "message"}}`;
the OpenAI routes answer in OpenAI's `{"error": {"message", "type", "param", "code"}}`, because
their router is built with `OpenAIErrorRoute` (see openai_api.py), not because anything looks at
the URL (route.py). A 5xx is logged with its traceback on stderr; the client gets the JSON error only.

ApiError(status, kind, message)   raised by routes and dependencies
BodyTooLarge                      raised while the body is read (limits.py): a 413
StoreFull (store/)                a write found the disk full: a 507 with the store's words
StoreUnavailable (store/)         the database server went away (PostgreSQL): a 503 with the store's words
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict
from starlette.exceptions import HTTPException as StarletteHTTPException

from .store import StoreFull, StoreUnavailable

__all__ = [
    "ApiError",
    "BodyTooLarge",
    "error_responses",
    "ERROR_RESPONSES",
    "ErrorBody",
    "ErrorShape",
    "OpenAIErrorBody",
    "install_error_handlers",
    "openai_error",
    "readable",
    "service_error",
    "to_response",
]

log = logging.getLogger("tessera.service")

ErrorShape = Callable[[int, str, str, Mapping[str, str] | None], JSONResponse]


class ApiError(Exception):
    """An error answer: HTTP `status`, a machine-readable `kind`, and a sentence for people."""

    def __init__(self, status: int, kind: str, message: str, headers: Mapping[str, str] | None = None):
        super().__init__(message)
        self.status, self.kind, self.message, self.headers = status, kind, message, headers


class BodyTooLarge(StarletteHTTPException):
    """The request body is over the limit. An HTTPException, so that FastAPI's body reading lets it
    through as it is (it turns other read errors into a 400)."""

    def __init__(self, message: str):
        super().__init__(413, message)


def service_error(status: int, kind: str, message: str, headers: Mapping[str, str] | None = None) -> JSONResponse:
    return JSONResponse({"error": {"kind": kind, "message": message}}, status_code=status, headers=headers)


_OPENAI_CODES = {401: "invalid_api_key", 413: "request_too_large", 422: "invalid_request", 404: "not_found"}
# Kinds that are OpenAI's own codes, kept as they are, with the request field they are about.
_OPENAI_OWN_CODES = {"model_not_found": "model", "context_length_exceeded": "messages"}


def openai_error(status: int, kind: str, message: str, headers: Mapping[str, str] | None = None) -> JSONResponse:
    error_type = ("authentication_error" if status == 401 else
                  "server_error" if status >= 500 else "invalid_request_error")
    code = kind if kind in _OPENAI_OWN_CODES else _OPENAI_CODES.get(status, kind)
    body = {"error": {"message": message, "type": error_type, "param": _OPENAI_OWN_CODES.get(kind), "code": code}}
    return JSONResponse(body, status_code=status, headers=headers)


def readable(exc: RequestValidationError) -> str:
    parts = []
    for e in exc.errors()[:5]:
        where = ".".join(str(p) for p in e.get("loc", ()) if p != "body") or "body"
        parts.append(f"{where}: {e.get('msg', 'invalid')}")
    return "the request is not valid: " + "; ".join(parts)


def to_response(exc: Exception, shape: ErrorShape, request: Request) -> JSONResponse:
    """Any exception as a JSON answer in `shape`; a 5xx is logged with its traceback."""
    if isinstance(exc, ApiError):
        return shape(exc.status, exc.kind, exc.message, exc.headers)
    if isinstance(exc, RequestValidationError):
        return shape(422, "invalid_request", readable(exc), None)
    if isinstance(exc, BodyTooLarge):
        return shape(413, "too_large", str(exc.detail), None)
    if isinstance(exc, StarletteHTTPException) and exc.status_code == 400 and exc.__cause__ is not None:
        # FastAPI's "error parsing the body" (bytes that are not UTF-8, say): the body is not valid JSON.
        return shape(422, "invalid_request", f"the request body is not valid JSON: {type(exc.__cause__).__name__}", None)
    if isinstance(exc, StoreFull):  # the operator's to fix, and said in words: not a 500 with a traceback
        log.error("%s %s: %s", request.method, request.url.path, exc)
        return shape(507, "insufficient_storage", str(exc), None)
    if isinstance(exc, StoreUnavailable):  # the same: the operator's, in words; the client may try again
        log.error("%s %s: %s", request.method, request.url.path, exc)
        return shape(503, "store_unavailable", str(exc), {"Retry-After": "2"})
    if isinstance(exc, StarletteHTTPException):
        # 405 carries Allow, 401 WWW-Authenticate: the headers go out with the JSON.
        return shape(exc.status_code, "http", str(exc.detail), exc.headers)
    log.error("%s %s failed", request.method, request.url.path, exc_info=exc)
    return shape(500, "internal", f"internal error: {type(exc).__name__}", None)


def install_error_handlers(app: FastAPI) -> None:
    """The service's shape for the errors outside any route: unknown paths (404), wrong methods (405)."""
    for exc_type in (ApiError, RequestValidationError, StarletteHTTPException):
        app.add_exception_handler(exc_type, lambda request, exc: to_response(exc, service_error, request))


class ErrorDetail(BaseModel):
    model_config = ConfigDict(extra="allow")  # a mission error adds its details (conflicts, ...)
    kind: str
    message: str


class ErrorBody(BaseModel):
    """Every error of the service's routes."""

    error: ErrorDetail


class OpenAIErrorDetail(BaseModel):
    message: str
    type: str
    param: str | None
    code: str | None


class OpenAIErrorBody(BaseModel):
    """Every error of the OpenAI routes, in OpenAI's shape."""

    error: OpenAIErrorDetail


_MEANING = {
    401: "missing or wrong API token ('Authorization: Bearer <token>')",
    404: "no such resource",
    409: "the mission cannot do that now (already running, ended, or its agents are not connected)",
    413: "the request body is over the limit (TESSERA_MAX_MESSAGE_BYTES)",
    422: "the request is not valid: the message says which field and why",
    499: "the client closed the connection before the answer: its work was stopped (nobody reads this)",
    503: "the service's database cannot be reached now (a PostgreSQL store): nothing stored is lost; try again",
    507: "the service's database cannot be written: its disk is full (nothing stored is lost)",
}


def error_responses(*codes: int, openai: bool = False, always: tuple[int, ...] = (401, 413, 422, 503, 507),
                    **meanings: str) -> dict[int | str, dict[str, Any]]:
    """The OpenAPI entries of these error statuses and of `always`'s, in the router's shape;
    `meanings` (as `e404="..."`) says what a status means on one route."""
    model = OpenAIErrorBody if openai else ErrorBody
    wanted = sorted({*always, *codes})
    return {code: {"model": model, "description": meanings.get(f"e{code}", _MEANING[code])} for code in wanted}


# The service's routers document these; a route adds its own 404 or 409.
ERROR_RESPONSES = error_responses()
