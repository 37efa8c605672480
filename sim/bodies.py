"""The bodies as the safety monitor sees them: an arm as capsules along its links, a person's hand
as a ball (docs/safety.md). Read from a scene's current MuJoCo state, so a lengthened arm
(scene.arm_link_scale) has longer capsules; plain tuples in metres, world frame.

Each capsule covers what moves along it, geometry of sim/assets/arm.xml included:

    column     the base to the shoulder joint: the pedestal (r 0.065) and the shoulder (r 0.055)
    upper_arm  shoulder joint to elbow: the link (r 0.04) and its joint cylinders (r 0.05, 0.042)
    forearm    elbow to wrist: the link (r 0.032) and the wrist cylinder (r 0.034)
    hand       wrist to the finger tips: the palm box (0.045 x 0.02 half sizes) and the fingers

The person's hand (scene._add_person: a palm ellipsoid and four fingers) fits in a ball of 0.08 m
about a point 3 cm ahead of and 3 cm above the palm site, in the hand's own frame.
"""

from __future__ import annotations

import numpy as np

from .scene import TableSim

__all__ = ["ARM_CAPSULE_RADII_M", "HAND_RADIUS_M", "ArmBody", "HandBody"]

ARM_CAPSULE_RADII_M = {"column": 0.065, "upper_arm": 0.05, "forearm": 0.042, "hand": 0.05}
FINGER_TIP_BELOW_GRIP_M = 0.015  # sim/arm.py's TIP_BELOW_GRIP_M: the pads reach this far past the grip site
HAND_RADIUS_M = 0.08
HAND_CENTRE_IN_BODY_M = (0.0, 0.03, 0.03)

Capsule = tuple[str, tuple[float, float, float], tuple[float, float, float], float]
Sphere = tuple[str, tuple[float, float, float], float]


def _point(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


class ArmBody:
    """The capsules and tool point of the arm `agent_id` of a scene."""

    def __init__(self, sim: TableSim, agent_id: str):
        model = sim.model
        self.sim = sim
        prefix = f"{agent_id}/"
        self._bodies = [model.body(prefix + name).id for name in ("base", "upper_arm", "forearm", "wrist", "hand")]
        self._grip = model.site(prefix + "grip").id

    def tool_m(self) -> tuple[float, float, float]:
        return _point(self.sim.data.site_xpos[self._grip])

    def capsules(self) -> list[Capsule]:
        d = self.sim.data
        base, shoulder, elbow, wrist, hand = (d.xpos[b] for b in self._bodies)
        tip = d.site_xpos[self._grip] + d.site_xmat[self._grip].reshape(3, 3)[:, 2] * FINGER_TIP_BELOW_GRIP_M
        r = ARM_CAPSULE_RADII_M
        return [
            ("column", _point(base), _point(shoulder), r["column"]),
            ("upper_arm", _point(shoulder), _point(elbow), r["upper_arm"]),
            ("forearm", _point(elbow), _point(wrist), r["forearm"]),
            ("hand", _point(wrist), _point(tip), r["hand"]),
        ]


class HandBody:
    """The ball around the hand of the person `agent_id` of a scene."""

    def __init__(self, sim: TableSim, agent_id: str):
        self.sim = sim
        self._body = sim.model.body(f"{agent_id}/hand").id

    def hands(self) -> list[Sphere]:
        d = self.sim.data
        centre = d.xpos[self._body] + d.xmat[self._body].reshape(3, 3) @ np.array(HAND_CENTRE_IN_BODY_M)
        return [("hand", _point(centre), HAND_RADIUS_M)]
