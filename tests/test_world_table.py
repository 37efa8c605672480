"""The live table over HTTP: `GET /v1/world`'s `table` and the world's SSE stream, from poses
published on the bus, outside any mission (the table's sensing, an `observer`) and during one, and
kept across a restart on the same database. Real Zenoh on loopback (the service's own router, a
raw client session as the observer, instant agents as real peers), uvicorn on 127.0.0.1, a real
SQLite file."""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

import httpx
import zenoh
from e2e import free_port, uvicorn_serving

from agents.bus import ZenohBus
from agents.instant import InstantAgent
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.service.store import SQLiteStore
from planner_service.settings import Settings

WORLD = default_world()
TILTED = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # on its side: 90 degrees about x


@contextmanager
def serving(db, zport: int, **settings) -> Iterator[str]:
    """The service (its own Zenoh router on `zport`) under uvicorn in a thread; its base URL."""
    app = create_app(Settings(db_path=db, zenoh_listen=f"tcp/127.0.0.1:{zport}", zenoh_connect=None, time_limit_s=2,
                              offload_workers=1, **settings))
    with uvicorn_serving(app) as base:
        yield base


@contextmanager
def observer(zport: int) -> Iterator:
    """The table's sensing as an outside peer: a raw Zenoh client session (no Tessera code), with
    `put(key, payload)` that waits until the service subscribes to the key (sent before, it would
    reach nobody)."""
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{zport}"]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(conf) as session:
        def put(key: str, payload: str | bytes) -> None:
            publisher = session.declare_publisher(key)
            try:
                deadline = time.monotonic() + 30
                while not publisher.matching_status.matching:
                    assert time.monotonic() < deadline, f"nobody subscribes to {key}"
                    time.sleep(0.05)
                publisher.put(payload)
            finally:
                publisher.undeclare()

        yield put
        time.sleep(0.3)  # let the last puts leave before the session closes


def block_pose(block_id: str, position_m, quaternion=(1.0, 0.0, 0.0, 0.0), moved_by: str = "observer") -> str:
    return json.dumps({"schema_version": "2", "type": "block_pose", "block_id": block_id, "position_m": list(position_m),
                       "quaternion_wxyz": list(quaternion), "moved_by": moved_by})


def on_cell(col: int, row: int) -> tuple[float, float, float]:
    x, y = WORLD.grid.cell_center_m((col, row))
    return (x, y, 0.02)


def sse_events(response: httpx.Response, within_s: float = 60.0) -> Iterator[tuple[str, dict]]:
    """(event, data) as they come, failing past `within_s`: the stream never ends by itself, and
    its pings (every 15 s) would keep a read timeout from ever firing."""
    deadline = time.monotonic() + within_s
    name = "message"
    for line in response.iter_lines():
        assert time.monotonic() < deadline, f"the stream did not send what was expected within {within_s:g} s"
        if line.startswith("event:"):
            name = line[6:].strip()
        elif line.startswith("data:"):
            yield name, json.loads(line[5:])
            name = "message"


def blocks(table: dict) -> dict[str, dict]:
    return {b["id"]: b for b in table["blocks"]}


def test_the_table_is_what_the_bus_reports_outside_missions_and_outlives_a_restart(tmp_path):
    db = tmp_path / "tessera.db"
    zport = free_port()
    with serving(db, zport) as base:
        world = httpx.get(f"{base}/v1/world", timeout=10).json()
        start = blocks(world["table"])
        assert set(world) == {"layout", "worker_speed", "table"}
        assert list(start) == [b["id"] for b in world["layout"]["blocks"]], "every block, in the world's order"
        assert all(b["moved_by"] == "world" and b["cell"] is None and b["stock"] for b in start.values())
        layout_xy = {b["id"]: b["position_m"] for b in world["layout"]["blocks"]}
        assert all(b["position_m"][:2] == layout_xy[b["id"]] for b in start.values())

        with httpx.stream("GET", f"{base}/v1/world/events", timeout=30) as stream, observer(zport) as put:
            events = sse_events(stream, within_s=20)
            name, table = next(events)
            assert name == "table" and table == world["table"]
            # What the table must not take: junk, a pose that is not finite, a block the world does
            # not have, a pose of one block on another's key.
            put("tessera/world/blocks/b03/observer", b"{not json")
            put("tessera/world/blocks/b03/observer", block_pose("b03", (float("nan"), 0.0, 0.02)))
            put("tessera/world/blocks/b99/observer", block_pose("b99", on_cell(0, 0)))
            put("tessera/world/blocks/b05/observer", block_pose("b04", on_cell(0, 0)))
            # Two moves the table's sensing saw: b01 onto [2, 3]; b02 knocked over on [4, 4].
            put("tessera/world/blocks/b01/observer", block_pose("b01", on_cell(2, 3)))
            put("tessera/world/blocks/b02/observer", block_pose("b02", on_cell(4, 4), TILTED))
            moved = []
            for name, data in events:
                assert name == "pose", (name, data)
                moved.append(data)
                if {m["block"]["id"] for m in moved} >= {"b01", "b02"}:
                    break
        assert [m["block"]["id"] for m in moved] == ["b01", "b02"], "each move once, nothing else"
        versions = [m["version"] for m in moved]
        # Poses that come together go out with the version of the table that holds them both.
        assert versions == sorted(versions) and versions[0] > table["version"]
        b01, b02 = (m["block"] for m in moved)
        assert b01 == {**start["b01"], "position_m": list(on_cell(2, 3)), "moved_by": "observer", "cell": [2, 3],
                       "stock": None}
        assert b02["cell"] is None and b02["stock"] is None, "on its side it is on no cell"
        assert b02["quaternion_wxyz"] == list(TILTED)

        world = httpx.get(f"{base}/v1/world", timeout=10).json()
        now = blocks(world["table"])
        assert world["table"]["version"] == versions[-1]
        assert now["b01"] == b01 and now["b02"] == b02
        assert {k: v for k, v in now.items() if k not in ("b01", "b02")} == \
            {k: v for k, v in start.items() if k not in ("b01", "b02")}, "the refused poses changed nothing"
        assert world["layout"]["blocks"][0]["position_m"] == layout_xy["b01"], "the layout is still the configured world"

    stored = SQLiteStore(db).table_poses()
    assert set(stored) == {"b01", "b02"}
    assert (stored["b01"].moved_by, stored["b01"].mission_id) == ("observer", None)

    with serving(db, free_port()) as base:  # another router port: nothing on the bus says where the blocks are
        again = httpx.get(f"{base}/v1/world", timeout=10).json()["table"]
        assert blocks(again)["b01"] == b01 and blocks(again)["b02"] == b02
        assert again["version"] >= versions[-1], "the version goes on from where it was, never back"


