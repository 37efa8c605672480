"""Every example that a `--help` shows, and every README command block marked runnable, is run
(issue 22: the example in `tessera demo --help` failed, and nothing had ever run it).

How each example runs is said here, per example line:
- run: as written, in a fresh folder, with three changes only: demos at `--speed max` on a free
  router port, a 2 s solver limit where the example sets none, and paths of this repository made
  absolute;
- a fixture: an example that needs an LLM server, a user's file or a service's database runs
  against one made here (`FIXTURES`): a loopback fake LLM in the provider's real wire format
  (tests/llm_servers.py), the sample world file tests/fixtures/my_lab.yaml, a SQLite database the
  service's own Store created, a problem file `tessera plan --json` wrote;
- parsed only (`PARSED_ONLY`): an example that runs until it is stopped (a server, a router, a
  worker waiting for its tasks) is parsed by the real parser, and the reason is given;
- run elsewhere (`RUN_ELSEWHERE`): a demo that another test runs with the same flags and `--json`,
  asserting more of the run than its exit code, is parsed here (one demo run, not two); and a demo
  example that is a case of test_demo_e2e.py has that file's assertions here (`DEMO_CHECKS`).
- the local model (`--adapter local`): run with the real shipped model where the local-llm extra is
  installed (`make setup-llm`, as .ci/run does); where it is not, the command must refuse in words
  (exit 2) and name `make setup-llm`.
A new example that fits none of these fails `test_every_example_is_accounted_for` until it is
placed. README blocks: a fenced block right after `<!-- runnable -->` (every command exits 0) or
`<!-- runnable: exit 2 -->` (every command is refused with exit 2, in words); `$ ` marks the
commands when the block also shows output.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import re
import shlex
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import LOCAL_LLM_GROUP, LOCAL_LLM_MISSING, ROOT
from e2e import ENV, free_endpoint
from llm_servers import GOOD_L, Answer, FakeServer
from test_adapt_e2e import KILL_EXAMPLE

from planner_service.cli import build_parser, main
from planner_service.settings import Settings

LOCAL_EXTRA = LOCAL_LLM_MISSING is None

TESSERA = [sys.executable, "-m", "planner_service.cli"]
FIXTURE_DIR = Path(__file__).resolve().parent / "fixtures"

# Examples that never end by themselves: parsed by the real parser, not run.
PARSED_ONLY = {
    "tessera observer --zenoh-connect tcp/127.0.0.1:7447":
        "the sensing runs until stopped, on a router; tests/test_pose_claims.py and test_quarantine_e2e.py run it",
    "TESSERA_ZENOH_PASSWORD=... tessera observer --zenoh-user observer": "a router that wants credentials",
    "tessera safety --zenoh-connect tcp/127.0.0.1:7447": "the safety monitor runs until stopped (tests/test_safety_e2e.py)",
    "tessera safety --parameters slow-reduced.json": "a user's parameters file, and a monitor that runs until stopped",
    "TESSERA_ZENOH_PASSWORD=... tessera safety --zenoh-user safety": "a router that wants credentials",
    "tessera world reset": "needs a running service and its sensing (tests/test_pose_claims.py)",
    "tessera world reset --url http://10.0.0.5:8000 --json": "a service on another machine",
    "tessera worker manipulator --id r1 --zenoh-connect tcp/127.0.0.1:7447 --speed 2":
        "a worker waits for tasks until stopped; tests/test_workers.py runs workers against a router",
    "tessera worker human --id h1 --interactive": "waits for a person at the terminal",
    "tessera worker manipulator --id r1 --body slow-arm.json": "a worker runs until stopped (test_estimates_e2e.py)",
    "tessera worker manipulator --id r1 --zenoh-user r1 --zenoh-password-file secrets/zenoh-r1":
        "a worker runs until stopped; tests/test_zenoh_hardening_e2e.py joins with credentials",
    "TESSERA_ZENOH_PASSWORD=... tessera worker human --id h1 --zenoh-user h1": "a worker runs until stopped",
    "tessera serve --spawn-workers": "a server: tests/test_service_e2e.py starts it",
    "tessera serve --spawn-workers --grid 12x8 --blocks 30 --robots 2": "a server, runs until stopped",
    "TESSERA_API_TOKEN=secret tessera serve --port 9000 --db var/tessera.db": "a server, runs until stopped",
    "tessera serve --replica --db postgresql://tessera@db/tessera --zenoh-connect tcp/zenoh:7447":
        "a replica, on compose's database and router (tests/test_replicas_failover.py runs two on the test cluster)",
    "PGPASSWORD=... tessera serve --db postgresql://tessera@db.example/tessera":
        "a server, on a PostgreSQL server of the user's (tests/test_store_service.py serves on the test cluster)",
    "TESSERA_API_TOKEN_FILE=keys/tessera-api-token tessera serve --host 0.0.0.0 --zenoh-connect tcp/zenoh:7447 "
    "--zenoh-users keys/zenoh-planner-users": "a server, and the compose network's router",
    "tessera serve --host 0.0.0.0 --insecure": "a server open to the network (tests/test_exposure.py runs it)",
    "tessera serve --spawn-workers --zenoh-users secrets/zenoh-users": "a server, runs until stopped",
    "tessera serve --spawn-workers --adapter local": "a server, runs until stopped (test_local_llm.py runs the model)",
    "tessera serve --zenoh-connect tcp/127.0.0.1:7447 --zenoh-users secrets/zenoh-users --spawn-workers":
        "a server, runs until stopped",
    "tessera router --listen tcp/127.0.0.1:7447": "a router, runs until stopped (tests/test_zenoh_access.py)",
    "tessera router --listen tcp/127.0.0.1:7448 --connect tcp/127.0.0.1:7447":
        "a router, runs until stopped (tests/test_router_mesh.py links two)",
    "tessera router --listen tcp/127.0.0.1:7447 --zenoh-users secrets/zenoh-users": "a router, runs until stopped",
    'tessera router --listen "tls/0.0.0.0:7447#listen_certificate_file=cert.pem;listen_private_key_file=key.pem" '
    '--zenoh-users secrets/zenoh-users': "a router, and a certificate of the user's",
    "tessera router --listen tcp/10.0.0.2:7447 --connect tcp/10.0.0.1:7447 --zenoh-users keys/zenoh-users --mesh-users r-1,r-2 "
    "--zenoh-user r-2": "a router of a mesh on another machine's address (tests/test_router_mesh.py runs one on loopback)",
    "tessera router --listen tcp/0.0.0.0:7447 --insecure":
        "a router open to the network (tests/test_exposure.py runs it on a held port)",
    "tessera db copy --from var/tessera.db --to postgresql://tessera@db.example/tessera":
        "a PostgreSQL server of the user's; tests/test_store_copy.py copies into the test cluster",
}

# Examples another test runs with the same flags and --json (its own --out, router port and solver
# limit), to assert more of the run than its exit code: parsed here, run there.
RUN_ELSEWHERE = {
    KILL_EXAMPLE: "tests/test_adapt_e2e.py::test_killing_one_of_two_arms_after_three_tasks_still_ends_verified",
    'tessera plan "Build the letter L within the grid" --adapter local --json':
        "tests/test_local_llm.py::test_plan_the_l_with_the_real_model_and_the_server_stops_with_the_command",
}

# Examples that need something from outside the repository, and what stands in for it.
FIXTURES = {
    'tessera plan "Build an L" --world my_lab.yaml': "world file",
    'tessera plan "Build the letter T" --db var/tessera.db': "service database",
    'tessera plan "Build the letter L" --adapter openai --llm-base-url http://127.0.0.1:8000/v1 --llm-model m':
        "openai server",
    'tessera plan "Build the letter L" --adapter ollama --llm-model llama3.1 --record cassettes/': "ollama server",
    'tessera plan "Build the letter L" --adapter replay --cassettes cassettes/': "the cassettes recorded above",
    "tessera eval --adapter openai --llm-base-url http://127.0.0.1:8000/v1 --llm-model qwen2.5-7b-instruct":
        "openai server",
    "tessera eval --adapter ollama --llm-model llama3.1 --record cassettes/ --output results.json": "ollama server",
    "tessera eval --adapter replay --cassettes cassettes/ --case L-default --case H": "the cassettes recorded above",
    "tessera solve problem.json --time-limit 30 --json": "problem file",
    "tessera db copy --from var/tessera.db --to var/backup.db --json": "service database",
    "tessera solve problem.json --time-limit 10 --fast": "problem file",
}


def help_examples() -> dict[str, list[str]]:
    """Each command's `--help` examples, as printed (comments dropped), in their order."""
    parser = build_parser(Settings())
    sub = next(a for a in parser._actions if a.choices and "plan" in a.choices)
    out: dict[str, list[str]] = {}
    for name, command in sub.choices.items():
        lines = [line.split("  # ")[0].strip() for line in (command.epilog or "").splitlines()]
        out[name] = [line for line in lines if line.startswith("tessera ") or re.match(r"[A-Z_]+=\S* tessera ", line)]
    top = [line.split("  # ")[0].strip() for line in (parser.epilog or "").splitlines()]
    assert {line for line in top if line.startswith("tessera ")} <= set(out["plan"]), "the top-level examples are plan's"
    return out


