"""The web console in a real browser: Playwright driving Debian's Chromium (installed by `make
setup`; browsers are never downloaded) against a real `tessera serve --spawn-workers` on loopback,
with workers flat out. Every request the page makes is checked to stay on 127.0.0.1, and the page
must log no error. A re-plan is a real repair: a failed grasp injected through the documented
simulation-only key, on the service's own Zenoh router. The table outlives the missions: a fresh
page draws the built L where the service's table has it, a pose from the table's sensing (a raw
Zenoh client) is drawn live, and planning a second mission resets nothing.

TESSERA_SCREENSHOTS=docs pytest tests/test_console_browser.py  also writes docs/console-*.png (workers at
speed 4 then).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import pytest
import zenoh
from conftest import ROOT
from playwright.sync_api import Page, sync_playwright

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]
MISSION = "Build the letter L within the grid"
SHOTS = os.environ.get("TESSERA_SCREENSHOTS")
SPEED = "4" if SHOTS else "max"  # screenshots at a speed where the actual bars have a length worth seeing
MISSION_RUN_MS = 180_000  # a whole mission on a loaded 2-core machine, with room to spare


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass(frozen=True)
class Served:
    base: str    # the HTTP API and the console
    db: Path
    zenoh_endpoint: str  # the service's own Zenoh router


@contextmanager
def serving(directory: Path) -> Iterator[Served]:
    """`tessera serve --spawn-workers` on free loopback ports, ready with both agents; stopped after,
    workers included."""
    db = directory / "tessera.db"
    port, zport = free_port(), free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "TESSERA_TIME_LIMIT_S": "5"}
    served = Served(f"http://127.0.0.1:{port}", db, f"tcp/127.0.0.1:{zport}")
    log = open(directory / "serve.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "planner_service.cli", "serve", "--spawn-workers", "--worker-speed", SPEED,
         "--host", "127.0.0.1", "--port", str(port), "--zenoh-listen", served.zenoh_endpoint, "--db", str(db)],
        env=env, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 90
        while True:
            assert proc.poll() is None, (directory / "serve.log").read_text()
            try:
                ready = httpx.get(f"{served.base}/readyz", timeout=2)
                if ready.status_code == 200 and {"h1", "r1"} <= set(ready.json()["agents"]):
                    break
            except httpx.HTTPError:
                pass
            assert time.monotonic() < deadline, "the service never became ready with its agents"
            time.sleep(0.3)
        yield served
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
        subprocess.run([sys.executable, "-m", "planner_service.cli", "stop-workers", "--db", str(db)], env=env,
                       cwd=ROOT, capture_output=True, timeout=30)
        log.close()


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    with serving(tmp_path_factory.mktemp("console")) as served:
        yield served


@pytest.fixture(scope="module")
def browser():
    assert Path(CHROMIUM).exists(), "Debian's Chromium is missing: `make setup` installs it (apt-get install chromium)"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield browser
        browser.close()


class Watched:
    """A page, with every request it made and every error it logged."""

    def __init__(self, page: Page):
        self.page, self.requests, self.errors = page, [], []
        page.on("request", lambda r: self.requests.append(r.url))
        # With the URL it is about: "Failed to load resource" alone does not say which.
        page.on("console", lambda m: self.errors.append(f"{m.text} ({m.location.get('url', '')})")
                if m.type == "error" else None)
        page.on("pageerror", lambda e: self.errors.append(str(e)))

        def local_only(route):
            # Refused, not just counted: the page must work without anything from elsewhere.
            if _is_local(route.request.url):
                route.continue_()
            else:
                route.abort()

        page.route("**/*", local_only)

    def outside(self) -> list[str]:
        return [u for u in self.requests if not _is_local(u)]


def _is_local(url: str) -> bool:
    parts = urlsplit(url[5:] if url.startswith("blob:") else url)
    return parts.scheme == "data" or parts.hostname == "127.0.0.1"


@contextmanager
def console_page(browser, base: str) -> Iterator[Watched]:
    """The console in a new page; at the end, no request may have left 127.0.0.1 and no error logged."""
    page = browser.new_page(viewport={"width": 1500, "height": 1000})
    try:
        watched = Watched(page)
        page.goto(f"{base}/")
        yield watched
        assert watched.outside() == [], "requests left 127.0.0.1"
        assert watched.errors == [], "the console logged errors"
    finally:
        page.close()


@pytest.fixture(scope="module")
def console(service, browser):
    with console_page(browser, service.base) as watched:
        yield watched


def count(page: Page, selector: str) -> int:
    return page.locator(selector).count()


def test_the_console_shows_both_agents_alive(console):
    page = console.page
    page.wait_for_selector('[data-testid=agent][data-agent-id=r1][data-alive=true]', timeout=20_000)
    page.wait_for_selector('[data-testid=agent][data-agent-id=h1][data-alive=true]', timeout=20_000)
    assert count(page, "[data-testid=agents] [data-testid=agent]") == 2
    assert count(page, "[data-testid=grid] [data-testid=cell]") == 64
    assert count(page, '[data-testid=cell][data-target=true]') == 0, "no mission yet, no target"


def plan_the_L(page: Page) -> str:
    """Chat the L; its id once the Gantt shows its 11 planned bars."""
    page.fill("[data-testid=chat-input]", MISSION)
    page.click("[data-testid=chat-send]")
    page.wait_for_function("document.querySelectorAll('[data-testid=gantt-bar][data-kind=planned]').length === 11",
                           timeout=60_000)
    return page.inner_text("[data-testid=mission-status]").split(":")[0]


def wait_until_done(page: Page) -> None:
    """Until the mission has ended (a failure is not waited out), which must be done."""
    ended = "/: (done|failed|cancelled)$/.test(document.querySelector('[data-testid=mission-status]').textContent)"
    page.wait_for_function(ended, timeout=MISSION_RUN_MS)
    assert page.inner_text("[data-testid=mission-status]").endswith(": done"), page.inner_text("#mission-message")


def test_a_chat_plans_the_L_with_11_target_cells_and_11_planned_bars(console):
    page = console.page
    plan_the_L(page)
    messages = page.locator("[data-testid=chat-log] [data-testid=chat-message]")
    assert messages.count() == 2 and messages.nth(0).inner_text() == MISSION
    assert messages.nth(1).inner_text().startswith("I'll build the letter L")
    assert count(page, '[data-testid=cell][data-target=true]') == 11
    targets = {(int(c.get_attribute("data-col")), int(c.get_attribute("data-row")))
               for c in page.locator('[data-testid=cell][data-target=true]').all()}
    assert targets == {(1, r) for r in range(7)} | {(c, 6) for c in range(1, 6)}
    assert "planned" in page.inner_text("[data-testid=mission-status]")
    bars = page.locator('[data-testid=gantt-bar][data-kind=planned]').all()
    assert {b.get_attribute("data-agent-id") for b in bars} == {"r1", "h1"}
    assert len({b.get_attribute("data-task-id") for b in bars}) == 11
    assert count(page, '[data-testid=gantt-bar][data-kind=actual]') == 0
    assert count(page, '[data-testid=cell][data-target=true]:not([data-block=""])') == 0
    if SHOTS:
        page.screenshot(path=str(Path(SHOTS) / "console-planned.png"), full_page=True)


def test_execute_fills_the_grid_to_11_of_11_and_the_mission_ends_done(console):
    page = console.page
    page.click("[data-testid=execute]")
    wait_until_done(page)
    page.wait_for_function(
        "document.querySelectorAll('[data-testid=cell][data-target=true]:not([data-block=\"\"])').length === 11",
        timeout=10_000)
    assert count(page, '[data-testid=cell][data-target=false]:not([data-block=""])') == 0, "no block off the letter"
    blocks = [c.get_attribute("data-block") for c in page.locator('[data-testid=cell][data-target=true]').all()]
    assert len(set(blocks)) == 11, "each target cell holds its own block"
    page.wait_for_function("document.querySelectorAll('[data-testid=gantt-bar][data-kind=actual]').length === 11",
                           timeout=10_000)
    assert count(page, "#event-log li") >= 3 * 11 + 1
    if SHOTS:
        page.screenshot(path=str(Path(SHOTS) / "console-done.png"), full_page=True)


def put_raw(endpoint: str, key: str, message: dict) -> None:
    """One message, as docs/protocol.md has outside clients send it: a raw Zenoh client session on
    the service's loopback router (no Tessera code). The put waits until a subscriber is matched:
    sent before, it would reach nobody."""
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(conf) as session:
        publisher = session.declare_publisher(key)
        try:
            deadline = time.monotonic() + 60
            while not publisher.matching_status.matching:
                assert time.monotonic() < deadline, f"nobody subscribes to {key}"
                time.sleep(0.05)
            publisher.put(json.dumps(message))
            time.sleep(0.5)  # let the put leave before the session closes
        finally:
            publisher.undeclare()


def send_sim_fault(endpoint: str, fault: dict) -> None:
    """One `sim_fault` on `tessera/sim/faults/{agent}`, the documented simulation-only key."""
    put_raw(endpoint, f"tessera/sim/faults/{fault['agent_id']}", fault)


# --- the table outlives missions: a fresh page, a pose from the table's sensing, a second mission ---

L_CELLS = {(1, r) for r in range(7)} | {(c, 6) for c in range(1, 6)}
DRAWN = """els => els.map(e => ({id: e.dataset.blockId, x_m: Number(e.dataset.xM), y_m: Number(e.dataset.yM),
  cell: e.dataset.cell, stock: e.dataset.stock,
  cx_mm: Number(e.getAttribute("x")) + Number(e.getAttribute("width")) / 2,
  cy_mm: Number(e.getAttribute("y")) + Number(e.getAttribute("height")) / 2}))"""


def drawn_blocks(page: Page) -> dict[str, dict]:
    """Each block as the page drew it: its rect's centre (SVG millimetres, y pointing down) and data."""
    return {b["id"]: b for b in page.eval_on_selector_all("[data-testid=grid] [data-testid=block]", DRAWN)}


