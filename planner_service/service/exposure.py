"""What a service that other machines can reach must have: an API token and a Zenoh users file.

On loopback only this machine's users reach the HTTP API and the Zenoh router, so both may be open
(the demo, the tests, a developer's laptop). On any other address, an open API lets anyone plan
and run missions, and an open router lets anyone command the agents (a `task_assignment` to an arm
is carried out). So `tessera serve` refuses to start that way unless `--insecure` is given, and
then the service says so loudly when it starts (app.py).
"""

from __future__ import annotations

import ipaddress
import os
import re
import secrets
from pathlib import Path

from planner_service.errors import TesseraError
from planner_service.settings import Settings

__all__ = ["API_TOKEN_FILE", "POSTGRES_PASSWORD_FILE", "ExposureError", "api_token", "db_password", "is_loopback", "open_router",
           "what_is_open", "write_api_token", "write_postgres_password"]


API_TOKEN_FILE = "tessera-api-token"  # the name `tessera router --new-users DIR` writes it under
POSTGRES_PASSWORD_FILE = "postgres-password"  # and compose.yaml's PostgreSQL password beside it


class ExposureError(TesseraError):
    """The API token file cannot be read, or written."""


def is_loopback(host: str) -> bool:
    """Whether only this machine can reach an address: a loopback IP or `localhost`."""
    host = host.strip("[]")
    if host == "localhost" or host.endswith(".localhost"):
        return True
    try:
        address = ipaddress.ip_address(host)
    except ValueError:  # a host name: it may resolve to anything
        return False
    mapped = getattr(address, "ipv4_mapped", None)  # ::ffff:127.0.0.1 is loopback too
    return address.is_loopback or (mapped is not None and mapped.is_loopback)


def _endpoint_host(endpoint: str | None) -> str | None:
    match = re.fullmatch(r"[a-z]+/(.+):\d+(?:#.*)?", endpoint or "")
    return match.group(1) if match else None


def api_token(settings: Settings) -> str | None:
    """The API token: TESSERA_API_TOKEN, or the first line of TESSERA_API_TOKEN_FILE."""
    if settings.api_token is not None:
        return settings.api_token.get_secret_value() or None
    if settings.api_token_file is None:
        return None
    try:
        lines = settings.api_token_file.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ExposureError(f"cannot read the API token file {settings.api_token_file}: "
                            f"{getattr(exc, 'strerror', None) or exc}") from None
    token = lines[0].strip() if lines else ""
    if not token:
        raise ExposureError(f"the API token file {settings.api_token_file} is empty")
    return token


def db_password(settings: Settings) -> None:
    """TESSERA_DB_PASSWORD_FILE's first line into PGPASSWORD, where libpq reads it for every
    connection of the store (a Docker secret is a file; libpq has no variable for one). A password
    already in PGPASSWORD, or in the URL, wins."""
    if settings.db_password_file is None or os.environ.get("PGPASSWORD"):
        return
    try:
        lines = settings.db_password_file.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ExposureError(f"cannot read the database password file {settings.db_password_file}: "
                            f"{getattr(exc, 'strerror', None) or exc}") from None
    if not lines or not lines[0].strip():
        raise ExposureError(f"the database password file {settings.db_password_file} is empty")
    os.environ["PGPASSWORD"] = lines[0].strip()


def what_is_open(settings: Settings, token: str | None) -> list[str]:
    """What other machines could reach without credentials, in words; [] when nothing is."""
    open_parts = []
    if not is_loopback(settings.host):
        if token is None:
            open_parts.append(f"the HTTP API on {settings.host} has no API token (TESSERA_API_TOKEN or "
                              "TESSERA_API_TOKEN_FILE): anyone who reaches it can plan and run missions")
        if settings.zenoh_users is None:
            open_parts.append("the Zenoh plane has no users file (--zenoh-users): anyone who reaches the router "
                              "can command the agents")
    elif not settings.zenoh_connect and (router := open_router(settings.zenoh_listen, settings.zenoh_users)):
        open_parts.append(router)
    return open_parts


def open_router(listen: str | None, users_file: Path | str | None) -> str | None:
    """In words, why a router listening on LISTEN with no users file is open to other machines; None
    when it is not (a users file, or loopback only)."""
    host = _endpoint_host(listen)
    if users_file is not None or host is None or is_loopback(host):
        return None
    return (f"the Zenoh router listens on {listen} with no users file (--zenoh-users): anyone who reaches it "
            "can command the agents")


def write_api_token(directory: str | Path) -> Path:
    """DIR/tessera-api-token: a fresh random token (128 bits), as the Zenoh passwords are written
    beside it (readable by the containers' user, never overwritten)."""
    return _write_secret(Path(directory) / API_TOKEN_FILE, "the API token")


def write_postgres_password(directory: str | Path) -> Path:
    """DIR/postgres-password: the password of compose.yaml's PostgreSQL (profile `replicated`), its
    official image's POSTGRES_PASSWORD_FILE; random, written once, as the API token is."""
    return _write_secret(Path(directory) / POSTGRES_PASSWORD_FILE, "the PostgreSQL password")


def _write_secret(path: Path, what: str) -> Path:
    if path.exists():
        raise ExposureError(f"not overwriting the existing {what.removeprefix('the ')} {path}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(secrets.token_hex(16) + "\n")
        path.chmod(0o644)
    except OSError as exc:
        raise ExposureError(f"cannot write {what} to {path}: {exc.strerror or exc}") from None
    return path
