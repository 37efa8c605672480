"""The Zenoh protocol: every key expression and every payload, in one place.

Payloads are JSON objects of the pydantic models below, each with its `schema_version`.

Versions (docs/protocol.md, "Versions"):
- 2 put the sending agent in the events key (`tessera/missions/{mission}/events/{agent}`), so that
  the router's access rules (agents/access_control.py) can give each agent its own key.
- 3 is the versioning itself: an agent lists the versions it speaks in its `agent_profile`, and the
  planner speaks the highest one both know to it (`encode(message, version)` writes a message as
  an older version reads it); a field added as optional (marked `since` below) does not bump the
  version, and a reader ignores the fields it does not know (`decode`, `read`). Version 3 added the
  failure `code` of a task event, the live table in the world layout, and the revision's plan time.
- 4 put the agent's session in its liveliness token (`tessera/agents/{agent}/alive/{session}`) and in
  the key its tasks come on (`tessera/agents/{agent}/sessions/{session}/tasks`): two processes that
  claim one agent id are two sessions, the planner gives work to one of them only and tells the
  other, on its own tasks key, that it is refused (`session_refused`). An agent of version 3 or 2
  (a bare `.../alive` token) is still given its tasks on `tessera/agents/{agent}/tasks`.
- 5 put the sender in the key of a block's pose (`tessera/world/blocks/{block}/{sender}`), so that
  the router's access rules let each user write only its own segment, and added the table's
  sensing: the `observer` publishes what it senses on `tessera/world/blocks/{block}/observer` and
  answers `tessera/world/sensing` with the whole table (`sensed_table`). The planner takes a pose
  outright from the sensing, or from the agent whose task moves that block; any other pose is a
  claim it confirms against the sensing first. A pose on the bare key of version 4 has no sender
  anyone vouches for: it is such a claim too.
  Version 5 also carries, as additions (new keys and messages an agent that does not know them
  may ignore, so no new version), the run-time safety of issue 25: each agent's `safety_pose` on
  `tessera/agents/{agent}/pose` (an arm's link capsules, a person's hands), the safety monitor's
  `safety_command` to each arm on `tessera/safety/{arm}/command`, its liveliness token
  `tessera/safety/alive`, and its `safety_summary` on the queryable `tessera/safety/summary`;
  `sim_fault` gained the kind `intrude` (with its `cell`).
  Version 6 carries, as an addition in the same way, `step_back` on a person's tasks key: the
  planner asks an idle person to step back from an arm a lasting protective stop holds (an agent
  that does not know it drops it; nothing the planner sends or expects changes meaning).

Code that builds a message still gets an error for a field that does not exist: only reading
from the bus is lenient. Ids that end up in key expressions (agents, blocks, missions) are checked
against `ID_PATTERN`; task ids go through `TaskRef`, the one codec of a task's identity.
"""

from __future__ import annotations

import json
from enum import StrEnum
from typing import Annotated, Any, Literal, TypeVar, Union

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationInfo, field_validator, model_validator

from .task_ref import TaskRef

__all__ = [
    "BLOCK_ID_PATTERN",
    "ID_PATTERN",
    "PROTOCOL_VERSION",
    "SUPPORTED_VERSIONS",
    "SessionRefused",
    "SensedTable",
    "AgentProfile",
    "AgentProgress",
    "AgentState",
    "BlockPose",
    "BodyCapsule",
    "BodySphere",
    "ClearAssignment",
    "EstimateReply",
    "EstimateRequest",
    "FailureCode",
    "Keys",
    "LayoutRequest",
    "LayoutAgent",
    "LayoutBlock",
    "LayoutStock",
    "Message",
    "PlanUpdate",
    "PlannedTask",
    "Replan",
    "SafetyCommand",
    "SafetyMode",
    "SafetyPose",
    "SafetySummary",
    "SafetyTransition",
    "SimFault",
    "StepBack",
    "TaskAssignment",
    "TaskCancel",
    "TaskEvent",
    "TaskMessage",
    "TaskProgress",
    "TaskRef",
    "Therblig",
    "WorldLayout",
    "common_version",
    "decode",
    "encode",
    "json_schemas",
    "read",
]

PROTOCOL_VERSION = "6"                       # what this code writes unless told to speak an older version
SUPPORTED_VERSIONS = ("2", "3", "4", "5", "6")  # what it can write; it reads these and any later one
# Agents, blocks and missions name chunks of key expressions: no '/', no Zenoh wildcards or '$'.
ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
# A block id has no '-': in a task id, `clear_{block}-{round}` must read one way only.
BLOCK_ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_]{0,63}$"
# Positions and turns are numbers: NaN and infinity are no place on a table (JSON has neither).
Real = Annotated[float, Field(allow_inf_nan=False)]
Vec2 = tuple[Real, Real]
Vec3 = tuple[Real, Real, Real]
Quat = tuple[Real, Real, Real, Real]


