"""Driving the web console in a real browser: a `tessera serve --spawn-workers` on free loopback
ports, Debian's Chromium through Playwright (browsers are never downloaded), a page that refuses
every request leaving 127.0.0.1 and records every error it logs, the chat steps a user takes, a
raw Zenoh client for what outside clients send, and the label checks (size on screen, overlaps).

Shared by tests/test_console_browser.py and docs/screenshots.py (which writes docs/console-*.png).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import zenoh
from playwright.sync_api import Browser, Page, sync_playwright

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run"]
VIEWPORT = {"width": 1500, "height": 1000}
MISSION = "Build the letter L within the grid"
MISSION_RUN_MS = 180_000  # a whole mission on a loaded 2-core machine, with room to spare
MIN_LABEL_PX = 11         # every label of the table and the Gantt chart, on screen


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass(frozen=True)
class Served:
    base: str    # the HTTP API and the console
    db: Path
    zenoh_endpoint: str  # the service's own Zenoh router


@contextmanager
def serving(directory: Path, *, speed: str = "max", extra: tuple[str, ...] = ()) -> Iterator[Served]:
    """`tessera serve --spawn-workers` on free loopback ports, ready with both agents; stopped after,
    workers included. `speed`: the workers' real-time factor, or max (paced, the safety monitor runs
    beside them); `extra`: more arguments of `tessera serve` (a smaller world, say)."""
    db = directory / "tessera.db"
    port, zport = free_port(), free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "TESSERA_TIME_LIMIT_S": "5"}
    served = Served(f"http://127.0.0.1:{port}", db, f"tcp/127.0.0.1:{zport}")
    log = open(directory / "serve.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "planner_service.cli", "serve", "--spawn-workers", "--worker-speed", speed,
         "--host", "127.0.0.1", "--port", str(port), "--zenoh-listen", served.zenoh_endpoint, "--db", str(db), *extra],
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


@contextmanager
def chromium() -> Iterator[Browser]:
    assert Path(CHROMIUM).exists(), "Debian's Chromium is missing: `make setup` installs it (apt-get install chromium)"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            yield browser
        finally:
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
            if is_local(route.request.url):
                route.continue_()
            else:
                route.abort()

        page.route("**/*", local_only)

    def outside(self) -> list[str]:
        return [u for u in self.requests if not is_local(u)]


def is_local(url: str) -> bool:
    parts = urlsplit(url[5:] if url.startswith("blob:") else url)
    return parts.scheme == "data" or parts.hostname == "127.0.0.1"


@contextmanager
def console_page(browser: Browser, base: str) -> Iterator[Watched]:
    """The console in a new page; at the end, no request may have left 127.0.0.1 and no error logged."""
    page = browser.new_page(viewport=VIEWPORT)
    try:
        watched = Watched(page)
        page.goto(f"{base}/")
        yield watched
        assert watched.outside() == [], "requests left 127.0.0.1"
        assert watched.errors == [], f"the console logged errors: {watched.errors}"
    finally:
        page.close()


def wait_for(page: Page, expression: str, timeout: float) -> None:
    """Until `expression` is true in the page, `timeout` in ms. Polled from here through
    page.evaluate: the console's Content-Security-Policy has no 'unsafe-eval', and Playwright's own
    wait_for_function polls with an eval inside the page, which the policy refuses (as it should)."""
    deadline = time.monotonic() + timeout / 1000
    while not page.evaluate(expression):
        if time.monotonic() > deadline:
            raise AssertionError(f"not true within {timeout / 1000:g} s: {expression}")
        page.wait_for_timeout(100)


def count(page: Page, selector: str) -> int:
    return page.locator(selector).count()


def plan_the_L(page: Page, bars: int = 11) -> str:
    """Chat the L; its id once the Gantt shows its planned bars (11 on the default grid)."""
    page.fill("[data-testid=chat-input]", MISSION)
    page.click("[data-testid=chat-send]")
    wait_for(page, f"document.querySelectorAll('[data-testid=gantt-bar][data-kind=planned]').length === {bars}",
             timeout=60_000)
    return page.inner_text("[data-testid=mission-status]").split(":")[0]


def wait_until_done(page: Page) -> None:
    """Until the mission has ended (a failure is not waited out), which must be done."""
    ended = "/: (done|failed|cancelled)$/.test(document.querySelector('[data-testid=mission-status]').textContent)"
    wait_for(page, ended, timeout=MISSION_RUN_MS)
    assert page.inner_text("[data-testid=mission-status]").endswith(": done"), page.inner_text("#mission-message")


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


def intrude(endpoint: str, person: str, cell: tuple[int, int]) -> None:
    """A `sim_fault` of kind `intrude` on the simulation-only key: the simulated person reaches
    into `cell`, holds a moment and takes the hand back (agents/faults.py, docs/safety.md)."""
    put_raw(endpoint, f"tessera/sim/faults/{person}",
            {"schema_version": "6", "type": "sim_fault", "agent_id": person, "kind": "intrude", "cell": list(cell)})


def drop_next_grasp(endpoint: str, agent_id: str) -> None:
    """A `sim_fault` on `tessera/sim/faults/{agent}`, the documented simulation-only key: that
    agent's next grasp fails (the block slips back down)."""
    put_raw(endpoint, f"tessera/sim/faults/{agent_id}",
            {"schema_version": "2", "type": "sim_fault", "agent_id": agent_id, "kind": "drop", "factor": 1.0})


