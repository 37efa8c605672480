"""Where a service's store lives: what `--db` and `TESSERA_DB` (or the older `TESSERA_DB_PATH`) say.

A value is either a file path, for the embedded SQLite store, or a `postgresql://` (or
`postgres://`) URL, for PostgreSQL (libpq's URL form: `postgresql://USER[:PASSWORD]@HOST[:PORT][,HOST2...]/DB?PARAMS`;
the password is better kept out of it, in PGPASSWORD or a passfile, where `ps` does not show it).
Any other `scheme://` is refused in words: before this, `--db postgresql://...` was taken for a
path and made a folder named `postgresql:`.

Here, and not in service/store/, because the settings and every command's flags read it before
anything of the service is imported (tests/test_startup.py): it parses text and touches nothing.

What the service keeps beside its database (the worker-logs/ folder of its spawned workers, which
`tessera stop-workers --db` finds again) is under `state_dir()`: for a SQLite file its folder, as
always; for a URL a folder of its own under var/, named after the server and the database (not
the user or the password, which may change while the database stays), so that the same `--db`
always finds the same folder and two databases never share one. TESSERA_STATE_DIR (`--state-dir`)
puts it elsewhere.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal
from urllib.parse import parse_qsl, unquote, urlsplit

__all__ = ["POSTGRES_SCHEMES", "StoreLocation", "masked", "store_location"]

POSTGRES_SCHEMES = ("postgresql", "postgres")
_URL = re.compile(r"^([A-Za-z][A-Za-z0-9+.-]*)://")
# "postgresql:/x", "postgres:host": a PostgreSQL URL mistyped, never a file named so.
_POSTGRES_PREFIX = re.compile(r"^(?:postgresql|postgres):", re.IGNORECASE)
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass(frozen=True)
class StoreLocation:
    """A parsed `--db`. `text` is the value as given (a URL may carry a password: it is never
    printed; str() and repr() show the URL with the password masked)."""

    text: str = field(repr=False)
    backend: Literal["sqlite", "postgresql"]

    @classmethod
    def parse(cls, value: str | Path | StoreLocation) -> StoreLocation:
        """The location `value` names; ValueError, in words, for one Tessera cannot use."""
        if isinstance(value, StoreLocation):
            return value
        text = str(value).strip() if isinstance(value, str) else str(value)
        if not text:
            raise ValueError("no database given: a SQLite file path, or a postgresql:// URL")
        scheme = _URL.match(text)
        if scheme and scheme.group(1).lower() in POSTGRES_SCHEMES:
            _check_postgres_url(text)
            return cls(text, "postgresql")
        if scheme:
            raise ValueError(
                f"{scheme.group(1)}:// is not a database Tessera can use ({masked(text)}): give a SQLite file path, or a postgresql:// URL"
            )
        if _POSTGRES_PREFIX.match(text):
            raise ValueError(f"{masked(text)} is not a PostgreSQL URL (they begin postgresql://HOST/DATABASE); a file path cannot begin so either")
        return cls(text, "sqlite")

    @property
    def is_postgres(self) -> bool:
        return self.backend == "postgresql"

    @property
    def path(self) -> Path:
        """The SQLite file (a URL has none)."""
        if self.is_postgres:
            raise ValueError(f"{self} is a PostgreSQL URL, not a file")
        return Path(self.text)

    @property
    def memory(self) -> bool:
        return self.text == ":memory:"

    def state_dir(self) -> Path:
        """The folder of what lives beside the database (worker-logs/), when no state_dir is set."""
        if not self.is_postgres:
            return Path("var") if self.memory else self.path.parent
        server, database = _server_and_database(self.text)
        return Path("var") / _UNSAFE.sub("_", f"postgresql-{server}-{database}").strip("_")

    def __str__(self) -> str:
        return masked(self.text) if self.is_postgres else self.text

    def __repr__(self) -> str:
        return f"StoreLocation({str(self)!r}, {self.backend!r})"


def store_location(value: str) -> StoreLocation:
    """argparse's `type=` for --db: the words of a location that cannot be used, as a usage error."""
    import argparse

    try:
        return StoreLocation.parse(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _check_postgres_url(text: str) -> None:
    parts = urlsplit(text)
    if parts.fragment:
        raise ValueError(f"{masked(text)}: a PostgreSQL URL has no #fragment")
    for host in filter(None, _hosts(parts.netloc).split(",")):
        port = host.rsplit("]", 1)[-1].rpartition(":")[2] if ":" in host.rsplit("]", 1)[-1] else ""
        if port and not port.isdigit():
            raise ValueError(f"{masked(text)}: the port {port!r} is not a number")
    try:
        parse_qsl(parts.query, strict_parsing=bool(parts.query))
    except ValueError:
        raise ValueError(f"{masked(text)}: its ?parameters do not read as key=value pairs") from None


def _hosts(netloc: str) -> str:
    return netloc.rpartition("@")[2]


def _server_and_database(text: str) -> tuple[str, str]:
    """('HOST:PORT[,...]' or the socket folder, 'DATABASE') as libpq would pick them."""
    parts = urlsplit(text)
    query = dict(parse_qsl(parts.query))
    server = unquote(_hosts(parts.netloc)) or query.get("host", "") or "local"
    if "port" in query and ":" not in server:
        server = f"{server}:{query['port']}"
    user = unquote(parts.netloc.rpartition("@")[0].partition(":")[0]) if "@" in parts.netloc else ""
    database = unquote(parts.path.lstrip("/")) or query.get("dbname", "") or user or "default"
    return server, database


def masked(text: str) -> str:
    """The URL with its password (in the user part or a password= parameter) masked."""
    parts = urlsplit(text)
    netloc = parts.netloc
    if "@" in netloc:
        userinfo, _, hosts = netloc.rpartition("@")
        if ":" in userinfo:
            netloc = f"{userinfo.partition(':')[0]}:***@{hosts}"
    query = re.sub(r"(?i)(^|&)(password=)[^&]*", r"\1\2***", parts.query)
    return parts._replace(netloc=netloc, query=query).geturl()