class Keys:
    """Key expressions. `{agent}`, `{mission}` and `{block}` are ids without slashes."""

    ROOT = "tessera"
    ALIVE_ALL = "tessera/agents/*/alive/**"  # protocol 4's session tokens, and an older agent's bare one
    TASKS_ALL = "tessera/agents/*/**/tasks"  # every agent's tasks key, bare or its session's
    STATE_ALL = "tessera/agents/*/state"
    BLOCKS_ALL = "tessera/world/blocks/**"  # protocol 5's poses with their sender, and an older agent's bare ones
    SENSING = "tessera/world/sensing"       # queryable on the table's sensing: the whole table it senses
    EVENTS_ALL = "tessera/missions/*/events/*"
    PLANS_ALL = "tessera/missions/*/plan"
    LAYOUT = "tessera/world/layout"
    PLANNER_ALIVE = "tessera/planner/alive"
    POSES_ALL = "tessera/agents/*/pose"                # every agent's safety pose (issue 25)
    SAFETY_COMMANDS_ALL = "tessera/safety/*/command"   # the safety monitor's command to each arm
    SAFETY_ALIVE = "tessera/safety/alive"              # the safety monitor's liveliness token
    SAFETY_SUMMARY = "tessera/safety/summary"          # queryable on the safety monitor: what it measured
    SAFETY = "safety"  # the safety monitor's Zenoh user
    OBSERVER = "observer"  # the `moved_by` of the table's own sensing (a camera, or a test's fault injector)

    @staticmethod
    def alive(agent: str, session: str = "") -> str:
        """The agent's liveliness token: with its session (protocol 4), or bare (an older agent)."""
        return f"tessera/agents/{agent}/alive/{session}" if session else f"tessera/agents/{agent}/alive"

    @staticmethod
    def alive_any(agent: str) -> str:
        """Every liveliness token of one agent id, whichever version declared it."""
        return f"tessera/agents/{agent}/alive/**"

    @staticmethod
    def profile(agent: str) -> str:
        return f"tessera/agents/{agent}/profile"

    @staticmethod
    def tasks(agent: str, session: str = "") -> str:
        """Where the planner sends an agent's work: to the one session it gave the agent's id to
        (protocol 4), or to an older agent's bare key."""
        return f"tessera/agents/{agent}/sessions/{session}/tasks" if session else f"tessera/agents/{agent}/tasks"

    @staticmethod
    def pose(agent: str) -> str:
        """Where an agent streams its safety pose (`safety_pose`), 20 times a second or more."""
        return f"tessera/agents/{agent}/pose"

    @staticmethod
    def safety_command(arm: str) -> str:
        """Where the safety monitor commands an arm (`safety_command`): on every change and as its heartbeat."""
        return f"tessera/safety/{arm}/command"

    @staticmethod
    def estimate(agent: str) -> str:
        return f"tessera/agents/{agent}/estimate"

    @staticmethod
    def progress(agent: str) -> str:
        return f"tessera/agents/{agent}/progress"

    @staticmethod
    def state(agent: str) -> str:
        return f"tessera/agents/{agent}/state"

    @staticmethod
    def events(mission: str, agent: str) -> str:
        """Where `agent` reports on the tasks of `mission` (protocol 2: the sender is in the key)."""
        return f"tessera/missions/{mission}/events/{agent}"

    @staticmethod
    def mission_events(mission: str) -> str:
        """Every agent's events of one mission."""
        return f"tessera/missions/{mission}/events/*"

    @staticmethod
    def block(block: str, sender: str = "") -> str:
        """Where `sender` publishes a pose of `block` (protocol 5), or the bare key of an older agent."""
        return f"tessera/world/blocks/{block}/{sender}" if sender else f"tessera/world/blocks/{block}"

    @staticmethod
    def pose_key_of(key: str) -> tuple[str, str] | None:
        """The (block, sender) of a pose's key: sender "" on the bare key of protocol 4 and older
        (nobody vouches for who sent it); None for a key that is no pose's."""
        parts = key.split("/")
        if parts[:3] != ["tessera", "world", "blocks"] or len(parts) not in (4, 5) or not all(parts[3:]):
            return None
        return parts[3], parts[4] if len(parts) == 5 else ""

    @staticmethod
    def plan(mission: str) -> str:
        return f"tessera/missions/{mission}/plan"

    @staticmethod
    def faults(agent: str) -> str:
        """Simulated agents only: faults a test injects (sim_fault)."""
        return f"tessera/sim/faults/{agent}"

    @staticmethod
    def agent_of(key: str) -> str:
        """The {agent} chunk of a tessera/agents/{agent}/... key."""
        parts = key.split("/")
        return parts[2] if len(parts) > 2 and parts[:2] == ["tessera", "agents"] else ""

    @staticmethod
    def session_of(key: str) -> str:
        """The {session} chunk of a tessera/agents/{agent}/alive/{session} token; "" for a bare one."""
        parts = key.split("/")
        return parts[4] if len(parts) == 5 and parts[:2] == ["tessera", "agents"] and parts[3] == "alive" else ""

    @staticmethod
    def sender_of(key: str) -> str:
        """The {agent} chunk of a tessera/missions/{mission}/events/{agent} key: who sent the event,
        as far as the router's access rules vouch for it."""
        parts = key.split("/")
        ok = len(parts) == 5 and parts[0] == "tessera" and parts[1] == "missions" and parts[3] == "events"
        return parts[4] if ok else ""


