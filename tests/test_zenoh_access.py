"""Zenoh credentials and access rules, enforced by a real router on loopback with real sessions.

Each refused case has its allowed twin sent by the rightful user, so a test can only pass when the
router tells them apart. A refused put is checked after a marker put from the same session on an
allowed key has arrived: one session's messages reach the router over one link, in order.
"""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ROOT

from agents.access_control import OBSERVER, PLANNER, SAFETY, access_control, users_of
from agents.bus import ZenohBus
from agents.credentials import Credentials, load_users, new_users, parse_users, read_password, write_users
from agents.errors import BusError, CredentialsError
from agents.protocol import Keys
from planner_service.domain.world import default_world
from planner_service.execution.world_layout import world_layout

LAYOUT = world_layout(default_world())


def free_endpoint(scheme: str = "tcp", host: str = "127.0.0.1") -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"{scheme}/{host}:{s.getsockname()[1]}"


def wait_for(predicate, timeout_s=5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


@pytest.fixture
def users(tmp_path) -> tuple[Path, dict[str, str]]:
    passwords = new_users(users_of(LAYOUT))
    files = write_users(tmp_path / "secrets", passwords)
    return files[0], passwords


@pytest.fixture
def secured(users):
    """A router with the lab world's rules, and a way to join it as any user."""
    users_file, passwords = users
    endpoint = free_endpoint()
    opened = []
    with ZenohBus(listen=endpoint, users_file=users_file, access=access_control(LAYOUT)) as router:
        def join(user: str) -> ZenohBus:
            bus = ZenohBus(connect=endpoint, credentials=Credentials(user, passwords[user]), open_timeout_s=5)
            opened.append(bus)
            return bus

        try:
            yield router, join, endpoint, passwords
        finally:
            for bus in opened:
                bus.close()


class Inbox:
    def __init__(self):
        self.keys: list[str] = []
        self.lock = threading.Lock()

    def __call__(self, key: str, payload: bytes) -> None:
        with self.lock:
            self.keys.append(f"{key} {payload.decode()}")

    def has(self, item: str) -> bool:
        with self.lock:
            return item in self.keys


def refused_then_allowed(inbox: Inbox, bus: ZenohBus, refused: list[str], marker: str) -> None:
    """Publish each refused key, then an allowed marker; once the marker arrives, none may have."""
    for key in refused:
        bus.publish(key, b"forged")
    bus.publish(marker, b"marker")
    assert wait_for(lambda: inbox.has(f"{marker} marker")), f"the allowed {marker} never arrived"
    time.sleep(0.1)
    leaked = [key for key in refused if inbox.has(f"{key} forged")]
    assert not leaked, f"the router delivered {leaked}"


def test_sessions_without_valid_credentials_cannot_open(secured):
    _, join, endpoint, passwords = secured
    with pytest.raises(BusError, match="cannot open a zenoh session"):
        ZenohBus(connect=endpoint, open_timeout_s=0.5)  # anonymous
    with pytest.raises(BusError, match="as r1"):
        ZenohBus(connect=endpoint, credentials=Credentials("r1", passwords["h1"]), open_timeout_s=0.5)
    with pytest.raises(BusError):
        ZenohBus(connect=endpoint, credentials=Credentials("mallory", "guess"), open_timeout_s=0.5)
    assert join("r1").connected()  # the rightful one does


def test_an_agent_writes_only_its_own_events_and_the_planner_only_tasks(secured):
    router, join, _, _ = secured
    planner, r1, h1 = join(PLANNER), join("r1"), join("h1")
    heard = Inbox()
    planner.subscribe(Keys.mission_events("m-1"), heard)
    planner.subscribe(Keys.BLOCKS_ALL, heard)
    planner.subscribe(Keys.STATE_ALL, heard)
    r1_tasks = Inbox()
    r1.subscribe(Keys.tasks("r1"), r1_tasks)
    r1.subscribe(Keys.BLOCKS_ALL, r1_tasks)  # the marker's way in
    time.sleep(0.3)  # the subscriptions reach the router

    # h1 may not speak for r1, nor give r1 work, nor report a block the world does not have.
    refused_then_allowed(heard, h1, [Keys.events("m-1", "r1"), Keys.state("r1"), Keys.block("b99"),
                                     "tessera/missions/m-1/events"], marker=Keys.events("m-1", "h1"))
    refused_then_allowed(r1_tasks, h1, [Keys.tasks("r1")], marker=Keys.block("b02"))
    # Protocol 5: h1 writes a pose under its own name only, never under r1's or the sensing's.
    refused_then_allowed(r1_tasks, h1, [Keys.block("b01", "r1"), Keys.block("b01", OBSERVER)],
                         marker=Keys.block("b01", "h1"))
    # The rightful writers of the same keys are heard.
    r1.publish(Keys.events("m-1", "r1"), b"real")
    r1.publish(Keys.state("r1"), b"real")
    planner.publish(Keys.tasks("r1"), b"real")
    h1.publish(Keys.block("b01"), b"real")  # a block within h1's reach
    assert wait_for(lambda: heard.has(f"{Keys.events('m-1', 'r1')} real") and heard.has(f"{Keys.state('r1')} real")
                    and heard.has(f"{Keys.block('b01')} real") and r1_tasks.has(f"{Keys.tasks('r1')} real"))
    # The router's own session is the planner when the service is the router: not held to the rules.
    router.publish(Keys.tasks("r1"), b"from the router")
    assert wait_for(lambda: r1_tasks.has(f"{Keys.tasks('r1')} from the router"))


def test_the_observer_writes_block_poses_only(secured):
    _, join, _, _ = secured
    planner, observer = join(PLANNER), join(OBSERVER)
    heard = Inbox()
    planner.subscribe("tessera/**", heard)
    time.sleep(0.3)
    # Protocol 5: the observer writes poses under its own name only, and answers the sensing's queryable.
    refused_then_allowed(heard, observer, [Keys.events("m-1", "r1"), Keys.tasks("r1"), Keys.block("b99", OBSERVER),
                                           Keys.block("b07", "r1"), Keys.block("b07")],
                         marker=Keys.block("b07", OBSERVER))
    observer.serve(Keys.SENSING, lambda _: b"the table")
    assert wait_for(lambda: planner.query(Keys.SENSING, timeout_s=1) == [b"the table"])


def test_the_safety_monitor_commands_the_arms_and_each_agent_writes_only_its_own_pose(secured):
    """Issue 25: `safety` writes the arms' commands and its token, and answers its summary; an agent
    writes its own safety pose, and no one else's nor a command."""
    _, join, _, _ = secured
    planner, safety, h1 = join(PLANNER), join(SAFETY), join("h1")
    heard = Inbox()
    planner.subscribe("tessera/**", heard)
    time.sleep(0.3)
    refused_then_allowed(heard, h1, [Keys.pose("r1"), Keys.safety_command("r1")], marker=Keys.pose("h1"))
    refused_then_allowed(heard, safety, [Keys.pose("r1"), Keys.safety_command("h1"), Keys.tasks("r1")],
                         marker=Keys.safety_command("r1"))
    safety.declare_token(Keys.SAFETY_ALIVE)
    safety.serve(Keys.SAFETY_SUMMARY, lambda _: b"the summary")
    assert wait_for(lambda: planner.alive(Keys.SAFETY_ALIVE) == [Keys.SAFETY_ALIVE])
    assert wait_for(lambda: planner.query(Keys.SAFETY_SUMMARY, timeout_s=1) == [b"the summary"])


def test_nobody_can_fake_another_agents_presence_or_answers(secured):
    _, join, _, _ = secured
    planner, h1 = join(PLANNER), join("h1")
    h1.declare_token(Keys.alive("r1"))
    h1.serve(Keys.progress("r1"), lambda _: b"forged progress")
    h1.serve(Keys.LAYOUT, lambda _: b"forged layout")
    h1.declare_token(Keys.alive("h1"))
    h1.serve(Keys.progress("h1"), lambda _: b"h1 progress")
    # h1's own token and answers get through (declarations reach the router asynchronously: wait),
    # and then, declared before them on the same session, the forged ones have not.
    assert wait_for(lambda: Keys.alive("h1") in planner.alive(Keys.ALIVE_ALL, timeout_s=0.5))
    assert wait_for(lambda: planner.query(Keys.progress("h1"), timeout_s=1) == [b"h1 progress"])
    assert planner.alive(Keys.ALIVE_ALL, timeout_s=0.5) == [Keys.alive("h1")]
    assert planner.query(Keys.progress("r1"), timeout_s=1) == []
    assert join("r1").query(Keys.LAYOUT, timeout_s=1) == []


def test_the_rules_are_generated_from_the_world():
    world = default_world(cols=12, rows=8, blocks=30)
    layout = world_layout(world)
    acl = access_control(layout)
    assert acl["enabled"] is True and acl["default_permission"] == "deny"
    rules = {r["id"]: r for r in acl["rules"]}
    policies = {p["id"]: p for p in acl["policies"]}
    for agent in world.agents:
        puts = rules[f"{agent.id}-puts"]
        assert puts["flows"] == ["ingress"] and puts["messages"] == ["put"]
        assert Keys.events("*", agent.id) in puts["key_exprs"] and Keys.state(agent.id) in puts["key_exprs"]
        movable = {b.id for b in world.blocks if agent.reaches(b.position_m)}
        poses = {k for k in puts["key_exprs"] if k.startswith("tessera/world/blocks/")}
        # Its own sender segment (protocol 5) and protocol 4's bare key, for each block within reach.
        assert poses == {Keys.block(b, agent.id) for b in movable} | {Keys.block(b) for b in movable}
        assert policies[f"user:{agent.id}"]["subjects"] == [f"user:{agent.id}"]
    h1_blocks = {k for k in rules["h1-puts"]["key_exprs"] if k.startswith("tessera/world/blocks/") and k.endswith("/h1")}
    assert len(h1_blocks) < len(world.blocks), "in this world h1 cannot reach every block"
    assert set(rules["observer-puts"]["key_exprs"]) == {Keys.block(b.id, OBSERVER) for b in world.blocks}
    assert rules["observer-answers"]["key_exprs"] == [Keys.SENSING]
    assert rules["planner-puts"]["key_exprs"] == ["tessera/agents/*/tasks", "tessera/agents/*/sessions/*/tasks",
                                                  "tessera/missions/*/plan"]
    for agent in world.agents:  # protocol 3's bare token and 4's per session, no other agent's
        assert rules[f"{agent.id}-presence"]["key_exprs"] == [f"tessera/agents/{agent.id}/alive",
                                                             f"tessera/agents/{agent.id}/alive/*"]
    ingress = [k for r in acl["rules"] if "ingress" in r["flows"] and set(r["messages"]) & {"put", "reply"}
               for k in r["key_exprs"]]
    assert not [k for k in ingress if "**" in k], "no user writes a whole subtree"
    with pytest.raises(CredentialsError, match="cannot be called planner"):
        users_of(layout.model_copy(update={"agents": [layout.agents[0].model_copy(update={"id": "planner"})]}))


def test_a_meshs_routers_pass_everything_known_by_user_and_by_an_id_only_their_password_gives():
    from agents.access_control import router_zid

    acl = access_control(LAYOUT, {"router-a": "pw-a", "router-b": "pw-b"})
    rule = next(r for r in acl["rules"] if r["id"] == "mesh-links")
    assert rule["key_exprs"] == ["tessera/**"] and rule["flows"] == ["ingress", "egress"]
    subjects = {s["id"]: s for s in acl["subjects"]}
    assert subjects["mesh"]["usernames"] == ["router-a", "router-b"]
    assert subjects["mesh-opened"]["zids"] == [router_zid("router-a", "pw-a"), router_zid("router-b", "pw-b")]
    assert router_zid("router-a", "pw-a") != router_zid("router-a", "another") and len(router_zid("x", "y")) == 32
    assert not [u for u in ("r-1", "r-2", "router-a", *map(str, range(50))) if router_zid(u, "pw").startswith("0")], "zenoh refuses"
    assert access_control(LAYOUT)["rules"] == [r for r in acl["rules"] if r["id"] != "mesh-links"], "the others' rules unchanged"
    with pytest.raises(CredentialsError, match="cannot sign in as r1"):
        access_control(LAYOUT, {"r1": "pw"})


def test_the_users_file_is_zenohs_format_and_mistakes_are_named(tmp_path):
    assert parse_users("planner:a:b:c\n\nr1:x\n", "f") == {"planner": "a:b:c", "r1": "x"}
    for text, problem in [("# users\nr1:x\n", "line 1: comments"), ("r1\n", "line 1: expected user:password"),
                          ("r1:x\nr1:y\n", "line 2: user r1 is listed twice"), ("r1:\n", "empty password"),
                          ("r 1:x\n", "letters, digits"), ("\n\n", "lists no users")]:
        with pytest.raises(CredentialsError, match=problem):
            parse_users(text, "f")
    with pytest.raises(CredentialsError, match="cannot read the Zenoh users file"):
        load_users(tmp_path / "nope")
    files = write_users(tmp_path / "s", {"planner": "p1", "r1": "p2"})
    assert [f.name for f in files] == ["zenoh-users", "zenoh-planner", "zenoh-r1"]
    assert load_users(files[0]) == {"planner": "p1", "r1": "p2"}
    assert read_password(files[2]) == "p2" and (tmp_path / "s").stat().st_mode & 0o777 == 0o700
    with pytest.raises(CredentialsError, match="not overwriting"):
        write_users(tmp_path / "s", {"r1": "other"})
    assert read_password(env={"TESSERA_ZENOH_PASSWORD": "from-env"}) == "from-env"
    with pytest.raises(CredentialsError, match="TESSERA_ZENOH_PASSWORD"):
        read_password(env={})
    assert "p2" not in repr(Credentials("r1", "p2"))
    assert len(set(new_users(["a", "b"]).values())) == 2


def test_the_router_command_prints_the_rules_and_writes_users(tmp_path):
    tessera = [sys.executable, "-m", "planner_service.cli", "router"]
    out = subprocess.run([*tessera, "--print-access-control"], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 0 and json.loads(out.stdout) == access_control(LAYOUT)
    made = subprocess.run([*tessera, "--new-users", str(tmp_path / "s")], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)
    assert made.returncode == 0, made.stderr
    assert set(load_users(tmp_path / "s" / "zenoh-users")) == {"planner", "observer", "safety", "r1", "h1"}
    assert load_users(tmp_path / "s" / "zenoh-planner-users") == {"planner": read_password(tmp_path / "s" / "zenoh-planner")}
    bad = tmp_path / "bad-users"
    bad.write_text("# no comments\n")
    refused = subprocess.run([*tessera, "--listen", free_endpoint(), "--zenoh-users", str(bad)], capture_output=True,
                             text=True, cwd=ROOT, timeout=60)
    assert refused.returncode == 2 and "line 1: comments are not allowed" in refused.stderr


@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command to make certificates")
def test_credentials_and_rules_over_tls(tmp_path, users):
    """TLS needs no option of ours: the endpoints carry the certificate (router) and the CA (client)."""
    users_file, passwords = users
    d = tmp_path

    def openssl(*args: str) -> None:
        subprocess.run(["openssl", *args], check=True, capture_output=True, timeout=60)

    openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{d}/ca.key", "-out", f"{d}/ca.pem",
            "-days", "2", "-subj", "/CN=tessera test CA")
    openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{d}/router.key", "-out", f"{d}/router.csr",
            "-subj", "/CN=localhost")
    (d / "san.cnf").write_text("subjectAltName=DNS:localhost\n")
    openssl("x509", "-req", "-in", f"{d}/router.csr", "-CA", f"{d}/ca.pem", "-CAkey", f"{d}/ca.key",
            "-CAcreateserial", "-out", f"{d}/router.pem", "-days", "2", "-extfile", f"{d}/san.cnf")
    endpoint = free_endpoint("tls", "localhost")
    listen = f"{endpoint}#listen_certificate_file={d}/router.pem;listen_private_key_file={d}/router.key"
    connect = f"{endpoint}#root_ca_certificate_file={d}/ca.pem"
    with ZenohBus(listen=listen, users_file=users_file, access=access_control(LAYOUT)):
        with pytest.raises(BusError):
            ZenohBus(connect=endpoint, credentials=Credentials("r1", passwords["r1"]), open_timeout_s=0.5)  # no CA
        with pytest.raises(BusError):
            ZenohBus(connect=connect, open_timeout_s=0.5)  # TLS but anonymous
        with ZenohBus(connect=connect, credentials=Credentials(PLANNER, passwords[PLANNER])) as planner, \
                ZenohBus(connect=connect, credentials=Credentials("h1", passwords["h1"])) as h1:
            heard = Inbox()
            planner.subscribe(Keys.mission_events("m-1"), heard)
            time.sleep(0.3)
            refused_then_allowed(heard, h1, [Keys.events("m-1", "r1")], marker=Keys.events("m-1", "h1"))


