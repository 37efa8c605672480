"""The closed loop end to end: `tessera demo` with a real Zenoh router on loopback, one real worker
process per agent stepping its own MuJoCo scene, and a fault of each kind: injected by the demo
(`--fault`), or made by an outside Zenoh client that speaks only the documented protocol (raw
zenoh, no Tessera imports), as a person's tablet or the table's camera would. Every verdict is the
table as the blocks' poses show it."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys

import pytest
from conftest import ROOT
from e2e import ENV, demo, demo_command, free_endpoint, parse, run_beside
from raw_zenoh import OPEN_SESSION

from planner_service.domain.world import default_world


@pytest.fixture(scope="module")
def saved_plan(tmp_path_factory) -> tuple:
    """`tessera plan` of the L as `--plan` reads it, made once for the module: (its file, its JSON)."""
    plan_file = tmp_path_factory.mktemp("plan") / "plan.json"
    plan = subprocess.run([sys.executable, "-m", "planner_service.cli", "plan", "Build the letter L within the grid",
                           "--json", "--time-limit", "5"], capture_output=True, text=True, env=ENV, cwd=ROOT, timeout=120)
    assert plan.returncode == 0, plan.stderr[-2000:]
    plan_file.write_text(plan.stdout)
    return plan_file, json.loads(plan.stdout)


def first_cell_of(plan: dict, agent: str) -> list[int]:
    return min((a for a in plan["schedule"]["assignments"] if a["agent_id"] == agent), key=lambda a: a["start_s"])["cell"]


def replans(out: dict) -> list[tuple[str, str]]:
    return [(r["reason"], r["decision"]) for r in out["replans"]]


def done_by(out: dict, agent: str) -> int:
    return sum(1 for t in out["tasks"] if t["agent_id"] == agent and t["status"] == "done")


# An example of `tessera demo --help`: run here (with --json, to see more of the run than its exit code)
# for tests/test_examples.py too, which only parses it (RUN_ELSEWHERE).
KILL_EXAMPLE = "tessera demo --robots 2 --fault kill:r1@3done"


def test_killing_one_of_two_arms_after_three_tasks_still_ends_verified(tmp_path):
    code, out, err = demo(tmp_path, *shlex.split(KILL_EXAMPLE)[2:])
    assert code == 0 and out["verified"], (out.get("message"), (out.get("rules") or {}).get("violations"), err[-3000:])
    assert "Traceback" not in err
    assert ("agent_lost", "reallocate") in replans(out)
    assert out["faults"][0]["applied"] and out["faults"][0]["note"] == "killed r1"
    lost = next(r for r in out["replans"] if r["reason"] == "agent_lost")
    assert lost["makespan_after_s"] >= lost["makespan_before_s"] > 0 and lost["solve_time_s"] < 5
    assert done_by(out, "r2") > 0


def test_a_person_three_times_slower_gets_fewer_tasks_through_a_reallocation(tmp_path, saved_plan):
    planned_h1 = sum(a["agent_id"] == "h1" for a in saved_plan[1]["schedule"]["assignments"])
    code, out, err = demo(tmp_path, "--fault", "slow:h1:3@1done")
    assert code == 0 and out["verified"], (out.get("message"), (out.get("rules") or {}).get("violations"), err[-3000:])
    assert ("late", "reallocate") in replans(out)
    assert done_by(out, "h1") < planned_h1


def test_a_failed_grasp_and_stray_and_removed_blocks_still_end_verified(tmp_path, saved_plan):
    # The block taken away is on h1's first cell, of a saved plan: filled from the start and untouched by
    # the other faults (r1's), it is there at the 5th done, and the removal strikes at once. A cell the
    # run fills last (as [1, 3] could be, after the repairs) would race the run's end: the removal then
    # waited for it and the run could verify first, the fault never applied.
    plan_file, plan = saved_plan
    cell = first_cell_of(plan, "h1")
    code, out, err = demo(tmp_path, "--plan", str(plan_file), "--fault", "drop:r1@1done", "--fault", "add:6,1@2done",
                          "--fault", "remove:{},{}@5done".format(*cell))
    assert code == 0 and out["verified"], (out.get("message"), (out.get("rules") or {}).get("violations"), err[-3000:])
    assert all(f["applied"] for f in out["faults"]), out["faults"]
    removed = out["faults"][2]
    assert removed["at_s"] == removed["due_s"] and not removed["waited_for"], removed
    reasons = {r for r, _ in replans(out)}
    assert {"task_failed", "cell_changed"} <= reasons
    failed = next(r for r in out["replans"] if r["reason"] == "task_failed")
    assert "injected fault" in failed["detail"]
    kinds = {t["kind"] for t in out["tasks"]}
    assert sorted(map(tuple, out["final_cells"])) == sorted(map(tuple, out["target_cells"]))
    # The stray on [6, 1] went back to a stock (a clear) or straight onto a target cell.
    assert [6, 1] not in out["final_cells"] and kinds <= {"place", "clear"}
    again = [t for t in out["tasks"] if t["cell"] == cell and t["status"] == "done"]
    assert len(again) == 2  # placed, taken away, placed again


OUTSIDE = OPEN_SESSION + r"""
mode, arg = sys.argv[2], json.loads(sys.argv[3])
deadline = time.monotonic() + 60
seen = []
def on_pose(sample):
    seen.append(json.loads(sample.payload.to_bytes()))
