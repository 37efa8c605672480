"""Helpers of the end-to-end tests: free loopback endpoints and `tessera demo` as a subprocess."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from conftest import ROOT

TESSERA = [sys.executable, "-m", "planner_service.cli"]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


@contextmanager
def uvicorn_serving(app) -> Iterator[str]:
    """The app under uvicorn in a thread on a free loopback port: its base URL, until the block ends."""
    import uvicorn

    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning",
                                           timeout_graceful_shutdown=5))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 60
    while not server.started:
        assert thread.is_alive() and time.monotonic() < deadline, "the service did not start"
        time.sleep(0.05)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=30)


def demo_command(out: Path, endpoint: str, *args: str) -> list[str]:
    return [*TESSERA, "demo", *args, "--speed", "max", "--out", str(out), "--zenoh-listen", endpoint,
            "--time-limit", "5", "--json"]


def demo(tmp_path: Path, *args: str, timeout: float = 180) -> tuple[int, dict, str]:
    """Run `tessera demo ... --speed max --json`: (exit code, its JSON, stderr)."""
    proc = subprocess.run(demo_command(tmp_path, free_endpoint(), *args), capture_output=True, text=True, env=ENV,
                          timeout=timeout, cwd=ROOT)
    return proc.returncode, parse(proc.stdout), proc.stderr


def run_beside(command: list[str], script: str, *script_args: str, timeout: float,
               script_timeout: float) -> tuple[int, str, str, str, str]:
    """Run `command` with an outside client (`python -c script ARGS`) beside it, both to their end:
    (the command's exit code, its stdout and stderr, the client's stdout and stderr). The client's
    stdin closes when the command has ended: a client that listens to the whole run stops there
    (`WAIT_FOR_THE_END`) rather than after a fixed sleep."""
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)
    client = subprocess.Popen([sys.executable, "-c", script, *script_args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=dict(ENV))
    try:
        out, err = proc.communicate(timeout=timeout)
        seen, seen_err = client.communicate(input="", timeout=script_timeout)
    finally:
        proc.kill()
        client.kill()
    return proc.returncode, out, err, seen, seen_err


# For a client script of run_beside: wait until the command beside it has ended (its stdin closes),
# or `limit_s` at most. The command's router is gone by then, so nothing more can arrive.
WAIT_FOR_THE_END = r"""
import threading
def wait_for_the_end(limit_s):
    ended = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), ended.set()), daemon=True).start()
    ended.wait(limit_s)
"""


def parse(stdout: str) -> dict:
    return json.loads(stdout) if stdout.strip().startswith("{") else {}
