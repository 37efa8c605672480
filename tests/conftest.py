"""Shared test setup. The guard below refuses every connection that leaves this machine, so no
test can reach a real LLM (or anything else outside) by accident; servers in tests use 127.0.0.1."""

from __future__ import annotations

import ipaddress
import json
import socket
from pathlib import Path

import pytest

from planner_service.shared_data import FJSP_DIR, MISSIONS, SHARED  # noqa: F401  (used by the tests)

ROOT = Path(__file__).resolve().parent.parent

_real_connect = socket.socket.connect
_real_connect_ex = socket.socket.connect_ex


def _is_local(address) -> bool:
    if not isinstance(address, tuple):  # AF_UNIX paths
        return True
    host = address[0]
    if host in ("localhost", ""):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class OutsideNetworkRefused(RuntimeError):
    pass


def _guarded_connect(self, address):
    if not _is_local(address):
        raise OutsideNetworkRefused(f"tests may not connect to {address!r}: real LLM and network calls are refused")
    return _real_connect(self, address)


def _guarded_connect_ex(self, address):
    if not _is_local(address):
        raise OutsideNetworkRefused(f"tests may not connect to {address!r}: real LLM and network calls are refused")
    return _real_connect_ex(self, address)


@pytest.fixture(autouse=True, scope="session")
def refuse_outside_network():
    socket.socket.connect = _guarded_connect
    socket.socket.connect_ex = _guarded_connect_ex
    yield
    socket.socket.connect = _real_connect
    socket.socket.connect_ex = _real_connect_ex


def load_missions() -> list[dict]:
    return [json.loads(line) for line in MISSIONS.read_text().splitlines() if line.strip()]


# --- PostgreSQL (tests/pg_cluster.py): one throwaway cluster per session, a database per test ------

_PG_STARTED: list[float] = []


@pytest.fixture(scope="session")
def postgres_cluster():
    """A running PostgreSQL cluster of the session's own, started on first use; the tests that need
    it are skipped, with the reason, only where it cannot be had (no binaries, no psycopg)."""
    from pg_cluster import Cluster, unavailable

    reason = unavailable()
    if reason is not None:
        pytest.skip(reason)
    cluster = Cluster().start()
    _PG_STARTED.append(cluster.started_in_s)
    yield cluster
    cluster.stop()


@pytest.fixture
def postgres_url(postgres_cluster) -> str:
    """The URL of a new, empty database on the session's cluster."""
    return postgres_cluster.create_database()


def pytest_terminal_summary(terminalreporter):
    if _PG_STARTED:
        terminalreporter.write_line(f"PostgreSQL test cluster: initdb and start took {_PG_STARTED[0]:.2f} s")