_READING = "tessera_reading"  # validation context: a message read from the bus or the log
_SINCE_3 = {"since": "3"}     # a field added in version 3: left out when speaking version 2
_SINCE_6 = {"since": "6"}     # a field added in version 6: left out when speaking 5 or older
# The dispatch lease's epoch (version 6): which replica's word an assignment or a cancel is. An
# agent ignores one whose epoch is below the highest it has seen for that mission; none (a planner
# of version 5 or older, or one service alone): taken as before.
_EPOCH = dict(json_schema_extra=_SINCE_6, ge=1,
              description="the dispatch lease's epoch; an agent ignores a message of a lower epoch than it has seen for the mission")


def common_version(theirs: list[str] | tuple[str, ...] | None) -> str:
    """The highest version both this code and a peer speak. A peer that lists none speaks 2 (its
    profile predates the list); one that lists only later versions gets this code's latest."""
    spoken = {int(v) for v in (theirs or ("2",)) if v.isdigit()}
    both = spoken & {int(v) for v in SUPPORTED_VERSIONS}
    return str(max(both)) if both else PROTOCOL_VERSION


class _Message(BaseModel):
    # Unknown fields are ignored when a message is read from the bus (a later version may have
    # added them) and refused when code builds one (a misspelt field must not vanish).
    model_config = ConfigDict(extra="ignore")
    schema_version: str = Field(PROTOCOL_VERSION, pattern=r"^[0-9]+$")

    @model_validator(mode="before")
    @classmethod
    def _no_unknown_fields(cls, data: Any, info: ValidationInfo) -> Any:
        if isinstance(data, dict) and not (info.context or {}).get(_READING):
            unknown = sorted(set(data) - set(cls.model_fields))
            if unknown:
                raise ValueError(f"{cls.__name__} has no field {', '.join(map(repr, unknown))}")
        return data

    @field_validator("schema_version")
    @classmethod
    def _spoken(cls, version: str) -> str:
        if int(version) < 2:
            raise ValueError(f"protocol {version} is not spoken: version 2 moved the task events to "
                             "tessera/missions/{mission}/events/{agent} (docs/protocol.md)")
        return version


Id = Annotated[str, Field(pattern=ID_PATTERN, description="an id that is a chunk of key expressions")]
BlockId = Annotated[str, Field(pattern=BLOCK_ID_PATTERN, description="a block's id: a chunk of key expressions, no '-'")]


class FailureCode(StrEnum):
    """Why a task failed, for the planner to act on; the event's `reason` says it for people."""

    CANCELLED = "cancelled"        # withdrawn before it started (a task_cancel): no failure of the work
    OUT_OF_REACH = "out_of_reach"  # the block or the place is beyond this agent: not given to it again
    GRASP_FAILED = "grasp_failed"  # the block slipped or fell on the way: worth another try
    NOT_FOUND = "not_found"        # the block is not where the assignment says, or not lying flat
    BLOCKED = "blocked"            # the place is taken by another block
    MISPLACED = "misplaced"        # the block came to rest somewhere else than asked
    UNFIT = "unfit"                # this agent cannot handle such a block (too wide, too heavy): not again
    DECLINED = "declined"          # the agent (a person) said no
    ERROR = "error"                # the agent's own software failed
    OTHER = "other"                # anything else, and every failure of an agent that sends no code


