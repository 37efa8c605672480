"""The mission corpus's rules (../shared/missions/README.md), implemented from the README alone.

Nothing here imports Tessera: the selectors and the glyph shapes are re-derived from the plan's
JSON, so a bug in the planner's own selector code cannot make its plans look right.

Besides the README's keys, a case may expect (bench/corpus/README.md):
- `colour_for`: `{selector: colour}`: every block placed in the selection has that colour;
- `deadline_s`: every placement ends by then;
- `anchor`: the glyph touches that side or corner of the grid (`center`: centred within a cell);
- `understood`: phrases that must appear in the plan's `understood` (for what the plan's cells
  cannot show, such as a separation or a size asked for).
"""

from __future__ import annotations

Cell = tuple[int, int]
SELECTORS = ("top_row", "bottom_row", "left_column", "center_column", "corners")


def select(name: str, cells: set[Cell]) -> set[Cell]:
    c0, c1 = min(c for c, _ in cells), max(c for c, _ in cells)
    r0, r1 = min(r for _, r in cells), max(r for _, r in cells)
    if name == "top_row":
        return {x for x in cells if x[1] == r0}
    if name == "bottom_row":
        return {x for x in cells if x[1] == r1}
    if name == "left_column":
        return {x for x in cells if x[0] == c0}
    if name == "center_column":  # two columns wide when the glyph is drawn at an even scale
        return {x for x in cells if x[0] in ((c0 + c1) // 2, (c0 + c1 + 1) // 2)}
    if name == "corners":
        return cells & {(c0, r0), (c1, r0), (c0, r1), (c1, r1)}
    raise ValueError(f"unknown selector {name!r}")


def selector_problems(expect: dict) -> list[str]:
    """The selectors a case names that the judge does not know: the case is wrong, not the plan."""
    named = [*expect.get("kind_for", {}), *[s for pair in expect.get("order", []) for s in pair],
             *expect.get("colour_for", {})]
    return [f"the case names the selector {s!r}, which the judge does not know (known: {', '.join(SELECTORS)})"
            for s in dict.fromkeys(named) if s not in SELECTORS]


def _normalise(cells: set[Cell]) -> tuple[set[Cell], int, int]:
    c0 = min(c for c, _ in cells)
    r0 = min(r for _, r in cells)
    norm = {(c - c0, r - r0) for c, r in cells}
    return norm, max(c for c, _ in norm) + 1, max(r for _, r in norm) + 1


def _unscaled(n: set[Cell], w: int, h: int) -> tuple[set[Cell], int, int]:
    """The README leaves the scale to the planner: a glyph drawn with k x k squares of cells is
    checked as the glyph of one cell per square."""
    for k in range(min(w, h), 1, -1):
        if w % k or h % k:
            continue
        small = {(c // k, r // k) for c, r in n}
        if all((c * k + i, r * k + j) in n for c, r in small for i in range(k) for j in range(k)):
            return small, w // k, h // k
    return n, w, h


def _col(n: set[Cell], c: int, h: int) -> bool:
    return all((c, r) in n for r in range(h))


def _row(n: set[Cell], r: int, w: int) -> bool:
    return all((c, r) in n for c in range(w))


def _shape_problems(ch: str, cells: set[Cell]) -> str | None:
    """A structural description of each corpus character; None when the cells match it."""
    n, w, h = _unscaled(*_normalise(cells))
    ok: bool
    if ch == "L":
        ok = _col(n, 0, h) and _row(n, h - 1, w) and n == {(0, r) for r in range(h)} | {(c, h - 1) for c in range(w)}
    elif ch == "T":
        mid = w // 2
        ok = w % 2 == 1 and _row(n, 0, w) and _col(n, mid, h) and n == {(c, 0) for c in range(w)} | {(mid, r) for r in range(h)}
    elif ch == "H":
        inner = {r for r in range(1, h - 1) if _row(n, r, w)}
        ok = _col(n, 0, h) and _col(n, w - 1, h) and len(inner) >= 1 and not any((c, 0) in n for c in range(1, w - 1))
    elif ch == "E":
        bars = [r for r in range(h) if _row(n, r, w - 1)]
        ok = _col(n, 0, h) and _row(n, 0, w) and _row(n, h - 1, w) and any(0 < r < h - 1 for r in bars) \
            and not any((w - 1, r) in n for r in range(1, h - 1) if r not in bars)
    elif ch == "F":
        ok = _col(n, 0, h) and _row(n, 0, w) and any(_row(n, r, 2) and 0 < r < h - 1 for r in range(h)) \
            and not any((c, h - 1) in n for c in range(1, w))
    elif ch == "I":
        mid = w // 2
        ok = _col(n, mid, h) and _row(n, 0, w) and _row(n, h - 1, w) and all((c, r) not in n for c in range(w) if c != mid for r in range(1, h - 1))
    elif ch == "U":
        ok = all((0, r) in n and (w - 1, r) in n for r in range(h - 1)) and all((c, h - 1) in n for c in range(1, w - 1)) \
            and not any((c, r) in n for c in range(1, w - 1) for r in range(h - 1))
    elif ch == "O":
        ok = all((0, r) in n and (w - 1, r) in n for r in range(1, h - 1)) \
            and all((c, 0) in n and (c, h - 1) in n for c in range(1, w - 1)) \
            and not any((c, r) in n for c in range(1, w - 1) for r in range(1, h - 1))
    elif ch == "C":
        ok = all((0, r) in n for r in range(1, h - 1)) and all((c, 0) in n and (c, h - 1) in n for c in range(1, w - 1)) \
            and not any((c, r) in n for c in range(1, w) for r in range(2, h - 2))
    elif ch == "X":
        ok = {(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1), (w // 2, h // 2)} <= n \
            and not any((w // 2, r) in n for r in (0, h - 1)) and all(len([c for c in range(w) if (c, r) in n]) <= 2 for r in range(h))
    elif ch == "7":
        below = [{c for c in range(w) if (c, r) in n} for r in range(1, h)]
        ok = _row(n, 0, w) and all(len(s) == 1 for s in below) and (w - 1) in below[0] \
            and all(max(a) >= max(b) for a, b in zip(below, below[1:]))
    elif ch == "1":
        counts = [len([c for c in range(w) if (c, r) in n]) for r in range(h)]
        stem = max(range(w), key=lambda c: sum((c, r) in n for r in range(h)))
        ok = all((stem, r) in n for r in range(h)) and counts[-1] >= 2 and any(c < stem for c, r in n if r in (0, 1))
    else:
        return None
    return None if ok else f"cells do not draw {ch!r}"


def glyph_problems(text: str, cells: set[Cell]) -> list[str]:
    """Split the cells into letters at empty columns and check each one's shape."""
    c0, c1 = min(c for c, _ in cells), max(c for c, _ in cells)
    groups: list[set[Cell]] = []
    current: set[Cell] = set()
    for col in range(c0, c1 + 1):
        column = {x for x in cells if x[0] == col}
        if column:
            current |= column
        elif current:
            groups.append(current)
            current = set()
    if current:
        groups.append(current)
    letters = [ch for ch in text if ch != " "]
    if len(groups) != len(letters):
        return [f"expected {len(letters)} separate characters, found {len(groups)} column groups"]
    return [p for ch, g in zip(letters, groups) if (p := _shape_problems(ch, g))]


def check_case(expect: dict, exit_code: int, output: dict) -> list[str]:
    """Everything in `output` (tessera plan --json) that breaks the case's expectations."""
    problems: list[str] = selector_problems(expect)
    if problems:
        return problems
    if expect.get("feasible") is False or expect.get("clarify"):
        if exit_code == 0:
            problems.append("expected the mission to be refused, exit code was 0")
        error = output.get("error")
        if not isinstance(error, dict) or not error.get("message") or not error.get("kind"):
            problems.append(f"expected an error object, got {str(output)[:200]}")
        elif expect.get("clarify") and error["kind"] != "clarification":
            problems.append(f"expected a clarification, got kind {error['kind']}")
        elif "Traceback" in error["message"]:
            problems.append("error message contains a traceback")
        return problems
    if exit_code != 0 or "error" in output:
        return [f"expected a plan, got exit {exit_code}: {output.get('error')}"]
    cells = {tuple(c) for c in output["target_cells"]}
    kinds = {a["id"]: a["kind"] for a in output["world"]["agents"]}
    by_cell = {tuple(a["cell"]): a for a in output["schedule"]["assignments"]}
    if set(by_cell) != cells:
        problems.append("assignments do not cover exactly the target cells")
    if "glyph" in expect:
        problems += glyph_problems(expect["glyph"], cells)
    if "only_kind" in expect:
        bad = [c for c, a in by_cell.items() if kinds[a["agent_id"]] != expect["only_kind"]]
        if bad:
            problems.append(f"cells {bad} not placed by a {expect['only_kind']}")
    for selector, kind in expect.get("kind_for", {}).items():
        chosen = select(selector, cells)
        bad = [c for c in chosen if kinds[by_cell[c]["agent_id"]] != kind]
        if not chosen or bad:
            problems.append(f"{selector}: cells {bad or chosen} not placed by a {kind}")
    for first, then in expect.get("order", []):
        a, b = select(first, cells), select(then, cells)
        early, late = a - b, b - a
        if early and late:
            last_end = max(by_cell[c]["end_s"] for c in early)
            first_start = min(by_cell[c]["start_s"] for c in late)
            if last_end > first_start + 1e-6:
                problems.append(f"order {first} before {then} broken: {last_end} > {first_start}")
    for kind, limit in expect.get("max_for_kind", {}).items():
        count = sum(1 for a in by_cell.values() if kinds[a["agent_id"]] == kind)
        if count > limit:
            problems.append(f"{kind} places {count} blocks, at most {limit} allowed")
    problems += _extra_problems(expect, output, cells, by_cell)
    if "uses_agents_at_least" in expect:
        used = {a["agent_id"] for a in by_cell.values()}
        if len(used) < expect["uses_agents_at_least"]:
            problems.append(f"only {len(used)} agents place blocks")
    return problems


def _anchored(anchor: str, cells: set[Cell], cols: int, rows: int) -> bool:
    c0, c1 = min(c for c, _ in cells), max(c for c, _ in cells)
    r0, r1 = min(r for _, r in cells), max(r for _, r in cells)
    if anchor == "center":
        return abs(c0 - (cols - 1 - c1)) <= 1 and abs(r0 - (rows - 1 - r1)) <= 1
    sides = {"top": r0 == 0, "bottom": r1 == rows - 1, "left": c0 == 0, "right": c1 == cols - 1}
    return all(sides[s] for s in anchor.split("_"))


def _extra_problems(expect: dict, output: dict, cells: set[Cell], by_cell: dict) -> list[str]:
    problems = []
    colours = {b["id"]: b["color"] for b in output["world"]["blocks"]}
    for selector, colour in expect.get("colour_for", {}).items():
        wrong = [c for c in select(selector, cells) if colours.get(by_cell[c].get("block_id")) != colour]
        if wrong:
            problems.append(f"{selector}: cells {wrong} not built from {colour} blocks")
    if "deadline_s" in expect:
        late = [c for c, a in by_cell.items() if a["end_s"] > expect["deadline_s"] + 1e-6]
        if late:
            problems.append(f"cells {late} end after {expect['deadline_s']} s")
    if "anchor" in expect:
        grid = output["world"]["grid"]
        if not _anchored(expect["anchor"], cells, grid["cols"], grid["rows"]):
            problems.append(f"the glyph is not placed {expect['anchor']}")
    said = output.get("understood") or []
    for phrase in expect.get("understood", []):
        if not any(phrase in line for line in said):
            problems.append(f"{phrase!r} not in what was understood: {said}")
    return problems