def pose(block, xy, moved_by, cell):
    return json.dumps({"schema_version": "2", "type": "block_pose", "block_id": block, "position_m": [xy[0], xy[1], 0.02],
                       "quaternion_wxyz": [1, 0, 0, 0], "moved_by": moved_by, "cell": cell})
with session:
    sub = session.declare_subscriber("tessera/world/blocks/**", on_pose)
    done = None
    while done is None and time.monotonic() < deadline:
        time.sleep(0.005)
        placed = [p for p in list(seen) if p.get("cell") and p["moved_by"] in ("r1", "h1")]
        if mode == "remove" and placed:
            # A person takes the first block placed back to where it came from.
            block, cell = placed[0]["block_id"], placed[0]["cell"]
            session.put(f"tessera/world/blocks/{block}/observer", pose(block, arg[block], "observer", None))
            done = {"removed": block, "cell": cell}
        elif mode == "takeover" and placed:
            # Once the team is at work, the person puts the spare block on the arm's last cell: the
            # table's sensing sees it (protocol 5: its key, naming who moved the block).
            session.put(f"tessera/world/blocks/{arg['block']}/observer", pose(arg["block"], arg["xy"], "h1", arg["cell"]))
            done = {"took_over": arg["cell"], "block": arg["block"]}
    time.sleep(0.5)
    sub.undeclare()
print(json.dumps(done))
"""


def run_with_outside(tmp_path, mode: str, arg: dict, *demo_args: str) -> tuple[int, dict, str, dict]:
    endpoint = free_endpoint()
    code, out, err, seen, seen_err = run_beside(demo_command(tmp_path, endpoint, *demo_args), OUTSIDE, endpoint, mode,
                                                json.dumps(arg), timeout=180, script_timeout=90)
    assert seen.strip() and seen.strip() != "null", seen_err[-2000:]
    return code, parse(out), err, json.loads(seen)


def test_a_block_taken_away_by_an_outside_client_is_placed_again(tmp_path):
    slots = {b.id: list(b.position_m) for b in default_world().blocks}
    code, out, err, did = run_with_outside(tmp_path, "remove", slots)
    assert code == 0 and out["verified"], (out.get("message"), (out.get("rules") or {}).get("violations"), err[-3000:])
    reasons = replans(out)
    cell = did["cell"]
    placed = [t for t in out["tasks"] if t["cell"] == cell and t["kind"] == "place" and t["status"] == "done"]
    if ("cell_changed", "reallocate") in reasons:  # taken away after its "done": placed again, a second round
        assert len(placed) == 2 and placed[1]["task_id"].endswith("-2")
    else:
        # On a loaded machine the pose of the block taken away can reach the planner before the agent's
        # "done": the placement itself is then failed and retried. Either way the cell is built again
        # (verified, above) through a repair.
        assert any(reason == "task_failed" for reason, _ in reasons), reasons
        assert placed, out["tasks"]


def test_a_takeover_of_the_arms_last_cell_from_a_saved_plan_ends_verified_with_one_block_there(tmp_path, saved_plan):
    plan_file, data = saved_plan
    last = max((a for a in data["schedule"]["assignments"] if a["agent_id"] == "r1"), key=lambda a: a["start_s"])
    spare = next(b["id"] for b in data["world"]["blocks"]
                 if b["id"] not in {a["block_id"] for a in data["schedule"]["assignments"]})
    world = default_world()
    xy = world.grid.cell_center_m(tuple(last["cell"]))
    code, out, err, did = run_with_outside(tmp_path, "takeover", {"block": spare, "cell": last["cell"], "xy": list(xy)},
                                           "--plan", str(plan_file))
    assert code == 0 and out["verified"], (out.get("message"), (out.get("rules") or {}).get("violations"), err[-3000:])
    task = next(t for t in out["tasks"] if t["task_id"] == last["task_id"])
    assert task["status"] == "cancelled", out["replans"]
    assert ("cell_changed", "shift") in replans(out)
    assert out["final_cells"].count(last["cell"]) == 1 and "more than one block" not in out["message"]