def test_a_mission_moves_the_table_and_the_next_one_starts_from_it(tmp_path):
    zport = free_port()
    stop = threading.Event()
    with serving(tmp_path / "tessera.db", zport) as base:
        agents = [InstantAgent(ZenohBus(connect=f"tcp/127.0.0.1:{zport}"), a.id, a.kind) for a in WORLD.agents]
        for agent in agents:
            threading.Thread(target=agent.run, args=(stop,), daemon=True).start()
        try:
            deadline = time.monotonic() + 30
            while set(httpx.get(f"{base}/readyz", timeout=5).json().get("agents", [])) < {"r1", "h1"}:
                assert time.monotonic() < deadline, "the agents never showed up"
                time.sleep(0.2)
            before = httpx.get(f"{base}/v1/world", timeout=10).json()["table"]
            with httpx.stream("GET", f"{base}/v1/world/events", timeout=60) as stream:
                events = sse_events(stream)
                assert next(events)[0] == "table"
                r = httpx.post(f"{base}/v1/chat", json={"message": "Build the letter L within the grid"}, timeout=60).json()
                mission, target = r["mission_id"], {tuple(c) for c in r["plan"]["target_cells"]}
                assert httpx.post(f"{base}/v1/missions/{mission}/execute", timeout=10).status_code == 202
                streamed = {}
                for name, data in events:
                    if name == "pose" and data["block"]["cell"]:
                        streamed[data["block"]["id"]] = data["block"]
                    if {tuple(b["cell"]) for b in streamed.values()} >= target:
                        break
            deadline = time.monotonic() + 60
            while (view := httpx.get(f"{base}/v1/missions/{mission}", timeout=5).json())["status"] != "done":
                assert view["status"] in ("queued", "executing") and time.monotonic() < deadline, view["message"]
                time.sleep(0.1)
            table = httpx.get(f"{base}/v1/world", timeout=10).json()["table"]
            on_cells = {b["id"]: b for b in table["blocks"] if b["cell"]}
            assert {tuple(b["cell"]) for b in on_cells.values()} == target
            assert all(b["moved_by"] in ("r1", "h1") and b["stock"] is None for b in on_cells.values())
            assert {k: v for k, v in streamed.items()} == {k: on_cells[k] for k in streamed}
            assert table["version"] > before["version"]
            # The mission's own stream gives the poses of the blocks it moved, as the table has them.
            text = httpx.get(f"{base}/v1/missions/{mission}/events", timeout=30).text
            mission_poses = {json.loads(line[5:])["block_id"] for line in text.splitlines()
                             if line.startswith("data:") and '"block_pose"' in line}
            assert mission_poses == set(on_cells)
            # Planning the next mission moves nothing: the table is where the L left it.
            httpx.post(f"{base}/v1/chat", json={"message": "Build the letter T"}, timeout=60).raise_for_status()
            assert httpx.get(f"{base}/v1/world", timeout=10).json()["table"] == table
        finally:
            stop.set()
            for agent in agents:
                agent.bus.close()
    stored = SQLiteStore(tmp_path / "tessera.db").table_poses(mission)
    assert set(stored) == set(on_cells) and all(p.mission_id == mission for p in stored.values())


def test_the_world_stream_needs_the_token_like_the_rest(tmp_path):
    with serving(tmp_path / "tessera.db", free_port(), api_token="s3cret") as base:
        refused = httpx.get(f"{base}/v1/world/events", timeout=10)
        assert refused.status_code == 401 and refused.json()["error"]["kind"] == "unauthorized"
        assert httpx.get(f"{base}/v1/world", timeout=10).status_code == 401
        bad = httpx.get(f"{base}/v1/world/events?since=3", headers={"Authorization": "Bearer s3cret"}, timeout=10)
        assert bad.status_code == 422 and "unknown query parameter since" in bad.json()["error"]["message"]
        with httpx.stream("GET", f"{base}/v1/world/events", headers={"Authorization": "Bearer s3cret"},
                          timeout=10) as stream:
            assert stream.headers["content-type"].startswith("text/event-stream")
            assert next(sse_events(stream))[0] == "table"
