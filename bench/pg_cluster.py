"""A throwaway PostgreSQL cluster for the tests and the benches: `initdb` in a temporary folder and
`pg_ctl start` on a free loopback port (and a Unix socket in that folder), one per test session; a
database of its own for each test that asks (`create_database`). The failover harness
(bench/replica_harness.py) starts one inside a network namespace instead: `prefix` runs the programs
there (`ip netns exec NS`), `listen` gives the namespace's addresses. As root, the server runs as the `postgres`
user (`runuser`), as PostgreSQL requires; otherwise as the user running the tests.

It is tuned to start fast and to lose everything, as a test cluster may: no fsync, no full-page
writes, no synchronous commit (`initdb -N` too). Password authentication (scram-sha-256) on TCP,
so that a wrong password is refused as it is on a real server; trust on the socket, for the admin.

`unavailable()` says why there can be none here (the binaries are not installed, psycopg is not),
or None; conftest.py skips the PostgreSQL tests with that reason, and only then.
"""

from __future__ import annotations

import glob
import itertools
import os
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path

__all__ = ["PASSWORD", "USER", "Cluster", "bindir", "unavailable"]

USER = "tessera"
PASSWORD = "tessera-test-password"
# Debian's packages put each major version's programs here; /usr/local/bin or PATH may link them.
DEBIAN_BINDIRS = "/usr/lib/postgresql/*/bin"


def bindir() -> Path | None:
    """The folder with initdb, pg_ctl and postgres: TESSERA_PG_BINDIR, else the newest of Debian's,
    else initdb's on PATH."""
    if os.environ.get("TESSERA_PG_BINDIR"):
        return Path(os.environ["TESSERA_PG_BINDIR"])
    for folder in sorted(glob.glob(DEBIAN_BINDIRS), key=lambda d: int(d.split("/")[-2]) if d.split("/")[-2].isdigit() else 0, reverse=True):
        if all((Path(folder) / p).is_file() for p in ("initdb", "pg_ctl", "postgres")):
            return Path(folder)
    initdb = shutil.which("initdb")
    return Path(initdb).resolve().parent if initdb and shutil.which("pg_ctl") else None


def unavailable() -> str | None:
    folder = bindir()
    if folder is None:
        return "PostgreSQL's initdb and pg_ctl are not installed (Debian: apt-get install postgresql)"
    if not all((folder / p).is_file() for p in ("initdb", "pg_ctl", "postgres")):
        return f"there are no initdb, pg_ctl and postgres in {folder} (TESSERA_PG_BINDIR)"
    try:
        import psycopg  # noqa: F401
    except ModuleNotFoundError:
        return "psycopg is not installed (pip install 'tessera[postgres]'; make setup installs it)"
    if os.geteuid() == 0:
        try:
            import pwd

            pwd.getpwnam("postgres")
        except KeyError:
            return "running as root, and there is no postgres user to run the server as"
        if shutil.which("runuser") is None:
            return "running as root, and there is no runuser to run the server as postgres"
    return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A running cluster; `url(database)` reaches it over TCP as USER with PASSWORD."""

    _names = itertools.count(1)

    def __init__(
        self, *, listen: tuple[str, ...] = ("127.0.0.1",), prefix: tuple[str, ...] = (), port: int | None = None, clients: tuple[str, ...] = ()
    ) -> None:
        self.bin = bindir()
        assert self.bin is not None, unavailable()
        self.folder = Path(tempfile.mkdtemp(prefix="tessera-pg-"))
        self.data = self.folder / "data"
        self.listen = listen
        self.clients = clients  # networks (CIDR) besides loopback whose hosts may sign in, with the password
        # In a namespace of its own the port is free whatever this one's are.
        self.port = port or _free_port()
        self.started_in_s = 0.0
        self._as: list[str] = list(prefix)
        if os.geteuid() == 0:  # the server refuses to run as root
            import pwd

            user = pwd.getpwnam("postgres")
            os.chown(self.folder, user.pw_uid, user.pw_gid)
            self._as += ["runuser", "-u", "postgres", "--"]

    def start(self) -> Cluster:
        began = time.perf_counter()
        pwfile = self.folder / "pw"
        pwfile.write_text(PASSWORD + "\n")
        if self._as:
            import pwd

            user = pwd.getpwnam("postgres")
            os.chown(pwfile, user.pw_uid, user.pw_gid)
        self._run(
            "initdb",
            "-D",
            str(self.data),
            "-U",
            USER,
            f"--pwfile={pwfile}",
            "-A",
            "scram-sha-256",
            "--auth-local=trust",
            "-E",
            "UTF8",
            "--locale=C",
            "-N",
        )
        with open(self.data / "pg_hba.conf", "a") as hba:
            hba.writelines(f"host all all {network} scram-sha-256\n" for network in self.clients)
        options = (
            f"-c listen_addresses={','.join(self.listen)} -p {self.port} -c unix_socket_directories={self.folder} "
            "-c fsync=off -c full_page_writes=off -c synchronous_commit=off -c max_connections=200"
        )
        self._run("pg_ctl", "-D", str(self.data), "-l", str(self.folder / "server.log"), "-w", "-t", "60", "-o", options, "start")
        self.started_in_s = time.perf_counter() - began
        return self

    def _run(self, program: str, *args: str) -> None:
        assert self.bin is not None
        done = subprocess.run([*self._as, str(self.bin / program), *args], capture_output=True, text=True, timeout=120, cwd=self.folder)
        if done.returncode != 0:
            log = self.folder / "server.log"
            raise RuntimeError(
                f"{program} failed ({done.returncode}): {done.stderr.strip()[-2000:]}{log.read_text()[-2000:] if log.exists() else ''}"
            )

    def url(
        self, database: str = "postgres", *, user: str = USER, password: str | None = PASSWORD, port: int | None = None, host: str | None = None
    ) -> str:
        credentials = f"{user}:{password}" if password is not None else user
        return f"postgresql://{credentials}@{host or self.listen[0]}:{port or self.port}/{database}"

    def create_database(self) -> str:
        """A new, empty database, and its URL."""
        import psycopg

        name = f"t{next(self._names)}_{os.getpid()}"
        # Over the Unix socket (trust): it is reached from any network namespace, as the folder is.
        with psycopg.connect(host=str(self.folder), port=self.port, user=USER, dbname="postgres", autocommit=True) as admin:
            admin.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def stop(self) -> None:
        try:
            self._run("pg_ctl", "-D", str(self.data), "-m", "immediate", "stop")
        finally:
            shutil.rmtree(self.folder, ignore_errors=True)
