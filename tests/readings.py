"""What the offline grammar made of a mission, for the grammar's tests: its meaning in words, or the
question it asked back."""

from __future__ import annotations

from planner_service.interpret.grammar import parse_mission


def meaning(mission: str) -> list[str]:
    spec = parse_mission(mission)
    assert spec.goal is not None, f"{mission!r} asked back: {spec.clarification}"
    return spec.meaning()


def question(mission: str) -> str:
    spec = parse_mission(mission)
    assert spec.goal is None and spec.clarification, f"{mission!r} was read as {spec.understood()}"
    return spec.clarification
