"""A running mission as the fault injector (agents/faults.py) reads it: the table and the plan in
force, without handing it the dispatcher itself."""

from __future__ import annotations

from typing import TYPE_CHECKING

from planner_service.domain.status import TaskKind, TaskStatus

from .tasks import ACTIVE, OPEN

if TYPE_CHECKING:
    from .dispatcher import Dispatcher

__all__ = ["DispatcherView", "fault_hook"]


class DispatcherView:
    def __init__(self, d: Dispatcher):
        self.d = d

    def now_s(self) -> float:
        return self.d.now()

    def done_count(self) -> int:
        return len(self.d.state.with_status(TaskStatus.DONE))

    def target_cells(self):
        return list(self.d.adaptation.target)

    def occupied(self):
        return self.d.table.occupied()

    def free_blocks(self):
        return self.d.table.free_blocks()

    def block_xy(self, block_id: str):
        return self.d.table.xy(block_id)

    def free_slots(self):
        taken = [r.destination_m for r in self.d.records.values() if r.status in ACTIVE and r.destination_m]
        return [xy for _, xy in self.d.table.free_slots(taken)]

    def moving_blocks(self) -> set[str]:
        return {r.block_id for r in self.d.records.values() if r.status == TaskStatus.STARTED}

    def sent_blocks(self) -> set[str]:
        return {r.block_id for r in self.d.records.values() if r.status in ACTIVE}

    def reserved_blocks(self) -> set[str]:
        return self.d.state.reserved_blocks()

    def place_task(self, cell):
        task = next((r for r in self.d.records.values() if r.kind == TaskKind.PLACE and r.cell == cell
                     and r.status not in (TaskStatus.CANCELLED, TaskStatus.FAILED)), None)
        return None if task is None else (task.status in OPEN, task.agent_id)


def fault_hook(injector):
    """The injector as a dispatcher hook."""
    return lambda d: injector(DispatcherView(d))
