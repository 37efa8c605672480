"""The bus: publish/subscribe, liveliness and queries, behind one small interface.

`ZenohBus` is the real thing (a zenoh 1.x session); `InMemoryBus` is a real implementation for unit
tests, with zenoh's key-expression matching (`zenoh.KeyExpr.intersects`) and delivery on its own
thread, as zenoh delivers on its threads. Both close cleanly: a zenoh process that exits with
callback subscribers still declared hangs forever (STACK-NOTES), so every handle is undeclared on
close and sessions are context managers.
"""

from __future__ import annotations

import json
import queue
import re
import threading
import time
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

import zenoh

from .credentials import Credentials
from .errors import BusError

__all__ = ["Bus", "BusError", "Handle", "InMemoryBus", "ZenohBus", "zenoh_config"]

Callback = Callable[[str, bytes], None]
LivelinessCallback = Callable[[str, bool], None]
QueryHandler = Callable[[bytes], bytes]
RepliesCallback = Callable[[list[bytes]], None]


class Handle(Protocol):
    def close(self) -> None: ...


class Bus(Protocol):
    # This session's id, unique on the bus: an agent's liveliness token and tasks key carry it
    # (protocol 4), so that two processes claiming one agent id are told apart.
    session_id: str

    def publish(self, key: str, payload: bytes) -> None: ...
    def subscribe(self, key_expr: str, callback: Callback) -> Handle: ...
    def declare_token(self, key: str) -> Handle: ...
    def watch_liveliness(self, key_expr: str, callback: LivelinessCallback) -> Handle: ...
    def alive(self, key_expr: str, timeout_s: float = 1.0) -> list[str]: ...
    def serve(self, key: str, handler: QueryHandler) -> Handle: ...
    def query(self, key: str, payload: bytes = b"", timeout_s: float = 2.0) -> list[bytes]: ...
    def query_each(self, queries: Sequence[tuple[str, bytes]], timeout_s: float = 2.0) -> list[list[bytes]]: ...
    def query_nowait(self, key: str, payload: bytes, on_done: RepliesCallback, timeout_s: float = 2.0) -> None: ...
    def connected(self) -> bool: ...
    def close(self) -> None: ...


def _intersects(key_expr: str, key: str) -> bool:
    """zenoh's own key-expression semantics (`*` one chunk, `**` any number)."""
    return zenoh.KeyExpr(key_expr).intersects(zenoh.KeyExpr(key))


class _Closer:
    def __init__(self, close: Callable[[], None]):
        self._close, self._closed = close, False

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._close()


