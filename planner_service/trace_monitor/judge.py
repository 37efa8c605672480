"""Run the compiled formulas over a trace with reelay's discrete-time past-time monitors and
report every formula's first false step as a violation: the event formulas (rules.py) over the
task events, and the separation formulas (poses.py, kind `ssm`) over the bodies."""

from __future__ import annotations

from dataclasses import dataclass, field

from reelay.discrete_timed_monitor import discrete_timed_monitor

from .poses import pose_monitors, pose_steps
from .rules import Names, RuleMonitor, compile_rules
from .trace import Trace, TraceStep

__all__ = ["Verdict", "Violation", "judge"]


@dataclass(frozen=True)
class Violation:
    kind: str
    rule: str
    subject: str
    step: int  # index into the trace's steps; len(steps) is the mission's end
    t_s: float
    plan_s: float
    event: str  # what happened there, in words

    def describe(self) -> str:
        return f"{self.rule} ({self.subject}): broken when {self.event}"

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "rule": self.rule,
            "subject": self.subject,
            "step": self.step,
            "t_s": round(self.t_s, 3),
            "plan_s": round(self.plan_s, 3),
            "event": self.event,
            "message": self.describe(),
        }


@dataclass(frozen=True)
class Verdict:
    monitors: int
    steps: int
    violations: list[Violation] = field(default_factory=list)
    kinds: dict[str, int] = field(default_factory=dict)  # monitors per rule kind

    @property
    def ok(self) -> bool:
        return not self.violations

    def to_json(self) -> dict:
        return {
            "ok": self.ok,
            "monitors": self.monitors,
            "steps": self.steps,
            "kinds": self.kinds,
            "violations": [v.to_json() for v in self.violations],
        }


def _valuations(trace: Trace, names: Names, counters: dict[str, frozenset[str]]) -> list[dict]:
    """Each step's atoms and numbers, then the mission's end (when it is over)."""
    placed: dict[str, set] = {c: set() for c in counters}
    # reelay keeps an atom's last value when a step leaves it out: every step must name them all.
    quiet = dict.fromkeys(names.atoms(), False)
    out = []
    for k, s in enumerate(trace.steps):
        v: dict = {**quiet, "time": k, "t": float(s.plan_s), "end": False}
        if s.event == "started":
            v[names.started(s.task_id)] = v[names.started(s.task_id, s.agent_id)] = True
        else:
            v[names.ended(s.task_id, s.agent_id)] = True
            if s.event == "done":
                v[names.done(s.task_id)] = v[names.done(s.task_id, s.agent_id)] = True
                for c, group in counters.items():
                    if s.kind == "place" and s.agent_id in group:
                        placed[c].add(tuple(s.cell))
        v.update({c: len(cells) for c, cells in placed.items()})
        out.append(v)
    if trace.ended:
        last = trace.steps[-1].plan_s if trace.steps else 0.0
        out.append({**quiet, "time": len(out), "t": float(last), "end": True, **{c: len(x) for c, x in placed.items()}})
    return out


def _event(trace: Trace, k: int) -> str:
    if k >= len(trace.steps):
        return "the mission ended"
    s: TraceStep = trace.steps[k]
    return f"{s.agent_id} {s.event} {s.task_id} at [{s.cell[0]}, {s.cell[1]}] (t {s.t_s:.3f} s, plan {s.plan_s:.2f} s)"


def judge(trace: Trace, monitors: list[RuleMonitor] | None = None) -> Verdict:
    """Every formula over the whole trace; one violation per formula, at its first false step."""
    names = Names(trace)
    monitors = compile_rules(trace) if monitors is None else monitors
    counters = {c: g for m in monitors for c, g in m.counters.items()}
    steps = _valuations(trace, names, counters)
    violations = []
    for m in monitors:
        monitor = discrete_timed_monitor(pattern=m.formula, condense=False)
        for k, v in enumerate(steps):
            if not monitor.update(v)["value"]:
                s = trace.steps[k] if k < len(trace.steps) else None
                violations.append(
                    Violation(
                        kind=m.kind,
                        rule=m.rule,
                        subject=m.subject,
                        step=k,
                        t_s=s.t_s if s else (trace.steps[-1].t_s if trace.steps else 0.0),
                        plan_s=v["t"],
                        event=_event(trace, k),
                    )
                )
                break
    kinds: dict[str, int] = {}
    for m in monitors:
        kinds[m.kind] = kinds.get(m.kind, 0) + 1
    bodies = pose_monitors(trace)
    if bodies:
        kinds["ssm"] = len(bodies)
        violations += _judge_poses(trace, bodies)
    return Verdict(monitors=len(monitors) + len(bodies), steps=len(steps), violations=violations, kinds=kinds)


def _judge_poses(trace: Trace, bodies) -> list[Violation]:
    steps = pose_steps(trace)
    out = []
    for m in bodies:
        monitor = discrete_timed_monitor(pattern=m.formula, condense=False)
        for k, (v, t, words) in enumerate(steps):
            if not monitor.update(v)["value"]:
                out.append(Violation(
                    kind="ssm",
                    rule=(f"a moving arm never comes within {trace.pose_floor_m:.3f} m of a person's hand"
                          + (", and more the faster it moves: what its stop from its speed needs" if trace.pose_approach else "")),
                    subject=f"{m.arm} and {m.person}",
                    step=k, t_s=t, plan_s=t, event=words,
                ))
                break
    return out