def world_table(base: str) -> dict:
    return httpx.get(f"{base}/v1/world", timeout=10).json()["table"]


def assert_drawn_as(page: Page, table: dict) -> None:
    """Every block drawn where the service's table has it, on the cell (or in the stock) it says."""
    page.wait_for_function(f"Number(document.querySelector('[data-testid=grid]').dataset.tableVersion) >= {table['version']}",
                           timeout=10_000)
    drawn = drawn_blocks(page)
    assert set(drawn) == {b["id"] for b in table["blocks"]}
    for b in table["blocks"]:
        x, y = b["position_m"][:2]
        d = drawn[b["id"]]
        assert (d["x_m"], d["y_m"]) == pytest.approx((x, y), abs=1e-9), b
        assert (d["cx_mm"], d["cy_mm"]) == pytest.approx((x * 1000, -y * 1000), abs=1e-6), b
        assert d["cell"] == (",".join(map(str, b["cell"])) if b["cell"] else "") and d["stock"] == (b["stock"] or "")
    held = {(int(c.get_attribute("data-col")), int(c.get_attribute("data-row")))
            for c in page.locator('[data-testid=cell]:not([data-block=""])').all()}
    assert held == {tuple(b["cell"]) for b in table["blocks"] if b["cell"]}


def test_a_fresh_page_draws_the_built_L_where_the_table_has_it_not_in_the_stocks(service, browser):
    table = world_table(service.base)
    on_cells = {b["id"]: tuple(b["cell"]) for b in table["blocks"] if b["cell"]}
    assert set(on_cells.values()) == L_CELLS, "the first mission built the L"
    start = {b["id"]: b["position_m"] for b in httpx.get(f"{service.base}/v1/world", timeout=10).json()["layout"]["blocks"]}
    with console_page(browser, service.base) as fresh:
        page = fresh.page
        page.wait_for_selector("body[data-ready=true]", timeout=20_000)
        assert_drawn_as(page, table)
        drawn = drawn_blocks(page)
        assert all((drawn[b]["x_m"], drawn[b]["y_m"]) != tuple(start[b]) for b in on_cells), "none where it started"
        assert sum(bool(d["stock"]) for d in drawn.values()) == len(drawn) - 11
        if SHOTS:
            page.screenshot(path=str(Path(SHOTS) / "console-table.png"), full_page=True)