class InMemoryBus:
    """One process, many peers: every InMemoryBus made with the same `hub` sees the others."""

    class Hub:
        def __init__(self):
            self.lock = threading.RLock()
            self.subscribers: list[tuple[str, Callback]] = []
            self.watchers: list[tuple[str, LivelinessCallback]] = []
            self.tokens: dict[str, int] = {}
            self.queryables: dict[str, QueryHandler] = {}
            self.inbox: queue.Queue = queue.Queue()
            self.thread = threading.Thread(target=self._deliver, daemon=True, name="inmemory-bus")
            self.thread.start()

        def _deliver(self) -> None:
            while True:
                fn, args = self.inbox.get()
                try:
                    fn(*args)
                except Exception:  # a failing subscriber must not stop delivery to the others
                    pass

        def drain(self, timeout_s: float = 2.0) -> None:
            done = threading.Event()
            self.inbox.put((done.set, ()))
            done.wait(timeout_s)

    def __init__(self, hub: InMemoryBus.Hub | None = None):
        self.hub = hub or InMemoryBus.Hub()
        self.session_id = uuid.uuid4().hex[:16]
        self._handles: list[_Closer] = []

    def _keep(self, handle: _Closer) -> _Closer:
        self._handles.append(handle)
        return handle

    def publish(self, key: str, payload: bytes) -> None:
        with self.hub.lock:
            targets = [cb for expr, cb in self.hub.subscribers if _intersects(expr, key)]
        for cb in targets:
            self.hub.inbox.put((cb, (key, bytes(payload))))

    def subscribe(self, key_expr: str, callback: Callback) -> Handle:
        entry = (key_expr, callback)
        with self.hub.lock:
            self.hub.subscribers.append(entry)
        return self._keep(_Closer(lambda: self._remove(self.hub.subscribers, entry)))

    def _remove(self, items: list, entry) -> None:
        with self.hub.lock:
            if entry in items:
                items.remove(entry)

    def _liveliness(self, key: str, alive: bool) -> None:
        with self.hub.lock:
            targets = [cb for expr, cb in self.hub.watchers if _intersects(expr, key)]
        for cb in targets:
            self.hub.inbox.put((cb, (key, alive)))

    def declare_token(self, key: str) -> Handle:
        with self.hub.lock:
            self.hub.tokens[key] = self.hub.tokens.get(key, 0) + 1
            first = self.hub.tokens[key] == 1
        if first:
            self._liveliness(key, True)

        def drop() -> None:
            with self.hub.lock:
                self.hub.tokens[key] -= 1
                gone = self.hub.tokens[key] == 0
                if gone:
                    del self.hub.tokens[key]
            if gone:
                self._liveliness(key, False)

        return self._keep(_Closer(drop))

    def watch_liveliness(self, key_expr: str, callback: LivelinessCallback) -> Handle:
        entry = (key_expr, callback)
        with self.hub.lock:
            self.hub.watchers.append(entry)
            present = [k for k in self.hub.tokens if _intersects(key_expr, k)]
        for key in present:  # history, as zenoh's history=True gives
            self.hub.inbox.put((callback, (key, True)))
        return self._keep(_Closer(lambda: self._remove(self.hub.watchers, entry)))

    def alive(self, key_expr: str, timeout_s: float = 1.0) -> list[str]:
        with self.hub.lock:
            return sorted(k for k in self.hub.tokens if _intersects(key_expr, k))

    def serve(self, key: str, handler: QueryHandler) -> Handle:
        with self.hub.lock:
            self.hub.queryables[key] = handler

        def drop() -> None:
            with self.hub.lock:
                if self.hub.queryables.get(key) is handler:
                    del self.hub.queryables[key]

        return self._keep(_Closer(drop))

    def query(self, key: str, payload: bytes = b"", timeout_s: float = 2.0) -> list[bytes]:
        with self.hub.lock:
            handlers = [h for k, h in self.hub.queryables.items() if _intersects(key, k)]
        return [h(payload) for h in handlers]

    def query_each(self, queries: Sequence[tuple[str, bytes]], timeout_s: float = 2.0) -> list[list[bytes]]:
        return [self.query(key, payload, timeout_s) for key, payload in queries]

    def query_nowait(self, key: str, payload: bytes, on_done: RepliesCallback, timeout_s: float = 2.0) -> None:
        on_done(self.query(key, payload, timeout_s))  # one process: the handlers answer at once

    def connected(self) -> bool:
        return True  # one process: there is no router to lose

    def close(self) -> None:
        for handle in reversed(self._handles):
            handle.close()
        self._handles.clear()

    def __enter__(self) -> InMemoryBus:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _plain(exc: Exception) -> str:
    """zenoh's message without the Rust source locations it appends."""
    return re.sub(r"\s+at\s+\S+\.rs:\d+(?::\d+)?\.?", "", str(exc)).strip()


def zenoh_config(*, listen: str | None = None, connect: str | None = None, credentials: Credentials | None = None,
                 users_file: str | Path | None = None, access: dict[str, Any] | None = None,
                 mesh: Sequence[str] = (), zid: str | None = None):
    """Router mode when listening (the planner), client mode when connecting (workers); no
    multicast scouting, so nothing leaves the endpoints we name.

    A router given `users_file` (Zenoh's usrpwd dictionary) admits only sessions with credentials
    from it, and applies `access` (access_control.py) to them. A client presents `credentials`.
    TLS needs nothing here: the endpoint carries it (`tls/host:port#root_ca_certificate_file=...`).
    A router given `mesh` also connects to those routers (a router per cell, linked: `tessera
    router --connect`), and keeps trying them, so that the mesh forms in any order of start; under a
    users file its links sign in with `credentials`, and it has the fixed `zid` the other routers'
    rules know it by (access_control.router_zid).
    """
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps("router" if listen else "client"))
    config.insert_json5("scouting/multicast/enabled", "false")
    if zid is not None:
        config.insert_json5("id", json.dumps(zid))
    if listen:
        config.insert_json5("listen/endpoints", json.dumps([listen]))
    if connect:
        config.insert_json5("connect/endpoints", json.dumps([connect]))
    if listen and mesh:
        config.insert_json5("connect/endpoints", json.dumps(list(mesh)))
        config.insert_json5("connect/timeout_ms", json.dumps({"router": -1}))  # a peer router not up yet: retried for ever
    if users_file is not None:
        config.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(str(users_file)))
    if access is not None:
        config.insert_json5("access_control", json.dumps(access))
    if credentials is not None:
        config.insert_json5("transport/auth/usrpwd/user", json.dumps(credentials.user))
        config.insert_json5("transport/auth/usrpwd/password", json.dumps(credentials.password))
    return config


