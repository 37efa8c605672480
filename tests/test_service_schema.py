"""The HTTP API against its own OpenAPI schema, with schemathesis: generated requests (a bounded
number per operation) must never get a 5xx, and every answer must be one the schema documents:
its status code, its body's schema, its content type, and `Allow` on a 405."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
import schemathesis
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error

from agents.bus import InMemoryBus
from planner_service.domain.world import default_world
from planner_service.service.app import create_app
from planner_service.settings import Settings

_DB = Path(tempfile.mkdtemp(prefix="tessera-schema-")) / "tessera.db"
TOKEN = "schema-token"
# Bodies up to 1 MB: generated invalid bodies must meet validation (a 422), not the size limit (a 413,
# which tests/test_service_api.py checks).
APP = create_app(Settings(db_path=_DB, time_limit_s=2, api_token=TOKEN, max_message_bytes=1 << 20),
                 bus=InMemoryBus(InMemoryBus.Hub()), world=default_world())
# The world's event stream never ends (it is the table, live): an answer schemathesis would wait
# for forever. tests/test_world_table.py reads it.
schema = schemathesis.openapi.from_asgi("/openapi.json", APP).exclude(path="/v1/world/events")


@pytest.fixture(scope="module", autouse=True)
def running():
    with TestClient(APP):  # the lifespan: store, manager, worker processes
        yield


@schema.parametrize()
@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
def test_the_api_keeps_to_its_schema(case):
    # With the token: schemathesis also checks that leaving it out, or sending a wrong one, is a 401.
    # The table's reset reads the table's sensing, which this in-memory bus has none of: its 503 says so
    # by design (tests/test_pose_claims.py holds it, and the reset with a sensing); every other check holds.
    excluded = [not_a_server_error] if case.path == "/v1/world/reset" else None
    case.call_and_validate(headers={"Authorization": f"Bearer {TOKEN}"}, excluded_checks=excluded)
