"""The people a store has seen: their learned duration models, rebuilt from the store's observed
durations on the world's model (domain/duration_model.py), and the view of one agent that
`GET /v1/agents/{id}` and `tessera agents show` give.

An observation is kept only for a person of the world (an arm's durations are its kinematic
estimate, re-checked by simulation, not learned here). The model is rebuilt from the world's prior
and every observation in order on each read: a store keeps what was seen, never a posterior that a
changed world model would leave stale.
"""

from __future__ import annotations

from collections import defaultdict
from typing import TYPE_CHECKING, Any

from planner_service.domain.duration_model import DurationModel, Observation
from planner_service.domain.fatigue import doses
from planner_service.domain.world import Agent, World

from .preferences import view as preferences_view
from .store import DurationRow, Store

if TYPE_CHECKING:
    from planner_service.execution.tasks import TaskRecord

__all__ = ["PLAUSIBLE_RATIO", "agent_view", "duration_models", "keep_observation", "learned_world", "model_of",
           "observations"]

# A task's time over the world model's mean that a person can take. Beyond it the time is not theirs
# (a 'done' confirmed long after, events of a worker whose clock the service does not share): kept
# out, since one such value in a log-normal model moves the posterior more than a mission of true ones.
PLAUSIBLE_RATIO = (0.25, 4.0)


def keep_observation(store: Store, world: World, mission_id: str, record: TaskRecord, took_s: float) -> bool:
    """A task confirmed done: keep how long it took, if a person of the world did it and its time
    is one they were seen to take (a task done while the service was away, or whose 'done' stood for
    its booking, says nothing of their pace). False when nothing was kept."""
    agent = world.agent(record.agent_id)
    if agent is None or agent.kind != "human" or record.mean_s is None or not record.took_seen:
        return False
    observation = Observation(took_s, record.mean_s)
    if not observation.usable or not PLAUSIBLE_RATIO[0] <= took_s / record.mean_s <= PLAUSIBLE_RATIO[1]:
        return False
    return store.add_duration(
        agent.id, took_s, record.mean_s, mission_id=mission_id, task_id=record.wire_id, start_s=record.plan_start_s, end_s=record.plan_end_s
    )


def observations(rows: list[DurationRow]) -> list[Observation]:
    """The store's rows of one person as observations, each with the dose of work they carried when
    it started (domain/fatigue.py): per mission, in the order the tasks started, from rested at its
    start; a gap between one task's end and the next one's start is rest. Rows of an older store
    without start times follow one another at once."""
    by_mission: dict[str, list[DurationRow]] = defaultdict(list)
    for row in rows:
        by_mission[row.mission_id].append(row)
    out = []
    for mission_rows in by_mission.values():
        if all(r.start_s is not None for r in mission_rows):
            mission_rows = sorted(mission_rows, key=lambda r: r.start_s or 0.0)
        for row, dose_s in zip(mission_rows, doses((r.start_s, r.took_s) for r in mission_rows), strict=True):
            out.append(Observation(row.took_s, row.mean_s, dose_s / 60))
    return out


def model_of(agent: Agent, store: Store | None) -> DurationModel | None:
    """A person's model: the world's prior, updated by what the store saw of them; None for an arm."""
    if agent.kind != "human" or agent.timing is None:
        return None
    rows = store.durations(agent.id) if store is not None else []
    return DurationModel.from_timing(agent.timing, observations(rows))


def duration_models(store: Store, world: World) -> dict[str, DurationModel]:
    """Every person's model, by agent id."""
    out = {}
    for agent in world.agents:
        model = model_of(agent, store)
        if model is not None:
            out[agent.id] = model
    return out


def learned_world(world: World, store: Store) -> World:
    """The world whose people book with what the store learned of them."""
    return world.with_duration_models(duration_models(store, world))


def agent_view(world: World, store: Store | None, agent_id: str) -> dict[str, Any] | None:
    """`{"id", "kind", "model": {"prior", "posterior", "observations", ...}, "preferences": [...]}` (the
    person's preferences that hold: service/preferences.py), or None if the world has no such agent."""
    agent = world.agent(agent_id)
    if agent is None:
        return None
    model = model_of(agent, store)
    if model is None:
        shown: dict[str, Any] = {"kind": "kinematic estimate (not learned)", "prior": None, "posterior": None, "observations": 0}
    else:
        shown = model.to_json()
    return {"id": agent.id, "kind": agent.kind, "model": shown,
            "preferences": preferences_view(store, agent.id) if agent.kind == "human" else []}
