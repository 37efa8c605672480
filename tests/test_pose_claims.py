"""Issue 23, poses as claims (protocol 5), outside a mission: the service in-process with its own
Zenoh router, the simulation's sensing (agents/observer.py) on a real client session, raw Zenoh
puts as the other senders.

- a pose that neither comes from the sensing nor reports the sender's own task is a claim: without
  a sensing it is not taken (unconfirmed), with one it is taken only as the sensing has it
  (contradicted: the table keeps the truth), counted per sender on GET /v1/agents;
- POST /v1/world/reset (and `tessera world reset`) re-reads the whole table from the sensing's
  queryable, and says in words when no sensing answers.
"""

from __future__ import annotations

import json
import subprocess
import threading
import time

import httpx
from e2e import ENV, TESSERA, free_port
from test_world_table import block_pose, blocks, observer, on_cell, serving

from agents.bus import ZenohBus
from agents.observer import SimulatedSensing
from agents.protocol import BlockPose, Keys, SensedTable, decode
from agents.world_source import fetch_world_layout


def wait_for(predicate, timeout_s: float = 10.0):
    deadline = time.monotonic() + timeout_s
    while not (value := predicate()):
        assert time.monotonic() < deadline, "never happened"
        time.sleep(0.1)
    return value


def table_of(base: str) -> dict[str, dict]:
    return blocks(httpx.get(f"{base}/v1/world", timeout=10).json()["table"])


def claims_of(base: str) -> dict:
    return httpx.get(f"{base}/v1/agents", timeout=10).json()["claims"]


def test_a_claim_is_taken_only_as_the_sensing_has_it_and_a_reset_rereads_the_sensing(tmp_path):
    zport = free_port()
    endpoint = f"tcp/127.0.0.1:{zport}"
    with serving(tmp_path / "t.db", zport) as base, observer(zport) as put:
        start = table_of(base)
        # No sensing on the bus: a reset says so, in words; a claim is not taken (unconfirmed).
        r = httpx.post(f"{base}/v1/world/reset", timeout=10)
        assert r.status_code == 503 and "no sensing answered tessera/world/sensing" in r.json()["error"]["message"]
        put("tessera/world/blocks/b03", block_pose("b03", on_cell(2, 3), moved_by="mallory"))  # protocol 4's bare key
        wait_for(lambda: claims_of(base).get("(unknown sender)", {}).get("unconfirmed") == 1)
        assert table_of(base)["b03"] == start["b03"], "a claim nobody confirmed is on the table"

        stop = threading.Event()
        with ZenohBus(connect=endpoint) as bus:
            sensing = SimulatedSensing(bus, fetch_world_layout(bus), period_s=0.5)
            sensing.start()
            runner = threading.Thread(target=sensing.run, args=(stop,), daemon=True)
            runner.start()
            try:
                # The sensing answers its queryable with the whole table.
                (reply,) = bus.query(Keys.SENSING, timeout_s=2)
                sensed = decode(reply)
                assert isinstance(sensed, SensedTable) and len(sensed.poses) == len(start)
                # r1 claims b03 on a cell: no task of r1 moves b03, the sensing has it in its stock.
                put(Keys.block("b03", "r1"), block_pose("b03", on_cell(2, 3), moved_by="r1"))
                wait_for(lambda: claims_of(base).get("r1", {}).get("contradicted") == 1)
                assert table_of(base)["b03"] == start["b03"], "a contradicted claim is on the table"
                assert sensing.disbelieved == 1
                # A pose on r1's key that names someone else is refused before it is judged.
                put(Keys.block("b03", "r1"), block_pose("b03", on_cell(2, 3), moved_by="h1"))
                wait_for(lambda: httpx.get(f"{base}/v1/agents", timeout=10).json()["refused_poses"].get("r1"))

                # The table's truth changed without a word to the service (the sensing was away, say):
                # a reset takes it from the sensing's queryable (which answers without the periodic publishing).
                stop.set()
                runner.join(timeout=5)
                x, y, z = on_cell(4, 4)
                with sensing._lock:
                    sensing.poses["b04"] = BlockPose(block_id="b04", position_m=(x, y, z), quaternion_wxyz=(1.0, 0.0, 0.0, 0.0), moved_by="observer")
                    sensing.published.clear()
                r = httpx.post(f"{base}/v1/world/reset", timeout=10)
                assert r.status_code == 200, r.text
                assert r.json()["sensed"] == len(start) and "b04" in r.json()["changed"], r.json()
                assert table_of(base)["b04"]["cell"] == [4, 4]
                # The CLI says the same, and now nothing differs.
                out = subprocess.run([*TESSERA, "world", "reset", "--url", base, "--json"], env=ENV, capture_output=True, text=True, timeout=60)
                assert out.returncode == 0, out.stdout + out.stderr
                assert json.loads(out.stdout)["changed"] == []
            finally:
                stop.set()
                runner.join(timeout=5)
                sensing.close()