# --- the world, as the planner serves it ---------------------------------------------------------

class LayoutBlock(_Message):
    type: Literal["layout_block"] = "layout_block"
    id: BlockId
    color: str
    position_m: Vec2
    size_m: float = 0.04
    mass_kg: float = 0.05


class LayoutStock(_Message):
    type: Literal["layout_stock"] = "layout_stock"
    id: Id
    center_m: Vec2
    size_m: Vec2


class LayoutAgent(_Message):
    """An agent as the world describes it; `model` holds the kinematics or the human timing model."""

    type: Literal["layout_agent"] = "layout_agent"
    id: Id
    kind: Literal["human", "manipulator"]
    base_m: Vec2
    home_m: Vec2
    reach_m: float
    payload_kg: float
    model: dict[str, Any] = {}


class WorldLayout(_Message):
    """Served by the planner on tessera/world/layout: the shared table every worker simulates."""

    type: Literal["world_layout"] = "world_layout"
    cols: int
    rows: int
    cell_pitch_m: float
    origin_m: Vec2
    blocks: list[LayoutBlock]
    stocks: list[LayoutStock]
    agents: list[LayoutAgent]
    protocol_versions: list[str] = Field(["2"], json_schema_extra=_SINCE_3,
                                         description="the versions the planner speaks")
    table: list[BlockPose] = Field([], json_schema_extra=_SINCE_3, description=(
        "where every block is now, as the planner's live table has it (a worker that joins late starts "
        "from there); `blocks` keeps the world's stock positions"))


class LayoutRequest(_Message):
    """The payload of a query of tessera/world/layout from an agent that speaks version 3 or later
    (an empty query gets the version 2 layout)."""

    type: Literal["layout_request"] = "layout_request"
    protocol_versions: list[str] = list(SUPPORTED_VERSIONS)


# --- agents -------------------------------------------------------------------------------------

class AgentProfile(_Message):
    """Answered by the queryable tessera/agents/{agent}/profile: what the agent is and can do."""

    type: Literal["agent_profile"] = "agent_profile"
    agent_id: Id
    kind: Literal["human", "manipulator"]
    name: str = ""
    skills: list[str] = ["pick_place"]
    base_m: Vec2
    reach_m: float
    payload_kg: float
    speed: float = Field(1.0, description="real-time factor the worker runs at; 0 means as fast as it can")
    simulated: bool = True
    protocol_versions: list[str] = Field(["2"], json_schema_extra=_SINCE_3, description=(
        "the versions the agent speaks; the planner speaks the highest one it knows too (none listed: 2)"))


class AgentState(_Message):
    """Published on tessera/agents/{agent}/state while working, a few times a second."""

    type: Literal["agent_state"] = "agent_state"
    agent_id: Id
    sim_time_s: float
    hand_position_m: Vec3
    task_id: str | None = None


class Therblig(_Message):
    """One step of a task as the planner models it; a simulated person samples its duration."""

    type: Literal["therblig"] = "therblig"
    name: Literal["transport_empty", "grasp", "transport_loaded", "release", "return"]
    mean_s: float
    sigma_s: float = 0.0


class TaskAssignment(_Message):
    """Planner -> agent on tessera/agents/{agent}/tasks: place block `block_id` on `cell`."""

    type: Literal["task_assignment"] = "task_assignment"
    mission_id: Id
    task_id: str
    agent_id: Id
    block_id: BlockId
    block_position_m: Vec2
    cell: tuple[int, int]
    cell_position_m: Vec2
    planned_start_s: float
    planned_duration_s: float
    therbligs: list[Therblig] = []
    epoch: int | None = Field(None, **_EPOCH)


class TaskCancel(_Message):
    type: Literal["task_cancel"] = "task_cancel"
    mission_id: Id
    task_id: str
    agent_id: Id
    reason: str = ""
    epoch: int | None = Field(None, **_EPOCH)


class ClearAssignment(_Message):
    """Planner -> agent on tessera/agents/{agent}/tasks: take block `block_id` from where it lies (a
    cell it should not be on) and put it down at `destination_m`, a free slot of stock `stock_id`."""

    type: Literal["clear_assignment"] = "clear_assignment"
    mission_id: Id
    task_id: str
    agent_id: Id
    block_id: BlockId
    block_position_m: Vec2
    destination_m: Vec2
    stock_id: str
    planned_start_s: float
    planned_duration_s: float
    therbligs: list[Therblig] = []
    epoch: int | None = Field(None, **_EPOCH)


