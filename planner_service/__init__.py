"""Tessera's planner: the pipeline from a mission in words to a schedule the team carries out.

`package_version()`: the package's version, as installed (the one in pyproject.toml); the
console's header and the API reference show it."""

from __future__ import annotations

from functools import cache
from pathlib import Path

__all__ = ["package_version"]

_PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"


@cache
def package_version() -> str:
    # Imported here: `tessera --help` needs neither, and importlib.metadata alone is 20 ms of its start.
    import tomllib
    from importlib import metadata

    try:
        return metadata.version("tessera")
    except metadata.PackageNotFoundError:  # run from a checkout that was never installed
        if _PYPROJECT.exists():
            return tomllib.loads(_PYPROJECT.read_text())["project"]["version"]
        return "unknown"
