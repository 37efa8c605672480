"""compose.yaml, the Dockerfile and docker/, checked offline and without a Docker engine.

What can be checked without running a container: the files parse; every image is pinned (the Zenoh
router to the release of the installed eclipse-zenoh package); every command is one that Tessera's
own argparse parser accepts, aimed at the router's real endpoint; start order is gated on health;
each TESSERA_* name is a real setting and the service's environment validates as Settings; the
router config is one that zenoh itself accepts and runs; the healthcheck script works against a
local HTTP server and a local Zenoh router; and the Compose schema accepts the file, with
`docker compose config` where the client has the plugin, or the older `docker-compose`.
"""

from __future__ import annotations

import fnmatch
import http.server
import json
import os
import re
import shlex
import shutil
import socket
import subprocess
import sys
import threading
import tomllib
from importlib.metadata import version
from pathlib import Path

import pytest
import yaml

from planner_service.cli import build_parser
from planner_service.settings import Settings

ROOT = Path(__file__).resolve().parent.parent
COMPOSE = ROOT / "compose.yaml"
DOCKERFILE = ROOT / "Dockerfile"
DOCKERIGNORE = ROOT / ".dockerignore"
ROUTER_CONFIG = ROOT / "docker" / "zenoh" / "router.json5"
HEALTHCHECK = ROOT / "docker" / "healthcheck.py"
DOCS = ROOT / "docs" / "compose.md"

ROUTER = "zenoh"  # the router's service name, which is also its host name on the compose network
TESSERA_SERVICES = ["service", "worker-r1", "worker-h1", "safety"]
REPLICAS = ["replica-a", "replica-b"]  # the service twice on PostgreSQL, profile `replicated`
ALL_SERVICES = {ROUTER, *TESSERA_SERVICES, "ollama", "ollama-pull", "postgres", *REPLICAS}
DATA_DIR = "/var/lib/tessera"


# --- helpers -------------------------------------------------------------------------------------

_VAR = re.compile(r"\$\$|\$\{(?P<name>[A-Za-z_][A-Za-z0-9_]*)(?:(?P<op>:?[-?+])(?P<arg>[^}]*))?\}"
                  r"|\$(?P<bare>[A-Za-z_][A-Za-z0-9_]*)")


def interpolate(value, env: dict[str, str]):
    """Compose's variable substitution (${V}, ${V:-default}, ${V-default}, ${V:?err}, ${V:+alt}, $$)."""
    if isinstance(value, dict):
        return {k: interpolate(v, env) for k, v in value.items()}
    if isinstance(value, list):
        return [interpolate(v, env) for v in value]
    if not isinstance(value, str):
        return value

    def one(m: re.Match) -> str:
        if m.group(0) == "$$":
            return "$"
        name = m.group("name") or m.group("bare")
        op, arg = m.group("op") or "", m.group("arg") or ""
        present = name in env and (env[name] != "" or not op.startswith(":"))
        if op.endswith("-"):
            return env[name] if present else arg
        if op.endswith("?"):
            if not present:
                raise AssertionError(f"compose.yaml requires ${name}: {arg}")
            return env[name]
        if op.endswith("+"):
            return arg if present else ""
        return env.get(name, "")

    return _VAR.sub(one, value)


def load_compose(env: dict[str, str] | None = None) -> dict:
    """compose.yaml as Compose sees it with nothing set in the environment (the defaults)."""
    return interpolate(yaml.safe_load(COMPOSE.read_text()), env or {})


def command_of(service: dict) -> list[str]:
    cmd = service["command"]
    return shlex.split(cmd) if isinstance(cmd, str) else list(cmd)


def subcommands(parser) -> set[str]:
    import argparse

    return {name for action in parser._actions if isinstance(action, argparse._SubParsersAction)
            for name in action.choices}