TaskMessage = Annotated[TaskAssignment | ClearAssignment | TaskCancel, Field(discriminator="type")]


class SessionRefused(_Message):
    """Planner -> a second session claiming an agent id, on that session's own tasks key: it gets no
    work while another session holds the id. A worker that reads it stops, saying why."""

    type: Literal["session_refused"] = "session_refused"
    agent_id: Id
    session: Id = Field(description="the refused session (the key's {session} chunk)")
    held_by: str = Field(description="the session the planner gives this agent's work to ('': an agent of protocol 2 or 3)")
    reason: str


class StepBack(_Message):
    """Planner -> a person on their tasks key: a protective stop of `arm_id` has lasted while the
    person was idle and the arm has nothing left the person could take over (its last task is under
    way, in its gripper): step back from it, so the stop can lift. A request, not work: nothing to
    report, no epoch (a stale replica's ask moves nothing but a hand). A person's tablet shows it;
    the simulated person draws its hand back off the table, and starts its next task from there."""

    type: Literal["step_back"] = "step_back"
    mission_id: Id
    agent_id: Id = Field(description="the person asked")
    arm_id: Id = Field(description="the arm whose protective stop they are asked to lift by stepping back")
    reason: str = ""


class TaskEvent(_Message):
    """Agent -> planner on tessera/missions/{mission}/events/{agent}, `agent` being `agent_id`."""

    type: Literal["task_event"] = "task_event"
    mission_id: Id
    task_id: str
    agent_id: Id
    event: Literal["accepted", "started", "done", "failed"]
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    reason: str = ""
    code: FailureCode | None = Field(None, json_schema_extra=_SINCE_3,
                                     description="why it failed (with event 'failed'); `reason` says it in words")

    @property
    def failure(self) -> FailureCode | None:
        """The failure's code. An agent that speaks version 2 sends none, and says a withdrawn task
        with the reason "cancelled", the word that version documents."""
        if self.event != "failed":
            return None
        if self.code is not None:
            return self.code
        return FailureCode.CANCELLED if self.reason == "cancelled" else FailureCode.OTHER


class BlockPose(_Message):
    """Published on tessera/world/blocks/{block} after every move of that block."""

    type: Literal["block_pose"] = "block_pose"
    block_id: BlockId
    position_m: Vec3
    quaternion_wxyz: Quat
    moved_by: str
    cell: tuple[int, int] | None = None
    sim_time_s: float = 0.0


class SensedTable(_Message):
    """The reply of tessera/world/sensing (protocol 5): every block's pose as the table's sensing
    has it now (`moved_by` "observer", or whom it saw move the block)."""

    type: Literal["sensed_table"] = "sensed_table"
    poses: list[BlockPose]
    sim_time_s: float = 0.0


class Replan(_Message):
    """One repair of a running plan: why, what was decided, and what it cost."""

    type: Literal["replan"] = "replan"
    at_s: float = Field(description="mission clock when the deviation was handled")
    reason: Literal["agent_lost", "task_failed", "late", "cell_changed", "block_moved", "feedback", "protective_stop"]
    decision: Literal["shift", "reallocate"]
    makespan_before_s: float
    makespan_after_s: float
    solve_time_s: float = 0.0
    handled_in_s: float = Field(0.0, description="from the observation reaching the planner to the new assignments sent")
    tasks_changed: int = 0
    detail: str = Field("", description="the deviation in words")
    plan_time_s: float | None = Field(None, json_schema_extra=_SINCE_3, description=(
        "plan seconds at which the revision takes effect: no waiting task of it starts earlier"))
    objective_before: float | None = Field(None, json_schema_extra=_SINCE_3,
                                           description="the plan's objective before the repair")
    objective_after: float | None = Field(None, json_schema_extra=_SINCE_3,
                                          description="the plan's objective after it (the problem's weights)")


class PlannedTask(_Message):
    """One task of the plan in force: a place (`cell`) or a clear (`destination_m`)."""

    type: Literal["planned_task"] = "planned_task"
    task_id: str
    kind: Literal["place", "clear"]
    agent_id: str
    block_id: str
    cell: tuple[int, int] | None = Field(None, description="place: the target cell; clear: the cell it is taken from")
    destination_m: Vec2 | None = None
    planned_start_s: float
    planned_end_s: float
    status: Literal["waiting", "released", "accepted", "started", "done", "failed", "cancelled"]
    attempt: int = Field(1, ge=1, description="the task goes to its agent as task_id, then task_id.2, .3 ... when redone")
    source_id: str | None = Field(None, json_schema_extra=_SINCE_3,
                                  description="the group of interchangeable blocks it draws from")
    booked_s: float | None = Field(None, json_schema_extra=_SINCE_3,
                                   description="the duration booked for its agent, before any pace")
    stock_id: str | None = Field(None, json_schema_extra=_SINCE_3, description="clear: the stock its block goes to")


