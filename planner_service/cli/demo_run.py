"""`tessera demo`: plan a mission (or take a saved plan), then build it with one simulated worker
process per agent, repairing the plan when faults strike.

It opens the Zenoh router, serves the world layout, spawns the workers, asks them for their
estimates and plans with those (FlexHRC's simulation in the loop), dispatches the plan, injects the
faults asked for, records the run, and verifies the table against the target from the blocks' real
poses. Paced (any speed but 'max'), it also starts the safety monitor (`tessera safety`), which the
arms obey, and reports what it measured over the run (docs/safety.md).
"""

from __future__ import annotations

import asyncio
import logging
import os
import signal
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from rich.console import Console, Group
from rich.live import Live
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

import cp_models as cp
from agents.bus import Bus, ZenohBus
from agents.errors import BusError
from agents.faults import FaultInjector, FaultRecord, FaultSpec
from agents.inbound import DropLog
from agents.protocol import Keys, SafetySummary, read
from agents.recorder import MissionRecorder, render_snapshot
from planner_service.domain.status import TaskStatus
from planner_service.domain.world import World
from planner_service.errors import TesseraError
from planner_service.execution.dispatcher import (
    DEFAULT_REPLAN_THRESHOLD,
    Dispatcher,
    ExecutablePlan,
    ExecutionReport,
    new_mission_id,
)
from planner_service.execution.estimates import EstimateGatherer, EstimateScope
from planner_service.execution.live_table import LiveTable
from planner_service.execution.run_view import fault_hook
from planner_service.execution.safety_watch import SafetyWatch
from planner_service.execution.stored_plan import StoredPlan
from planner_service.execution.world_layout import layout_server, world_layout
from planner_service.interpret.interpreter import interpret
from planner_service.interpret.llm import OfflineModel
from planner_service.interpret.llm.base import ChatModel
from planner_service.pipeline import plan
from planner_service.render import plan_view, schedule_view
from planner_service.service.people import keep_observation, learned_world
from planner_service.service.store import Store
from planner_service.service.worker_pool import (
    OBSERVER,
    SAFETY,
    safety_runs_at,
    spawn_observer,
    spawn_safety,
    spawn_workers,
    stop_workers,
)
from planner_service.trace_monitor import Verdict, judge, trace_from_run
from planner_service.trace_monitor.pose_recorder import PoseRecorder, with_bodies
from sim.errors import SimError

__all__ = ["DEFAULT_REPLAN_THRESHOLD", "DemoError", "DemoResult", "run_demo"]


class DemoError(TesseraError):
    pass