def parse_tessera(argv: list[str], where: str):
    """Parse a `tessera ...` command line with the CLI's own parser; fail with the reason, not exit 2."""
    assert argv[0] == "tessera", f"{where}: runs {argv[0]!r}, not the tessera CLI"
    parser = build_parser(Settings())
    assert argv[1] in subcommands(parser), (
        f"{where} runs `tessera {argv[1]}`, but the CLI has no {argv[1]!r} subcommand (has: "
        f"{', '.join(sorted(subcommands(parser)))})")
    try:
        return parser.parse_args(argv[1:])
    except SystemExit as exc:
        raise AssertionError(f"{where}: `{shlex.join(argv)}` is rejected by tessera's parser (exit {exc.code})") from None


def settings_env_names() -> set[str]:
    """Every environment variable the pydantic-settings classes read, by their own configuration."""
    from pydantic import AliasChoices
    from pydantic_settings import BaseSettings

    from planner_service.interpret.llm.settings import LLMSettings

    names: set[str] = set()

    def walk(cls: type[BaseSettings]) -> None:
        prefix = cls.model_config.get("env_prefix", "")
        for name, field in cls.model_fields.items():
            annotation = field.annotation
            if isinstance(annotation, type) and issubclass(annotation, BaseSettings):
                walk(annotation)  # nested settings read their own prefix (LLMSettings: TESSERA_LLM_)
                continue
            alias = field.validation_alias or field.alias
            if alias is None:
                names.add(f"{prefix}{name}".upper())
            elif isinstance(alias, str):
                names.add(alias.upper())
            elif isinstance(alias, AliasChoices):
                names.update(c.upper() for c in alias.choices if isinstance(c, str))

    walk(Settings)
    walk(LLMSettings)
    return names


def dockerfile_instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) pairs, with line continuations joined and comments dropped."""
    out, buf = [], ""
    for raw in DOCKERFILE.read_text().splitlines():
        line = raw.strip()
        if line.startswith("#") or (not line and not buf):
            continue
        if line.endswith("\\"):
            buf += line[:-1] + " "
            continue
        buf += line
        keyword, _, rest = buf.partition(" ")
        out.append((keyword.upper(), rest.strip()))
        buf = ""
    return out


def exec_form(arguments: str, where: str) -> list[str]:
    try:
        argv = json.loads(arguments)
    except json.JSONDecodeError:
        raise AssertionError(f"{where} should use the exec (JSON) form, got {arguments!r}") from None
    assert isinstance(argv, list) and all(isinstance(a, str) for a in argv), where
    return argv


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def router_port() -> int:
    import zenoh

    endpoints = json.loads(zenoh.Config.from_file(str(ROUTER_CONFIG)).get_json("listen/endpoints"))
    ports = {int(e.rsplit(":", 1)[1]) for e in endpoints if e.startswith("tcp/")}
    assert len(ports) == 1, endpoints
    return ports.pop()


def run_healthcheck(*args: str, timeout: float = 30) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(HEALTHCHECK), *args], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=ROOT)


# --- compose.yaml --------------------------------------------------------------------------------

def test_compose_parses_with_the_expected_services():
    compose = load_compose()
    assert set(compose["services"]) == ALL_SERVICES
    assert "version" not in compose, "the Compose Specification has no version key"
    assert set(compose["volumes"]) >= {"tessera-data", "ollama-models"}


def test_router_is_the_official_image_pinned_to_the_python_packages_release():
    image = load_compose()["services"][ROUTER]["image"]
    m = re.fullmatch(r"eclipse/zenoh:(\d+)\.(\d+)\.(\d+)", image)
    assert m, f"the router should be eclipse/zenoh pinned to a release, got {image!r}"
    major, minor = int(m[1]), int(m[2])
    py_major, py_minor = (int(p) for p in version("eclipse-zenoh").split(".")[:2])
    assert (major, minor) == (py_major, py_minor), (
        f"router {image} and the eclipse-zenoh {version('eclipse-zenoh')} Python package should be one release series")


def test_every_image_is_pinned():
    for name, service in load_compose()["services"].items():
        image = service["image"]
        repo, _, tag = image.rpartition(":")
        assert repo and "/" not in tag, f"{name}: image {image!r} has no tag"
        assert tag != "latest", f"{name}: image {image!r} is not pinned"
        if "build" not in service:  # pulled, not built here: a version number
            # PostgreSQL numbers its releases MAJOR.MINOR (15.18); everything else here MAJOR.MINOR.PATCH.
            release = r"\d+\.\d+" if repo == "postgres" else r"v?\d+\.\d+\.\d+.*"
            assert re.fullmatch(release, tag), f"{name}: {image!r} is not pinned to a release"


@pytest.mark.parametrize("name", TESSERA_SERVICES)
def test_service_commands_parse_with_the_tessera_cli(name):
    service = load_compose()["services"][name]
    image = "tessera-service:local" if name == "service" else "tessera-worker:local"
    assert "build" in service and service["image"] == image, f"{name} should run the image built here"
    parse_tessera(command_of(service), f"compose service {name}")


def test_two_images_each_with_only_the_extras_it_needs():
    """Issue 22: the service's image carries neither MuJoCo nor rerun-sdk, the workers' no web stack."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("docker_requirements", ROOT / "docker" / "requirements.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    requirements = module.requirements
    services = load_compose()["services"]
    extras = {name: services[name]["build"]["args"]["EXTRAS"] for name in TESSERA_SERVICES}
    assert extras == {"service": "service", "worker-r1": "sim", "worker-h1": "sim", "safety": "sim"}
    names = {image: {re.split(r"[<>=\[ ]", r)[0] for r in requirements(extra.split(","), ROOT / "pyproject.toml")}
             for image, extra in (("service", "service"), ("workers", "sim"), ("all", "all"))}
    assert {"fastapi", "uvicorn"} <= names["service"] and not {"mujoco", "rerun-sdk", "pillow"} & names["service"]
    assert "mujoco" in names["workers"] and not {"fastapi", "uvicorn", "rerun-sdk"} & names["workers"]
    assert {"fastapi", "mujoco", "rerun-sdk"} <= names["all"]
    dockerfile = DOCKERFILE.read_text()
    assert "ARG EXTRAS=all" in dockerfile and 'requirements.py "$EXTRAS"' in dockerfile