class PlanUpdate(_Message):
    """Planner -> all on tessera/missions/{mission}/plan after every repair: the whole plan in force."""

    type: Literal["plan_update"] = "plan_update"
    mission_id: Id
    revision: int = Field(ge=1, description="1 for the first repair, then counting up by one, across restarts")
    replan: Replan
    tasks: list[PlannedTask]


class SimFault(_Message):
    """Tests -> a simulated worker on tessera/sim/faults/{agent}: slow (from now on every task takes
    `factor` times as long), drop (the next grasp fails and the block falls) or intrude (a simulated
    person reaches into `cell`, holds there a moment, or up to `hold_s` once idle, and takes the hand back)."""

    type: Literal["sim_fault"] = "sim_fault"
    agent_id: Id
    kind: Literal["slow", "drop", "intrude"]
    factor: float = Field(1.0, gt=0)
    cell: tuple[int, int] | None = Field(None, json_schema_extra=_SINCE_6, description="intrude: the cell reached into")
    hold_s: float | None = Field(None, gt=0, le=600, json_schema_extra=_SINCE_6, description=(
        "intrude: the hand is left over the cell up to this long, once the person is idle, until given work or "
        "asked to step back (absent: a moment's hold)"))


# --- run-time safety (issue 25; docs/safety.md) ---------------------------------------------------

SafetyMode = Literal["full", "reduced", "stop"]


class _Part(BaseModel):
    """A part of a message, kept small (no type, no version of its own), read leniently like one."""

    model_config = ConfigDict(extra="ignore")

    @model_validator(mode="before")
    @classmethod
    def _no_unknown_fields(cls, data: Any, info: ValidationInfo) -> Any:
        return _Message._no_unknown_fields.__func__(cls, data, info)


class BodyCapsule(_Part):
    """A segment from `a_m` to `b_m` swept by a ball of `radius_m`: one link of an arm."""

    name: str
    a_m: Vec3
    b_m: Vec3
    radius_m: float = Field(ge=0)


class BodySphere(_Part):
    """A ball around a body part: a person's hand."""

    name: str
    center_m: Vec3
    radius_m: float = Field(ge=0)


class SafetyPose(_Message):
    """Agent -> the safety monitor on tessera/agents/{agent}/pose, at a steady wall-clock rate (20 Hz
    or more) while the agent runs: where its body is. An arm sends its link capsules, its tool point
    and the state of its speed governor; a person sends their hands. Positions are table frame, metres;
    speeds are metres per second of the agent's own clock (sim seconds for a simulator)."""

    type: Literal["safety_pose"] = "safety_pose"
    agent_id: Id
    kind: Literal["human", "manipulator"]
    seq: int = Field(ge=0, description="counts up by one per pose of this agent's session")
    wall_time_s: float = Field(description="Unix time the pose was sampled")
    sim_time_s: float = 0.0
    time_factor: float = Field(1.0, ge=0, description=(
        "the agent's seconds per wall-clock second: 1 for a real agent, the worker's speed for a simulator, "
        "0 for one that runs flat out (no bound on its reaction in its own time exists then)"))
    capsules: list[BodyCapsule] = Field([], description="an arm's links")
    hands: list[BodySphere] = Field([], description="a person's hands")
    tool_m: Vec3 | None = Field(None, description="an arm's tool point")
    speed_m_s: float = Field(0.0, ge=0, description="the fastest point of the body, as measured")
    max_speed_m_s: float | None = Field(None, ge=0, description="an arm: the most any of its points moves at full speed")
    stop_time_s: float | None = Field(None, ge=0, description="an arm: its time to rest from full speed (a linear ramp)")
    speed_scale: float = Field(1.0, ge=0, le=1, description="an arm: the share of its speed it runs at now")
    obeying: Literal["full", "reduced", "stop", "silent", "unmonitored"] | None = Field(None, description=(
        "an arm: the command it follows: the monitor's mode, 'silent' (it heard no command for too long and "
        "stops by itself) or 'unmonitored' (started with --no-safety)"))
    command_seq: int | None = Field(None, description="an arm: the seq of the monitor's command it follows")


