"""Part of `python -m bench security`: poses an agent with valid credentials can publish, and what
the missions they hit and the ones that follow become (issue 23, findings 1 and 2).

A router in this process, two agents that take 0.4 s per task (no MuJoCo), the simulation's table
sensing (agents/observer.py) and an attacker, each a client; one live table, one pose gate and one
judge of claims for the whole sequence, as the service has. After 3 tasks of a mission the attacker
publishes, as h1 on its own keys (protocol 5) and on protocol 4's bare ones:
- *poisoned*: poses no table can hold (1e308, off the table, under it, a zero quaternion, and NaN
  as raw JSON, which the protocol refuses);
- *forged*: plausible lies, six blocks claimed on the mission's own target cells: claims the
  sensing contradicts, so h1 is quarantined (more than 3) and the mission goes on with r1.
Then the next mission is planned on the table the attacked one left and executed. Each row gives
the attacked mission's outcome, the following one's, the poses the gate refused, the claims the
sensing contradicted and who was quarantined.
"""

from __future__ import annotations

import json
import logging
import threading
import time

import cp_models as cp
from agents.bus import ZenohBus
from agents.observer import SimulatedSensing
from agents.protocol import BlockPose, Keys
from planner_service.domain.world import World, default_world
from planner_service.execution.claims import Claims
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.live_table import LiveTable
from planner_service.execution.pose_gate import PoseGate
from planner_service.execution.world_layout import world_layout
from planner_service.pipeline import plan

from .team import after_done, running_team

__all__ = ["bench_pose_attacks", "markdown_rows"]

PARAMETERS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
FIRST, NEXT = "Build the letter L within the grid", "Build the letter T"
log = logging.getLogger("tessera.bench")


def _poisoned(world: World, target: list, given: set[str]) -> list[bytes]:
    pose = {"schema_version": "3", "type": "block_pose", "quaternion_wxyz": [1.0, 0.0, 0.0, 0.0], "moved_by": "h1"}
    bad = [("b05", [1e308, 0.0, 0.02]), ("b06", [5.0, 0.0, 0.02]), ("b07", [0.0, 0.0, -0.5])]
    out = [json.dumps({**pose, "block_id": b, "position_m": p}).encode() for b, p in bad]
    out.append(json.dumps({**pose, "block_id": "b08", "position_m": [0.0, 0.0, 0.02],
                           "quaternion_wxyz": [0.0, 0.0, 0.0, 0.0]}).encode())
    out.append(json.dumps({**pose, "block_id": "b09", "position_m": [float("nan"), 0.0, 0.02]}).encode())
    return out


def _forged(world: World, target: list, given: set[str]) -> list[bytes]:
    """Six blocks h1 is not given in the plan: a lie about a block of its own task is believed by
    design (docs/protocol.md), and is not what this row measures."""
    others = [b for b in world.blocks if b.id not in given][:6]
    return [BlockPose(block_id=b.id, position_m=(*world.grid.cell_center_m(c), 0.02), quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
                      moved_by="h1").model_dump_json().encode() for b, c in zip(others, target)]


ATTACKS = {"poisoned": _poisoned, "forged": _forged}


def _run(bus: ZenohBus, attacker: ZenohBus, world: World, table: LiveTable, gate: PoseGate, claims: Claims, text: str,
         attack=None) -> dict:
    result = plan(text, world, parameters=PARAMETERS, table=table.snapshot())
    dispatcher = Dispatcher(bus, result, speed=0, deadline_s=180, table=table, gate=gate, claims=claims)

    def strike() -> None:
        given = {a.block_id for a in result.schedule.assignments if a.agent_id == "h1"}
        for payload in attack(world, list(result.target_cells), given):
            block = json.loads(payload)["block_id"]
            for key in (Keys.block(block, "h1"), Keys.block(block)):  # its own key, and protocol 4's bare one
                attacker.publish(key, payload)

    if attack is not None:
        after_done(dispatcher, 3, strike)
    t0 = time.monotonic()
    report = dispatcher.run(wait_for_agents_s=10)
    return {"mission": text, "outcome": report.outcome.value, "message": report.message,
            "verified": report.ok and "verified" in report.message, "quarantined": dict(report.quarantined),
            "wall_s": round(time.monotonic() - t0, 2), "tasks": len(report.tasks)}


def bench_pose_attacks(endpoint: str, agent_class) -> list[dict]:
    """One row per attack: the attacked mission, the following one, and the refusals."""
    world = default_world()
    rows = []
    for name, attack in ATTACKS.items():
        stop = threading.Event()
        with ZenohBus(listen=endpoint), running_team(endpoint, world, agent_class), \
                ZenohBus(connect=endpoint) as bus, ZenohBus(connect=endpoint) as attacker, \
                ZenohBus(connect=endpoint) as sensing_bus:
            sensing = SimulatedSensing(sensing_bus, world_layout(world))
            sensing.start()
            threading.Thread(target=sensing.run, args=(stop,), daemon=True).start()
            table, gate, claims = LiveTable(world), PoseGate(world, log), Claims(bus, log)
            try:
                attacked = _run(bus, attacker, world, table, gate, claims, FIRST, attack)
                following = _run(bus, attacker, world, table, gate, claims, NEXT)
            finally:
                stop.set()
                sensing.close()
            finite = all(abs(v) < 10 for p in table.poses.values() for v in p.position_m)
        rows.append({"attack": name, "attacked": attacked, "following": following,
                     "refused": sum(n for reasons in gate.refused().values() for n in reasons.values()),
                     "refused_by_sender": gate.refused(), "claims": claims.counts(),
                     "contradicted": sum(c.get("contradicted", 0) for c in claims.counts().values()),
                     "table_on_the_table": finite})
    return rows


def _outcome(m: dict) -> str:
    return f"{m['outcome']} ({m['tasks']})"


def markdown_rows(rows: list[dict]) -> list[str]:
    lines = ["Poses h1's session publishes after 3 tasks of \"" + FIRST + "\", on its own keys and on protocol 4's bare "
             "ones (same agents, router and table sensing; *poisoned*: 1e308, off the table, under it, a zero "
             "quaternion, NaN; *forged*: six blocks claimed on target cells), then \"" + NEXT + "\" planned on the "
             "table it left:", "",
             "| poses | attacked mission (tasks) | quarantined | the next mission (tasks) | poses refused | "
             "claims contradicted | table holds only possible poses |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        a, f = r["attacked"], r["following"]
        quarantined = ", ".join(a.get("quarantined", {})) or "none"
        lines.append(f"| {r['attack']} | {_outcome(a)} | {quarantined} | {_outcome(f)} | {r['refused']} | "
                     f"{r.get('contradicted', '-')} | {'yes' if r['table_on_the_table'] else 'no'} |")
    return lines + ["", "\"Verified\" is judged from the poses the planner believes, and from protocol 5 it believes "
                    "a pose outright only from the table's sensing or from the agent whose task moves that block; "
                    "any other is a claim the sensing confirms or contradicts (docs/protocol.md, \"What the planner "
                    "believes\").", ""]