@pytest.mark.parametrize("name", TESSERA_SERVICES)
def test_every_tessera_process_connects_to_the_router(name):
    args = parse_tessera(command_of(load_compose()["services"][name]), name)
    assert args.zenoh_connect == f"tcp/{ROUTER}:{router_port()}"
    assert getattr(args, "zenoh_listen", None) is None, f"{name} must join the router, not be one"


def test_the_service_serves_on_its_published_port_and_keeps_the_db_on_the_volume():
    compose = load_compose()
    service = compose["services"]["service"]
    args = parse_tessera(command_of(service), "service")
    assert args.command == "serve"
    assert args.host == "0.0.0.0", "inside a container the service must listen on every interface"
    assert any(p.endswith(f":{args.port}") for p in service["ports"]), service["ports"]
    assert f"tessera-data:{DATA_DIR}" in service["volumes"]
    assert str(args.db).startswith(DATA_DIR + "/"), f"--db {args.db} is not on the tessera-data volume"


def test_workers_are_the_default_worlds_arm_and_person():
    from planner_service.domain.world import default_world

    agents = {a.id: a.kind for a in default_world().agents}
    compose = load_compose()
    seen = {}
    for name in ("worker-r1", "worker-h1"):
        args = parse_tessera(command_of(compose["services"][name]), name)
        assert args.command == "worker"
        seen[args.id] = args.kind
        assert not args.interactive and args.world is None, f"{name}: the layout comes from the service"
    assert seen == agents == {"r1": "manipulator", "h1": "human"}


@pytest.mark.parametrize("speed", [None, "2.5"])
def test_workers_and_dispatcher_agree_on_the_speed(speed, monkeypatch):
    """The dispatcher turns wall time into plan time with TESSERA_WORKER_SPEED: the workers' --speed."""
    compose = load_compose({} if speed is None else {"TESSERA_WORKER_SPEED": speed})
    for var in list(os.environ):
        if var.startswith("TESSERA_"):
            monkeypatch.delenv(var)
    monkeypatch.setenv("TESSERA_WORKER_SPEED", compose["services"]["service"]["environment"]["TESSERA_WORKER_SPEED"])
    service_speed = Settings().worker_speed
    assert service_speed == (1.0 if speed is None else 2.5)
    for name in ("worker-r1", "worker-h1"):
        assert parse_tessera(command_of(compose["services"][name]), name).speed == service_speed