def commands(line: str) -> Iterator[tuple[dict[str, str], list[str], str | None]]:
    """The commands of one example line: (environment, argv after `tessera`, file stdout goes to)."""
    words = shlex.split(line, comments=True)
    while words:
        cut = words.index("&&") if "&&" in words else len(words)
        one, words = words[:cut], words[cut + 1:]
        env = {}
        while "=" in one[0] and one[0] != "tessera":
            key, value = one.pop(0).split("=", 1)
            env[key] = value
        assert one[0] == "tessera", line
        argv, out = one[1:], None
        if ">" in argv:
            at = argv.index(">")
            argv, out = argv[:at] + argv[at + 2:], argv[at + 1]
        yield env, argv, out


def prepared(argv: list[str]) -> list[str]:
    """The changes every run makes: paths of this repository made absolute, demos flat out on a free
    port, and a short solver limit unless the example sets one."""
    argv = [str(ROOT / a) if "/" in a and not a.startswith(("-", "tcp/", "http")) and (ROOT / a).exists() else a
            for a in argv]
    if argv[0] == "demo":
        if "--speed" in argv:
            argv[argv.index("--speed") + 1] = "max"
        else:
            argv += ["--speed", "max"]
        argv += ["--zenoh-listen", free_endpoint()]
    if argv[0] in ("plan", "solve", "demo", "eval") and "--time-limit" not in argv:
        argv += ["--time-limit", "2"]
    return argv


