"""The store's exceptions: each message is one line that names the database (a URL with its
password masked), for the operator, never a traceback.

StoreError          a database this Tessera cannot use: one that cannot be opened or reached, not
 |                  a store, damaged, or written by a newer version
 +-- StoreLocked       another service holds the database
 +-- StoreFull         a write found the disk full (HTTP 507); nothing stored before is lost
 +-- StoreUnavailable  the database server went away during a call (HTTP 503); the call's write
                       is rolled back by the server, and the next call connects again
"""

from __future__ import annotations

from planner_service.errors import TesseraError

__all__ = ["StoreError", "StoreFull", "StoreLocked", "StoreUnavailable"]


class StoreError(TesseraError):
    """A database this Tessera cannot use; the message is one line that names it."""


class StoreLocked(StoreError):
    pass


class StoreFull(StoreError):
    pass


class StoreUnavailable(StoreError):
    pass
