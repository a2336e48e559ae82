"""Visual and collision shapes of a module chain, sized from the module data (ROS-free).

The robot files give masses and joint placements, not meshes, so every link is drawn as
primitive shapes an RViz or Foxglove 3D panel can show and a collision checker can use:

- the **module housing** of joint i: a cylinder along joint i's axis at link i's origin;
- the **link body**: a cylinder from link i's origin to the next joint (or to ``tool0`` on
  the last link), of the radius that gives an aluminium cylinder (ρ = 2700 kg/m³, the usual
  housing material of such modules) of that length the link's mass, r = √(m / (ρ π L)),
  clamped to [``MIN_RADIUS_M``, L/2]; a link whose next joint coincides with its origin is a
  sphere of the same mass;
- the **handle** (``tool0``): a grip cylinder along tool0's z axis of ``HANDLE_RADIUS_M`` /
  ``HANDLE_LENGTH_M`` (a power grip of a human hand: 30-50 mm diameter, ~0.1 m long).

The housing is ``HOUSING_SCALE`` × the body radius (the drive is wider than the tube it
moves). Shapes carry no mass: the inertial data stays what the robot file says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ALUMINIUM_DENSITY_KG_M3 = 2700.0
MIN_RADIUS_M = 0.01
HOUSING_SCALE = 1.3
HANDLE_RADIUS_M = 0.02
HANDLE_LENGTH_M = 0.12


@dataclass(frozen=True)
class Shape:
    """One primitive in a link frame.

    Attributes:
        kind: ``cylinder`` (along its local z) or ``sphere``.
        xyz: centre in the link frame [m].
        rpy: orientation of the shape frame in the link frame [rad].
        radius: [m].
        length: cylinder length [m] (0 for a sphere).
        role: ``housing``, ``body`` or ``handle`` (the URDF element's name).
    """

    kind: str
    xyz: np.ndarray
    rpy: np.ndarray
    radius: float
    length: float
    role: str


def rpy_z_to(direction: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw (URDF fixed axes) of a frame whose z axis points along ``direction``."""
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    pitch = math.atan2(math.hypot(d[0], d[1]), d[2])
    yaw = math.atan2(d[1], d[0]) if math.hypot(d[0], d[1]) > 1e-12 else 0.0
    return np.array([0.0, pitch, yaw])


def body_radius(mass: float, length: float) -> float:
    """Radius [m] of an aluminium cylinder of ``mass`` [kg] and ``length`` [m], clamped (module doc)."""
    r = math.sqrt(mass / (ALUMINIUM_DENSITY_KG_M3 * math.pi * length))
    return min(max(r, MIN_RADIUS_M), 0.5 * length) if length > 2 * MIN_RADIUS_M else MIN_RADIUS_M


def sphere_radius(mass: float) -> float:
    """Radius [m] of an aluminium sphere of ``mass`` [kg] (at least ``MIN_RADIUS_M``)."""
    return max((3.0 * mass / (4.0 * math.pi * ALUMINIUM_DENSITY_KG_M3)) ** (1.0 / 3.0), MIN_RADIUS_M)


def link_shapes(spec) -> list[list[Shape]]:
    """Shapes of link_1 … link_n (index i − 1) of a :class:`~mrm_description.robot_spec.RobotSpec`."""
    out = []
    for i, m in enumerate(spec.modules):
        nxt = spec.modules[i + 1].origin_xyz if i + 1 < spec.n else spec.handle_xyz
        length = float(np.linalg.norm(nxt))
        zero3 = np.zeros(3)
        if length > 1e-6:
            r = body_radius(m.mass, length)
            body = Shape("cylinder", 0.5 * np.asarray(nxt, dtype=float), rpy_z_to(nxt), r, length, "body")
        else:
            r = sphere_radius(m.mass)
            body = Shape("sphere", zero3, zero3, r, 0.0, "body")
        housing = Shape("cylinder", zero3, rpy_z_to(m.axis), HOUSING_SCALE * r, 2.0 * HOUSING_SCALE * r, "housing")
        out.append([housing, body])
    return out


def base_shape(spec) -> Shape:
    """The base plate under joint 1: a cylinder from base_link's origin up to joint 1's origin."""
    r = HOUSING_SCALE * link_shapes(spec)[0][0].radius
    h = float(np.linalg.norm(spec.modules[0].origin_xyz))
    if h < 2 * MIN_RADIUS_M:
        return Shape("cylinder", np.zeros(3), np.zeros(3), r, 2 * MIN_RADIUS_M, "base")
    d = np.asarray(spec.modules[0].origin_xyz, dtype=float)
    return Shape("cylinder", 0.5 * d, rpy_z_to(d), r, h, "base")


def handle_shape() -> Shape:
    """The grip on tool0 (along tool0's z axis, centred on it)."""
    return Shape("cylinder", np.zeros(3), np.zeros(3), HANDLE_RADIUS_M, HANDLE_LENGTH_M, "handle")
