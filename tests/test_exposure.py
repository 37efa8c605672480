"""Secure by default where it matters (issue 23, finding 5): `tessera serve --host 0.0.0.0`, its own
help example, served an open API and an open Zenoh plane without a word. Now a service that other
machines can reach refuses to start without an API token and a Zenoh users file, in one line with
exit code 2, unless `--insecure` is given; then it starts and says loudly what is open.

Nothing here listens on anything but 127.0.0.1: the refusals come before any socket is bound, and
`--insecure` is shown to pass the check by the port it then tries to bind (held here on loopback)."""

from __future__ import annotations

import logging
import os
import socket
import subprocess
import sys

import pytest
from conftest import ROOT
from test_request_bounds import serving

from planner_service.service.exposure import ExposureError, api_token, is_loopback, what_is_open
from planner_service.settings import Settings

ENV = {k: v for k, v in os.environ.items() if not k.startswith("TESSERA_")} | {"PYTHONPATH": str(ROOT)}


def serve(*flags: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "planner_service.cli", "serve", *flags], capture_output=True, text=True,
                          cwd=ROOT, env={**ENV, **(env or {})}, timeout=60)


def test_serve_on_every_interface_without_credentials_is_refused_in_one_line(tmp_path):
    out = serve("--host", "0.0.0.0", "--port", "0", "--db", str(tmp_path / "t.db"))
    assert out.returncode == 2, out
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in out.stderr, out.stderr
    assert lines[0].startswith("cannot serve: the HTTP API on 0.0.0.0 has no API token")
    assert "no users file (--zenoh-users)" in lines[0] and "--insecure" in lines[0]
    assert not (tmp_path / "t.db").exists(), "refused before anything was made"


def test_a_token_alone_is_not_enough_on_every_interface(tmp_path):
    out = serve("--host", "0.0.0.0", "--port", "0", "--db", str(tmp_path / "t.db"), env={"TESSERA_API_TOKEN": "s3cret"})
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert "API token" not in out.stderr and "no users file (--zenoh-users)" in out.stderr


def test_an_unreadable_token_file_is_one_line(tmp_path):
    out = serve("--db", str(tmp_path / "t.db"), env={"TESSERA_API_TOKEN_FILE": str(tmp_path / "missing")})
    assert out.returncode == 2 and out.stderr.strip() == (
        f"cannot serve: cannot read the API token file {tmp_path / 'missing'}: No such file or directory"), out.stderr


def test_insecure_gets_past_the_check(tmp_path):
    # The port is held on loopback, so the bind on 0.0.0.0 fails after the check: --insecure let the
    # service go on to bind, and nothing listened on another interface.
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        out = serve("--host", "0.0.0.0", "--port", str(port), "--db", str(tmp_path / "t.db"), "--insecure")
    assert out.returncode == 2, out
    assert out.stderr.strip().startswith(f"cannot serve: 0.0.0.0:{port} is not free for HTTP"), out.stderr


def test_an_insecure_service_starts_and_warns_what_is_open(tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="tessera.service")
    with serving(tmp_path, host="0.0.0.0", insecure=True, time_limit_s=5):
        pass
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING and "INSECURE" in r.getMessage()]
    assert len(warnings) == 2, warnings
    assert "no API token" in warnings[0] and "anyone who reaches it can plan and run missions" in warnings[0]
    assert "no users file" in warnings[1] and "can command the agents" in warnings[1]


