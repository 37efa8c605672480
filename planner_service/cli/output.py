"""How every command ends: its exit code, and with --json the one JSON object it prints."""

from __future__ import annotations

import json
import sys
from typing import Any

__all__ = ["EXIT_BUG", "EXIT_CANNOT", "EXIT_OK", "emit_json"]

EXIT_OK, EXIT_BUG, EXIT_CANNOT = 0, 1, 2


def emit_json(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=2) + "\n")
