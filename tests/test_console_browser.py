"""The web console in a real browser: Playwright driving Debian's Chromium (installed by `make
setup`; browsers are never downloaded) against a real `tessera serve --spawn-workers` on loopback,
with workers flat out (console_driver.py). Every request the page makes is checked to stay on
127.0.0.1, and the page must log no error. A re-plan is a real repair: failed grasps injected
through the documented simulation-only key, on the service's own Zenoh router. The table outlives
the missions: a fresh page draws the built L where the service's table has it, a pose from the
table's sensing (a raw Zenoh client) is drawn live, and planning a second mission resets nothing.
Every label of the table and of the Gantt chart is at least 11 px on screen, inside its drawing,
and covers no other label, no tray and not the grid (console_driver.label_problems).

The screenshots in docs/ are written by `python docs/screenshots.py`, with the same helpers.
"""

from __future__ import annotations

import httpx
import pytest
from console_driver import (
    MISSION,
    Watched,
    chromium,
    console_page,
    count,
    drop_next_grasp,
    label_problems,
    labels_inside,
    plan_the_L,
    put_raw,
    serving,
    wait_for,
    wait_until_done,
)
from playwright.sync_api import Page

from planner_service import package_version


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    with serving(tmp_path_factory.mktemp("console")) as served:
        yield served


@pytest.fixture(scope="module")
def browser():
    with chromium() as browser:
        yield browser


@pytest.fixture(scope="module")
def console(service, browser):
    with console_page(browser, service.base) as watched:
        yield watched


def assert_labels_readable(page: Page) -> None:
    """At least 11 px on screen, none over another label, a tray or the grid, none cut off."""
    assert label_problems(page) == []
    assert labels_inside(page, "grid") == [] and labels_inside(page, "gantt") == [], "a label is cut off at an edge"


def test_the_console_shows_both_agents_alive(console):
    page = console.page
    page.wait_for_selector('[data-testid=agent][data-agent-id=r1][data-alive=true]', timeout=20_000)
    page.wait_for_selector('[data-testid=agent][data-agent-id=h1][data-alive=true]', timeout=20_000)
    assert count(page, "[data-testid=agents] [data-testid=agent]") == 2
    assert count(page, "[data-testid=grid] [data-testid=cell]") == 64
    assert count(page, '[data-testid=cell][data-target=true]') == 0, "no mission yet, no target"
    assert_labels_readable(page)  # the trays beside the grid leave every row number readable
    assert page.inner_text("[data-testid=version]") == f"v{package_version()}"
    icon = page.eval_on_selector("link[rel=icon]", "l => l.href")
    assert httpx.get(icon, timeout=10).headers["content-type"].startswith("image/svg+xml")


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
    assert_labels_readable(page)


