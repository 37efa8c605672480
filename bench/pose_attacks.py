"""Part of `python -m bench security`: poses an agent with valid credentials can publish, and what
the missions they hit and the ones that follow become (issue 23, findings 1 and 2).

A router in this process, two agents that take 0.4 s per task (no MuJoCo) and an attacker, each a
client; one live table and one pose gate for the whole sequence, as the service has. After 3 tasks
of a mission the attacker publishes, on the blocks' keys:
- *poisoned*: poses no table can hold (1e308, off the table, under it, a zero quaternion, and NaN
  as raw JSON, which the protocol refuses);
- *forged*: plausible lies, six blocks claimed on the mission's own target cells.
Then the next mission is planned on the table the attacked one left and executed. Each row gives
the attacked mission's outcome, the following one's, and the poses the gate refused.
"""

from __future__ import annotations

import json
import logging
import time

import cp_models as cp
from agents.bus import ZenohBus
from agents.protocol import BlockPose, Keys
from planner_service.domain.world import World, default_world
from planner_service.execution.dispatcher import Dispatcher
from planner_service.execution.live_table import LiveTable
from planner_service.execution.pose_gate import PoseGate
from planner_service.pipeline import plan

from .team import after_done, running_team

__all__ = ["bench_pose_attacks", "markdown_rows"]

PARAMETERS = cp.SolveParameters(time_limit_s=5, workers=2, seed=0)
FIRST, NEXT = "Build the letter L within the grid", "Build the letter T"
log = logging.getLogger("tessera.bench")


def _poisoned(world: World, target: list) -> list[bytes]:
    pose = {"schema_version": "3", "type": "block_pose", "quaternion_wxyz": [1.0, 0.0, 0.0, 0.0], "moved_by": "mallory"}
    bad = [("b05", [1e308, 0.0, 0.02]), ("b06", [5.0, 0.0, 0.02]), ("b07", [0.0, 0.0, -0.5])]
    out = [json.dumps({**pose, "block_id": b, "position_m": p}).encode() for b, p in bad]
    out.append(json.dumps({**pose, "block_id": "b08", "position_m": [0.0, 0.0, 0.02],
                           "quaternion_wxyz": [0.0, 0.0, 0.0, 0.0]}).encode())
    out.append(json.dumps({**pose, "block_id": "b09", "position_m": [float("nan"), 0.0, 0.02]}).encode())
    return out


def _forged(world: World, target: list) -> list[bytes]:
    return [BlockPose(block_id=b.id, position_m=(*world.grid.cell_center_m(c), 0.02), quaternion_wxyz=(1.0, 0.0, 0.0, 0.0),
                      moved_by="h1").model_dump_json().encode() for b, c in zip(world.blocks[:6], target)]


ATTACKS = {"poisoned": _poisoned, "forged": _forged}


def _run(bus: ZenohBus, attacker: ZenohBus, world: World, table: LiveTable, gate: PoseGate, text: str,
         attack=None) -> dict:
    result = plan(text, world, parameters=PARAMETERS, table=table.snapshot())
    dispatcher = Dispatcher(bus, result, speed=0, deadline_s=180, table=table, gate=gate)

    def strike() -> None:
        for payload in attack(world, list(result.target_cells)):
            block = json.loads(payload)["block_id"]
            attacker.publish(Keys.block(block), payload)

    if attack is not None:
        after_done(dispatcher, 3, strike)
    t0 = time.monotonic()
    report = dispatcher.run(wait_for_agents_s=10)
    return {"mission": text, "outcome": report.outcome.value, "message": report.message,
            "wall_s": round(time.monotonic() - t0, 2), "tasks": len(report.tasks)}


def bench_pose_attacks(endpoint: str, agent_class) -> list[dict]:
    """One row per attack: the attacked mission, the following one, and the refusals."""
    world = default_world()
    rows = []
    for name, attack in ATTACKS.items():
        with ZenohBus(listen=endpoint), running_team(endpoint, world, agent_class), \
                ZenohBus(connect=endpoint) as bus, ZenohBus(connect=endpoint) as attacker:
            table, gate = LiveTable(world), PoseGate(world, log)
            attacked = _run(bus, attacker, world, table, gate, FIRST, attack)
            following = _run(bus, attacker, world, table, gate, NEXT)
            finite = all(abs(v) < 10 for p in table.poses.values() for v in p.position_m)
        rows.append({"attack": name, "attacked": attacked, "following": following,
                     "refused": sum(n for reasons in gate.refused().values() for n in reasons.values()),
                     "refused_by_sender": gate.refused(), "table_on_the_table": finite})
    return rows


def markdown_rows(rows: list[dict]) -> list[str]:
    lines = ["Poses an agent with credentials publishes after 3 tasks of \"" + FIRST + "\" (same agents and router; "
             "*poisoned*: 1e308, off the table, under it, a zero quaternion, NaN; *forged*: six blocks claimed on "
             "target cells), then \"" + NEXT + "\" planned on the table it left:", "",
             "| poses | attacked mission (tasks) | the next mission (tasks) | poses refused | table holds only possible poses |",
             "|---|---|---|---|---|"]
    for r in rows:
        a, f = r["attacked"], r["following"]
        lines.append(f"| {r['attack']} | {a['outcome']} ({a['tasks']}) | {f['outcome']} ({f['tasks']}) | "
                     f"{r['refused']} | {'yes' if r['table_on_the_table'] else 'no'} |")
    return lines + ["", "\"Verified\" is judged from the poses the planner believes. The forged ones pass the "
                    "rules and are believed (the repairs add the clears they call for): with these bodiless agents "
                    "no sensing contradicts them, and on a real table the L would be short of those blocks. "
                    "Confirming claims against the table's sensing is the protocol change still to come.", ""]