# --- labels: their size on screen, and that none covers another ------------------------------------

# Every text of the table and of the Gantt chart: its font size on screen (the computed size, in the
# SVG's user units, times the units' scale on screen) and its box. The trays and the grid's cells are
# boxes too, which no label may cover; bar labels sit inside their bars by design.
_LABELS = """() => {
  const box = (n) => { const r = n.getBoundingClientRect(); return {x: r.x, y: r.y, w: r.width, h: r.height}; };
  const labels = [...document.querySelectorAll("#grid text, #gantt text")].map((t) => ({
    what: `${t.closest("svg").id} '${t.textContent}'`, box: box(t),
    px: parseFloat(getComputedStyle(t).fontSize) * t.getScreenCTM().a}));
  const cells = [...document.querySelectorAll("#grid [data-testid=cell]")].map(box);
  const x0 = Math.min(...cells.map((c) => c.x)), y0 = Math.min(...cells.map((c) => c.y));
  const grid = {x: x0, y: y0, w: Math.max(...cells.map((c) => c.x + c.w)) - x0, h: Math.max(...cells.map((c) => c.y + c.h)) - y0};
  const trays = [...document.querySelectorAll("#grid rect.stock")].map((s, i) => ({what: `tray ${s.dataset.stockId || i}`, box: box(s)}));
  return {labels, obstacles: [{what: "the grid's cells", box: grid}, ...trays]};
}"""


def _overlap(a: dict, b: dict) -> bool:
    return a["x"] < b["x"] + b["w"] and b["x"] < a["x"] + a["w"] and a["y"] < b["y"] + b["h"] and b["y"] < a["y"] + a["h"]


def label_problems(page: Page) -> list[str]:
    """What is wrong with the labels now, in words: each too small on screen, each pair of label
    boxes that overlap, each label over a tray or the grid's cells. Empty when all is well."""
    found = page.evaluate(_LABELS)
    labels, obstacles = found["labels"], found["obstacles"]
    problems = [f"{label['what']} is {label['px']:.1f} px on screen" for label in labels
                if label["px"] < MIN_LABEL_PX - 1e-6]
    for i, a in enumerate(labels):
        problems += [f"{a['what']} overlaps {b['what']}" for b in labels[i + 1:] if _overlap(a["box"], b["box"])]
        if a["what"].startswith("grid"):
            problems += [f"{a['what']} overlaps {o['what']}" for o in obstacles if _overlap(a["box"], o["box"])]
    return problems


def labels_inside(page: Page, svg_id: str) -> list[str]:
    """The labels of this drawing that stick out of it (cut off at its edge)."""
    return page.evaluate("""(id) => {
      const svg = document.getElementById(id).getBoundingClientRect();
      return [...document.querySelectorAll(`#${id} text`)].filter((t) => {
        const r = t.getBoundingClientRect();
        return r.left < svg.left - 0.5 || r.right > svg.right + 0.5 || r.top < svg.top - 0.5 || r.bottom > svg.bottom + 0.5;
      }).map((t) => t.textContent);
    }""", svg_id)