def test_start_order_is_gated_on_health():
    services = load_compose()["services"]
    for name in (ROUTER, *TESSERA_SERVICES, "ollama"):
        test = services[name].get("healthcheck", {}).get("test")
        assert test and test[0] in ("CMD", "CMD-SHELL") and len(test) > 1, f"{name} has no healthcheck"
    for name, service in services.items():
        depends = service.get("depends_on", {})
        assert isinstance(depends, dict), f"{name}: depends_on must say the condition"
        for target, rule in depends.items():
            assert rule == {"condition": "service_healthy"}, f"{name} -> {target}: {rule}"
            assert "healthcheck" in services[target], f"{name} waits on {target}, which has no healthcheck"
    assert set(services["service"]["depends_on"]) == {ROUTER}
    for worker in ("worker-r1", "worker-h1"):
        assert set(services[worker]["depends_on"]) == {ROUTER, "service"}
    assert set(services["ollama-pull"]["depends_on"]) == {"ollama"}


def test_healthchecks_probe_the_right_things():
    services = load_compose()["services"]
    service = services["service"]
    port = parse_tessera(command_of(service), "service").port
    assert service["healthcheck"]["test"] == ["CMD", "tessera-healthcheck", "http", f"http://127.0.0.1:{port}/readyz"]
    for name in ("worker-r1", "worker-h1"):
        args = parse_tessera(command_of(services[name]), name)
        assert services[name]["healthcheck"]["test"] == [
            "CMD", "tessera-healthcheck", "alive", args.id, "--zenoh-connect", args.zenoh_connect,
            "--zenoh-user", args.zenoh_user, "--zenoh-password-file", args.zenoh_password_file]
    # The router's REST plugin, bound to the container's loopback by the router config.
    import zenoh

    rest = json.loads(zenoh.Config.from_file(str(ROUTER_CONFIG)).get_json("plugins/rest"))
    test = services[ROUTER]["healthcheck"]["test"]
    assert test[:2] == ["CMD", "wget"] and any(a.startswith(f"http://{rest['http_port']}/") for a in test), test


def test_restart_policies():
    services = load_compose()["services"]
    assert services["worker-r1"]["restart"] == services["worker-h1"]["restart"] == "on-failure"
    for name in (ROUTER, "service", "ollama"):
        assert services[name]["restart"] == "unless-stopped"
    assert services["ollama-pull"]["restart"] == "no"


def test_the_llm_server_is_optional():
    services = load_compose()["services"]
    for name in ("ollama", "ollama-pull"):
        assert services[name]["profiles"] == ["llm"], f"{name} should start only with --profile llm"
    for name in (ROUTER, *TESSERA_SERVICES):
        assert "profiles" not in services[name]
        assert not set(services[name].get("depends_on", {})) & {"ollama", "ollama-pull"}
    assert services["ollama"]["image"].startswith("ollama/ollama:")
    assert services["ollama-pull"]["image"] == services["ollama"]["image"]


def test_every_tessera_variable_in_compose_is_a_setting():
    used = set(re.findall(r"\bTESSERA_[A-Z0-9_]+\b", COMPOSE.read_text()))
    known = settings_env_names()
    assert used, "compose.yaml configures the service through TESSERA_* variables"
    unknown = sorted(used - known)
    assert not unknown, (f"compose.yaml uses {unknown}, which are not fields of planner_service.settings.Settings "
                         f"or planner_service.interpret.llm.settings.LLMSettings (known: {sorted(known)})")


