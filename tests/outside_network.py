"""The guard that refuses every connection leaving this machine: no test may reach a real LLM (or
anything else outside) by accident. Loopback stays open, so the fakes in llm_servers.py and the real
llama.cpp server that tests/test_local_llm.py starts on 127.0.0.1 are reachable.

conftest.py installs it in the test process; tests/network_guard/sitecustomize.py installs it in a
subprocess (a `tessera` command, and the llama.cpp server that command starts) whose PYTHONPATH starts
with that folder (`guarded_env`)."""

from __future__ import annotations

import contextlib
import ipaddress
import os
import socket
from collections.abc import Iterator
from pathlib import Path

__all__ = ["OutsideNetworkRefused", "allow", "guarded_env", "on_this_machine", "refuse"]

TESTS = Path(__file__).resolve().parent

_real_connect = socket.socket.connect
_real_connect_ex = socket.socket.connect_ex
# Networks that are on this machine for now: the network namespaces a test made (on_this_machine).
_here: list[ipaddress.IPv4Network | ipaddress.IPv6Network] = []


class OutsideNetworkRefused(RuntimeError):
    pass


def _is_local(address) -> bool:
    if not isinstance(address, tuple):  # AF_UNIX paths
        return True
    host = address[0]
    if host in ("localhost", ""):
        return True
    try:
        ip = ipaddress.ip_address(host)
    except ValueError:
        return False
    return ip.is_loopback or any(ip in network for network in _here)


def _guarded_connect(self, address):
    if not _is_local(address):
        raise OutsideNetworkRefused(f"tests may not connect to {address!r}: real LLM and network calls are refused")
    return _real_connect(self, address)


def _guarded_connect_ex(self, address):
    if not _is_local(address):
        raise OutsideNetworkRefused(f"tests may not connect to {address!r}: real LLM and network calls are refused")
    return _real_connect_ex(self, address)


@contextlib.contextmanager
def on_this_machine(*networks: str) -> Iterator[None]:
    """NETWORKS count as this machine's for the block: those of network namespaces the test made
    itself (bench/netns.py), reached nowhere else."""
    added = [ipaddress.ip_network(n) for n in networks]
    _here.extend(added)
    try:
        yield
    finally:
        for network in added:
            _here.remove(network)


def refuse() -> None:
    socket.socket.connect = _guarded_connect  # type: ignore[method-assign]
    socket.socket.connect_ex = _guarded_connect_ex  # type: ignore[method-assign]


def allow() -> None:
    socket.socket.connect = _real_connect  # type: ignore[method-assign]
    socket.socket.connect_ex = _real_connect_ex  # type: ignore[method-assign]


def guarded_env(**more: str) -> dict[str, str]:
    """The environment of a subprocess that runs under the guard (and whose own children do too)."""
    root = TESTS.parent
    path = os.pathsep.join([str(TESTS / "network_guard"), str(TESTS), str(root)])
    return {**os.environ, "PYTHONPATH": path, "TESSERA_NETWORK_GUARD": "1", **more}