class Runner:
    """Runs commands in one folder, in order (a later example may read what an earlier one wrote)."""

    def __init__(self, folder: Path, capsys, monkeypatch):
        self.folder, self.capsys, self.monkeypatch = folder, capsys, monkeypatch
        self.stdout = ""  # the last command's
        monkeypatch.chdir(folder)

    def run(self, line: str, *, expect: int = 0, env: dict[str, str] | None = None,
            rewrite: dict[str, str] | None = None) -> str:
        said = []
        for extra_env, argv, out in commands(line):
            argv = prepared([(rewrite or {}).get(a, a) for a in argv])
            code, stdout, stderr = self._one(argv, {**extra_env, **(env or {})})
            assert "Traceback" not in stdout + stderr, (line, stderr[-3000:])
            assert code == expect, f"{line!r} ({argv}) exited {code}:\n{stdout[-2000:]}\n{stderr[-2000:]}"
            if out is not None:
                (self.folder / out).write_text(stdout)
            self.stdout = stdout
            said.append(stdout + stderr)
        return "\n".join(said)

    def _one(self, argv: list[str], env: dict[str, str]) -> tuple[int, str, str]:
        if argv[0] == "demo":  # a router and worker processes: its own process, as a user runs it
            proc = subprocess.run([*TESSERA, *argv], capture_output=True, text=True, cwd=self.folder,
                                  env={**ENV, **env}, timeout=240)
            return proc.returncode, proc.stdout, proc.stderr
        with self.monkeypatch.context() as m:
            for key, value in env.items():
                m.setenv(key, value)
            self.capsys.readouterr()
            code = main(argv)
            captured = self.capsys.readouterr()
        return code, captured.out, captured.err


def _spelled_hi(runner: Runner) -> None:
    out = json.loads(runner.stdout)
    assert out["verified"] and len(out["final_cells"]) == 28, out.get("message")


def _e_by_the_robot_alone(runner: Runner) -> None:
    trace = json.loads((runner.folder / "out" / "e" / "trace.json").read_text())  # the run's trace (trace_monitor)
    assert len(trace["target_cells"]) == 11
    assert trace["steps"] and {step["agent_id"] for step in trace["steps"]} == {"r1"}, "only the robot works"


# Demo examples that are also missions of test_demo_e2e.py: what that file asserted of its own run of
# the same command is asserted here of the example's run (one demo, not two; exit 0 means verified).
DEMO_CHECKS = {
    'tessera demo "Spell HI" --grid 12x8 --blocks 30 --json': _spelled_hi,
    'tessera demo "Build the letter E using only the robot" --speed max --out out/e': _e_by_the_robot_alone,
}


def parse_only(line: str) -> None:
    parser = build_parser(Settings())
    for _, argv, _ in commands(line):
        args = parser.parse_args(argv)
        command = importlib.import_module(f"planner_service.cli.{args.command_module}")
        assert callable(command.run)


@contextlib.contextmanager
def fixtures(folder: Path) -> Iterator[dict]:
    """What the FIXTURES examples need: fake LLM servers on loopback, a world file, a service's database
    and a problem file, made in `folder`."""
    from planner_service.service.store import SQLiteStore

    shutil.copy(FIXTURE_DIR / "my_lab.yaml", folder / "my_lab.yaml")
    (folder / "var").mkdir()
    SQLiteStore(folder / "var" / "tessera.db").close()  # what `tessera serve --db var/tessera.db` leaves
    with FakeServer("openai", [Answer(f"```json\n{GOOD_L}\n```")]) as openai, \
            FakeServer("ollama", [Answer(GOOD_L)]) as ollama:
        yield {"openai": openai, "ollama": ollama}


