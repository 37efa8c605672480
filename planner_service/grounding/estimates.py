"""What the agents said about the options grounding gives them (FlexHRC: ask before allocating).

Grounding turns every (task, agent, source) option into one `EstimateQuery`: the source's farthest
block (the one the built-in model finds longest, which every block of the source then meets) and
the cell's centre, exactly the two positions of the protocol's `estimate_request`. Whoever asks the
agents (planner_service/execution/estimates.py, over Zenoh) hands the answers back as a plain
`EstimateTable`; grounding itself never talks to the bus.

How an answer is used (docs/protocol.md says the same to agent writers):
- `feasible: false` removes the option, and the agent's reason is the one explanations give;
- a manipulator's `duration_s > 0` is the duration booked;
- a person's `duration_s > 0` is their mean: the plan books it plus the chance margin
  sigma * Phi^-1(p_min) of the planner's model of that person, as for the built-in mean;
- `duration_s` 0, or no answer in time, leaves the built-in model's duration (domain/durations.py);
- a person whose learned model (domain/duration_model.py) has seen them books its posterior's p_min
  quantile whatever they answer about the duration (their observed times supersede their own
  estimate; `feasible: false` still removes the option): 'learned'.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from planner_service.domain.durations import TaskEstimate
from planner_service.domain.world import Agent, Cell, Point

__all__ = ["AgentEstimate", "EstimateQuery", "EstimateTable", "Estimator", "booked_duration_s", "duration_notes"]


def _key(agent_id: str, block: Point, cell: Point) -> tuple:
    # Positions to a tenth of a millimetre: the same block and cell however they were computed.
    return (agent_id, round(block[0], 4), round(block[1], 4), round(cell[0], 4), round(cell[1], 4))


@dataclass(frozen=True)
class EstimateQuery:
    """One option's question to its agent."""

    agent_id: str
    source_id: str
    cell: Cell
    block_position_m: Point
    cell_position_m: Point

    @property
    def key(self) -> tuple:
        return _key(self.agent_id, self.block_position_m, self.cell_position_m)


@dataclass(frozen=True)
class AgentEstimate:
    """An agent's answer to one query, as the protocol's estimate_reply has it."""

    feasible: bool
    duration_s: float
    reason: str = ""


@dataclass(frozen=True)
class EstimateTable:
    """The answers gathered so far, keyed by (agent, block position, cell position)."""

    answers: dict[tuple, AgentEstimate] = field(default_factory=dict)
    timeout_s: float = 0.5

    def get(self, query: EstimateQuery) -> AgentEstimate | None:
        return self.answers.get(query.key)

    def merged(self, other: EstimateTable) -> EstimateTable:
        return EstimateTable({**self.answers, **other.answers}, other.timeout_s)

    def for_cell(self, agent_id: str, cell_xy: Point) -> list[tuple[Point, AgentEstimate]]:
        """Every answer of this agent about this cell, with the block position it was about."""
        index = self._by_cell()
        return index.get((agent_id, round(cell_xy[0], 4), round(cell_xy[1], 4)), [])

    def _by_cell(self) -> dict[tuple, list[tuple[Point, AgentEstimate]]]:
        cached = self.__dict__.get("_index")
        if cached is None:
            cached = defaultdict(list)
            for (agent, bx, by, cx, cy), answer in self.answers.items():
                cached[(agent, cx, cy)].append(((bx, by), answer))
            object.__setattr__(self, "_index", cached)
        return cached


# Whoever gathers estimates: the queries in, the answers (of those it got) out.
Estimator = Callable[[list[EstimateQuery]], EstimateTable]


def booked_duration_s(agent: Agent, built_in: TaskEstimate, answer: AgentEstimate | None) -> tuple[float, str]:
    """The duration an option books, and where it came from: 'estimate', 'learned' or 'built-in'."""
    learned = agent.duration_model
    if agent.kind == "human" and learned is not None and learned.learned:
        return built_in.duration_s, "learned"
    if answer is None or not answer.feasible or not answer.duration_s > 0 or answer.duration_s == float("inf"):
        return built_in.duration_s, "built-in"
    if agent.kind == "human":
        # Their answer is a mean: the chance margin of the planner's model still goes on top.
        return answer.duration_s + max(0.0, built_in.duration_s - built_in.mean_s), "estimate"
    return answer.duration_s, "estimate"


def duration_notes(agents: Iterable[Agent], used: Iterable[tuple[str, str]], declined: Iterable[tuple[str, str]],
                   timeout_s: float) -> list[str]:
    """The plan's notes on which durations came from whom: `used` holds (agent, 'estimate' |
    'built-in') per option booked, `declined` (agent, reason) per option an agent refused."""
    counts = Counter(used)
    refusals: dict[str, Counter] = defaultdict(Counter)
    for agent_id, reason in declined:
        refusals[agent_id][reason] += 1
    notes = []
    for agent in agents:
        own, model = counts[(agent.id, "estimate")], counts[(agent.id, "built-in")]
        learned = counts[(agent.id, "learned")]
        if not own and not model and not learned and not refusals[agent.id]:
            continue
        parts = []
        if own:
            what = "its mean plus the chance margin" if agent.kind == "human" else "its duration"
            parts.append(f"{own} option{'s' if own != 1 else ''} from {agent.id}'s own estimate ({what})")
        if learned:
            seen = len(agent.duration_model.observations) if agent.duration_model is not None else 0
            parts.append(f"{learned} option{'s' if learned != 1 else ''} from {agent.id}'s learned model "
                         f"({seen} task{'s' if seen != 1 else ''} observed)")
        if model:
            parts.append(f"{model} from the built-in model (no duration from {agent.id} within {timeout_s:g} s)")
        notes.append(f"durations of {agent.id}: " + "; ".join(parts) if parts else f"durations of {agent.id}: none booked")
        if refusals[agent.id]:
            total = sum(refusals[agent.id].values())
            shown = "; ".join(reason for reason, _ in refusals[agent.id].most_common(3))
            more = " ..." if len(refusals[agent.id]) > 3 else ""
            notes.append(f"{agent.id} declined {total} of the options it was asked about: {shown}{more}")
    return notes
