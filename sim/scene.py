"""The MuJoCo scene built from a `SimWorld`, and `TableSim`, which steps and renders it.

Scene structure (names are part of the contract):

- `table`: a box whose top is z = 0; `cell_<col>_<row>` thin visual tiles (a checkerboard, with a
  dark strip `grid_far_edge` along the far edge, beside row 0); `stock_<id>` visual tiles;
- `block_<id>`: one free body per block (a box geom of the same name, condim 4, friction 1.2);
- arms: `sim/assets/arm.xml` attached at each arm's base with the prefix `<agent>/`
  (`r1/shoulder_pan`, `r1/grip`, ...), its base +x turned towards the grid's origin; per block a
  disabled weld `<agent>/grasp_<block>` between the arm's hand and the block (the optional grasp
  assist, off by default);
- people: a mocap body `<agent>/hand` (visual only) and a visual torso `<agent>/torso` at the base;
  per block a disabled weld `<agent>/carry_<block>` that carries a block while the hand holds it;
- cameras: `top` (orthographic, straight down; the image shows row 0 at the top and col 0 at the
  left) and `front` (perspective, from the people's side);
- a keyframe `home`: blocks in their stock slots, arms folded at home.

An agent's own scene (agent_id given) holds the table, every block and that agent's body only;
agent_id=None gives the viewer scene with every agent (for snapshots).
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np

from ._gl import gl_backend_note
from .errors import RenderError, UnknownObjectError
from .world import AgentSpec, SimWorld

__all__ = [
    "ARM_XML",
    "HAND_HOME_Z_M",
    "TIMESTEP_S",
    "TableSim",
    "arm_link_scale",
    "block_color_rgba",
    "build_spec",
    "scene_xml",
]

ARM_XML = Path(__file__).resolve().parent / "assets" / "arm.xml"
TIMESTEP_S = 0.002
HAND_HOME_Z_M = 0.15          # a person's hand rests this high above the table
TABLE_THICKNESS_M = 0.04
MAX_MIRROR_HEIGHT_M = 2.0     # no block of a mirrored pose is higher above the table than this
TILE_Z_M = 0.0004             # visual tiles float this much above the collision surface
BLOCK_FRICTION = (1.2, 0.02, 0.0001)

_COLORS = {
    "red": (0.85, 0.12, 0.10), "blue": (0.10, 0.25, 0.85), "green": (0.10, 0.65, 0.20),
    "yellow": (0.95, 0.80, 0.10), "orange": (0.95, 0.50, 0.10), "purple": (0.55, 0.20, 0.70),
    "white": (0.96, 0.96, 0.96), "black": (0.08, 0.08, 0.08), "grey": (0.5, 0.5, 0.5),
    "gray": (0.5, 0.5, 0.5), "pink": (0.95, 0.50, 0.65), "cyan": (0.10, 0.75, 0.80),
}


def block_color_rgba(color: str) -> tuple[float, float, float, float]:
    """RGBA for a colour name or '#rrggbb'; unknown names are grey."""
    name = color.strip().lower()
    if name in _COLORS:
        return (*_COLORS[name], 1.0)
    if name.startswith("#") and len(name) == 7:
        try:
            return (int(name[1:3], 16) / 255, int(name[3:5], 16) / 255, int(name[5:7], 16) / 255, 1.0)
        except ValueError:
            pass
    return (0.5, 0.5, 0.5, 1.0)


def _bounds(world: SimWorld) -> tuple[float, float, float, float]:
    """x_min, x_max, y_min, y_max of the table top: the grid, stocks, blocks and arm bases."""
    ox, oy = world.origin_m
    hw, hd = world.half_extent_m
    xs, ys = [ox - hw, ox + hw], [oy - hd, oy + hd]
    for stock in world.stocks:
        xs += [stock.center_m[0] - stock.size_m[0] / 2, stock.center_m[0] + stock.size_m[0] / 2]
        ys += [stock.center_m[1] - stock.size_m[1] / 2, stock.center_m[1] + stock.size_m[1] / 2]
    for block in world.blocks:
        xs += [block.position_m[0] - block.size_m, block.position_m[0] + block.size_m]
        ys += [block.position_m[1] - block.size_m, block.position_m[1] + block.size_m]
    for agent in world.agents:
        if agent.kind == "manipulator":
            xs += [agent.base_m[0] - 0.1, agent.base_m[0] + 0.1]
            ys += [agent.base_m[1] - 0.1, agent.base_m[1] + 0.1]
    margin = 0.06
    return min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin


def _arm_yaw(world: SimWorld, agent: AgentSpec) -> float:
    """An arm's base faces the grid's origin."""
    dx = world.origin_m[0] - agent.base_m[0]
    dy = world.origin_m[1] - agent.base_m[1]
    return math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-9 else 0.0


def _add_classes(spec: mujoco.MjSpec) -> dict[str, mujoco.MjsDefault]:
    """Visual-only geom classes: no collisions, no mass."""
    classes = {}
    for name, rgba in (("decor", None), ("person", (0.35, 0.45, 0.6, 0.9)), ("person_skin", (0.93, 0.74, 0.62, 1.0))):
        default = spec.add_default(name, spec.default)
        default.geom.contype = default.geom.conaffinity = 0
        default.geom.group = 1
        default.geom.density = 0.0
        if rgba is not None:
            default.geom.rgba = rgba
        classes[name] = default
    return classes


def _add_settings(spec: mujoco.MjSpec, world: SimWorld) -> None:
    """Physics options (STACK-NOTES' friction grasp), statistics, offscreen size, materials."""
    x0, x1, y0, y1 = _bounds(world)
    spec.modelname = "tessera_table"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10
    spec.stat.center = [(x0 + x1) / 2, (y0 + y1) / 2, 0.1]
    spec.stat.extent = max(x1 - x0, y1 - y0)
    spec.visual.global_.offwidth = spec.visual.global_.offheight = 1280
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.15, 0.15, 0.15]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.quality.shadowsize = 0
    for name, rgba in (("table", (0.58, 0.45, 0.33, 1)), ("tile_a", (0.92, 0.92, 0.89, 1)),
                       ("tile_b", (0.74, 0.75, 0.73, 1)), ("stock", (0.96, 0.88, 0.55, 1))):
        spec.add_material(name=name, rgba=rgba)