class ZenohBus:
    """A zenoh session. `ZenohBus(listen=EP)` is a router; `ZenohBus(connect=EP)` a client, which
    retries until the router answers (a client cannot open without one, nor with credentials the
    router refuses: the error says which user it tried)."""

    def __init__(self, *, listen: str | None = None, connect: str | None = None, open_timeout_s: float = 15.0,
                 stop: threading.Event | None = None, credentials: Credentials | None = None,
                 users_file: str | Path | None = None, access: dict[str, Any] | None = None,
                 mesh: Sequence[str] = (), zid: str | None = None):
        if bool(listen) == bool(connect):
            raise BusError("give exactly one of listen and connect")
        if mesh and not listen:
            raise BusError("only a router (listen) connects to other routers")
        self.endpoint = listen or connect
        self.is_router = bool(listen)
        config = zenoh_config(listen=listen, connect=connect, credentials=credentials, users_file=users_file,
                              access=access, mesh=mesh, zid=zid)
        who = f" as {credentials.user}" if credentials else ""
        deadline = time.monotonic() + open_timeout_s
        while True:
            try:
                self.session = zenoh.open(config)
                break
            except Exception as exc:  # zenoh raises its own ZError
                # Only a client has a reason to wait (for its router); a router that cannot listen
                # (port taken, bad endpoint) will not do better in a second.
                if listen or time.monotonic() > deadline or (stop is not None and stop.is_set()):
                    raise BusError(f"cannot open a zenoh session on {self.endpoint}{who}: {_plain(exc)}") from None
                time.sleep(0.2)
        self.session_id = str(self.session.zid())
        self._handles: list[_Closer] = []
        self._lock = threading.Lock()

    def _keep(self, undeclare: Callable[[], None]) -> _Closer:
        handle = _Closer(undeclare)
        with self._lock:
            self._handles.append(handle)
        return handle

    def publish(self, key: str, payload: bytes) -> None:
        self.session.put(key, payload)

    def subscribe(self, key_expr: str, callback: Callback) -> Handle:
        sub = self.session.declare_subscriber(key_expr, lambda s: callback(str(s.key_expr), s.payload.to_bytes()))
        return self._keep(sub.undeclare)

    def declare_token(self, key: str) -> Handle:
        token = self.session.liveliness().declare_token(key)
        return self._keep(token.undeclare)

    def watch_liveliness(self, key_expr: str, callback: LivelinessCallback) -> Handle:
        def on_sample(sample) -> None:
            callback(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        sub = self.session.liveliness().declare_subscriber(key_expr, on_sample, history=True)
        return self._keep(sub.undeclare)

    def alive(self, key_expr: str, timeout_s: float = 1.0) -> list[str]:
        replies = self.session.liveliness().get(key_expr, timeout=timeout_s)
        return sorted({str(r.ok.key_expr) for r in replies if r.ok is not None})

    def serve(self, key: str, handler: QueryHandler) -> Handle:
        def on_query(query) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            query.reply(key, handler(payload))

        queryable = self.session.declare_queryable(key, on_query)
        return self._keep(queryable.undeclare)

    def query(self, key: str, payload: bytes = b"", timeout_s: float = 2.0) -> list[bytes]:
        replies = self.session.get(key, payload=payload or None, timeout=timeout_s)
        return [r.ok.payload.to_bytes() for r in replies if r.ok is not None]

    def query_each(self, queries: Sequence[tuple[str, bytes]], timeout_s: float = 2.0) -> list[list[bytes]]:
        """Each query's replies, in order. Every query goes out before any reply is read, so all of
        them wait together: the whole call takes at most `timeout_s`, not `timeout_s` per query
        (a query zenoh refuses to send has no replies)."""
        pending = []
        for key, payload in queries:
            try:
                pending.append(self.session.get(key, payload=payload or None, timeout=timeout_s))
            except Exception:  # zenoh's ZError: a malformed key, a closed session
                pending.append(())
        return [[r.ok.payload.to_bytes() for r in replies if r.ok is not None] for replies in pending]

    def query_nowait(self, key: str, payload: bytes, on_done: RepliesCallback, timeout_s: float = 2.0) -> None:
        """Send a query and return at once: `on_done(replies)` is called once, on zenoh's thread,
        when the query has ended (every queryable answered, or `timeout_s` passed). It must be
        quick. A query zenoh refuses to send ends at once, with no replies."""
        replies: list[bytes] = []
        ended = threading.Event()

        def on_reply(reply) -> None:
            if reply.ok is not None:
                replies.append(reply.ok.payload.to_bytes())

        def on_end() -> None:
            if not ended.is_set():  # once, however zenoh lets go of the handler
                ended.set()
                on_done(replies)

        try:
            self.session.get(key, zenoh.handlers.Callback(on_reply, on_end), payload=payload or None, timeout=timeout_s)
        except Exception:  # zenoh's ZError: a malformed key, a closed session
            on_end()

    def connected(self) -> bool:
        """A router is its own bus; a client is connected while it has a router (it reconnects by
        itself after an outage, and re-declares what it declared)."""
        if self.is_router:
            return True
        try:
            return any(True for _ in self.session.info.routers_zid())
        except Exception:  # a closed session has no routers
            return False

    def close(self) -> None:
        with self._lock:
            handles, self._handles = self._handles, []
        for handle in reversed(handles):
            try:
                handle.close()
            except Exception:  # undeclaring on a session that is going away may fail; closing must not
                pass
        self.session.close()

    def __enter__(self) -> ZenohBus:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
