"""End to end: `tessera demo` with real worker processes over a real Zenoh router on loopback,
real MuJoCo scenes, the recording read back, and an independent raw-zenoh observer."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from e2e import TESSERA, demo, free_endpoint, run_beside
from raw_zenoh import OPEN_SESSION


def test_demo_builds_the_l_and_verifies_it(tmp_path):
    code, out, err = demo(tmp_path)
    assert code == 0, (out, err)
    assert out["verified"] is True
    assert sorted(map(tuple, out["final_cells"])) == sorted(map(tuple, out["target_cells"]))
    assert len(out["target_cells"]) == 11
    assert out["planned_makespan_s"] > 0 and out["actual_makespan_s"] > 0
    assert out["events"] == 3 * 11
    assert {a["id"] for a in out["agents"]} == {"h1", "r1"}
    assert Path(out["recording"]).stat().st_size > 0 and Path(out["snapshot"]).stat().st_size > 0
    assert "Traceback" not in err

    from rerun.chunk import RrdReader
    entities = {str(chunk.entity_path) for chunk in RrdReader(out["recording"]).stream()}
    expected = {"/world/table", "/world/grid", "/events", "/timeline/r1/planned", "/timeline/h1/planned",
                "/timeline/r1/actual", "/timeline/h1/actual"}
    assert expected <= entities, sorted(entities)
    placed = {t["block_id"] for t in out["tasks"]}
    assert {f"/world/blocks/{b}" for b in placed} <= entities
    assert any(e.startswith("/world/agents/") and e.endswith("/hand") for e in entities)

    from PIL import Image
    image = Image.open(out["snapshot"]).convert("RGB")
    assert image.size == (640, 640)


@pytest.mark.parametrize("mission,args,count", [
    ("Build the letter T in the middle of the grid", [], 11),
    ("Build the letter E using only the robot", [], 11),
    ("Spell HI", ["--grid", "12x8", "--blocks", "30"], 28),
])
def test_demo_builds_other_missions(tmp_path, mission, args, count):
    code, out, err = demo(tmp_path, mission, *args)
    assert code == 0 and out["verified"], (out.get("message"), err[-2000:])
    assert len(out["final_cells"]) == count
    if "only the robot" in mission:
        assert all(t["agent_id"] == "r1" for t in out["tasks"])


def test_killing_the_only_arm_ends_at_once_naming_the_cells_nobody_left_reaches(tmp_path):
    code, out, err = demo(tmp_path, "--fault", "kill:r1@0s")
    assert code == 2 and out["verified"] is False and out["outcome"] == "impossible", (out.get("message"), err[-2000:])
    assert out["message"] == "cannot finish: cell [1, 0] is reachable only by r1, which disappeared"
    (fault,) = out["faults"]
    assert fault["spec"] == "kill:r1@0s" and fault["applied"] and fault["note"] == "killed r1"
    assert fault["waited_for"] == "" and fault["due_s"] == fault["at_s"]  # it had nothing to wait for
    # It stopped at once: the person's work was withdrawn, not carried on to the deadline.
    statuses = {t["status"] for t in out["tasks"]}
    assert "cancelled" in statuses and statuses <= {"done", "cancelled", "failed"}
    assert next(t for t in out["tasks"] if t["cell"] == [1, 0])["status"] == "failed"
    assert "Traceback" not in err


OBSERVER = OPEN_SESSION + """
seen = {"alive": set(), "tasks": {}, "events": 0, "blocks": set(), "non_json": 0, "versions": set(),
        "event_senders": set(), "misfiled_events": 0}
def on_sample(sample):
    key = str(sample.key_expr)
    try:
        data = json.loads(sample.payload.to_bytes())
    except ValueError:
        seen["non_json"] += 1
        return
    seen["versions"].add(data.get("schema_version"))
    parts = key.split("/")
    if key.endswith("/tasks"):
        seen["tasks"].setdefault(parts[2], 0)
        seen["tasks"][parts[2]] += 1
    elif len(parts) == 5 and parts[1] == "missions" and parts[3] == "events":
        # tessera/missions/{mission}/events/{agent}: the sender's own id last, as in its agent_id
        seen["events"] += 1
        seen["event_senders"].add(parts[4])
        if data.get("type") != "task_event" or data.get("agent_id") != parts[4] or data.get("mission_id") != parts[2]:
            seen["misfiled_events"] += 1
    elif key.startswith("tessera/world/blocks/"):
        seen["blocks"].add(data["block_id"])
def on_alive(sample):
    if sample.kind == zenoh.SampleKind.PUT:
        seen["alive"].add(str(sample.key_expr).split("/")[2])
with session:
    sub = session.declare_subscriber("tessera/**", on_sample)
    live = session.liveliness().declare_subscriber("tessera/agents/*/alive/**", on_alive, history=True)
    time.sleep(float(sys.argv[2]))
    sub.undeclare(); live.undeclare()
print(json.dumps({k: sorted(v) if isinstance(v, set) else v for k, v in seen.items()}))
"""


def test_an_independent_zenoh_client_sees_the_whole_run(tmp_path):
    """Written against docs/protocol.md only: raw zenoh, no Tessera imports."""
    endpoint = free_endpoint()
    code, demo_out, demo_err, seen_out, seen_err = run_beside(
        [*TESSERA, "demo", "--speed", "4", "--out", str(tmp_path), "--zenoh-listen", endpoint, "--json",
         "--no-safety"],  # at speed 4 the safety monitor would hold the arm near the resting hand (docs/safety.md)
        OBSERVER, endpoint, "25", timeout=120, script_timeout=60)
    result = json.loads(demo_out)
    assert code == 0 and result["verified"], (result.get("message"), demo_err[-2000:])
    seen = json.loads(seen_out)
    assert set(seen["alive"]) == {"h1", "r1"}
    assert {a["id"] for a in result["agents"] if a["tasks"]} == set(seen["tasks"])
    assert seen["events"] >= 3 * len(result["tasks"])
    assert set(seen["event_senders"]) == {t["agent_id"] for t in result["tasks"]}
    assert seen["misfiled_events"] == 0
    assert {t["block_id"] for t in result["tasks"]} <= set(seen["blocks"])
    assert seen["non_json"] == 0
    assert seen["versions"] == ["5"], "protocol version 5 on every payload: both sides speak it (docs/protocol.md)"
