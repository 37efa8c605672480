"""Regenerate the console's screenshots in docs/: `python docs/screenshots.py` (or `make screenshots`).

Offline, on loopback: a `tessera serve --spawn-workers` (workers at speed 4, so the actual bars
have a length worth seeing) driven by Debian's Chromium, as tests/test_console_browser.py drives it.

- console-planned.png: "Build the letter L within the grid", planned;
- console-done.png: the same, built: 11/11;
- console-replan.png: on a service of its own, the first grasps of both r1 and h1 made to fail
  (a `drop` sim_fault each): two repairs close together, each failed attempt and its retry.

Before each picture the labels are checked as the browser test checks them (at least 11 px on
screen, no two label boxes overlapping, none over a tray or the grid, none cut off at an edge);
the script stops with what is wrong rather than write a picture that shows it.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from console_driver import (  # noqa: E402  (the tests' own browser helpers)
    ROOT,
    Watched,
    chromium,
    console_page,
    drop_next_grasp,
    label_problems,
    labels_inside,
    plan_the_L,
    serving,
    wait_for,
    wait_until_done,
)

SPEED = "4"


def shoot(watched: Watched, path: Path) -> None:
    page = watched.page
    problems = label_problems(page) + [f"{svg} label '{t}' is cut off" for svg in ("grid", "gantt")
                                       for t in labels_inside(page, svg)]
    if problems:
        raise SystemExit(f"not writing {path}: " + "; ".join(problems))
    page.screenshot(path=str(path), full_page=True)
    print(f"wrote {path}")


def wait_for_team(watched: Watched) -> None:
    for agent in ("r1", "h1"):
        watched.page.wait_for_selector(f"[data-testid=agent][data-agent-id={agent}][data-alive=true]", timeout=30_000)


def planned_and_done(browser, directory: Path, out: Path) -> None:
    with serving(directory, speed=SPEED) as served, console_page(browser, served.base) as watched:
        wait_for_team(watched)
        plan_the_L(watched.page)
        shoot(watched, out / "console-planned.png")
        watched.page.click("[data-testid=execute]")
        wait_until_done(watched.page)
        wait_for(watched.page, "document.querySelectorAll('[data-testid=gantt-bar][data-kind=actual]').length === 11",
                 timeout=20_000)
        shoot(watched, out / "console-done.png")


def two_close_repairs(browser, directory: Path, out: Path) -> None:
    with serving(directory, speed=SPEED) as served, console_page(browser, served.base) as watched:
        wait_for_team(watched)
        plan_the_L(watched.page)
        for agent in ("r1", "h1"):
            drop_next_grasp(served.zenoh_endpoint, agent)
        watched.page.click("[data-testid=execute]")
        wait_until_done(watched.page)
        wait_for(watched.page, "document.querySelectorAll('[data-testid=gantt-replan]').length >= 2", timeout=20_000)
        shoot(watched, out / "console-replan.png")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python docs/screenshots.py", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs", help="where the PNGs go (default: docs/)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    with chromium() as browser, tempfile.TemporaryDirectory(prefix="tessera-shots-") as tmp:
        (Path(tmp) / "first").mkdir()
        planned_and_done(browser, Path(tmp) / "first", args.out)
        (Path(tmp) / "repairs").mkdir()
        two_close_repairs(browser, Path(tmp) / "repairs", args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
