"""Issue 25 end to end: `tessera demo --speed 2` with the safety monitor, real worker processes,
a real Zenoh router on loopback and real MuJoCo scenes. A person who reaches into the arm's cell
slows and stops it, with no violation, and the mission verifies; a monitor killed mid-run stops
the arm by itself within 200 ms (an outside raw-zenoh client watches the commands and the arm's
own poses), and the mission says why it failed."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from e2e import ENV, ROOT, TESSERA, free_endpoint, run_beside
from raw_zenoh import OPEN_SESSION

from planner_service.execution.protective_stops import LASTING_S
from planner_service.trace_monitor import Trace, judge
from planner_service.trace_monitor.mutations import POSE_MUTATIONS

# The monitor's p99 under 20 ms, a stop within 200 ms of the last command, a reach timed to the arm's
# moves: wall time, on a machine that runs no other test beside them (`make test`'s serial pass).
pytestmark = pytest.mark.exclusive

PACED = ["--time-limit", "2", "--speed", "2", "--json"]
# A small table keeps the run that fails short: a 5x5 L of 7 cells, the arm's in column 1.
SMALL = ["--grid", "5x5", "--blocks", "8", *PACED]

WATCH = (
    OPEN_SESSION
    + """
commands, poses = [], []
def on_command(sample):
    c = json.loads(sample.payload.to_bytes())
    commands.append((time.time(), c["mode"]))
def on_pose(sample):
    p = json.loads(sample.payload.to_bytes())
    poses.append((time.time(), p["obeying"], p["speed_m_s"], p["speed_scale"]))
with session:
    a = session.declare_subscriber("tessera/safety/r1/command", on_command)
    b = session.declare_subscriber("tessera/agents/r1/pose", on_pose)
    time.sleep(float(sys.argv[2]))
    a.undeclare(); b.undeclare()
