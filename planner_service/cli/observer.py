"""`tessera observer`: the simulation's table sensing (agents/observer.py)."""

from __future__ import annotations

import argparse
import logging

from rich.console import Console

from agents.observer import main as observer_main

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    return observer_main(connect=args.zenoh_connect, period_s=args.period, zenoh_user=args.zenoh_user, password_file=args.zenoh_password_file)