def test_the_services_environment_validates_as_settings(monkeypatch):
    from planner_service.interpret.llm.settings import LLMSettings

    for var in list(os.environ):
        if var.startswith("TESSERA_"):
            monkeypatch.delenv(var)
    environment = load_compose()["services"]["service"]["environment"]
    assert isinstance(environment, dict)
    for var, value in environment.items():
        if value is not None:  # None: passed through from the shell only when set there
            assert value != "", f"{var} would be set to an empty string"
            monkeypatch.setenv(var, str(value))
    settings, llm = Settings(), LLMSettings()
    assert settings.adapter == "offline"
    assert (settings.time_limit_s, settings.workers, settings.seed, settings.worker_speed) == (10.0, 2, 0, 1.0)
    assert llm.api_key is None and llm.base_url is None


def test_compose_mounts_the_router_config_it_names():
    router = load_compose()["services"][ROUTER]
    source, target, mode = router["volumes"][0].split(":")
    assert (ROOT / source).resolve() == ROUTER_CONFIG and mode == "ro"
    assert router["command"] == ["-c", target]


# --- the Zenoh router config and the healthcheck script ------------------------------------------

def test_router_config_is_one_zenoh_accepts():
    import zenoh

    config = zenoh.Config.from_file(str(ROUTER_CONFIG))  # strict: an unknown key raises
    assert json.loads(config.get_json("mode")) == "router"
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    assert json.loads(config.get_json("listen/endpoints")) == [f"tcp/0.0.0.0:{router_port()}"]
    assert json.loads(config.get_json("adminspace/permissions")) == {"read": True, "write": False}


def secrets_made_by_tessera(tmp_path) -> Path:
    """The files `tessera router --new-users DIR` writes, as an operator makes them before `up`."""
    from planner_service.cli import main

    assert main(["router", "--new-users", str(tmp_path / "secrets")]) == 0
    return tmp_path / "secrets"


def running_router_config(users_file: Path):
    """The router config as the container runs it, but on loopback and with the users file here."""
    import zenoh

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = zenoh.Config.from_file(str(ROUTER_CONFIG))
    config.insert_json5("listen/endpoints", json.dumps([endpoint]))  # loopback instead of 0.0.0.0:7447
    config.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(str(users_file)))
    return config, endpoint


def test_the_router_config_runs_a_router_and_the_alive_check_sees_agents(tmp_path):
    import zenoh

    from agents.bus import ZenohBus
    from agents.credentials import Credentials, read_password
    from agents.protocol import Keys

    secrets = secrets_made_by_tessera(tmp_path)
    config, endpoint = running_router_config(secrets / "zenoh-users")
    as_r1 = ["--zenoh-user", "r1", "--zenoh-password-file", str(secrets / "zenoh-r1")]
    with zenoh.open(config), ZenohBus(connect=endpoint, credentials=Credentials("r1", read_password(secrets / "zenoh-r1"))) as worker:
        worker.declare_token(Keys.alive("r1"))
        ok = run_healthcheck("alive", "r1", "--zenoh-connect", endpoint, *as_r1)
        assert ok.returncode == 0, ok.stderr
        missing = run_healthcheck("alive", "h1", "--zenoh-connect", endpoint, *as_r1)
        assert missing.returncode == 1 and "no liveliness token tessera/agents/h1/alive" in missing.stderr
        anonymous = run_healthcheck("alive", "r1", "--zenoh-connect", endpoint, "--timeout", "0.5")
        assert anonymous.returncode == 1 and "cannot open a zenoh session" in anonymous.stderr
    gone = run_healthcheck("alive", "r1", "--zenoh-connect", endpoint, "--timeout", "0.5", *as_r1)
    assert gone.returncode == 1 and "cannot open a zenoh session" in gone.stderr


def test_the_router_config_enforces_the_default_worlds_access_rules():
    import zenoh

    from agents.access_control import access_control
    from planner_service.domain.world import default_world
    from planner_service.execution.world_layout import world_layout

    config = zenoh.Config.from_file(str(ROUTER_CONFIG))
    generated = zenoh.Config()  # through zenoh's own parser too, which spells out the unset fields
    generated.insert_json5("access_control", json.dumps(access_control(world_layout(default_world()))))
    assert json.loads(config.get_json("access_control")) == json.loads(generated.get_json("access_control")), (
        "paste `tessera router --print-access-control` into docker/zenoh/router.json5")
    users_file = json.loads(config.get_json("transport/auth/usrpwd/dictionary_file"))
    router = load_compose()["services"][ROUTER]
    assert users_file == "/run/secrets/zenoh-users" and router["secrets"] == ["zenoh-users"]


