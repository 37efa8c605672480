"""Shared test setup. The guard (outside_network.py) refuses every connection that leaves this machine,
so no test can reach a real LLM (or anything else outside) by accident; servers in tests use 127.0.0.1,
the real llama.cpp server of test_local_llm.py too."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from outside_network import OutsideNetworkRefused, allow, refuse  # noqa: F401  (OutsideNetworkRefused: test_network_guard)

from planner_service.shared_data import FJSP_DIR, MISSIONS, SHARED  # noqa: F401  (used by the tests)

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True, scope="session")
def refuse_outside_network():
    refuse()
    yield
    allow()


def load_missions() -> list[dict]:
    return [json.loads(line) for line in MISSIONS.read_text().splitlines() if line.strip()]