print(json.dumps({"commands": commands, "poses": poses}))
"""
)


def verified_demo(tmp_path, *flags: str) -> dict:
    """`tessera demo --json` with these flags, which must end verified; its JSON."""
    import subprocess

    proc = subprocess.run([*TESSERA, "demo", *flags, "--out", str(tmp_path), "--zenoh-listen", free_endpoint()],
                          capture_output=True, text=True, env=ENV, cwd=ROOT, timeout=240)
    out = json.loads(proc.stdout)
    assert proc.returncode == 0 and out["verified"], (out.get("message"), proc.stderr[-2000:])
    return out


def test_an_intrusion_slows_and_stops_the_arm_with_no_violation_and_the_mission_verifies(tmp_path):
    out = verified_demo(tmp_path, *PACED, "--fault", "intrude:h1:1,1@3s")
    safety = out["safety"]
    assert safety["monitored"] and safety["violations_s"] == 0.0, safety
    assert safety["min_separation_m"] is not None and safety["protective_distance_m"] is not None
    assert safety["monitor_p99_ms"] < 20.0, safety  # the goal for the loop latency
    (fault,) = out["faults"]
    assert fault["applied"] and fault["note"].startswith("h1 reached into [1, 1]"), fault
    # While the hand was in, the arm was stopped: a stop began within a second or two of the reach.
    stops = [t for t in safety["transitions"] if t["mode"] == "stop" and fault["at_s"] - 0.5 <= t["at_s"] <= fault["at_s"] + 3]
    assert stops and safety["stops"] >= 1, safety["transitions"]
    assert any(t["mode"] != "stop" and t["at_s"] > stops[0]["at_s"] for t in safety["transitions"]), "the stop was lifted"
    assert out["rules"]["ok"], out["rules"]["violations"]
    # The second judge of separation, on the bodies the run recorded (trace_monitor/poses.py), and
    # the proof it can fail: a hand said to be on the moving arm's link in that recorded trace, and
    # one beside its fastest pose, beyond what a stopped arm needs but within what its speed does.
    assert out["rules"]["kinds"].get("ssm") == 1, out["rules"]["kinds"]
    trace = Trace.load(Path(out["trace"]))
    assert {p.agent_id for p in trace.poses} == {"h1", "r1"} and trace.pose_floor_m and trace.pose_approach
    for name, (mutate, kind) in POSE_MUTATIONS.items():
        mutated = mutate(trace)
        assert mutated is not None, name
        assert kind in {v.kind for v in judge(mutated[1]).violations}, name


def test_a_killed_monitor_stops_the_arm_within_200_ms_and_the_mission_says_why(tmp_path):
    code, stdout, stderr, seen, seen_err = run_beside(
        [*TESSERA, "demo", *SMALL, "--fault", "kill:safety@2s", "--out", str(tmp_path), "--zenoh-listen", (ep := free_endpoint())],
        WATCH,
        ep,
        "15",
        timeout=240,
        script_timeout=90,
    )
    out = json.loads(stdout)
    assert code == 2 and not out["verified"] and out["outcome"] == "failed", (out.get("message"), stderr[-2000:])
    assert "safety monitor" in out["message"] and "r1 stopped by itself" in out["message"], out["message"]
    assert any(f["spec"] == "kill:safety@2s" and f["applied"] for f in out["faults"]), out["faults"]
    watched = json.loads(seen)
    last_command = max(t for t, _ in watched["commands"])
    after = [(t, obeying, speed, scale) for t, obeying, speed, scale in watched["poses"] if t > last_command]
    silent = next(t for t, obeying, _, _ in after if obeying == "silent")
    assert silent - last_command <= 0.2 + 0.05, silent - last_command  # the governor's 200 ms, and a pose period
    still = next(t for t, _, speed, scale in after if scale == 0.0 and speed < 0.01)
    # From full speed to rest in 0.2 s of the arm's time: 0.1 s at speed 2.
    assert still - last_command <= 0.2 + 0.1 + 0.05, still - last_command
    print(f"last command to 'silent': {(silent - last_command) * 1000:.0f} ms, to rest: {(still - last_command) * 1000:.0f} ms")


def test_a_cell_the_person_reaches_for_twice_while_the_arm_is_held_is_given_to_the_person(tmp_path):
    # The planner hears it (docs/safety.md): on the small table [1, 1] is the arm's, next to the
    # ones it works first. The person reaches for it twice while the arm is stopped for them: the
    # second reach re-allocates that cell to the person, who places it, and the mission verifies
    # (~30 s; a lasting stop beside the person's resting hand may be re-planned on the way).
    out = verified_demo(tmp_path, *SMALL, "--time-limit", "5",
                        "--fault", "intrude:h1:1,1@3s", "--fault", "intrude:h1:1,1@9s")
    assert all(f["applied"] for f in out["faults"]), out["faults"]
    given = [r["detail"] for r in out["replans"] if (r["reason"], r["decision"]) == ("protective_stop", "reallocate")]
    first = re.match(r"h1 reached for \[(\d+), (\d+)\] again \(2 reaches while r1 was held\): given to h1", given[0] if given else "")
    assert first, out["replans"]
    # The cell a reach is counted over is where the hand is when the arm stops for it: [1, 1], or
    # [1, 2] that the hand crosses on its way there, as the run's timing has it (seen in a CI run).
    # Whether a lasting stop follows depends on that too; its rule is test_protective_stops.py's.
    cell = (int(first[1]), int(first[2]))
    assert max(abs(cell[0] - 1), abs(cell[1] - 1)) <= 1, cell
    trace = Trace.load(Path(out["trace"]))
    (placed,) = [s for s in trace.steps if s.event == "done" and s.kind == "place" and s.cell == cell]
    assert placed.agent_id == "h1", placed
    assert out["safety"]["violations_s"] == 0.0 and out["rules"]["ok"], (out["safety"], out["rules"]["violations"])


def test_a_hand_left_by_the_arm_once_the_persons_work_is_done_is_asked_to_step_back_and_the_mission_verifies(tmp_path):
    # A lasting stop on the arm's started task, with nothing of the arm's the person can take
    # (docs/safety.md, "A lasting stop"): on the small table, a T whose top row, the arm's three
    # cells (the person does not reach row 0), comes last. Once the person's four are done the
    # person, idle, leaves a hand over [2, 1], beside the arm: the arm stops and stays stopped, and
    # 3 s later the planner asks the person to step back. The simulated person does (a step back
    # from the table, where the arm may run at full speed), the stop lifts and the arm places its
    # three: every task once.
    out = verified_demo(tmp_path, "Build a T, the horizontal stroke last; the robot places at most 3 blocks", *SMALL,
                        "--fault", "intrude:h1:2,1:30s@4done")
    (fault,) = out["faults"]
    assert fault["applied"] and "left there up to 30 s" in fault["note"], fault
    (ask,) = [a for a in out["step_backs"] if a["at_s"] >= fault["at_s"]]
    assert (ask["agent_id"], ask["arm_id"]) == ("h1", "r1") and "please step back from r1" in ask["detail"], ask
    transitions = out["safety"]["transitions"]
    (stop,) = [t for t in transitions if t["mode"] == "stop" and t["at_s"] <= ask["at_s"]][-1:]
    assert stop["at_s"] >= fault["at_s"] - 0.5 and ask["at_s"] - stop["at_s"] >= LASTING_S - 0.1, (stop, ask, fault)
    lifted = next(t for t in transitions if t["mode"] != "stop" and t["at_s"] > ask["at_s"])
    assert lifted["at_s"] - ask["at_s"] < 5.0, (ask, lifted)  # the person stepped back at once: the stop lifted
    # Every task once: each target cell placed by one done task, none retried, none re-allocated
    # for the stop (nothing was left to give), the top row the arm's.
    tasks = out["tasks"]
    assert all(t["status"] == "done" and t["attempts"] == 1 for t in tasks), tasks
    assert sorted(tuple(t["cell"]) for t in tasks) == sorted(tuple(c) for c in out["target_cells"]), tasks
    assert {tuple(t["cell"]) for t in tasks if t["agent_id"] == "r1"} == {(1, 0), (2, 0), (3, 0)}, tasks
    assert not [r for r in out["replans"] if "lasting" in r["detail"]], out["replans"]
    trace = Trace.load(Path(out["trace"]))
    done = [s.task_id for s in trace.steps if s.event == "done"]
    assert len(done) == len(set(done)) == len(tasks), done
    assert out["safety"]["violations_s"] == 0.0 and out["rules"]["ok"], (out["safety"], out["rules"]["violations"])
