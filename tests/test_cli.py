"""The command line: help, the JSON contracts, errors without tracebacks, exit codes."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import FJSP_DIR, ROOT

import cp_models as cp
from planner_service.cli import main

FAST = ["--time-limit", "5", "--workers", "2", "--seed", "0"]
TESSERA = str(Path(sys.executable).with_name("tessera"))


def run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize("command", [[], ["plan"], ["interpret"], ["solve"]])
def test_help_everywhere_with_examples(capsys, command):
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--help"])
    out = capsys.readouterr().out
    assert exit_.value.code == 0
    assert "examples:" in out and "tessera" in out


def test_plan_json_contract(capsys):
    code, out, _ = run(capsys, "plan", "Build the letter L within the grid", *FAST, "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) >= {"mission", "adapter", "prompt_version", "spec", "world", "target_cells", "schedule", "problem"}
    assert isinstance(data["mission"], str) and data["adapter"] == "offline"
    assert {"cols", "rows"} <= set(data["world"]["grid"])
    assert all(a["kind"] in ("human", "manipulator") and isinstance(a["id"], str) for a in data["world"]["agents"])
    assert all(isinstance(b["id"], str) and isinstance(b["color"], str) for b in data["world"]["blocks"])
    assert all(len(c) == 2 and all(isinstance(v, int) for v in c) for c in data["target_cells"])
    s = data["schedule"]
    assert s["status"] in ("OPTIMAL", "FEASIBLE")
    for key in ("makespan_s", "objective", "bound", "gap", "solve_time_s"):
        assert isinstance(s[key], (int, float))
    for a in s["assignments"]:
        assert set(a) >= {"task_id", "agent_id", "block_id", "cell", "start_s", "end_s"}
        assert isinstance(a["start_s"], float) and a["end_s"] > a["start_s"]
    assert sorted(map(tuple, data["target_cells"])) == sorted(tuple(a["cell"]) for a in s["assignments"])
    # The plan's problem re-validates and its schedule passes the independent checker.
    cp.SchedulingProblem.model_validate(data["problem"])
    assert cp.check_schedule(data["problem"], s) == []


def test_default_l_is_proven_optimal(capsys):
    # How fast is a benchmark figure (bench/results/latency.json), not a timed test.
    code, out, _ = run(capsys, "plan", "Build the letter L within the grid", "--json")
    s = json.loads(out)["schedule"]
    assert s["status"] == "OPTIMAL" and s["gap"] == 0 and s["bound"] == s["objective"]


def test_plan_human_readable(capsys):
    code, out, _ = run(capsys, "plan", "Build the letter L within the grid", *FAST)
    assert code == 0
    for expected in ("Plan: the letter L", "Allocation", "Gantt", "status OPTIMAL", "objective", "bound", "gap", "solve time"):
        assert expected in out
    assert "r1" in out and "h1" in out


@pytest.mark.parametrize("mission,args,kind", [
    ("Build the letter M", ["--blocks", "4"], "invalid"),
    ("Bake a chocolate cake", [], "not_understood"),
    ("Build something nice", [], "clarification"),
    ("   ", [], "not_understood"),
    ("Build the letter E; the human places the corner blocks and the human places at most 2 blocks", [], "infeasible"),
])
def test_errors_are_json_with_exit_code_2(capsys, mission, args, kind):
    code, out, err = run(capsys, "plan", mission, *args, *FAST, "--json")
    assert code == 2
    error = json.loads(out)["error"]
    assert error["kind"] == kind and error["message"]
    assert "Traceback" not in out + err


def test_infeasible_mission_names_the_conflicting_constraints(capsys):
    mission = "Build the letter E; the human places the corner blocks and the human places at most 2 blocks"
    code, out, _ = run(capsys, "plan", mission, *FAST, "--json")
    error = json.loads(out)["error"]
    assert "'the human places the corners'" in error["message"]
    assert "'the human places at most 2 blocks'" in error["message"]
    assert set(error["conflicts"]) == {"the human places the corners", "the human places at most 2 blocks"}


def test_plain_errors_are_sentences(capsys):
    code, out, _ = run(capsys, "plan", "Build something nice")
    assert code == 2 and out.startswith("Question: What should I build?")
    code, out, _ = run(capsys, "plan", "Build the letter M", "--blocks", "4")
    assert code == 2 and "needs at least 13 blocks; the world has 4" in out


def test_bad_flags_and_files(capsys, tmp_path):
    code, out, _ = run(capsys, "plan", "Build an L", "--world", str(tmp_path / "none.yaml"), "--json")
    assert code == 2 and "cannot read" in json.loads(out)["error"]["message"]
    code, out, _ = run(capsys, "plan", "Build an L", "--world", "w.yaml", "--grid", "8x8")
    assert code == 2 and "either --world" in out
    with pytest.raises(SystemExit) as exit_:
        main(["plan", "Build an L", "--grid", "8by8"])
    assert exit_.value.code == 2
    (tmp_path / "p.json").write_text("{not json")
    code, out, _ = run(capsys, "solve", str(tmp_path / "p.json"))
    # The console wraps at 80 columns after the path, whose length is tmp_path's (longer under xdist:
    # popen-gw0/): the words, whatever line they end up on.
    assert code == 2 and "not JSON" in " ".join(out.split())
    (tmp_path / "q.json").write_text(json.dumps({"agents": [], "tasks": []}))
    code, out, _ = run(capsys, "solve", str(tmp_path / "q.json"), "--json")
    assert code == 2 and "not a valid SchedulingProblem" in json.loads(out)["error"]["message"]


@pytest.mark.parametrize(("path", "value"), [(("objective", "effort_weight"), 1e308),
                                           (("objective", "time_weight"), float("inf")),
                                           (("tasks", 0, "options", 0, "duration_ms"), 10**30)])
def test_solve_refuses_numbers_the_integer_model_cannot_hold(capsys, tmp_path, path, value):
    """A weight of 1e308 or a duration of 10**30 overflowed CP-SAT's 64-bit objective: an internal
    error; now it is refused, saying which field and its bound."""
    code, out, _ = run(capsys, "plan", "Build the letter L", *FAST, "--json")
    problem = json.loads(out)["problem"]
    *parents, last = path
    node = problem
    for key in parents:
        node = node[key]
    node[last] = value
    (tmp_path / "p.json").write_text(json.dumps(problem))
    code, out, _ = run(capsys, "solve", str(tmp_path / "p.json"), *FAST, "--json")
    message = json.loads(out)["error"]["message"]
    assert code == 2 and "not a valid SchedulingProblem" in message and str(last) in message
    assert "less than or equal to" in message


def test_interpret_prints_the_spec(capsys):
    code, out, _ = run(capsys, "interpret", "Build the letter L; the human places the corner blocks", "--json")
    spec = json.loads(out)
    assert code == 0 and spec["goal"]["text"] == "L"
    assert spec["rules"][0] == {**spec["rules"][0], "type": "assign", "agent_kind": "human", "mode": "only"}
    assert spec["rules"][0]["selector"]["kind"] == "corners"


def test_solve_round_trips_a_saved_plan(capsys, tmp_path):
    code, out, _ = run(capsys, "plan", "Build the letter T", *FAST, "--json")
    plan = json.loads(out)
    (tmp_path / "plan.json").write_text(out)
    (tmp_path / "problem.json").write_text(json.dumps(plan["problem"]))
    for name in ("plan.json", "problem.json"):
        code, out, _ = run(capsys, "solve", str(tmp_path / name), *FAST, "--json")
        s = json.loads(out)["schedule"]
        assert code == 0 and s["objective"] == pytest.approx(plan["schedule"]["objective"], rel=1e-6)
        assert cp.check_schedule(plan["problem"], s) == []


def test_solve_fjsp_contract(capsys):
    code, out, _ = run(capsys, "solve", "--fjsp", str(FJSP_DIR / "mk01.fjs"), "--time-limit", "5", "--workers", "2", "--json")
    s = json.loads(out)["schedule"]
    assert code == 0 and set(s) >= {"status", "makespan_s", "bound", "solve_time_s", "assignments"}
    inst = cp.read_fjsp(FJSP_DIR / "mk01.fjs")
    machines: dict[int, list] = {}
    for row in s["assignments"]:
        durations = dict(inst.jobs[row["job"]][row["op"]])
        assert row["end_s"] - row["start_s"] == durations[row["machine"]]
        machines.setdefault(row["machine"], []).append((row["start_s"], row["end_s"]))
    for spans in machines.values():
        spans.sort()
        assert all(a[1] <= b[0] for a, b in zip(spans, spans[1:]))
    assert s["makespan_s"] == max(r["end_s"] for r in s["assignments"]) >= 40


def test_solve_recognises_an_fjsp_file_without_the_flag(capsys, tmp_path):
    # issue 22: `tessera solve mk01.fjs` said "is not JSON: Extra data"
    code, out, _ = run(capsys, "solve", str(FJSP_DIR / "mk01.fjs"), *FAST, "--json")
    assert code == 0 and json.loads(out)["schedule"]["makespan_s"] >= 40
    renamed = tmp_path / "mk01.txt"  # not by its name: by its text, which reads as an FJSP file
    renamed.write_text((FJSP_DIR / "mk01.fjs").read_text())
    code, out, _ = run(capsys, "solve", str(renamed), *FAST, "--json")
    assert code == 0 and {"job", "op", "machine"} <= set(json.loads(out)["schedule"]["assignments"][0])
    garbled = tmp_path / "problem.json"
    garbled.write_text("10 6\n6 2 1 5 3 4\n")  # neither JSON nor a whole FJSP file: the hint says what else
    code, out, _ = run(capsys, "solve", str(garbled), *FAST)
    said = " ".join(out.split())  # rich wraps the line
    assert code == 2 and "is not JSON" in said and "a flexible job-shop (.fjs) file goes with --fjsp FILE" in said


def test_console_script_never_prints_a_traceback():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for argv in (["plan", "Bake a cake"], ["plan", "x" * 20000, "--json"], ["solve", "--fjsp", "/nonexistent.fjs"]):
        proc = subprocess.run([TESSERA, *argv], capture_output=True, text=True, env=env, timeout=60)
        assert proc.returncode == 2, proc.stdout + proc.stderr
        assert "Traceback" not in proc.stdout + proc.stderr


def test_the_terminal_gantt_labels_each_task_with_its_cell_and_has_a_legend(capsys):
    code, out, _ = run(capsys, "plan", "Build the letter L within the grid", *FAST)
    assert code == 0
    gantt = out.split("Gantt", 1)[1].split("status ", 1)[0]
    plan = json.loads(run(capsys, "plan", "Build the letter L within the grid", *FAST, "--json")[1])
    for a in plan["schedule"]["assignments"]:
        row = next(line for line in gantt.splitlines() if line.strip().startswith(f"{a['agent_id']} │"))
        assert f"{a['cell'][0]},{a['cell'][1]}" in row, (a, row)
    assert "█/▓ alternate from one task to the next; labels: cells col,row" in gantt


def test_the_fjsp_gantt_counts_in_the_files_time_units(capsys):
    code, out, _ = run(capsys, "solve", "--fjsp", str(FJSP_DIR / "mk01.fjs"), *FAST)
    assert code == 0
    header, *rows = out.split("status ", 1)[0].strip().splitlines()
    assert header.endswith("time units")
    assert all(not line.rstrip().endswith(" s") for line in rows), "FJSP times are not seconds"
    assert "labels: task ids" in out


def test_late_by_is_only_shown_when_planned_and_actual_share_a_clock():
    from types import SimpleNamespace

    from rich.console import Console

    from planner_service.cli.demo_run import comparison_table
    from planner_service.domain.status import TaskStatus

    task = SimpleNamespace(task_id="place_1_0", agent_id="r1", cell=(1, 0), planned_start_s=0.0, planned_end_s=60.0,
                           started_s=0.5, ended_s=2.0, status=TaskStatus.DONE)
    report = SimpleNamespace(tasks=[task])

    def shown(unit: str) -> str:
        console = Console(width=200, record=True)
        console.print(comparison_table(report, unit))
        return console.export_text()

    assert "-58.0" in shown("plan_s")  # 2 s against 60 s, both plan seconds: early by 58
    wall = shown("wall_s")
    assert "-58.0" not in wall and "no 'late by'" in wall


def test_plan_prints_what_it_understood_read_and_ignored(capsys):
    # issue 20: the plain CLI shows what the chat shows, so a misread is never silent
    code, out, _ = run(capsys, "plan", "Hi! Build the leter L in the top left, I mean top right, please", *FAST)
    assert code == 0
    assert "Understood: build the letter L; anchored top right" in out
    assert "Read 'top left, I mean top right' as 'top right', 'leter' as 'letter'" in out
    assert "Ignored 'Hi', 'please'" in out


def test_plan_asks_back_a_span_it_cannot_read(capsys):
    code, out, err = run(capsys, "plan", "Spell HI, the robot zorbs 3 blocks", *FAST)
    said = " ".join((out + err).split())
    assert code != 0
    assert "'the robot zorbs 3 blocks'" in said and "Did you mean to limit the robot to 3 blocks" in said