def test_every_example_is_accounted_for():
    shown = {line for lines in help_examples().values() for line in lines}
    placed = set(PARSED_ONLY) | set(RUN_ELSEWHERE) | set(FIXTURES) | set(DEMO_CHECKS)
    assert shown >= placed, placed - shown
    assert len(shown) >= 30  # every command has examples


# The commands whose examples the session's llama.cpp server reads run where that server is (conftest.py).
READ_BY_THE_LOCAL_MODEL = {command for command, lines in help_examples().items()
                           if any("--adapter local" in line and line not in PARSED_ONLY and line not in RUN_ELSEWHERE for line in lines)}


@pytest.mark.parametrize("command", [pytest.param(c, marks=pytest.mark.xdist_group(LOCAL_LLM_GROUP)) if c in READ_BY_THE_LOCAL_MODEL else c
                                     for c in sorted(help_examples())])
def test_help_examples_run(command, tmp_path, capsys, monkeypatch, request):
    monkeypatch.setenv("TESSERA_LLM_MAX_RETRIES", "0")
    monkeypatch.setenv("TESSERA_LLM_API_KEY", "sk-fake-for-the-example")
    runner = Runner(tmp_path, capsys, monkeypatch)
    with fixtures(tmp_path) as servers:
        for line in help_examples()[command]:
            if line in PARSED_ONLY or line in RUN_ELSEWHERE:
                parse_only(line)
                continue
            if "--adapter local" in line:
                # The session's llama.cpp server (conftest.py): starting one per example would load
                # the model and read the whole prompt again; test_local_llm.py starts its own.
                # The 60 s default is a user's patience; a loaded CI machine once needed more (the
                # model's speed is bench/results/local_llm.md's, not this test's).
                env = {"TESSERA_LLM_BASE_URL": request.getfixturevalue("local_llm_server").base_url,
                       "TESSERA_LLM_TIMEOUT_S": "300"} if LOCAL_EXTRA else {}
                said = runner.run(line, env=env, expect=0 if LOCAL_EXTRA else 2)
                assert LOCAL_EXTRA or "make setup-llm" in said, said
                continue
            if "problem.json" in line and not (tmp_path / "problem.json").exists():
                plan = runner.run('tessera plan "Build the letter L" --json')
                (tmp_path / "problem.json").write_text(json.dumps(json.loads(plan)["problem"]))
            server = {"openai server": servers["openai"], "ollama server": servers["ollama"]}.get(FIXTURES.get(line))
            env = {"TESSERA_LLM_BASE_URL": server.base_url} if server is not None else {}
            said = runner.run(line, env=env, rewrite={"http://127.0.0.1:8000/v1": servers["openai"].base_url})
            if server is not None:
                assert server.chat_requests, f"{line!r} never asked its server"
            if line == "tessera demo":  # what the mission was read as, as `tessera plan` shows it
                assert "Understood: build the letter L" in said and "VERIFIED" in said
            if line in DEMO_CHECKS:
                DEMO_CHECKS[line](runner)


def readme_blocks() -> list[tuple[int, list[str]]]:
    """(expected exit code, commands) of each README block marked runnable."""
    text = (ROOT / "README.md").read_text()
    blocks = []
    for m in re.finditer(r"<!-- runnable(?:: exit (\d))? -->\n```[a-z]*\n(.*?)```", text, re.S):
        lines = [line for line in m.group(2).splitlines() if line.strip()]
        if any(line.startswith("$ ") for line in lines):
            lines = [line[2:] for line in lines if line.startswith("$ ")]
        blocks.append((int(m.group(1) or 0), lines))
    return blocks


def test_the_readme_marks_its_offline_blocks_runnable():
    blocks = readme_blocks()
    assert len(blocks) >= 2 and sum(len(lines) for _, lines in blocks) >= 8, blocks
    assert {code for code, _ in blocks} == {0, 2}


@pytest.mark.parametrize("number", range(len(readme_blocks())))
def test_readme_runnable_blocks(number, tmp_path, capsys, monkeypatch):
    expect, lines = readme_blocks()[number]
    runner = Runner(tmp_path, capsys, monkeypatch)
    for line in lines:
        said = runner.run(line, expect=expect)
        if expect == 2:
            assert re.search(r"Cannot plan:|Question:|\"error\"", said), said


def test_the_sample_world_file_is_the_lab():
    from planner_service.domain.world import default_world, load_world

    assert load_world(FIXTURE_DIR / "my_lab.yaml") == default_world()

