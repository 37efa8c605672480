"""`tessera db copy --from PATH|URL --to PATH|URL`: a service's store, every row, into a new, empty
one (service/store/copy.py): moving from the SQLite file to PostgreSQL, or back."""

from __future__ import annotations

import argparse
import sys

from rich.console import Console

from .output import EXIT_CANNOT, EXIT_OK, emit_json

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    from planner_service.service.store import StoreError
    from planner_service.service.store.copy import copy_store

    try:
        report = copy_store(args.source, args.target)
    except StoreError as exc:  # the store's one line (which database, why), and nothing copied
        if args.json:
            emit_json({"error": {"kind": "invalid", "message": f"cannot copy: {exc}"}})
        else:
            print(f"cannot copy: {exc}", file=sys.stderr)
        return EXIT_CANNOT
    if args.json:
        emit_json(report.to_json())
    else:
        console.print(report.words())
    return EXIT_OK