def _add_table(spec: mujoco.MjSpec, world: SimWorld, decor: mujoco.MjsDefault) -> None:
    """The table top (the only collision surface), its legs, the grid's tiles and the stock areas."""
    box = mujoco.mjtGeom.mjGEOM_BOX
    body = spec.worldbody
    x0, x1, y0, y1 = _bounds(world)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    body.add_geom(name="table", type=box, size=[(x1 - x0) / 2, (y1 - y0) / 2, TABLE_THICKNESS_M / 2],
                  pos=[cx, cy, -TABLE_THICKNESS_M / 2], material="table", friction=[1.0, 0.02, 0.0001])
    for x, y in ((x0 + 0.05, y0 + 0.05), (x0 + 0.05, y1 - 0.05), (x1 - 0.05, y0 + 0.05), (x1 - 0.05, y1 - 0.05)):
        body.add_geom(decor, type=box, size=[0.025, 0.025, 0.36], pos=[x, y, -TABLE_THICKNESS_M - 0.36],
                      material="table")
    half_tile = world.cell_pitch_m / 2 - 0.0015
    for row in range(world.rows):
        for col in range(world.cols):
            x, y = world.cell_center_m((col, row))
            body.add_geom(decor, name=f"cell_{col}_{row}", type=box, size=[half_tile, half_tile, TILE_Z_M / 2],
                          pos=[x, y, TILE_Z_M / 2], material="tile_a" if (col + row) % 2 == 0 else "tile_b")
    ox, oy = world.origin_m
    hw, hd = world.half_extent_m
    body.add_geom(decor, name="grid_far_edge", type=box, size=[hw, 0.003, TILE_Z_M / 2],
                  pos=[ox, oy + hd + 0.004, TILE_Z_M / 2], rgba=[0.2, 0.2, 0.22, 1])
    for stock in world.stocks:
        body.add_geom(decor, name=f"stock_{stock.id}", type=box,
                      size=[stock.size_m[0] / 2, stock.size_m[1] / 2, TILE_Z_M / 2],
                      pos=[stock.center_m[0], stock.center_m[1], TILE_Z_M / 2], material="stock")


