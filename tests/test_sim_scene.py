"""The MuJoCo scenes: every scene compiles and steps without warnings; blocks, cells, teleports and
the top-down snapshot (row 0 at the top of the image)."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402
from test_sim_world import default_layout, wide_layout  # noqa: E402

from sim import RenderError, TableSim, UnknownObjectError, scene_xml  # noqa: E402
from sim.scene import ARM_XML, arm_link_scale  # noqa: E402

LAYOUTS = {"8x8": default_layout, "12x8": wide_layout}


@pytest.mark.parametrize("layout_name", LAYOUTS)
@pytest.mark.parametrize("agent_id", ["r1", "h1", None])
def test_every_scene_compiles_and_steps_one_second_without_warnings(layout_name, agent_id, capfd):
    layout = LAYOUTS[layout_name]()
    xml = scene_xml(layout, agent_id)
    model = mujoco.MjModel.from_xml_string(xml)          # the MJCF text stands alone
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for _ in range(round(1.0 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert model.opt.timestep == 0.002
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.impratio == 10

    sim = TableSim(layout, agent_id)
    sim.step(round(1.0 / sim.model.opt.timestep))
    assert sim.time_s == pytest.approx(1.0)
    assert sim.warnings() == {}
    for block in layout.blocks:                          # resting blocks stay put
        (x, y, z), _ = sim.block_pose(block.id)
        assert math.hypot(x - block.position_m[0], y - block.position_m[1]) < 1e-3
        assert z == pytest.approx(block.size_m / 2, abs=1e-3)
    names = {model.body(i).name for i in range(model.nbody)}
    assert {f"block_{b.id}" for b in layout.blocks} <= names
    assert ("r1/hand" in names) == (agent_id in ("r1", None))
    assert ("h1/hand" in names) == (agent_id in ("h1", None))
    assert model.camera("top") is not None
    assert model.geom(f"cell_{layout.cols - 1}_{layout.rows - 1}") is not None
    assert capfd.readouterr() == ("", "")                # the library never prints


def test_the_arm_file_is_a_menagerie_style_robot():
    spec = mujoco.MjSpec.from_file(str(ARM_XML))
    model = spec.compile()
    hinges = [model.joint(i).name for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    slides = [model.joint(i).name for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_SLIDE]
    assert len(hinges) >= 4 and slides == ["left_finger", "right_finger"]
    assert {model.actuator(i).name for i in range(model.nu)} == set(hinges) | set(slides)
    assert all(model.actuator_biastype[i] == mujoco.mjtBias.mjBIAS_AFFINE for i in range(model.nu))  # position servos
    assert model.key("home") is not None and model.site("grip") is not None
    assert spec.find_default("visual") is not None and spec.find_default("collision") is not None
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    grip = data.site("grip")
    assert grip.xmat.reshape(3, 3)[:, 2] == pytest.approx([0, 0, -1], abs=1e-3)   # gripper points down
    assert grip.xpos == pytest.approx([0.05, 0.0, 0.30], abs=2e-3)


def test_arm_links_grow_only_for_reaches_beyond_the_file_arm():
    assert arm_link_scale(0.731) == 1.0
    assert arm_link_scale(0.859) == pytest.approx((0.859 + 0.02) / 0.82)
    assert arm_link_scale(5.0) == 1.25


def test_block_cells_maps_resting_blocks_to_cells():
    layout = default_layout()
    sim = TableSim(layout, "h1")
    assert set(sim.block_cells().values()) == {None}               # all in the stocks, beside the grid
    x, y = layout.cell_center_m((2, 5))
    sim.set_block_pose("b01", (x + 0.01, y - 0.005, 0.02))
    tilted = (math.cos(math.radians(10)), math.sin(math.radians(10)), 0.0, 0.0)   # 20 degrees about x
    x, y = layout.cell_center_m((3, 3))
    sim.set_block_pose("b02", (x, y, 0.02 * (math.cos(math.radians(20)) + math.sin(math.radians(20)))), tilted)
    x, y = layout.cell_center_m((4, 4))
    sim.set_block_pose("b03", (x, y, 0.2))                         # in the air
    x, y = layout.cell_center_m((7, 0))
    turned = (math.cos(math.radians(45)), 0.0, math.sin(math.radians(45)), 0.0)    # on its side: still flat
    sim.set_block_pose("b04", (x, y, 0.02), turned)
    cells = sim.block_cells()
    assert cells["b01"] == (2, 5) and cells["b04"] == (7, 0)
    assert cells["b02"] is None and cells["b03"] is None
    assert sim.block_cells(upright_tolerance_deg=25.0)["b02"] == (3, 3)


def test_set_block_pose_mirrors_a_move_and_the_block_stays():
    layout = default_layout()
    worker_a, worker_b = TableSim(layout, "r1"), TableSim(layout, "h1")
    worker_a.step(100)
    worker_b.step(100)
    x, y = layout.cell_center_m((4, 3))
    yaw = math.radians(5)
    worker_a.set_block_pose("b07", (x, y, 0.02), (math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)))
    worker_a.step(250)
    position, quaternion = worker_a.block_pose("b07")
    worker_b.set_block_pose("b07", position, quaternion)           # mirror what the other sim reports
    worker_b.step(250)
    for sim in (worker_a, worker_b):
        (px, py, pz), q = sim.block_pose("b07")
        assert (px, py, pz) == pytest.approx((x, y, 0.02), abs=1e-3)
        assert abs(q[0]) == pytest.approx(math.cos(yaw / 2), abs=1e-3)
        assert sim.block_cells()["b07"] == (4, 3)
        dof = sim.model.jnt_dofadr[sim.model.joint("block_b07").id]
        assert np.abs(sim.data.qvel[dof:dof + 6]).max() < 1e-3
        assert sim.warnings() == {}
    with pytest.raises(UnknownObjectError, match="no block 'b99'"):
        worker_a.set_block_pose("b99", (0, 0, 0.02))


def _pixel(sim: TableSim, xy, width: int, height: int) -> tuple[int, int]:
    """Where a table point appears in the orthographic top image (column, row of pixels)."""
    cam = sim.model.camera("top")
    extent = float(sim.model.cam_fovy[cam.id])                     # orthographic: metres, vertically
    cx, cy = sim.model.cam_pos[cam.id][:2]
    scale = height / extent
    return round(width / 2 + (xy[0] - cx) * scale), round(height / 2 - (xy[1] - cy) * scale)


def test_snapshot_shows_row_0_at_the_top_and_col_0_on_the_left(tmp_path: Path):
    layout = default_layout()
    sim = TableSim(layout)                                         # the viewer scene: every agent
    sim.set_block_pose("b01", (*layout.cell_center_m((0, 0)), 0.02))   # red, top-left cell
    sim.set_block_pose("b03", (*layout.cell_center_m((7, 7)), 0.02))   # blue, bottom-right cell
    path = tmp_path / "table.png"
    try:
        sim.snapshot(path, width=480, height=480)
    except RenderError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    assert image.shape == (480, 480, 3)
    u, v = _pixel(sim, layout.cell_center_m((0, 0)), 480, 480)
    assert u < 240 and v < 240                                     # top-left quadrant
    r, g, b = image[v - 2:v + 3, u - 2:u + 3].reshape(-1, 3).mean(axis=0)
    assert r > 150 and g < 90 and b < 90, (r, g, b)                # red block at [0, 0]
    u, v = _pixel(sim, layout.cell_center_m((7, 7)), 480, 480)
    assert u > 240 and v > 240
    r, g, b = image[v - 2:v + 3, u - 2:u + 3].reshape(-1, 3).mean(axis=0)
    assert b > 150 and r < 90 and g < 120, (r, g, b)               # blue block at [7, 7]
    u, v = _pixel(sim, layout.cell_center_m((3, 3)), 480, 480)     # an empty tile is light grey
    assert image[v, u].min() > 150
    wide = sim.render_top(width=320, height=200)
    assert wide.shape == (200, 320, 3) and wide.dtype == np.uint8
    sim.close()


def test_a_viewer_scene_holds_several_arms_and_people_under_their_own_prefixes():
    import dataclasses

    from sim import AgentSpec, ArmController, HandController

    layout = default_layout()
    layout = dataclasses.replace(layout, agents=layout.agents + (
        AgentSpec("r2", "manipulator", (0.3, 0.47), (0.3, 0.42), 0.731),
        AgentSpec("h2", "human", (0.3, -0.52), (0.3, -0.44), 0.781)))
    sim = TableSim(layout)
    sim.step(250)
    assert sim.warnings() == {} and sim.model.nu == 14 and sim.model.nmocap == 2
    for name in ("r1/shoulder_pan", "r2/shoulder_pan", "r2/left_finger"):
        assert sim.model.actuator(name) is not None
    assert ArmController(sim, "r2").pick_and_place("b06", (6, 1)).ok
    durations = {"transport_empty": 1.0, "grasp": 0.4, "transport_loaded": 1.0, "release": 0.3, "return": 1.0}
    assert HandController(sim, "h2").pick_and_place("b04", (5, 5), durations).ok
    assert sim.block_cells()["b06"] == (6, 1) and sim.block_cells()["b04"] == (5, 5)
