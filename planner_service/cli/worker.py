"""`tessera worker manipulator|human --id ID`: one simulated agent connected over Zenoh."""

from __future__ import annotations

import argparse

from rich.console import Console

from agents.worker import main as worker_main

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    return worker_main(args.kind, args.id, connect=args.zenoh_connect, speed=args.speed, seed=args.seed,
                       interactive=args.interactive, world=args.world, body=args.body,
                       zenoh_user=args.zenoh_user, password_file=args.zenoh_password_file, fatigue=args.fatigue,
                       safety=not args.no_safety)
