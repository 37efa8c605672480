"""`tessera protocol --schema`: the JSON Schema of every Zenoh payload (docs/protocol.md)."""

from __future__ import annotations

import argparse

from rich.console import Console

from agents.protocol import json_schemas

from .output import EXIT_OK, emit_json

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    emit_json(json_schemas())
    return EXIT_OK
