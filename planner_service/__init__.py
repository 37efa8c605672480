"""Tessera's planner: the pipeline from a mission in words to a schedule the team carries out.

`package_version()`: the package's version, as installed (the one in pyproject.toml); the
console's header and the API reference show it."""

from __future__ import annotations

import tomllib
from functools import cache
from importlib import metadata
from pathlib import Path

__all__ = ["package_version"]

_PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"


@cache
def package_version() -> str:
    try:
        return metadata.version("tessera")
    except metadata.PackageNotFoundError:  # run from a checkout that was never installed
        if _PYPROJECT.exists():
            return tomllib.loads(_PYPROJECT.read_text())["project"]["version"]
        return "unknown"