def _add_blocks(spec: mujoco.MjSpec, world: SimWorld) -> None:
    for block in world.blocks:
        h = block.size_m / 2
        name = f"block_{block.id}"
        body = spec.worldbody.add_body(name=name, pos=[block.position_m[0], block.position_m[1], h])
        body.add_freejoint(name=name)
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[h, h, h], mass=block.mass_kg,
                      rgba=block_color_rgba(block.color), condim=4, friction=BLOCK_FRICTION)


def _person_quat(world: SimWorld, person: AgentSpec) -> list[float]:
    """A person faces the grid: local +y towards the table, shoulders along local x."""
    facing = math.atan2(world.origin_m[1] - person.base_m[1], world.origin_m[0] - person.base_m[0])
    return [math.cos((facing - math.pi / 2) / 2), 0.0, 0.0, math.sin((facing - math.pi / 2) / 2)]


def _add_person(spec: mujoco.MjSpec, world: SimWorld, person: AgentSpec, classes: dict[str, mujoco.MjsDefault]) -> None:
    """A visual torso at the base, and the mocap hand (no collisions) at home, 0.15 m up."""
    quat = _person_quat(world, person)
    body_class, skin = classes["person"], classes["person_skin"]
    capsule, ellipsoid = mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_ELLIPSOID
    torso = spec.worldbody.add_body(name=f"{person.id}/torso", pos=[person.base_m[0], person.base_m[1], 0.30], quat=quat)
    torso.add_geom(body_class, type=capsule, fromto=[-0.15, -0.03, 0, 0.15, -0.03, 0], size=[0.05, 0, 0])
    torso.add_geom(body_class, type=ellipsoid, size=[0.14, 0.07, 0.22], pos=[0, -0.04, -0.18])
    torso.add_geom(skin, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.075, 0, 0], pos=[0, -0.05, 0.17])
    hand = spec.worldbody.add_body(name=f"{person.id}/hand", mocap=True,
                                   pos=[person.home_m[0], person.home_m[1], HAND_HOME_Z_M], quat=quat)
    hand.add_geom(skin, type=ellipsoid, size=[0.04, 0.05, 0.014], pos=[0, 0, 0.03])
    for fromto, radius in (([-0.03, 0.045, 0.03, -0.035, 0.09, 0.03], 0.009), ([-0.01, 0.05, 0.03, -0.01, 0.1, 0.03], 0.009),
                           ([0.01, 0.05, 0.03, 0.01, 0.1, 0.03], 0.009), ([0.03, 0.045, 0.03, 0.035, 0.09, 0.03], 0.008)):
        hand.add_geom(skin, type=capsule, fromto=fromto, size=[radius, 0, 0])
    hand.add_site(name=f"{person.id}/palm", pos=[0, 0, 0], size=[0.006, 0.005, 0.005], group=4)


def _add_cameras_and_lights(spec: mujoco.MjSpec, world: SimWorld, view_box) -> None:
    """`top`: orthographic, straight down over the view box; `front`: from the people's side."""
    vx0, vx1, vy0, vy1 = view_box
    extent = max(vx1 - vx0, vy1 - vy0) + 0.04
    body = spec.worldbody
    body.add_camera(name="top", mode=mujoco.mjtCamLight.mjCAMLIGHT_FIXED, proj=mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC,
                    fovy=extent, pos=[(vx0 + vx1) / 2, (vy0 + vy1) / 2, 2.0], quat=[1, 0, 0, 0])
    tilt = 0.85  # radians from vertical, looking away from the front
    dist = extent * 1.3
    ox, oy = world.origin_m
    front = body.add_camera(name="front", mode=mujoco.mjtCamLight.mjCAMLIGHT_FIXED, fovy=45,
                            pos=[ox, oy - dist * math.sin(tilt), dist * math.cos(tilt)])
    front.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    front.alt.xyaxes = [1, 0, 0, 0, math.cos(tilt), math.sin(tilt)]
    body.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                   diffuse=[0.45, 0.45, 0.45], specular=[0.1, 0.1, 0.1], castshadow=False)
    body.add_light(name="key", pos=[0.8, -1.2, 2.0], dir=[-0.35, 0.5, -0.8], diffuse=[0.15, 0.15, 0.15],
                   castshadow=False)


