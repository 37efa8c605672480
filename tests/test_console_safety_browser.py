"""Run-time safety in the web console (issue 25, docs/safety.md), in a real browser: Playwright
driving Debian's Chromium against a real `tessera serve --spawn-workers --worker-speed 2`, which
starts the safety monitor beside the MuJoCo workers on its own Zenoh router (console_driver.py).
The simulated person reaches into the arm's next cell as soon as the arm starts its first
(a raw `sim_fault` on the simulation-only key): the console shows the arm slowed and stopped,
beside the arm while it is and in the event log, and the stop lifted; the test then cancels the
mission (what the paced L would take to the end, some 60 s more, shows nothing more of safety:
the whole mission's figures are `bench safety`'s) and the monitor's figures over what ran come
with no violation. About 35 s in all, against 98 to 123 s for the whole mission."""

from __future__ import annotations

import httpx
import pytest
from console_driver import chromium, console_page, count, intrude, plan_the_L, serving, wait_for
from test_service_api import sse

# The person reaches in as the arm starts its first cell, and the monitor must see it in time: wall
# time, on a machine that runs no other test beside it (`make test`'s serial pass).
pytestmark = pytest.mark.exclusive

# The event log has r1 slowed, stopped for h1, and a mode other than stop after that stop.
LIFTED = """(() => {
  const modes = [...document.querySelectorAll('#event-log li[data-kind=safety]')].map(l => [l.dataset.mode, l.textContent]);
  const stop = modes.findIndex(([m, t]) => m === 'stop' && t.startsWith('r1 PROTECTIVE STOP (h1 '));
  return stop >= 0 && modes.slice(stop).some(([m]) => m !== 'stop') && modes.some(([m]) => m === 'reduced');
})()"""


def test_an_intrusion_shows_the_arm_slowing_and_stopping_and_no_violation(tmp_path):
    with serving(tmp_path, speed="2") as served, chromium() as browser, console_page(browser, served.base) as console:
        page = console.page
        for agent in ("r1", "h1"):
            page.wait_for_selector(f"[data-testid=agent][data-agent-id={agent}][data-alive=true]", timeout=20_000)
        mission = plan_the_L(page)
        view = httpx.get(f"{served.base}/v1/missions/{mission}", timeout=10).json()
        arm_cells = [t["cell"] for t in sorted(view["tasks"], key=lambda t: t["planned_start_s"]) if t["agent_id"] == "r1" and t["cell"]]
        assert arm_cells, view["tasks"]
        page.click("[data-testid=execute]")
        # While the arm works its first cell, the person reaches for its next one.
        wait_for(
            page, "[...document.querySelectorAll('#event-log li[data-kind=task]')].some(l => l.textContent.startsWith('r1 started'))", timeout=30_000
        )
        intrude(served.zenoh_endpoint, "h1", tuple(arm_cells[min(1, len(arm_cells) - 1)]))
        # Beside the arm, while it is held or slowed: its mode, the person and the separation.
        wait_for(page, "document.querySelector('[data-testid=agent][data-agent-id=r1] [data-testid=safety-mode]') !== null", timeout=30_000)
        badge = page.inner_text("[data-testid=agent][data-agent-id=r1] [data-testid=safety-mode]")
        assert badge.startswith(("PROTECTIVE STOP (h1 ", "slowed to ")) and " m away; protective distance at its speed then " in badge, badge
        page.screenshot(path=str(tmp_path / "console-safety-running.png"), full_page=True)
        # The arm slowed and stopped for h1 in the event log, and the stop lifted after: then enough is seen.
        wait_for(page, LIFTED, timeout=60_000)
        page.click("[data-testid=cancel]")
        ended = "/: (done|failed|cancelled)$/.test(document.querySelector('[data-testid=mission-status]').textContent)"
        wait_for(page, ended, timeout=30_000)
        assert page.inner_text("[data-testid=mission-status]").endswith((": cancelled", ": done")), page.inner_text("#mission-message")
        wait_for(page, "document.querySelector('#event-log li[data-kind=safety_summary]') !== null", timeout=10_000)
        page.screenshot(path=str(tmp_path / "console-safety-done.png"), full_page=True)
        assert count(page, "[data-testid=safety-mode]") == 0, "beside the arm while the mission runs only"

        modes = [(li.get_attribute("data-mode"), li.inner_text()) for li in page.locator("#event-log li[data-kind=safety]").all()]
        assert any(m == "stop" and text.startswith("r1 PROTECTIVE STOP (h1 ") for m, text in modes), modes
        assert any(m == "reduced" and text.startswith("r1 slowed to ") for m, text in modes), modes
        first_stop = next(i for i, (m, _) in enumerate(modes) if m == "stop")
        assert any(m != "stop" for m, _ in modes[first_stop:]), "the stop is lifted when the person has left"
        # The monitor's figures over the mission, after its events: no violation.
        summary = page.locator("#event-log li[data-kind=safety_summary]")
        assert summary.count() == 1 and summary.get_attribute("data-violation") == "false"
        text = summary.inner_text()
        assert text.startswith("safety: no violation · ") and "protective stop(s)" in text and "slowed " in text, text
        assert count(page, "#event-log li[data-kind=rule_violation]") == 0, "the trace monitors found no rule broken"
        (logged,) = [e for e in sse(httpx.get(f"{served.base}/v1/missions/{mission}/events", timeout=30).text) if e[0] == "safety_summary"]
        data = logged[1]
        assert data["violations_s"] == 0.0 and data["stops"] >= 1 and data["counted_from"] == "mission", data
