"""Issue 23, poses as claims under a users file, end to end: `tessera serve --spawn-workers` as a
subprocess (its router, real worker processes with MuJoCo scenes, the simulation's sensing as the
`observer` user), h1's credentials in a raw session of the test.

- h1 cannot write a pose under r1's name: the router drops it;
- h1 claims four blocks it was never given on target cells: the sensing contradicts each, the
  table never takes them, and h1 is quarantined with the reason on the mission's stream; the
  mission goes on with r1 alone and ends done and verified.
"""

from __future__ import annotations

import json
import math
import time

import httpx
from test_zenoh_hardening_e2e import free_port, make_users, serving, start_mission, wait_ready, wait_until

from agents.bus import ZenohBus
from agents.credentials import Credentials
from agents.protocol import BlockPose, Keys, SensedTable, decode, encode
from planner_service.domain.world import default_world

WORLD = default_world()


def observer_processes(endpoint: str) -> list[list[str]]:
    import psutil

    return [
        p.info["cmdline"]
        for p in psutil.process_iter(["cmdline"])
        if "agents.observer" in (p.info["cmdline"] or []) and endpoint in p.info["cmdline"]
    ]


def on_cell(cell) -> tuple[float, float, float]:
    x, y = WORLD.grid.cell_center_m(tuple(cell))
    return (x, y, 0.02)


def stream(base: str, mission: str) -> list[dict]:
    text = httpx.get(f"{base}/v1/missions/{mission}/events", timeout=30).text
    return [json.loads(line[5:]) for line in text.splitlines() if line.startswith("data:")]


def test_under_a_users_file_an_agent_whose_claims_the_sensing_contradicts_is_quarantined(tmp_path):
    users_file, passwords = make_users(tmp_path)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    zenoh = ["--zenoh-listen", endpoint, "--zenoh-users", str(users_file)]
    # Workers at 4x: the mission still outlasts the forged claims and h1's quarantine.
    with serving(tmp_path, zenoh, endpoint, speed="4") as (proc, base):
        wait_ready(base, proc)
        (observer,) = observer_processes(endpoint)
        assert dict(zip(observer, observer[1:])).get("--zenoh-user") == "observer"
        with (
            ZenohBus(connect=endpoint, credentials=Credentials("h1", passwords["h1"])) as h1,
            ZenohBus(connect=endpoint, credentials=Credentials("r1", passwords["r1"])) as listener,
        ):
            # The sensing answers (h1 may query), with every block.
            deadline = time.monotonic() + 30
            while not (replies := h1.query(Keys.SENSING, timeout_s=1)):
                assert time.monotonic() < deadline, "the sensing never answered"
            sensed = decode(replies[0])
            assert isinstance(sensed, SensedTable) and len(sensed.poses) == len(WORLD.blocks)
            # h1 may not write under r1's name: another session hears h1's own key, never r1's.
            heard: list[str] = []
            listener.subscribe("tessera/world/blocks/**", lambda key, _: heard.append(key))
            time.sleep(0.5)
            stock = {p.block_id: p for p in sensed.poses}
            h1.publish(Keys.block("b01", "r1"), encode(stock["b01"].model_copy(update={"moved_by": "r1"})))
            h1.publish(Keys.block("b01", "h1"), encode(stock["b01"].model_copy(update={"moved_by": "h1"})))
            time.sleep(1.0)
            assert Keys.block("b01", "r1") not in heard, "the router let h1 write r1's pose"
            assert Keys.block("b01", "h1") in heard, heard

            # The whole L, not the small one of the other tests: with 7 cells, h1's claims name r1's
            # first cells, and r1 (alone once h1 is quarantined) was seen failing one twice.
            mission, planned = start_mission(base, "Build the letter L within the grid")
            wait_until(base, mission, lambda v: v["status"] == "executing", 30)
            given_h1 = {a["block_id"] for a in planned["schedule"]["assignments"] if a["agent_id"] == "h1"}
            cells = [a["cell"] for a in planned["schedule"]["assignments"]]
            reach = next(a for a in WORLD.agents if a.id == "h1")
            forged = [b.id for b in WORLD.blocks if b.id not in given_h1 and math.dist(reach.base_m, b.position_m) <= reach.reach_m][:4]
            assert len(forged) == 4, forged
            for block, cell in zip(forged, cells):
                h1.publish(
                    Keys.block(block, "h1"),
                    encode(
                        BlockPose(block_id=block, position_m=on_cell(cell), quaternion_wxyz=(1.0, 0.0, 0.0, 0.0), moved_by="h1", cell=tuple(cell))
                    ),
                )
                time.sleep(0.2)
            final = wait_until(base, mission, lambda v: v["status"] in ("done", "failed", "cancelled"), 240)
            assert final["status"] == "done" and "verified" in final["message"], final["message"]
            (q,) = [e for e in stream(base, mission) if e.get("kind") == "quarantine"]
            assert '"h1"' in json.dumps(q) and "contradicted by the table's sensing" in json.dumps(q), q
            claims = httpx.get(f"{base}/v1/agents", timeout=10).json()["claims"]
            assert claims["h1"].get("contradicted", 0) >= 4, claims