def _table_spec(world: SimWorld, people: list[AgentSpec], view_box) -> mujoco.MjSpec:
    """The shared table, with the given people's bodies; arms are attached by `build_spec`."""
    spec = mujoco.MjSpec()
    _add_settings(spec, world)
    classes = _add_classes(spec)
    _add_table(spec, world, classes["decor"])
    _add_blocks(spec, world)
    for person in people:
        _add_person(spec, world, person, classes)
    _add_cameras_and_lights(spec, world, view_box)
    return spec


def _view_box(world: SimWorld, agents: list[AgentSpec]) -> tuple[float, float, float, float]:
    x0, x1, y0, y1 = _bounds(world)
    for agent in agents:
        if agent.kind == "human":
            x0, x1 = min(x0, agent.base_m[0] - 0.2), max(x1, agent.base_m[0] + 0.2)
            y0, y1 = min(y0, agent.base_m[1] - 0.12), max(y1, agent.base_m[1] + 0.12)
    return x0, x1, y0, y1


ARM_LINKS_M = 0.82            # upper arm + forearm of sim/assets/arm.xml as written
ARM_REACH_MARGIN_M = 0.02     # the arm is sized to reach a little past its reach_m
ARM_MAX_LINK_SCALE = 1.25     # an arm never grows past this (about 1.0 m of reach)


def arm_link_scale(reach_m: float) -> float:
    """How much an arm's upper arm and forearm are lengthened so that it physically reaches
    `reach_m` (at the grasp and the approach heights); 1 for reaches up to 0.80 m, so the default
    8x8 arm is the file's arm; at most ARM_MAX_LINK_SCALE. The gripper is never scaled."""
    return min(ARM_MAX_LINK_SCALE, max(1.0, (reach_m + ARM_REACH_MARGIN_M) / ARM_LINKS_M))


def _size_arm(arm_spec: mujoco.MjSpec, scale: float) -> None:
    if scale == 1.0:
        return
    for link, child in (("upper_arm", "forearm"), ("forearm", "wrist")):
        body = arm_spec.body(link)
        length = float(arm_spec.body(child).pos[0])
        arm_spec.body(child).pos = [length * scale, 0.0, 0.0]
        body.ipos = [float(body.ipos[0]) * scale, 0.0, 0.0]
        for geom in body.geoms:
            fromto = np.array(geom.fromto, dtype=float)
            if np.all(np.isfinite(fromto)) and np.any(fromto):
                # Link capsules run along +x from the joint: keep their start, move their end with the child.
                fromto[3] += length * (scale - 1.0)
                geom.fromto = fromto