def test_each_container_gets_only_its_own_credentials_as_secrets(tmp_path):
    compose = load_compose()
    services, secrets = compose["services"], compose["secrets"]
    made = secrets_made_by_tessera(tmp_path)
    for name, secret in secrets.items():
        source = (ROOT / secret["file"]).resolve()
        assert source.parent == (ROOT / "docker" / "secrets").resolve(), f"secret {name} lives in docker/secrets/"
        assert (made / source.name).exists(), f"`tessera router --new-users` does not write {source.name}"
    service = parse_tessera(command_of(services["service"]), "service")
    assert services["service"]["secrets"] == ["zenoh-planner-users", "tessera-api-token"]
    assert str(service.zenoh_users) == "/run/secrets/zenoh-planner-users"
    # Issue 23: on 0.0.0.0 the service starts only with an API token and a users file; both are secrets.
    from planner_service.service.exposure import api_token, what_is_open

    token_file = services["service"]["environment"]["TESSERA_API_TOKEN_FILE"]
    assert token_file == "/run/secrets/tessera-api-token" and "TESSERA_API_TOKEN" not in services["service"]["environment"]
    as_run = Settings(host=service.host, zenoh_users=made / "zenoh-planner-users", api_token_file=made / "tessera-api-token",
                      zenoh_connect=service.zenoh_connect, zenoh_listen=None)
    assert not service.insecure and what_is_open(as_run, api_token(as_run)) == []
    from agents.credentials import load_users

    assert set(load_users(made / "zenoh-planner-users")) == {"planner"}, "the service holds no agent's password"
    for name in ("worker-r1", "worker-h1"):
        args = parse_tessera(command_of(services[name]), name)
        assert args.zenoh_user == args.id and services[name]["secrets"] == [f"zenoh-{args.id}"]
        assert args.zenoh_password_file == f"/run/secrets/zenoh-{args.id}"
        assert not any("TESSERA_ZENOH_PASSWORD" in str(v) for v in (services[name].get("environment") or {}).values())
    for ignore in (ROOT / ".gitignore", DOCKERIGNORE):
        patterns = [p.strip().rstrip("/") for p in ignore.read_text().splitlines()]
        assert "docker/secrets" in patterns, f"{ignore.name} must keep docker/secrets/ out"


def test_the_http_check_passes_on_2xx_only():
    statuses = {"/readyz": 200, "/not-ready": 503}

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            code = statuses.get(self.path, 404)
            self.send_response(code)
            self.send_header("Content-Type", "application/json")
            self.end_headers()
            self.wfile.write(json.dumps({"status": code}).encode())

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    base = f"http://127.0.0.1:{server.server_address[1]}"
    try:
        assert run_healthcheck("http", f"{base}/readyz").returncode == 0
        not_ready = run_healthcheck("http", f"{base}/not-ready")
        assert not_ready.returncode == 1 and "HTTP 503" in not_ready.stderr
    finally:
        server.shutdown()
        server.server_close()
    assert run_healthcheck("http", f"{base}/readyz", "--timeout", "1").returncode == 1  # nothing listens


# --- Dockerfile ----------------------------------------------------------------------------------

def test_dockerfile_base_image_is_pinned_python_311_slim():
    froms = [args for kw, args in dockerfile_instructions() if kw == "FROM"]
    assert len(froms) == 1, froms
    image = froms[0].split()[0]
    m = re.fullmatch(r"python:3\.(\d+)\.(\d+)-slim-(bookworm|trixie)(@sha256:[0-9a-f]{64})?", image)
    assert m, f"base image {image!r} should be python:3.11.PATCH-slim-DISTRO"
    assert int(m[1]) == 11
    requires = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    assert requires == ">=3.11", requires


