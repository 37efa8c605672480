"""Tessera's MuJoCo simulation: the table scene, an articulated arm with a friction grasp, and a
kinematic hand standing in for a person. A pure library: it imports mujoco, numpy and pillow only,
never prints, and reports failures as results (`PlaceResult`) or `SimError` exceptions.

    from sim import TableSim, ArmController
    sim = TableSim(world, "r1")
    result = ArmController(sim, "r1").pick_and_place("b03", (1, 0))

See docs/sim.md.
"""

from ._gl import choose_gl_backend

choose_gl_backend()  # before the first `import mujoco`

from .arm import ArmController  # noqa: E402
from .errors import AgentKindError, RenderError, SimError, SimWorldError, TaskError, UnknownObjectError  # noqa: E402
from .hand import HandController  # noqa: E402
from .results import PHASES, PlaceResult  # noqa: E402
from .scene import TableSim, scene_xml  # noqa: E402
from .world import AgentSpec, BlockSpec, SimWorld, StockSpec  # noqa: E402

__all__ = [
    "PHASES",
    "AgentKindError",
    "AgentSpec",
    "ArmController",
    "BlockSpec",
    "HandController",
    "SimWorldError",
    "PlaceResult",
    "RenderError",
    "SimError",
    "StockSpec",
    "SimWorld",
    "TableSim",
    "TaskError",
    "UnknownObjectError",
    "scene_xml",
]
