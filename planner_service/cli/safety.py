"""`tessera safety`: the speed and separation monitor (agents/safety/monitor.py)."""

from __future__ import annotations

import argparse
import logging

from rich.console import Console

from agents.safety.monitor import main as safety_main

__all__ = ["run"]


def run(args: argparse.Namespace, console: Console) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    return safety_main(connect=args.zenoh_connect, parameters=args.parameters, zenoh_user=args.zenoh_user, password_file=args.zenoh_password_file)