def test_a_block_moved_by_the_tables_sensing_is_drawn_live_and_on_a_fresh_page(service, console, browser):
    page = console.page  # open since the L was built: it follows the table, no mission runs now
    world = httpx.get(f"{service.base}/v1/world", timeout=10).json()
    table, g = world["table"], world["layout"]
    block = next(b for b in table["blocks"] if b["stock"])
    x = g["origin_m"][0] + (6 - (g["cols"] - 1) / 2) * g["cell_pitch_m"]  # the centre of cell [6, 1], off the L
    y = g["origin_m"][1] + ((g["rows"] - 1) / 2 - 1) * g["cell_pitch_m"]
    put_raw(service.zenoh_endpoint, f"tessera/world/blocks/{block['id']}",
            {"schema_version": "2", "type": "block_pose", "block_id": block["id"], "position_m": [x, y, 0.02],
             "quaternion_wxyz": [1.0, 0.0, 0.0, 0.0], "moved_by": "observer"})
    page.wait_for_selector(f'[data-testid=block][data-block-id="{block["id"]}"][data-cell="6,1"]', timeout=10_000)
    moved = world_table(service.base)
    assert moved["version"] > table["version"]
    assert next(b for b in moved["blocks"] if b["id"] == block["id"])["moved_by"] == "observer"
    assert_drawn_as(page, moved)
    with console_page(browser, service.base) as fresh:
        fresh.page.wait_for_selector("body[data-ready=true]", timeout=20_000)
        assert_drawn_as(fresh.page, moved)


