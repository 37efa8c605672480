"""Issue 23, finding 7's smaller items: the console had no Content-Security-Policy or frame options,
and /readyz says ready or not and lists agent ids only to the token's holders. (That the console
still works under its policy is tests/test_console_browser.py's: Chromium reports any violation as
a console error, which fails it.)"""

from __future__ import annotations

from fastapi.testclient import TestClient
from test_service_hardening import client_for

from agents.bus import InMemoryBus
from agents.protocol import Keys
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.service.headers import CONSOLE_CSP
from planner_service.settings import Settings


def test_the_console_has_a_strict_policy_and_nothing_may_frame_the_service(tmp_path):
    with client_for(tmp_path) as client:
        page = client.get("/")
        assert page.status_code == 200 and page.headers["content-security-policy"] == CONSOLE_CSP
        for directive in ("default-src 'none'", "script-src 'self'", "style-src 'self'", "connect-src 'self'",
                          "frame-ancestors 'none'"):
            assert directive in CONSOLE_CSP
        assert "unsafe-inline" not in CONSOLE_CSP and "<script>" not in page.text, "no inline script to allow"
        for path in ("/", "/console/console.js", "/console/console.css", "/v1/missions", "/healthz", "/docs",
                     "/no-such-page"):
            r = client.get(path)
            assert r.headers["x-frame-options"] == "DENY", path
            assert r.headers["x-content-type-options"] == "nosniff", path
            assert "frame-ancestors 'none'" in r.headers["content-security-policy"], path


def test_readyz_says_ready_and_names_agents_only_to_the_tokens_holders(tmp_path):
    hub = InMemoryBus.Hub()
    settings = Settings(db_path=tmp_path / "t.db", time_limit_s=5, api_token="tok")
    with TestClient(create_app(settings, bus=InMemoryBus(hub), world=default_world())) as client:
        agent = InMemoryBus(hub)
        agent.declare_token(Keys.alive("r1"))
        anonymous = client.get("/readyz")
        assert anonymous.status_code == 200 and anonymous.json() == {"status": "ready", "agents_alive": 1}
        holder = client.get("/readyz", headers={"Authorization": "Bearer tok"}).json()
        assert holder == {"status": "ready", "agents_alive": 1, "agents": ["r1"]}
        assert client.get("/readyz", headers={"Authorization": "Bearer wrong"}).json().get("agents") is None