@dataclass
class DemoResult:
    report: ExecutionReport
    recording: Path
    snapshot: Path | None
    plan: ExecutablePlan
    wall_time_s: float
    agents: list[dict] = field(default_factory=list)
    faults: list[FaultRecord] = field(default_factory=list)
    # Actual times are the mission clock: wall time times the workers' speed, i.e. plan seconds;
    # flat out ('max') there is no such factor, and they are plain wall seconds.
    time_unit: str = "plan_s"
    notes: list[str] = field(default_factory=list)
    rules: Verdict | None = None  # the mission's rules checked again on the trace (trace_monitor)
    trace: Path | None = None
    safety: dict | None = None  # what the safety monitor measured (safety_report), or why there was none

    @property
    def verified(self) -> bool:
        return self.report.ok and self.report.verification is not None and self.report.verification.verified

    def to_json(self) -> dict:
        v = self.report.verification
        return {
            "verified": self.verified,
            "outcome": self.report.outcome.value,
            "mission_id": self.report.mission_id,
            "message": self.report.message,
            "target_cells": [list(c) for c in self.plan.target_cells],
            "final_cells": [list(c) for c in (v.final_cells if v else [])],
            "planned_makespan_s": self.report.planned_makespan_s,
            "actual_makespan_s": round(self.report.actual_makespan_s, 3),
            "executed_makespan_s": round(self.report.executed_makespan_s, 3),
            "revisions_failed_check": self.report.revisions_failed_check,
            "wall_time_s": round(self.wall_time_s, 2),
            "recording": str(self.recording),
            "snapshot": str(self.snapshot) if self.snapshot else None,
            "time_unit": self.time_unit,
            "agents": self.agents,
            "events": self.report.events,
            "notes": self.notes,
            "replans": [r.model_dump(mode="json", exclude={"schema_version", "type"}) for r in self.report.replans],
            "step_backs": self.report.step_backs,
            "faults": [f.to_json() for f in self.faults],
            "rules": self.rules.to_json() if self.rules is not None else None,
            "safety": self.safety,
            "trace": str(self.trace) if self.trace else None,
            "tasks": [
                {"task_id": r.task_id, "kind": r.kind.value, "agent_id": r.agent_id, "block_id": r.block_id,
                 "cell": list(r.cell) if r.cell else None,
                 "destination_m": list(r.destination_m) if r.destination_m else None,
                 "planned_start_s": round(r.planned_start_s, 3), "planned_end_s": round(r.planned_end_s, 3),
                 "actual_start_s": None if r.started_s is None else round(r.started_s, 3),
                 "actual_end_s": None if r.ended_s is None else round(r.ended_s, 3),
                 "attempts": r.attempt, "status": _final(r.status).value}
                for r in self.report.tasks
            ],
        }


def _final(status: TaskStatus) -> TaskStatus:
    """Done, cancelled or failed: what a run that ended left unfinished was withdrawn."""
    return status if status in (TaskStatus.DONE, TaskStatus.FAILED, TaskStatus.CANCELLED) else TaskStatus.CANCELLED