class SafetyCommand(_Message):
    """The safety monitor -> an arm on tessera/safety/{arm}/command: on every change of mode and as a
    heartbeat (20 Hz or more). An arm that hears none for 200 ms stops by itself."""

    type: Literal["safety_command"] = "safety_command"
    arm_id: Id
    mode: SafetyMode
    speed_scale: float = Field(ge=0, le=1, description="the share of its full speed the arm may run at: 1, reduced, 0")
    seq: int = Field(ge=0, description="counts up by one per command of this monitor's session")
    monitor: str = Field(description="the monitor's session: a new one starts its seq again")
    wall_time_s: float = Field(description="Unix time the command was decided")
    separation_m: float | None = Field(None, description="the least separation from a person's hand to this arm")
    protective_distance_m: float | None = Field(None, description="the separation this arm needs now, for its speed")
    person: str | None = Field(None, description="the person nearest the arm")
    reason: str = ""


class SafetyTransition(_Part):
    """One change of an arm's commanded mode, in a `safety_summary`."""

    arm_id: str
    mode: SafetyMode
    wall_time_s: float
    separation_m: float | None = None
    protective_distance_m: float | None = None
    person: str | None = None
    reason: str = ""


class SafetySummary(_Message):
    """The reply of tessera/safety/summary: what the monitor measured since it started. Durations are
    the agents' own seconds (wall seconds times their time factor: plan seconds for a simulation)."""

    type: Literal["safety_summary"] = "safety_summary"
    monitor: str
    since_wall_s: float
    arms: list[str] = []
    people: list[str] = []
    evaluations: int = 0
    min_separation_m: float | None = None
    protective_distance_m: float | None = Field(None, description=(
        "the protective distance at the moment of the least separation, for the arm's speed then"))
    min_separation_arm: str | None = None
    min_separation_person: str | None = None
    min_separation_arm_speed_m_s: float | None = None
    violations_s: float = Field(0.0, description=(
        "time with an arm moving while the separation was below the protective distance for its speed"))
    stops: int = Field(0, description="protective stops commanded")
    reduced_speed_s: float = 0.0
    stopped_s: float = 0.0
    monitor_p50_ms: float | None = Field(None, description="loop latency, a pose in to the commands out, wall ms")
    monitor_p99_ms: float | None = None
    monitor_budget_ms: float | None = Field(None, description="what the protective distances assume it takes")
    monitor_over_budget: int = Field(0, description="poses it took longer than its budget over")
    pose_age_p99_ms: float | None = Field(None, description="how old poses were on arrival, wall ms (one clock)")
    transitions: list[SafetyTransition] = []


class TaskProgress(_Message):
    type: Literal["task_progress"] = "task_progress"
    mission_id: Id
    task_id: str
    block_id: BlockId
    ok: bool
    reason: str = ""
    code: FailureCode | None = Field(None, json_schema_extra=_SINCE_3, description="why it failed, when it did")
    block_pose: BlockPose | None = None
    runs: int = Field(1, description="how many times the agent executed it (a correct planner never makes this 2)")


class AgentProgress(_Message):
    """Answered by the queryable tessera/agents/{agent}/progress: what the agent has done and is
    doing, so that a restarted planner learns what happened while it was away."""

    type: Literal["agent_progress"] = "agent_progress"
    agent_id: Id
    finished: list[TaskProgress] = []
    current: str | None = Field(None, description="'{mission_id}/{task_id}' of the task in hand")
    queued: list[str] = []


class EstimateRequest(_Message):
    """Asked of the queryable tessera/agents/{agent}/estimate before allocating (FlexHRC)."""

    type: Literal["estimate_request"] = "estimate_request"
    block_position_m: Vec2
    cell_position_m: Vec2


class EstimateReply(_Message):
    type: Literal["estimate_reply"] = "estimate_reply"
    agent_id: Id
    feasible: bool
    duration_s: float
    reason: str = ""


_MESSAGES = (WorldLayout, LayoutRequest, AgentProfile, AgentState, TaskAssignment, ClearAssignment, TaskCancel,
             TaskEvent, BlockPose, EstimateRequest, EstimateReply, AgentProgress, PlanUpdate, SimFault, SessionRefused,
             SensedTable, SafetyPose, SafetyCommand, SafetySummary, StepBack)
_MESSAGE_SINCE: dict[type[BaseModel], int] = {LayoutRequest: 3, SessionRefused: 4, SensedTable: 5,  # messages a version added
                                              SafetyPose: 5, SafetyCommand: 5, SafetySummary: 5, StepBack: 6}
Message = Annotated[Union[_MESSAGES], Field(discriminator="type")]  # noqa: UP007 (a Union over the tuple: | cannot spell it)
_MESSAGE = TypeAdapter(Message)
M = TypeVar("M", bound=BaseModel)


