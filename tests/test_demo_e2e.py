"""End to end: `tessera demo` with real worker processes over a real Zenoh router on loopback,
real MuJoCo scenes, the recording read back, and an independent raw-zenoh observer."""

from __future__ import annotations

import json
from pathlib import Path

from e2e import TESSERA, WAIT_FOR_THE_END, demo, free_endpoint, run_beside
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


def test_demo_builds_another_mission(tmp_path):
    # The E by the robot alone and "Spell HI" on a 12x8 grid are examples of `tessera demo --help`:
    # tests/test_examples.py runs them and asserts the same of them (DEMO_CHECKS).
    code, out, err = demo(tmp_path, "Build the letter T in the middle of the grid")
    assert code == 0 and out["verified"], (out.get("message"), err[-2000:])
    assert len(out["final_cells"]) == 11


def test_killing_the_only_arm_ends_at_once_naming_the_cells_nobody_left_reaches(tmp_path):
    code, out, err = demo(tmp_path, "--fault", "kill:r1@0s")
    assert code == 2 and out["verified"] is False and out["outcome"] == "impossible", (out.get("message"), err[-2000:])
    assert out["message"] == ("cannot finish: cell [1, 0] is reachable only by r1, which disappeared; "
                              "it would finish with an arm that reaches cell [1, 0] (or r1 back)")
    (fault,) = out["faults"]
    assert fault["spec"] == "kill:r1@0s" and fault["applied"] and fault["note"] == "killed r1"
    assert fault["waited_for"] == "" and fault["due_s"] == fault["at_s"]  # it had nothing to wait for
    # It stopped at once: the person's work was withdrawn, not carried on to the deadline.
    statuses = {t["status"] for t in out["tasks"]}
    assert "cancelled" in statuses and statuses <= {"done", "cancelled", "failed"}
    assert next(t for t in out["tasks"] if t["cell"] == [1, 0])["status"] == "failed"
    assert "Traceback" not in err


OBSERVER = OPEN_SESSION + WAIT_FOR_THE_END + """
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
    wait_for_the_end(float(sys.argv[2]))  # the whole run: the demo has ended, its router with it
    sub.undeclare(); live.undeclare()
print(json.dumps({k: sorted(v) if isinstance(v, set) else v for k, v in seen.items()}))
"""


def test_an_independent_zenoh_client_sees_the_whole_run(tmp_path):
    """Written against docs/protocol.md only: raw zenoh, no Tessera imports."""
    endpoint = free_endpoint()
    # A small L (7 blocks, both agents at work) at 4x: every kind of message, in two thirds of the L's time.
    code, demo_out, demo_err, seen_out, seen_err = run_beside(
        [*TESSERA, "demo", "Build a small L", "--speed", "4", "--out", str(tmp_path), "--zenoh-listen", endpoint, "--json",
         "--no-safety"],  # at speed 4 the safety monitor would hold the arm near the resting hand (docs/safety.md)
        OBSERVER, endpoint, "100", timeout=120, script_timeout=60)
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
    assert seen["versions"] == ["6"], "protocol version 6 on every payload: both sides speak it (docs/protocol.md)"