def test_dockerfile_installs_the_package_and_offscreen_gl():
    instructions = dockerfile_instructions()
    runs = " ".join(args for kw, args in instructions if kw == "RUN")
    assert re.search(r"pip install (--no-deps )?\.(\s|$)", runs), "the image must `pip install .`"
    for lib in ("libegl1", "libgl1-mesa-dri", "libosmesa6"):
        assert lib in runs, f"{lib} is not installed"
    envs = " ".join(args for kw, args in instructions if kw == "ENV")
    assert re.search(r"\bMUJOCO_GL=egl\b", envs)


def test_dockerfile_copies_every_package_and_the_dockerignore_keeps_them():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    packages = {p.rstrip("*").rstrip(".") for p in pyproject["tool"]["setuptools"]["packages"]["find"]["include"]}
    copied = set()
    for kw, args in dockerfile_instructions():
        if kw == "COPY" and not args.startswith("--from"):
            *sources, _dest = args.split()
            copied.update(s.rstrip("/") for s in sources)
    needed = packages | {"pyproject.toml", pyproject["project"]["readme"], "docker/healthcheck.py"}
    assert needed <= copied, f"not copied into the image: {sorted(needed - copied)}"
    ignored = [p.strip().rstrip("/") for p in DOCKERIGNORE.read_text().splitlines()
               if p.strip() and not p.startswith("#")]
    assert not any(p.startswith("!") for p in ignored), "no exceptions, so the simple match below holds"
    for source in copied:
        assert (ROOT / source).exists(), f"COPY {source}: no such file"
        hit = [p for p in ignored if fnmatch.fnmatch(source, p) or source.startswith(p + "/")]
        assert not hit, f".dockerignore {hit} drops {source}, which the Dockerfile copies"
    assert ".venv" in ignored and ".git" in ignored


def test_dockerfile_runs_as_a_non_root_user_with_a_data_dir():
    instructions = dockerfile_instructions()
    users = [args for kw, args in instructions if kw == "USER"]
    assert users and users[-1].split(":")[0] not in ("root", "0")
    keywords = [kw for kw, _ in instructions]
    assert keywords.index("USER") < keywords.index("CMD")
    runs = " ".join(args for kw, args in instructions if kw == "RUN")
    assert f"-o {users[-1]}" in runs and DATA_DIR in runs, f"{DATA_DIR} should belong to {users[-1]}"


def test_dockerfile_cmd_and_healthcheck():
    instructions = dict(dockerfile_instructions())
    assert "ENTRYPOINT" not in instructions, "compose's command: lines are whole tessera command lines"
    args = parse_tessera(exec_form(instructions["CMD"], "CMD"), "the Dockerfile's CMD")
    assert args.command == "serve" and args.host == "0.0.0.0"
    assert str(args.db).startswith(DATA_DIR + "/")
    exposed = {int(p.split("/")[0]) for p in instructions["EXPOSE"].split()}
    assert args.port in exposed
    check = exec_form(instructions["HEALTHCHECK"].split(" CMD ", 1)[1], "HEALTHCHECK")
    assert check == ["tessera-healthcheck", "http", f"http://127.0.0.1:{args.port}/readyz"]


# --- the Compose schema, through a real client when there is one -------------------------------

def _compose_config(argv: list[str]) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("TESSERA_", "COMPOSE_"))}
    for extra in ([], ["--profile", "llm"]):
        done = subprocess.run([*argv, "-f", str(COMPOSE), *extra, "config", "-q"], capture_output=True,
                              text=True, timeout=60, cwd=ROOT, env=env)
        assert done.returncode == 0, f"{shlex.join(done.args)}:\n{done.stdout}{done.stderr}"


def test_docker_compose_config_validates():
    if shutil.which("docker") is None:
        pytest.skip("no docker client on this machine")
    probe = subprocess.run(["docker", "compose", "version"], capture_output=True, text=True, timeout=30)
    if probe.returncode != 0:
        pytest.skip("the docker client here has no compose plugin (`docker compose version`: "
                    f"{(probe.stderr or probe.stdout).strip().splitlines()[0]})")
    _compose_config(["docker", "compose"])


