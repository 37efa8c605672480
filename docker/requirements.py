"""The requirements of an image: pyproject.toml's core dependencies and those of the extras given
(comma-separated, e.g. "service" or "sim,record"), with the extras they name expanded ("all" is
tessera[service,sim,record]). One per line, for `pip install -r`.

    python requirements.py service > requirements.txt
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

__all__ = ["requirements"]


def requirements(extras: list[str], pyproject: Path = Path("pyproject.toml")) -> list[str]:
    project = tomllib.loads(pyproject.read_text())["project"]
    optional, name = project.get("optional-dependencies", {}), project["name"]
    wanted, seen, out = [e for e in extras if e], set(), list(project["dependencies"])
    while wanted:
        extra = wanted.pop(0)
        if extra in seen:
            continue
        if extra not in optional:
            raise SystemExit(f"no extra {extra!r} in {pyproject}; there are: {', '.join(sorted(optional))}")
        seen.add(extra)
        for requirement in optional[extra]:
            own = re.fullmatch(rf"{re.escape(name)}\[([^\]]+)\]", requirement)
            if own:  # an extra made of other extras
                wanted += [e.strip() for e in own[1].split(",")]
            elif requirement not in out:
                out.append(requirement)
    return out


if __name__ == "__main__":
    print("\n".join(requirements(sys.argv[1].split(",") if len(sys.argv) > 1 else [])))
