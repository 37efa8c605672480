"""Reading a user's JSON file (a saved plan, a problem): a WorldError that says what is wrong."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from planner_service.errors import WorldError

__all__ = ["invalid_fields", "read_json"]


def read_json(path: str | Path, what: str, hint: str = "") -> Any:
    """The file's JSON; `what` names the file in the error ("plan file", say), and `hint` follows
    the error of a file that is not JSON (what else it may be)."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise WorldError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise WorldError(f"{what} {path} is not JSON: {exc}{hint}") from None


def invalid_fields(exc: ValidationError, root: str, most: int = 5) -> str:
    """The first few problems of a validation, each with where it is ("schedule.assignments.0: ...")."""
    return "; ".join(f"{'.'.join(str(p) for p in e['loc']) or root}: {e['msg']}" for e in exc.errors()[:most])