def test_execute_fills_the_grid_to_11_of_11_and_the_mission_ends_done(console):
    page = console.page
    page.click("[data-testid=execute]")
    wait_until_done(page)
    wait_for(page, "document.querySelectorAll('[data-testid=cell][data-target=true]:not([data-block=\"\"])').length === 11",
             timeout=10_000)
    assert count(page, '[data-testid=cell][data-target=false]:not([data-block=""])') == 0, "no block off the letter"
    blocks = [c.get_attribute("data-block") for c in page.locator('[data-testid=cell][data-target=true]').all()]
    assert len(set(blocks)) == 11, "each target cell holds its own block"
    wait_for(page, "document.querySelectorAll('[data-testid=gantt-bar][data-kind=actual]').length === 11",
             timeout=10_000)
    assert count(page, "#event-log li") >= 3 * 11 + 1
    assert_labels_readable(page)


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
    wait_for(page, f"Number(document.querySelector('[data-testid=grid]').dataset.tableVersion) >= {table['version']}",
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


def test_a_block_moved_by_the_tables_sensing_is_drawn_live_and_on_a_fresh_page(service, console, browser):
    page = console.page  # open since the L was built: it follows the table, no mission runs now
    world = httpx.get(f"{service.base}/v1/world", timeout=10).json()
    table, g = world["table"], world["layout"]
    block = next(b for b in table["blocks"] if b["stock"])
    x = g["origin_m"][0] + (6 - (g["cols"] - 1) / 2) * g["cell_pitch_m"]  # the centre of cell [6, 1], off the L
    y = g["origin_m"][1] + ((g["rows"] - 1) / 2 - 1) * g["cell_pitch_m"]
    put_raw(service.zenoh_endpoint, f"tessera/world/blocks/{block['id']}/observer",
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
    wait_for(page, "document.querySelector('[data-testid=mission-status]').textContent.endsWith(': planned')",
             timeout=60_000)
    page.wait_for_timeout(500)  # the new mission's stream has opened and sent what it had
    assert_drawn_as(page, table)
    assert count(page, '[data-testid=cell][data-target=true]') > 0, "the T's cells are marked"


def attr(page: Page, selector: str, name: str) -> list[str]:
    return [node.get_attribute(name) for node in page.locator(selector).all()]


def test_two_failed_grasps_are_repaired_and_the_console_draws_both_replans(browser, tmp_path):
    # Its own service: the first one's table holds the built L already, where another L has nothing
    # to do. The first grasps of r1 and of h1 fail (the block slips back down): two repairs close
    # together; the planner retries each task under a new id; the console draws it all from the API
    # and the event stream, with the two markers' labels apart.
    with serving(tmp_path) as served, console_page(browser, served.base) as console:
        page = console.page
        for agent in ("r1", "h1"):
            page.wait_for_selector(f'[data-testid=agent][data-agent-id={agent}][data-alive=true]', timeout=20_000)
        mission = plan_the_L(page)
        for agent in ("r1", "h1"):
            drop_next_grasp(served.zenoh_endpoint, agent)
        page.click("[data-testid=execute]")
        wait_until_done(page)
        wait_for(page, "document.querySelectorAll('[data-testid=replans] [data-testid=replan]"
                 "[data-reason=task_failed]').length >= 2", timeout=20_000)
        view = httpx.get(f"{served.base}/v1/missions/{mission}", timeout=10).json()
        assert view["status"] == "done" and view["progress"]["done"] == view["progress"]["total"] == 11, view["message"]
        assert [r["reason"] for r in view["replans"]][:2] == ["task_failed", "task_failed"], view["replans"]

        # The missions panel: one line per repair, with its reason, decision and makespans.
        lines = page.locator("[data-testid=replans] [data-testid=replan]")
        assert lines.count() == len(view["replans"])
        for i, repair in enumerate(view["replans"]):
            line = lines.nth(i).inner_text()
            assert f"{repair['reason']} → {repair['decision']}" in line and "makespan" in line and repair["detail"] in line

        # The Gantt: a marker per repair, the plan in force, each failed task's retry.
        assert attr(page, "[data-testid=gantt-replan]", "data-reason") == [r["reason"] for r in view["replans"]]
        assert attr(page, "[data-testid=gantt-replan]", "data-decision") == [r["decision"] for r in view["replans"]]
        in_force = {(t["task_id"], t["agent_id"]) for t in view["tasks"] if t["status"] != "cancelled"}
        bars = page.locator("[data-testid=gantt-bar][data-kind=planned]").all()
        assert {(b.get_attribute("data-task-id"), b.get_attribute("data-agent-id")) for b in bars} == in_force
        failed = attr(page, "[data-testid=gantt-bar][data-kind=actual][data-result=failed]", "data-task-id")
        assert len(failed) == 2 and not any("." in f for f in failed), "each failed attempt is its task's first"
        for task_id in failed:
            retried = page.locator(f'[data-testid=gantt-bar][data-kind=actual][data-task-id="{task_id}.2"]')
            assert retried.count() == 1 and retried.get_attribute("data-result") == "done"
            task = next(t for t in view["tasks"] if t["task_id"] == task_id)
            assert task["attempt"] == 2 and task["status"] == "done"
            planned_bar = page.locator(f'[data-testid=gantt-bar][data-kind=planned][data-task-id="{task_id}"]')
            assert planned_bar.get_attribute("data-attempt") == "2"
            assert page.locator(f'#gantt .superseded[data-task-id="{task_id}"]').count() == 1, \
                ("the failed task's first planned bar, moved by the repair, is drawn dashed", task, view["replans"])
        done = sum(t["status"] == "done" for t in view["tasks"])
        assert count(page, "[data-testid=gantt-bar][data-kind=actual][data-result=done]") == done >= 11

        # The two markers are close: on one line, their labels would overlap. They do not.
        marks = page.eval_on_selector_all("#gantt [data-testid=gantt-replan] line", "ls => ls.map(l => Number(l.getAttribute('x1')))")
        widths = page.eval_on_selector_all("#gantt .replan-label", "ts => ts.map(t => t.getComputedTextLength())")
        assert abs(marks[1] - marks[0]) < widths[0], (marks, widths)
        assert_labels_readable(page)

        # The table: the L built all the same.
        assert "11/11" in page.inner_text("#grid-count")
        assert count(page, '[data-testid=cell][data-target=true]:not([data-block=""])') == 11
        assert count(page, '[data-testid=cell][data-target=false]:not([data-block=""])') == 0
        assert page.locator("#event-log li[data-kind=plan_update]").first.inner_text().startswith("re-plan 1: task_failed")


def test_cancel_stops_a_planned_mission(console):
    page = console.page
    page.fill("[data-testid=chat-input]", "Build the letter T")
    page.click("[data-testid=chat-send]")
    wait_for(page, "document.querySelector('[data-testid=mission-status]').textContent.includes('planned')",
             timeout=30_000)
    page.click("[data-testid=cancel]")
    wait_for(page, "document.querySelector('[data-testid=mission-status]').textContent.includes('cancelled')",
             timeout=10_000)
    # The status text and the buttons are drawn from one update, but not in one frame: wait for both.
    wait_for(page, "document.querySelector('[data-testid=execute]').disabled", timeout=10_000)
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