def test_bad_credentials_are_clear_errors_before_anything_runs(tmp_path, users):
    users_file, passwords = users
    tessera = [sys.executable, "-m", "planner_service.cli"]
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}

    def run(*args: str, **extra_env: str) -> subprocess.CompletedProcess:
        return subprocess.run([*tessera, *args], capture_output=True, text=True, cwd=ROOT, timeout=60,
                              env={**env, **extra_env})

    bad = tmp_path / "bad"
    bad.write_text("r1 has no colon\n")
    served = run("serve", "--zenoh-users", str(bad), "--port", "0")
    assert served.returncode == 2 and "line 1: expected user:password" in served.stdout + served.stderr
    only_planner = tmp_path / "planner-only"
    only_planner.write_text(f"planner:{passwords['planner']}\n")
    spawning = run("serve", "--zenoh-users", str(only_planner), "--spawn-workers", "--port", "0")
    assert spawning.returncode == 2 and "no entry for the Zenoh user 'r1'" in spawning.stdout + spawning.stderr
    orphan = run("worker", "manipulator", "--id", "r1", "--zenoh-password-file", str(users_file))
    assert orphan.returncode == 2 and "--zenoh-password-file needs --zenoh-user" in orphan.stderr
    nameless = run("worker", "manipulator", "--id", "r1", "--zenoh-user", "r1")
    assert nameless.returncode == 2 and "TESSERA_ZENOH_PASSWORD" in nameless.stderr
    assert "Traceback" not in served.stderr + spawning.stderr + orphan.stderr + nameless.stderr