def _progress_view(schedule: cp.Schedule, agents: list[str]):
    """The live view: each agent's task in hand, and an arm's safety mode when it is not full speed."""
    progress = Progress(TextColumn("{task.description:<24}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn())
    overall = progress.add_task("all agents", total=len(schedule.assignments))
    per_agent = {agent: progress.add_task(f"{agent}", total=0) for agent in agents}

    def update(d: Dispatcher) -> None:
        done = {a: 0 for a in per_agent}
        total = {a: 0 for a in per_agent}
        running = {}
        for r in d.records.values():
            if r.agent_id not in per_agent or r.status == TaskStatus.CANCELLED:
                continue
            total[r.agent_id] += 1
            if r.status == TaskStatus.DONE:
                done[r.agent_id] += 1
            elif r.status == TaskStatus.STARTED:
                running[r.agent_id] = ("clearing " if r.kind.value == "clear" else "placing ") + (
                    f"[{r.cell[0]}, {r.cell[1]}]" if r.cell else r.block_id)
        modes = d.safety.modes if d.safety is not None else {}
        for agent, task_id in per_agent.items():
            mode = modes.get(agent, "full")
            said = {"reduced": " [yellow]slowed[/yellow]", "stop": " [red]stopped[/red]"}.get(mode, "")
            progress.update(task_id, completed=done[agent], total=total[agent],
                            description=f"{agent} {running.get(agent, '')}{said}")
        progress.update(overall, completed=sum(done.values()), total=sum(total.values()))

    return progress, update


def comparison_table(report: ExecutionReport, time_unit: str = "plan_s") -> Table:
    same_clock = time_unit == "plan_s"
    # Flat out, actual times are wall seconds: subtracting plan seconds from them means nothing.
    unit = "plan seconds" if same_clock else "planned in plan seconds, actual in wall seconds (--speed max): no 'late by'"
    table = Table(title=f"Planned against actual ({unit})", title_justify="left", show_edge=False)
    for name in ("task", "agent", "cell", "planned", "actual", "late by", "status"):
        table.add_column(name, justify="right" if name in ("planned", "actual", "late by") else "left")
    for r in report.tasks:
        actual = "-" if r.started_s is None or r.ended_s is None else f"{r.started_s:.1f}-{r.ended_s:.1f}"
        late = "-" if r.ended_s is None or not same_clock else f"{r.ended_s - r.planned_end_s:+.1f}"
        cell = f"[{r.cell[0]}, {r.cell[1]}]" if r.cell else "-"
        table.add_row(r.task_id, r.agent_id, cell, f"{r.planned_start_s:.1f}-{r.planned_end_s:.1f}", actual, late,
                      _final(r.status).value)
    return table


def _replan_table(report: ExecutionReport) -> Table:
    table = Table(title="Repairs", title_justify="left", show_edge=False)
    for name in ("at", "reason", "decision", "makespan", "solve", "tasks", "what"):
        table.add_column(name)
    for r in report.replans:
        table.add_row(f"{r.at_s:.1f}", r.reason, r.decision, f"{r.makespan_before_s:.1f} -> {r.makespan_after_s:.1f}",
                      f"{r.solve_time_s * 1000:.0f} ms", str(r.tasks_changed), escape(r.detail))
    return table


def _team(mission: str, saved_plan: StoredPlan | None, world: World, model: ChatModel) -> set[str]:
    """Who gets a worker: the plan's team, working or not (a repair may need the idle ones). A
    mission this world cannot serve fails here, before anything is started."""
    if saved_plan is not None:
        return {a.id for a in saved_plan.problem.agents}
    return {a.id for a in asyncio.run(interpret(mission, world, model)).grounded.agents}


def _await_agents(bus: Bus, agent_ids: set[str], health, timeout_s: float = 30.0) -> set[str]:
    """The agents alive once all of them are, one of the workers has exited, or time is up: the
    plan asks those for estimates (the dispatcher reports a missing one)."""
    alive: set[str] = set()
    changed = threading.Event()

    def on_alive(key: str, up: bool) -> None:
        (alive.add if up else alive.discard)(Keys.agent_of(key))
        changed.set()

    handle = bus.watch_liveliness(Keys.ALIVE_ALL, on_alive)
    try:
        deadline = time.monotonic() + timeout_s
        while not agent_ids <= alive and not health() and time.monotonic() < deadline:
            changed.wait(0.1)
            changed.clear()
        return set(alive)
    finally:
        handle.close()


def _obtain_plan(mission: str, saved_plan: StoredPlan | None, world: World, parameters: cp.SolveParameters | None,
                 bus: Bus, console: Console, quiet: bool, model: ChatModel) -> ExecutablePlan:
    """The saved plan, or the mission planned with what the workers say about their options:
    simulated durations and feasibility."""
    if saved_plan is not None:
        if not quiet:
            console.print(schedule_view(saved_plan.problem, saved_plan.schedule))
        return saved_plan
    estimator = EstimateGatherer(bus).estimator(EstimateScope.of(world))
    result = plan(mission, world, model=model, parameters=parameters, estimator=estimator)
    if not quiet:
        console.print(plan_view(result))
        for note in result.problem.notes:
            console.print(f"note: {escape(note)}")
    return result


class _Processes:
    """The run's worker processes, as the fault injector kills them and the dispatcher asks after them."""

    def __init__(self, procs: dict[str, subprocess.Popen], logs: Path):
        self.procs, self.logs, self.killed = procs, logs, set[str]()

    def kill(self, agent_id: str) -> bool:
        proc = self.procs.get(agent_id)
        if proc is None or proc.poll() is not None:
            return False
        os.kill(proc.pid, signal.SIGKILL)
        self.killed.add(agent_id)
        return True

    def health(self) -> dict[str, str]:
        """Workers whose process ended: lost agents (a kill the faults asked for included)."""
        lost = {}
        for agent_id, p in self.procs.items():
            if agent_id in (OBSERVER, SAFETY) or p.poll() is None:  # no agents: claims wait, arms stop
                continue
            lost[agent_id] = "disappeared" if agent_id in self.killed else \
                f"disappeared (its worker exited with code {p.returncode}; log: {self.logs / f'{agent_id}.log'})"
        return lost


def run_demo(
    mission: str,
    world: World,
    *,
    out_dir: Path,
    speed: float = 2.0,
    listen: str = "tcp/127.0.0.1:7447",
    parameters: cp.SolveParameters | None = None,
    seed: int = 0,
    console: Console | None = None,
    quiet: bool = False,
    saved_plan: StoredPlan | None = None,
    faults: list[FaultSpec] = (),
    replan_threshold: float = DEFAULT_REPLAN_THRESHOLD,
    store: Store | None = None,
    model: ChatModel | None = None,
    fatigue: float = 0.0,
    safety: bool = True,
) -> DemoResult:
    """`store`: a service database whose learned durations the people book with (service/people.py),
    and which keeps every task a person finishes here, for the next plan. `model` reads the mission
    (default: the offline grammar). `fatigue`: the simulated people tire at this rate
    (agents/fatigue.py). `safety`: the arms obey a safety monitor (paced runs only: flat out,
    nothing bounds a reaction); False runs them without."""
    model = model or OfflineModel()
    started = time.monotonic()
    console = console or Console()
    world = saved_plan.world if saved_plan is not None else world
    if store is not None:
        world = learned_world(world, store)
    team = _team(mission, saved_plan, world, model)
    out_dir.mkdir(parents=True, exist_ok=True)
    layout = world_layout(world)
    table = LiveTable(world)
    mission_id = new_mission_id()
    try:
        bus = ZenohBus(listen=listen)
    except BusError as exc:
        raise DemoError(f"cannot open the Zenoh router on {listen}: {exc} (is another demo running? try --zenoh-listen)") from None
    procs: dict[str, subprocess.Popen] = {}
    recorder = observer = None
    monitored = safety and safety_runs_at(speed)
    started_wall: list[float] = []
    # The bodies, for the trace's second judge of separation (trace_monitor/poses.py).
    bodies = PoseRecorder(bus, DropLog(logging.getLogger("tessera.trace"))) if monitored else None
    try:
        if bodies is not None:
            bodies.start()
        bus.serve(Keys.LAYOUT, layout_server(world, table))
        bus.declare_token(Keys.PLANNER_ALIVE)
        procs = spawn_workers([a for a in world.agents if a.id in team], listen, speed, seed, out_dir / "logs",
                              die_with_parent=True, fatigue=fatigue, safety=monitored)
        # The table's sensing: claims are confirmed against it (agents/observer.py).
        procs[OBSERVER] = spawn_observer(listen, out_dir / "logs", die_with_parent=True)
        if monitored:  # speed and separation monitoring: the arms obey it (agents/safety/)
            procs[SAFETY] = spawn_safety(listen, out_dir / "logs", die_with_parent=True)
        processes = _Processes(procs, out_dir / "logs")
        _await_agents(bus, team, processes.health)
        result = _obtain_plan(mission, saved_plan, world, parameters, bus, console, quiet, model)

        # The table's sensing, and the people's tablets: a peer of its own, as they would be.
        observer = ZenohBus(connect=listen)
        injector = FaultInjector(observer, list(faults), kill=processes.kill, layout=layout)
        recorder = MissionRecorder(bus, layout, out_dir / "recording.rrd", mission_id=mission_id, speed=speed)
        progress, update = _progress_view(result.schedule, sorted(team))
        rows = [(a.agent_id, a.task_id, a.start_s, a.end_s) for a in result.schedule.assignments]
        # The recording's clock starts with the dispatcher's, once every agent is alive.
        def on_start() -> None:
            started_wall.append(time.time())
            recorder.start(rows)

        dispatcher = Dispatcher(bus, result, mission_id=mission_id, speed=speed, on_update=update, health=processes.health,
                                on_start=on_start, hooks=[fault_hook(injector)], table=table,
                                safety=SafetyWatch(bus),
                                replan_threshold=replan_threshold,
                                repair_parameters=_repair_parameters(parameters),
                                on_done=None if store is None else lambda record, took_s: keep_observation(
                                    store, world, mission_id, record, took_s))
        if quiet:
            report = dispatcher.run()
        else:
            with Live(Group(progress), console=console, refresh_per_second=8):
                report = dispatcher.run()
            console.print()
        recorder.note(report.message, error=not report.ok)
        safety_report = _safety_report(bus, monitored, speed, started_wall[0] if started_wall else time.time(), safety)
        snapshot, snapshot_problem = _snapshot(layout, dispatcher.table.poses, out_dir / "final.png")
    finally:
        if bodies is not None:
            bodies.close()
        if recorder is not None:
            recorder.close()
        stop_workers(procs)
        if observer is not None:
            observer.close()
        bus.close()
    trace = trace_from_run(report, result, spec=_spec_of(result), letters=_letters_of(result))
    if bodies is not None and started_wall:
        trace = with_bodies(trace, bodies, started_wall[0], speed)  # the monitor runs with its defaults here
    demo = DemoResult(
        rules=judge(trace), trace=trace.save(out_dir / "trace.json"), safety=safety_report,
        report=report, recording=out_dir / "recording.rrd", snapshot=snapshot, plan=result,
        faults=injector.finish(), time_unit="plan_s" if speed > 0 else "wall_s",
        notes=list(result.problem.notes) + ([snapshot_problem] if snapshot_problem else []),
        wall_time_s=time.monotonic() - started,
        agents=[{"id": a.id, "kind": a.kind, "tasks": sum(1 for r in report.tasks if r.agent_id == a.id
                                                          and r.status == TaskStatus.DONE)} for a in world.agents],
    )
    if not quiet:
        _print_outcome(console, demo)
    return demo


def _snapshot(layout, poses, path: Path) -> tuple[Path | None, str]:
    """The final picture, or why there is none: a missing GL library must not cost the result of a
    verified build."""
    try:
        return render_snapshot(layout, poses, path), ""
    except SimError as exc:
        return None, f"snapshot skipped: {exc}"


def _safety_report(bus: Bus, monitored: bool, speed: float, started_wall_s: float, asked: bool) -> dict:
    """What the safety monitor measured over the run (its `safety_summary`), in the demo's terms:
    times of its transitions on the mission clock; or why there is nothing to report."""
    empty = {"monitored": monitored, "min_separation_m": None, "protective_distance_m": None, "violations_s": None,
             "stops": None, "reduced_speed_s": None, "monitor_p99_ms": None}
    if not monitored:
        why = "--no-safety" if not asked else "the run is flat out (--speed max): nothing bounds a reaction in its time"
        return {**empty, "note": f"no safety monitor: {why}; the arms ran unmonitored"}
    replies = bus.query(Keys.SAFETY_SUMMARY, timeout_s=3.0)
    if not replies:
        return {**empty, "note": "the safety monitor did not answer at the end of the run (it was gone)"}
    summary = read(SafetySummary, replies[0])
    return {
        "monitored": True,
        "min_separation_m": summary.min_separation_m,
        "protective_distance_m": summary.protective_distance_m,
        "violations_s": summary.violations_s,
        "stops": summary.stops,
        "reduced_speed_s": summary.reduced_speed_s,
        "monitor_p99_ms": summary.monitor_p99_ms,
        "monitor_p50_ms": summary.monitor_p50_ms,
        "monitor_over_budget": summary.monitor_over_budget,
        "pose_age_p99_ms": summary.pose_age_p99_ms,
        "stopped_s": summary.stopped_s,
        "min_separation_arm": summary.min_separation_arm,
        "min_separation_person": summary.min_separation_person,
        "min_separation_arm_speed_m_s": summary.min_separation_arm_speed_m_s,
        "evaluations": summary.evaluations,
        "transitions": [{"arm_id": t.arm_id, "mode": t.mode,
                         "at_s": round(max(0.0, t.wall_time_s - started_wall_s) * speed, 3),
                         "separation_m": t.separation_m, "protective_distance_m": t.protective_distance_m,
                         "person": t.person} for t in summary.transitions if t.wall_time_s >= started_wall_s],
    }


def _spec_of(plan: ExecutablePlan):
    """The mission's spec, when the plan was made here (a saved plan keeps none: then only the
    planner's safety rules are checked on the trace)."""
    interpretation = getattr(plan, "interpretation", None)
    return interpretation.spec if interpretation is not None else None


def _letters_of(plan: ExecutablePlan) -> list:
    target = getattr(plan, "target", None)
    return [sorted(letter) for letter in target.letters] if target is not None else []


def _repair_parameters(parameters: cp.SolveParameters | None) -> cp.SolveParameters:
    """Repairs get about a second, with the run's workers and seed."""
    base = parameters or cp.SolveParameters()
    return base.model_copy(update={"time_limit_s": min(1.0, base.time_limit_s)})


def _print_safety(console: Console, safety: dict | None) -> None:
    if safety is None:
        return
    if safety.get("note"):
        console.print(f"safety: {escape(safety['note'])}")
    if safety.get("min_separation_m") is None and safety.get("stops") is None:
        return
    words = {"full": "full speed", "reduced": "[yellow]slowed[/yellow]", "stop": "[red]protective stop[/red]"}
    for t in safety.get("transitions", [])[:40]:
        near = "" if t["separation_m"] is None else (
            f" ({t['person']}'s hand {t['separation_m']:.2f} m away; protective distance at {t['arm_id']}'s speed then "
            f"{t['protective_distance_m']:.2f} m)")
        console.print(f"  {t['at_s']:6.1f} s  {t['arm_id']}: {words[t['mode']]}{near}")
    violations = safety["violations_s"] or 0.0
    style = "bold red" if violations > 0 else "green"
    minimum = safety["min_separation_m"]
    console.print(
        f"[{style}]safety[/{style}]: {safety['stops']} protective stops, {safety['reduced_speed_s']:.1f} s slowed, "
        f"violations {violations:.2f} s; least separation "
        + ("-" if minimum is None else f"{minimum:.3f} m (protective distance at the arm's speed then {safety['protective_distance_m']:.3f} m)")
        + f"; monitor latency p99 {safety['monitor_p99_ms']} ms")


def _print_outcome(console: Console, demo: DemoResult) -> None:
    report = demo.report
    console.print(comparison_table(report, demo.time_unit))
    if report.replans:
        console.print(_replan_table(report))
    for fault in demo.faults:
        console.print(escape(fault.describe()))
    _print_safety(console, demo.safety)
    if demo.rules is not None:
        for v in demo.rules.violations:
            console.print(f"[bold red]RULE VIOLATED[/bold red]: {escape(v.describe())}")
        if demo.rules.ok:
            console.print(f"rules checked on the trace: {demo.rules.monitors} monitors over {demo.rules.steps} steps, "
                          "no violation")
    style = "bold green" if demo.verified else "bold red"
    unit = "plan seconds" if demo.time_unit == "plan_s" else "wall seconds"
    console.print(f"[{style}]{'VERIFIED' if demo.verified else 'NOT VERIFIED'}[/{style}]: {escape(report.message)}")
    console.print(f"planned makespan {report.planned_makespan_s:.1f} s, actual {report.actual_makespan_s:.1f} s "
                  f"({unit}); {report.events} events; {len(report.replans)} repairs; wall time {demo.wall_time_s:.1f} s")
    console.print(f"recording: {demo.recording}\nsnapshot:  {demo.snapshot or escape(demo.notes[0] if demo.notes else '')}")