def test_docker_compose_standalone_config_validates():
    """The standalone `docker-compose` (Debian's 1.29 here) checks the file against its Compose schema."""
    if shutil.which("docker-compose") is None:
        pytest.skip("no standalone docker-compose on this machine (Debian: apt-get install docker-compose)")
    _compose_config(["docker-compose"])


# --- docs ----------------------------------------------------------------------------------------

def test_docs_name_the_pinned_images_and_services():
    text = DOCS.read_text()
    services = load_compose()["services"]
    base = next(args for kw, args in dockerfile_instructions() if kw == "FROM").split()[0]
    for pinned in (services[ROUTER]["image"], services["ollama"]["image"], base):
        assert pinned in text, f"docs/compose.md should name {pinned}"
    for name in services:
        assert f"`{name}`" in text, f"docs/compose.md does not describe the {name} service"


def test_postgresql_is_the_official_image_in_the_replicated_profile_only():
    services = load_compose()["services"]
    postgres = services["postgres"]
    assert re.fullmatch(r"postgres:15\.\d+", postgres["image"]), "the official image, PostgreSQL 15 as the tests run"
    assert postgres["profiles"] == ["replicated"], "a plain `docker compose up` keeps the SQLite store"
    assert "ports" not in postgres, "on the compose network only"
    assert postgres["secrets"] == ["postgres-password"]
    assert postgres["environment"]["POSTGRES_PASSWORD_FILE"] == "/run/secrets/postgres-password"
    assert "POSTGRES_PASSWORD" not in postgres["environment"] and "POSTGRES_HOST_AUTH_METHOD" not in postgres["environment"]
    assert postgres["healthcheck"]["test"][:2] == ["CMD", "pg_isready"]
    assert "postgres-data:/var/lib/postgresql/data" in postgres["volumes"]
    for name, service in services.items():
        if name != "postgres" and name not in REPLICAS:
            assert "replicated" not in service.get("profiles", []) and "postgres" not in service.get("depends_on", {})
    from planner_service.store_location import StoreLocation

    user, db = postgres["environment"]["POSTGRES_USER"], postgres["environment"]["POSTGRES_DB"]
    assert StoreLocation.parse(f"postgresql://{user}@postgres:5432/{db}").is_postgres, "the --db its services give"



@pytest.mark.parametrize("name", REPLICAS)
def test_the_replicas_serve_on_postgresql_in_the_replicated_profile_with_every_credential(name, monkeypatch):
    """Issue 26: two `serve --replica` on the profile's PostgreSQL, each on a loopback port of its
    own, secure as the service is (API token, the planner's Zenoh line), the database password from
    its secret."""
    services = load_compose()["services"]
    replica = services[name]
    assert replica["profiles"] == ["replicated"] and replica["image"] == "tessera-service:local"
    args = parse_tessera(command_of(replica), name)
    assert args.command == "serve" and args.replica and args.host == "0.0.0.0"
    assert args.zenoh_connect == f"tcp/{ROUTER}:{router_port()}"
    assert args.db.is_postgres and "@postgres:5432/" in args.db.text and ":" not in args.db.text.split("@")[0].split("//")[1]
    assert set(replica["secrets"]) == {"zenoh-planner-users", "tessera-api-token", "postgres-password"}
    assert {k: replica["depends_on"][k]["condition"] for k in replica["depends_on"]} == {ROUTER: "service_healthy", "postgres": "service_healthy"}
    assert replica["healthcheck"]["test"][-1].endswith("/readyz")
    ports = {s["ports"][0] for n, s in services.items() if "ports" in s}
    assert replica["ports"][0].startswith("127.0.0.1:") and len(ports) == len([s for s in services.values() if "ports" in s])
    env = interpolate(replica["environment"], {})
    assert env["TESSERA_DB_PASSWORD_FILE"] == "/run/secrets/postgres-password"
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    from planner_service.settings import Settings

    assert Settings().db_password_file is not None