def build_spec(world: SimWorld, agent_id: str | None = None) -> mujoco.MjSpec:
    """The scene as an (uncompiled) MjSpec; `scene_xml` and `TableSim` both build on it."""
    if agent_id is None:
        agents = list(world.agents)
    else:
        agents = [world.agent(agent_id)]
    people = [a for a in agents if a.kind == "human"]
    arms = [a for a in agents if a.kind == "manipulator"]
    # The view box is the same for every agent's scene, so every worker's snapshot looks alike.
    spec = _table_spec(world, people, _view_box(world, list(world.agents)))
    arm_keys = []
    for arm in arms:
        arm_spec = mujoco.MjSpec.from_file(str(ARM_XML))
        _size_arm(arm_spec, arm_link_scale(arm.reach_m))
        arm_keys.append((np.array(arm_spec.key("home").qpos), np.array(arm_spec.key("home").ctrl)))
        yaw = _arm_yaw(world, arm)
        frame = spec.worldbody.add_frame(pos=[arm.base_m[0], arm.base_m[1], 0.0],
                                         quat=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
        frame.attach_body(arm_spec.body("base"), f"{arm.id}/", "")
    for key in list(spec.keys):
        spec.delete(key)
    for agent in agents:
        hand = f"{agent.id}/hand"
        kind = "grasp" if agent.kind == "manipulator" else "carry"
        for block in world.blocks:
            eq = spec.add_equality(name=f"{agent.id}/{kind}_{block.id}", type=mujoco.mjtEq.mjEQ_WELD,
                                   objtype=mujoco.mjtObj.mjOBJ_BODY, name1=hand, name2=f"block_{block.id}",
                                   active=False)
            eq.solref = [0.01, 1.0]
    qpos: list[float] = []
    for block in world.blocks:
        qpos += [block.position_m[0], block.position_m[1], block.size_m / 2, 1.0, 0.0, 0.0, 0.0]
    ctrl: list[float] = []
    for q, c in arm_keys:
        qpos += list(q)
        ctrl += list(c)
    mpos, mquat = [], []
    for person in people:
        mpos += [person.home_m[0], person.home_m[1], HAND_HOME_Z_M]
        mquat += _person_quat(world, person)
    key = spec.add_key(name="home", qpos=qpos)
    if ctrl:
        key.ctrl = ctrl
    if mpos:
        key.mpos = mpos
        key.mquat = mquat
    return spec


def scene_xml(world: SimWorld, agent_id: str | None = None) -> str:
    """MJCF for the table, the grid cells, the stock areas, every block as a free body named
    'block_<id>', and the named agent's body (an arm, or a person's mocap hand), or with
    agent_id=None every agent (a viewer scene for snapshots). Self-contained: the arm file is
    inlined. A top-down camera 'top' shows row 0 at the top and col 0 at the left."""
    spec = build_spec(world, agent_id)
    spec.compile()
    return spec.to_xml()


class TableSim:
    """One MuJoCo scene of the table: step it, read and teleport blocks, see which cell each block
    rests on, and render the top view. Every agent's worker runs its own TableSim."""

    def __init__(self, world: SimWorld, agent_id: str | None = None):
        self.world = world
        self.agent_id = agent_id
        self.spec = build_spec(world, agent_id)
        self.model: mujoco.MjModel = self.spec.compile()
        self.data: mujoco.MjData = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        mujoco.mj_forward(self.model, self.data)
        self._blocks = {}
        for block in world.blocks:
            body = self.model.body(f"block_{block.id}")
            joint = self.model.joint(f"block_{block.id}")
            self._blocks[block.id] = (block, body.id, int(self.model.jnt_qposadr[joint.id]),
                                      int(self.model.jnt_dofadr[joint.id]))
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}

    # -- time --------------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def step(self, n: int = 1) -> None:
        if n > 0:
            mujoco.mj_step(self.model, self.data, nstep=int(n))

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters that are non-zero (empty when the run was clean)."""
        out = {}
        for i, stat in enumerate(self.data.warning):
            if stat.number:
                out[mujoco.mjtWarning(i).name] = int(stat.number)
        return out

    # -- blocks ------------------------------------------------------------------------------------
    def _block(self, block_id: str):
        try:
            return self._blocks[block_id]
        except KeyError:
            raise UnknownObjectError(f"the scene has no block {block_id!r}") from None

    def block_spec(self, block_id: str):
        return self._block(block_id)[0]

    def block_body_id(self, block_id: str) -> int:
        return self._block(block_id)[1]

    @property
    def block_ids(self) -> tuple[str, ...]:
        return tuple(self._blocks)

    def block_pose(self, block_id: str) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        """Position (m) and orientation (quaternion w, x, y, z) of a block's centre."""
        _, _, qadr, _ = self._block(block_id)
        q = self.data.qpos[qadr:qadr + 7]
        return (float(q[0]), float(q[1]), float(q[2])), (float(q[3]), float(q[4]), float(q[5]), float(q[6]))

    def set_block_pose(self, block_id: str, position, quaternion=(1.0, 0.0, 0.0, 0.0)) -> None:
        """Teleport a block (to mirror a move made in another agent's simulation); zero its velocity."""
        _, _, qadr, dadr = self._block(block_id)
        quat = np.asarray(quaternion, dtype=float)
        norm = float(np.linalg.norm(quat))
        quat = quat / norm if norm > 1e-9 else np.array([1.0, 0.0, 0.0, 0.0])
        self.data.qpos[qadr:qadr + 3] = np.asarray(position, dtype=float)
        self.data.qpos[qadr + 3:qadr + 7] = quat
        self.data.qvel[dadr:dadr + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def holds(self, block_id: str, position) -> bool:
        """Could this block's centre be at `position` in this scene: finite, above the table top's
        rectangle, not sunk into it, and no higher than MAX_MIRROR_HEIGHT_M? A pose that is not
        (1e308, under the table) would wreck the physics if mirrored."""
        spec = self._block(block_id)[0]
        if len(position) != 3 or not all(math.isfinite(float(v)) for v in position):
            return False
        x0, x1, y0, y1 = _bounds(self.world)
        x, y, z = (float(v) for v in position)
        return x0 <= x <= x1 and y0 <= y <= y1 and spec.size_m / 2 - 0.015 <= z <= MAX_MIRROR_HEIGHT_M

    def block_tilt_deg(self, block_id: str) -> float:
        """Angle between the vertical and the nearest of the cube's face axes (0 = lying flat)."""
        _, body, _, _ = self._block(block_id)
        mat = self.data.xmat[body].reshape(3, 3)
        return math.degrees(math.acos(min(1.0, float(np.max(np.abs(mat[2, :]))))))

    def block_resting(self, block_id: str, upright_tolerance_deg: float = 15.0) -> bool:
        """On the table (bottom within 5 mm of z = 0) and flat within the tolerance."""
        spec, _, _, _ = self._block(block_id)
        (_, _, z), _ = self.block_pose(block_id)
        tilt = self.block_tilt_deg(block_id)
        half_height = spec.size_m / 2 * (math.cos(math.radians(tilt)) + math.sin(math.radians(tilt)))
        return tilt <= upright_tolerance_deg and abs(z - half_height) <= 0.005

    def block_cells(self, upright_tolerance_deg: float = 15.0) -> dict[str, tuple[int, int] | None]:
        """Which cell each block rests on (on the table, flat within the tolerance, centre within a
        quarter pitch of the cell's centre), else None."""
        out: dict[str, tuple[int, int] | None] = {}
        for block_id in self._blocks:
            if self.block_resting(block_id, upright_tolerance_deg):
                (x, y, _), _ = self.block_pose(block_id)
                out[block_id] = self.world.cell_of((x, y))
            else:
                out[block_id] = None
        return out

    # -- rendering ---------------------------------------------------------------------------------
    def render_top(self, width: int = 640, height: int = 640, camera: str = "top") -> np.ndarray:
        """An HxWx3 uint8 image from the top camera: row 0 at the top, col 0 at the left."""
        key = (int(width), int(height))
        renderer = self._renderers.get(key)
        if renderer is None:
            vis = self.model.vis.global_
            vis.offwidth = max(vis.offwidth, key[0])
            vis.offheight = max(vis.offheight, key[1])
            try:
                renderer = mujoco.Renderer(self.model, height=key[1], width=key[0])
            except Exception as exc:  # no GL context: EGL or OSMesa missing, or mujoco imported before sim
                raise RenderError(f"offscreen rendering is unavailable ({gl_backend_note()}): {exc}") from None
            self._renderers[key] = renderer
        renderer.update_scene(self.data, camera=camera)
        return renderer.render().copy()

    def snapshot(self, path, width: int = 640, height: int = 640) -> None:
        """Write the top view as a PNG."""
        from PIL import Image

        Image.fromarray(self.render_top(width, height)).save(str(path), format="PNG")

    def weld(self, equality: str, body_id: int, block_id: str, on: bool) -> None:
        """Toggle the weld `equality` between a body and a block, at their current relative pose:
        a weld enabled with its compile-time pose would snap the block there (STACK-NOTES)."""
        m, d = self.model, self.data
        eq = m.equality(equality).id
        if on:
            mujoco.mj_forward(m, d)  # poses may have just been set: refresh xpos/xquat
            block = self.block_body_id(block_id)
            p1, p2 = d.xpos[body_id], d.xpos[block]
            r1 = d.xmat[body_id].reshape(3, 3)
            neg, rel = np.zeros(4), np.zeros(4)
            mujoco.mju_negQuat(neg, d.xquat[body_id])
            mujoco.mju_mulQuat(rel, neg, d.xquat[block])
            m.eq_data[eq, 0:3] = 0.0
            m.eq_data[eq, 3:6] = r1.T @ (p2 - p1)
            m.eq_data[eq, 6:10] = rel
        d.eq_active[eq] = on

    def close(self) -> None:
        """Free the offscreen renderers (the simulation itself needs no cleanup)."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()

    def __enter__(self) -> TableSim:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