def test_planning_a_second_mission_leaves_the_table_drawn_as_it_stands(service, console):
    page = console.page
    table = world_table(service.base)
    page.fill("[data-testid=chat-input]", "Build the letter T")
    page.click("[data-testid=chat-send]")
    page.wait_for_function("document.querySelector('[data-testid=mission-status]').textContent.endsWith(': planned')",
                           timeout=60_000)
    page.wait_for_timeout(500)  # the new mission's stream has opened and sent what it had
    assert_drawn_as(page, table)
    assert count(page, '[data-testid=cell][data-target=true]') > 0, "the T's cells are marked"


def attr(page: Page, selector: str, name: str) -> list[str]:
    return [node.get_attribute(name) for node in page.locator(selector).all()]


def test_a_failed_grasp_is_repaired_and_the_console_draws_the_replan(browser, tmp_path):
    # Its own service: the first one's table holds the built L already, where another L has nothing
    # to do. r1's next grasp fails (the block slips back down); the planner repairs the plan and
    # retries the task under a new id; the console draws it all from the API and the event stream.
    with serving(tmp_path) as served, console_page(browser, served.base) as console:
        page = console.page
        page.wait_for_selector('[data-testid=agent][data-agent-id=r1][data-alive=true]', timeout=20_000)
        mission = plan_the_L(page)
        send_sim_fault(served.zenoh_endpoint, {"schema_version": "2", "type": "sim_fault", "agent_id": "r1", "kind": "drop",
                                      "factor": 1.0})
        page.click("[data-testid=execute]")
        wait_until_done(page)
        page.wait_for_selector("[data-testid=replans] [data-testid=replan][data-reason=task_failed]", timeout=20_000)
        view = httpx.get(f"{served.base}/v1/missions/{mission}", timeout=10).json()
        assert view["status"] == "done" and view["progress"]["done"] == view["progress"]["total"] == 11, view["message"]
        first = view["replans"][0]
        assert first["reason"] == "task_failed", view["replans"]

        # The missions panel: one line per repair, with its reason, decision and makespans.
        lines = page.locator("[data-testid=replans] [data-testid=replan]")
        assert lines.count() == len(view["replans"])
        line = lines.nth(0).inner_text()
        assert f"task_failed → {first['decision']}" in line and "makespan" in line and first["detail"] in line

        # The Gantt: a marker per repair, the plan in force, the retried task's actual bar.
        assert attr(page, "[data-testid=gantt-replan]", "data-reason") == [r["reason"] for r in view["replans"]]
        assert attr(page, "[data-testid=gantt-replan]", "data-decision") == [r["decision"] for r in view["replans"]]
        in_force = {(t["task_id"], t["agent_id"]) for t in view["tasks"] if t["status"] != "cancelled"}
        bars = page.locator("[data-testid=gantt-bar][data-kind=planned]").all()
        assert {(b.get_attribute("data-task-id"), b.get_attribute("data-agent-id")) for b in bars} == in_force
        failed = attr(page, "[data-testid=gantt-bar][data-kind=actual][data-result=failed]", "data-task-id")
        assert len(failed) == 1 and "." not in failed[0], "the failed attempt is the task's first"
        retried = page.locator(f'[data-testid=gantt-bar][data-kind=actual][data-task-id="{failed[0]}.2"]')
        assert retried.count() == 1 and retried.get_attribute("data-result") == "done"
        task = next(t for t in view["tasks"] if t["task_id"] == failed[0])
        assert task["attempt"] == 2 and task["status"] == "done"
        planned_bar = page.locator(f'[data-testid=gantt-bar][data-kind=planned][data-task-id="{failed[0]}"]')
        assert planned_bar.get_attribute("data-attempt") == "2"
        first_bar = next(a for a in view["schedule"]["assignments"] if a["task_id"] == failed[0])
        assert page.locator(f'#gantt .superseded[data-task-id="{failed[0]}"]').count() == 1, \
            ("the failed task's first planned bar, moved by the repair, is drawn dashed", first_bar, task, view["replans"])
        done = sum(t["status"] == "done" for t in view["tasks"])
        assert count(page, "[data-testid=gantt-bar][data-kind=actual][data-result=done]") == done >= 11

        # The table: the L built all the same.
        assert "11/11" in page.inner_text("#grid-count")
        assert count(page, '[data-testid=cell][data-target=true]:not([data-block=""])') == 11
        assert count(page, '[data-testid=cell][data-target=false]:not([data-block=""])') == 0
        assert page.locator("#event-log li[data-kind=plan_update]").first.inner_text().startswith("re-plan 1: task_failed")
        if SHOTS:
            page.screenshot(path=str(Path(SHOTS) / "console-replan.png"), full_page=True)


def test_cancel_stops_a_planned_mission(console):
    page = console.page
    page.fill("[data-testid=chat-input]", "Build the letter T")
    page.click("[data-testid=chat-send]")
    page.wait_for_function("document.querySelector('[data-testid=mission-status]').textContent.includes('planned')",
                           timeout=30_000)
    page.click("[data-testid=cancel]")
    page.wait_for_function("document.querySelector('[data-testid=mission-status]').textContent.includes('cancelled')",
                           timeout=10_000)
    assert page.locator("[data-testid=execute]").is_disabled()


def test_the_api_docs_render_offline(service, browser):
    base = service.base
    page = browser.new_page()
    watched = Watched(page)
    page.goto(f"{base}/docs")
    page.wait_for_selector(".opblock", timeout=30_000)
    assert page.locator(".opblock").count() >= 10
    assert "/v1/chat" in page.inner_text("body")
    page.goto(f"{base}/redoc")
    page.wait_for_selector("[data-section-id]", timeout=30_000)
    assert "/v1/missions" in page.inner_text("body")
    assert watched.outside() == [] and watched.errors == [], watched.errors
    page.close()