def test_what_counts_as_open(tmp_path):
    users = tmp_path / "users"
    users.write_text("planner:pw\n")
    assert what_is_open(Settings(), None) == [], "loopback: open is fine"
    assert what_is_open(Settings(host="localhost"), None) == []
    assert what_is_open(Settings(host="::1"), None) == []
    assert what_is_open(Settings(host="0.0.0.0", zenoh_users=users), "token") == []
    assert len(what_is_open(Settings(host="192.168.1.5"), None)) == 2
    assert len(what_is_open(Settings(host="my-host.example"), None)) == 2, "a name may resolve to anything"
    router = what_is_open(Settings(zenoh_listen="tcp/0.0.0.0:7447"), None)
    assert len(router) == 1 and "tcp/0.0.0.0:7447 with no users file" in router[0]
    assert what_is_open(Settings(zenoh_listen="tcp/0.0.0.0:7447", zenoh_users=users), None) == []
    assert is_loopback("127.0.0.2") and is_loopback("[::1]") and is_loopback("::ffff:127.0.0.1")
    assert not is_loopback("0.0.0.0") and not is_loopback("::")


def test_the_token_can_come_from_a_file(tmp_path):
    (tmp_path / "token").write_text("abc123\n")
    assert api_token(Settings(api_token_file=tmp_path / "token")) == "abc123"
    assert api_token(Settings(api_token="direct", api_token_file=tmp_path / "token")) == "direct"
    (tmp_path / "empty").write_text("\n")
    with pytest.raises(ExposureError, match="is empty"):
        api_token(Settings(api_token_file=tmp_path / "empty"))


def test_the_new_users_command_writes_the_api_token_too(tmp_path):
    out = subprocess.run([sys.executable, "-m", "planner_service.cli", "router", "--new-users", str(tmp_path / "s")],
                         capture_output=True, text=True, cwd=ROOT, env=ENV, timeout=60)
    assert out.returncode == 0, out.stderr
    token = (tmp_path / "s" / "tessera-api-token").read_text().strip()
    assert len(token) == 32 and api_token(Settings(api_token_file=tmp_path / "s" / "tessera-api-token")) == token


def router(*flags: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "planner_service.cli", "router", *flags], capture_output=True,
                          text=True, cwd=ROOT, env=ENV, timeout=60)


def test_a_router_on_every_interface_without_users_is_refused_in_one_line():
    """`tessera router --listen tcp/0.0.0.0:7447` routed for anyone in silence; like `serve`, it now
    refuses before it binds anything."""
    out = router("--listen", "tcp/0.0.0.0:7447")
    assert out.returncode == 2, out
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("router: cannot route: the Zenoh router listens on tcp/0.0.0.0:7447")
    assert "--zenoh-users" in lines[0] and "--insecure" in lines[0]


def test_an_insecure_router_warns_then_binds():
    # Held on loopback, the port makes the bind on 0.0.0.0 fail after the warning: nothing listened.
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        out = router("--listen", f"tcp/0.0.0.0:{port}", "--insecure")
    assert f"WARNING: the Zenoh router listens on tcp/0.0.0.0:{port} with no users file" in out.stdout, out
    assert out.returncode == 2 and out.stderr.startswith("router: "), out


def test_the_database_password_file_goes_into_pgpassword_unless_one_is_there(tmp_path, monkeypatch):
    """Issue 26: compose's replicas get the PostgreSQL password as a Docker secret, a file; libpq
    reads PGPASSWORD, so the service puts the file's first line there at start."""
    from planner_service.service.exposure import ExposureError, db_password
    from planner_service.settings import Settings

    secret = tmp_path / "postgres-password"
    secret.write_text("s3cret\n")
    monkeypatch.delenv("PGPASSWORD", raising=False)
    db_password(Settings(db_password_file=secret))
    assert os.environ["PGPASSWORD"] == "s3cret"
    monkeypatch.setenv("PGPASSWORD", "given")
    db_password(Settings(db_password_file=secret))
    assert os.environ["PGPASSWORD"] == "given", "a password already there wins"
    monkeypatch.delenv("PGPASSWORD")
    (tmp_path / "empty").write_text("")
    for bad, said in ((tmp_path / "empty", "is empty"), (tmp_path / "missing", "cannot read")):
        with pytest.raises(ExposureError, match=said):
            db_password(Settings(db_password_file=bad))
    assert "PGPASSWORD" not in os.environ
