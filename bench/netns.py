"""Test hosts on one machine: Linux network namespaces joined by veth pairs to bridges, for the
failover harness (bench/replica_harness.py). Each host is a namespace with its own loopback and one
interface per network it is on; a network is a bridge inside a "switch" namespace, so that nothing
is added to this machine's own namespace (no address, no interface, no route), and cutting a
host's link (`cut`) is setting its port on the switch down, as pulling a cable would.

Names carry this process's id (`tsr-PID-HOST`): two runs do not collide, and `Lab()` removes the
namespaces of runs whose process is gone (one killed before its clean-up). `unavailable()` says
why there can be none here (not root, no `ip`), or None.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

__all__ = ["Lab", "in_netns", "unavailable"]

PREFIX = "tsr"
CLONE_NEWNET = 0x40000000


def unavailable() -> str | None:
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add)"
    if shutil.which("ip") is None:
        return "there is no `ip` (iproute2) to make network namespaces with"
    # Root in a container may still lack the right to make one (CAP_SYS_ADMIN): try.
    name = f"{PREFIX}-{os.getpid()}-probe"
    probe = subprocess.run(["ip", "netns", "add", name], capture_output=True, text=True)
    subprocess.run(["ip", "netns", "del", name], capture_output=True)
    if probe.returncode != 0:
        return f"`ip netns add` does not work here: {probe.stderr.strip()}"
    return None


def _ip(*args: str) -> None:
    done = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30)
    if done.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {done.stderr.strip()}")


def _namespaces() -> list[str]:
    listed = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    return [line.split()[0] for line in listed.splitlines() if line.strip()]


def _delete(namespace: str) -> None:
    """Its processes killed first: a namespace with a process in it outlives `ip netns del`."""
    pids = subprocess.run(["ip", "netns", "pids", namespace], capture_output=True, text=True).stdout.split()
    for pid in map(int, pids):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    subprocess.run(["ip", "netns", "del", namespace], capture_output=True)


def remove_stale() -> list[str]:
    """The namespaces of earlier runs whose process is gone."""
    removed = []
    for namespace in _namespaces():
        match = re.fullmatch(rf"{PREFIX}-(\d+)-.+", namespace)
        if match and not os.path.exists(f"/proc/{match.group(1)}"):
            _delete(namespace)
            removed.append(namespace)
    return removed


@dataclass
class Lab:
    """Namespaces made by this run, removed by `close()` (a `with` block: also on failure)."""

    tag: str = field(default_factory=lambda: str(os.getpid()))
    made: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        remove_stale()
        self.switch = self.host("sw")

    def name(self, host: str) -> str:
        return f"{PREFIX}-{self.tag}-{host}"

    def host(self, host: str) -> str:
        namespace = self.name(host)
        _delete(namespace)  # a leftover of this very tag (a reused pid)
        _ip("netns", "add", namespace)
        self.made.append(namespace)
        _ip("-n", namespace, "link", "set", "lo", "up")
        return namespace

    def network(self, net: str) -> None:
        _ip("-n", self.switch, "link", "add", net, "type", "bridge")
        _ip("-n", self.switch, "link", "set", net, "up")

    def plug(self, host: str, net: str, address_cidr: str) -> None:
        """HOST's interface NET, at ADDRESS/PREFIXLEN, cabled to the switch's bridge NET."""
        port = self.port(host, net)
        _ip("-n", self.switch, "link", "add", port, "type", "veth", "peer", "name", net, "netns", self.name(host))
        _ip("-n", self.switch, "link", "set", port, "master", net)
        _ip("-n", self.switch, "link", "set", port, "up")
        _ip("-n", self.name(host), "addr", "add", address_cidr, "dev", net)
        _ip("-n", self.name(host), "link", "set", net, "up")

    @staticmethod
    def port(host: str, net: str) -> str:
        return f"{host}-{net}"[:15]  # IFNAMSIZ

    def cut(self, host: str, net: str) -> None:
        _ip("-n", self.switch, "link", "set", self.port(host, net), "down")

    def mend(self, host: str, net: str) -> None:
        _ip("-n", self.switch, "link", "set", self.port(host, net), "up")

    def prefix(self, host: str) -> list[str]:
        """The command prefix that runs a program on HOST."""
        return ["ip", "netns", "exec", self.name(host)]

    def close(self) -> None:
        for namespace in reversed(self.made):
            _delete(namespace)
        self.made.clear()

    def __enter__(self) -> Lab:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@contextlib.contextmanager
def in_netns(namespace: str) -> Iterator[None]:
    """This thread in NAMESPACE's network for the block: the sockets it opens there (HTTP, the
    database) stay there after it, and the threads and processes it starts there begin there too.
    Only the calling thread moves (setns(2) on a network namespace), so the rest of the process,
    a test runner's threads, are not disturbed."""
    libc = ctypes.CDLL(None, use_errno=True)
    own = os.open("/proc/thread-self/ns/net", os.O_RDONLY)
    target = os.open(f"/run/netns/{namespace}", os.O_RDONLY)
    try:
        if libc.setns(target, CLONE_NEWNET) != 0:
            raise OSError(ctypes.get_errno(), f"setns into {namespace}: {os.strerror(ctypes.get_errno())}")
        try:
            yield
        finally:
            if libc.setns(own, CLONE_NEWNET) != 0:  # never leave a thread elsewhere
                raise OSError(ctypes.get_errno(), "setns back: " + os.strerror(ctypes.get_errno()))
    finally:
        os.close(target)
        os.close(own)


def wait_reachable(probe, timeout_s: float = 10) -> None:
    """Until `probe()` is true (a freshly plugged bridge port forwards after a moment)."""
    deadline = time.monotonic() + timeout_s
    while not probe():
        if time.monotonic() > deadline:
            raise RuntimeError("the namespaces' network did not come up")
        time.sleep(0.05)
