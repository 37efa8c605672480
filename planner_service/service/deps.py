"""What the routes need from the running service, as FastAPI dependencies: the API token check and
the parts the lifespan built (store, mission manager, chat)."""

from __future__ import annotations

import hashlib
import hmac

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from planner_service.settings import Settings

from .chat import ChatService
from .http_errors import ApiError
from .missions import MissionManager
from .store import Store

__all__ = ["authorize", "caller_of", "chat_of", "check_token", "known_query", "manager_of", "settings_of", "store_of"]

# auto_error=False: a missing or malformed header is our own 401 in our own shape, not FastAPI's 403.
# The scheme is matched case-insensitively ("bearer" is as good as "Bearer", RFC 7235).
_bearer = HTTPBearer(auto_error=False, description="TESSERA_API_TOKEN, when the service has one")


def check_token(request: Request) -> None:
    """ApiError 401 unless the request carries the service's token (when it has one)."""
    token: str | None = request.app.state.token
    if token is None:
        return
    scheme, _, given = request.headers.get("authorization", "").partition(" ")
    # compare_digest: as long to refuse a token that is almost right as one that is all wrong.
    if scheme.lower() != "bearer" or not hmac.compare_digest(given.strip().encode(), token.encode()):
        raise ApiError(401, "unauthorized", "missing or wrong API token: send 'Authorization: Bearer <token>'",
                       headers={"WWW-Authenticate": "Bearer"})


def caller_of(request: Request, user: str | None) -> str:
    """Who is asking, as a short hash: the API token they sent and the `user` they named (OpenAI's
    field). Conversations belong to the caller that started them. Without a token, `user` tells
    callers apart but proves nothing: there, a conversation's id is its key (routes/chat.py)."""
    token = request.headers.get("authorization", "").partition(" ")[2].strip()  # whatever the scheme's case
    return hashlib.sha256(f"{token}\x1e{user or ''}".encode()).hexdigest()[:12]


def authorize(request: Request, credentials: HTTPAuthorizationCredentials | None = Depends(_bearer)) -> None:
    """The token check as a dependency: it puts the bearer scheme in the OpenAPI schema. ServiceRoute
    has already checked by then, before reading the body."""
    check_token(request)


def known_query(request: Request) -> None:
    """A query parameter the route does not take is refused (422), not silently ignored: a typo such
    as `?limt=5` says so instead of answering as if it had not been sent."""
    route = request.scope.get("route")
    known = _query_names(route.dependant) if route is not None else set()
    unknown = sorted(set(request.query_params) - known)
    if unknown:
        takes = ", ".join(sorted(known)) or "no query parameters"
        raise ApiError(422, "invalid_request", f"unknown query parameter {', '.join(unknown)}; this endpoint takes {takes}")


def _query_names(dependant) -> set[str]:
    names = {p.alias for p in dependant.query_params}
    for sub in dependant.dependencies:
        names |= _query_names(sub)
    return names


def settings_of(request: Request) -> Settings:
    return request.app.state.settings


def store_of(request: Request) -> Store:
    return request.app.state.store


def manager_of(request: Request) -> MissionManager:
    return request.app.state.manager


def chat_of(request: Request) -> ChatService:
    return request.app.state.chat