def encode(message: BaseModel, version: str = PROTOCOL_VERSION) -> bytes:
    """The message as a peer speaking `version` reads it: the fields added after that version left
    out, and `schema_version` that version, in every part of it."""
    if version == PROTOCOL_VERSION:
        return message.model_dump_json().encode()
    if int(version) < _MESSAGE_SINCE.get(type(message), 2):
        raise ValueError(f"a {getattr(message, 'type', type(message).__name__)} is not a message of protocol {version}")
    return json.dumps(_as_version(message, message.model_dump(mode="json"), int(version)),
                      separators=(",", ":")).encode()


def _as_version(message: BaseModel, data: dict, version: int) -> dict:
    for name, field in type(message).model_fields.items():
        extra = field.json_schema_extra if isinstance(field.json_schema_extra, dict) else {}
        if int(extra.get("since", 0)) > version:
            data.pop(name, None)
            continue
        value = getattr(message, name)
        parts = value if isinstance(value, (list, tuple)) else [value]
        dumped = data[name] if isinstance(value, (list, tuple)) else [data[name]]
        for part, part_data in zip(parts, dumped):
            if isinstance(part, BaseModel):
                _as_version(part, part_data, version)
    if "schema_version" in data:
        data["schema_version"] = str(version)
    return data


def decode(payload: bytes | str) -> BaseModel:
    """Any protocol message, read as the bus delivers it (fields of a later version ignored);
    raises pydantic.ValidationError for anything else."""
    return _MESSAGE.validate_json(payload, context={_READING: True})


def read(model: type[M], payload: bytes | str | dict) -> M:
    """A payload from the bus, or one stored in a log, as `model`, read leniently like `decode`."""
    if isinstance(payload, dict):
        return model.model_validate(payload, context={_READING: True})
    return model.model_validate_json(payload, context={_READING: True})


def json_schemas() -> dict[str, Any]:
    """The JSON Schema of every payload, keyed by its `type`."""
    return {
        "protocol_version": PROTOCOL_VERSION,
        "supported_versions": list(SUPPORTED_VERSIONS),
        "messages": {m.model_fields["type"].default: m.model_json_schema() for m in _MESSAGES},
        "keys": {
            "tessera/agents/{agent}/alive/{session}": "liveliness token of a live agent's session (protocol 4)",
            "tessera/agents/{agent}/alive": "liveliness token of a live agent of protocol 2 or 3",
            "tessera/agents/{agent}/profile": "queryable -> agent_profile",
            "tessera/agents/{agent}/sessions/{session}/tasks": (
                "planner -> the agent's session: task_assignment | clear_assignment | task_cancel | session_refused"
                " | step_back (to a person)"),
            "tessera/agents/{agent}/tasks": "planner -> an agent of protocol 2 or 3: task_assignment | clear_assignment | task_cancel",
            "tessera/agents/{agent}/estimate": "queryable: estimate_request -> estimate_reply",
            "tessera/agents/{agent}/progress": "queryable -> agent_progress (tasks finished, in hand, queued)",
            "tessera/agents/{agent}/state": "agent -> all: agent_state",
            "tessera/missions/{mission}/events/{agent}": "agent -> planner: task_event about its own tasks",
            "tessera/world/blocks/{block}/{sender}": (
                "the sender (the agent that moved the block, or the observer) -> all: block_pose (protocol 5)"),
            "tessera/world/blocks/{block}": "an agent of protocol 4 or older -> all: block_pose, a claim from an unknown sender",
            "tessera/world/sensing": "queryable on the table's sensing (the observer) -> sensed_table (protocol 5)",
            "tessera/missions/{mission}/plan": "planner -> all: plan_update after every repair",
            "tessera/sim/faults/{agent}": "tests -> simulated worker: sim_fault (slow, drop, intrude); simulation only",
            "tessera/agents/{agent}/pose": "agent -> the safety monitor: safety_pose, 20 Hz or more (an arm's capsules, a person's hands)",
            "tessera/safety/{arm}/command": "the safety monitor -> the arm: safety_command (full, reduced, stop), also its heartbeat",
            "tessera/safety/alive": "liveliness token of the safety monitor",
            "tessera/safety/summary": "queryable on the safety monitor -> safety_summary (what it measured)",
            "tessera/world/layout": "queryable on the planner: (layout_request | nothing) -> world_layout",
            "tessera/planner/alive": "liveliness token of the planner (workers stop when it is gone for long)",
        },
    }

