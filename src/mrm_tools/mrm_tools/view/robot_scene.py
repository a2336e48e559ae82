"""The robot for the 3D view, from ``robot_description`` alone: link frames and visual shapes. ROS-free.

Frames: Pinocchio forward kinematics of the URDF (``buildModelFromXML``), one transform per
URDF link relative to its parent link (what ``robot_state_publisher`` would put on /tf).
Shapes: whatever ``<visual>`` geometry the URDF carries (box, cylinder, sphere, mesh by URL),
each in its link's frame with its ``<origin>`` and ``<material><color>``; a link without a
visual is drawn by the skeleton line through the joint origins only.
Units: m, rad; quaternions (x, y, z, w).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from mrm_common.errors import RobotDescriptionError

HANDLE_FRAME = "tool0"
ROOT_FRAME = "base_link"
DEFAULT_RGBA = (0.75, 0.75, 0.78, 1.0)


@dataclass(frozen=True)
class Transform:
    """parent → child: child origin in parent coordinates [m], rotation quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]


@dataclass(frozen=True)
class VisualShape:
    """One ``<visual>`` of a link.

    Attributes:
        link: the link whose frame it is drawn in.
        kind: ``box``, ``cylinder``, ``sphere`` or ``mesh``.
        size: box size / (2r, 2r, length) / (2r, 2r, 2r) / mesh scale [m].
        xyz, quat: the visual's origin in the link frame.
        rgba: colour, 0..1.
        url: the mesh file name (``package://``, ``file://`` or ``http(s)://``), '' otherwise.
    """

    link: str
    kind: str
    size: tuple[float, float, float]
    xyz: tuple[float, float, float]
    quat: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]
    url: str = ""


def _floats(text: str | None, n: int, default: tuple[float, ...], what: str) -> tuple[float, ...]:
    if text is None:
        return default
    try:
        v = tuple(float(x) for x in text.split())
    except ValueError:
        raise RobotDescriptionError(what, f"not numbers: {text!r}") from None
    if len(v) != n or not all(np.isfinite(v)):
        raise RobotDescriptionError(what, f"needs {n} finite numbers, got {text!r}")
    return v


def _vec3(text: str | None, default: tuple[float, float, float], what: str) -> tuple[float, float, float]:
    x, y, z = _floats(text, 3, default, what)
    return (x, y, z)


def _vec4(text: str | None, default: tuple[float, float, float, float], what: str) -> tuple[float, float, float, float]:
    a, b, c, d = _floats(text, 4, default, what)
    return (a, b, c, d)


def _quat(rpy: tuple[float, ...]) -> tuple[float, float, float, float]:
    q = pin.Quaternion(pin.rpy.rpyToMatrix(*rpy))
    return (q.x, q.y, q.z, q.w)


def _materials(root: ET.Element) -> dict[str, tuple[float, float, float, float]]:
    out = {}
    for m in root.findall("material"):
        c, name = m.find("color"), m.get("name")
        if name and c is not None:
            out[name] = _vec4(c.get("rgba"), DEFAULT_RGBA, f"material {name}")
    return out


def parse_visuals(urdf: str) -> list[VisualShape]:
    """Every ``<visual>`` of every link (unknown geometry kinds are skipped)."""
    try:
        root = ET.fromstring(urdf)
    except ET.ParseError as exc:
        raise RobotDescriptionError("robot_description", f"not XML: {exc}") from None
    named = _materials(root)
    shapes = []
    for link in root.findall("link"):
        name = link.get("name", "")
        for vis in link.findall("visual"):
            o = vis.find("origin")
            xyz = _vec3(o.get("xyz") if o is not None else None, (0.0, 0.0, 0.0), f"{name} visual origin")
            rpy = _vec3(o.get("rpy") if o is not None else None, (0.0, 0.0, 0.0), f"{name} visual origin")
            mat = vis.find("material")
            rgba = DEFAULT_RGBA
            if mat is not None:
                c = mat.find("color")
                rgba = (_vec4(c.get("rgba"), DEFAULT_RGBA, f"{name} color") if c is not None
                        else named.get(mat.get("name", ""), DEFAULT_RGBA))
            geo = vis.find("geometry")
            if geo is None or len(geo) == 0:
                continue
            g = geo[0]
            if g.tag == "box":
                size = _vec3(g.get("size"), (0.0, 0.0, 0.0), f"{name} box size")
            elif g.tag == "cylinder":
                r, h = float(g.get("radius", 0)), float(g.get("length", 0))
                size = (2 * r, 2 * r, h)
            elif g.tag == "sphere":
                r = float(g.get("radius", 0))
                size = (2 * r, 2 * r, 2 * r)
            elif g.tag == "mesh":
                size = _vec3(g.get("scale"), (1.0, 1.0, 1.0), f"{name} mesh scale")
            else:
                continue
            shapes.append(VisualShape(name, g.tag, size, xyz, _quat(rpy), rgba, g.get("filename", "")))
    return shapes


class RobotScene:
    """Forward kinematics and shapes of one URDF.

    Args:
        urdf: the ``robot_description`` text.

    Raises:
        RobotDescriptionError: not a URDF Pinocchio can build.
    """

    def __init__(self, urdf: str) -> None:
        try:
            self.model = pin.buildModelFromXML(urdf)
        except (RuntimeError, ValueError) as exc:
            raise RobotDescriptionError("robot_description", f"Pinocchio cannot build it: {exc}") from None
        self.data = self.model.createData()
        self.n = self.model.nq
        self.visuals = parse_visuals(urdf)
        m = self.model
        bodies = [f for f in range(len(m.frames)) if m.frames[f].type == pin.FrameType.BODY]
        self.links = [m.frames[f].name for f in bodies]
        self._frame = {m.frames[f].name: f for f in bodies}
        if ROOT_FRAME in self.links:
            self._frame.setdefault(ROOT_FRAME, m.getFrameId(ROOT_FRAME))
        self._parent = self._link_parents(urdf)
        self.handle_frame = HANDLE_FRAME if m.existFrame(HANDLE_FRAME) else self.links[-1]

    @staticmethod
    def _link_parents(urdf: str) -> dict[str, str]:
        root = ET.fromstring(urdf)
        out = {}
        for j in root.findall("joint"):
            p, c = j.find("parent"), j.find("child")
            parent, child = (p.get("link") if p is not None else None), (c.get("link") if c is not None else None)
            if parent and child:
                out[child] = parent
        return out

    def _fk(self, q: np.ndarray) -> None:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.size != self.n or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be {self.n} finite values, got {q.tolist()}")
        pin.framesForwardKinematics(self.model, self.data, q)

    def world_poses(self, q: np.ndarray) -> dict[str, pin.SE3]:
        """Every link's pose in the root frame at q [rad]."""
        self._fk(q)
        return {name: self.data.oMf[fid] for name, fid in self._frame.items()}

    def transforms(self, q: np.ndarray) -> list[Transform]:
        """One parent → child transform per link with a parent (the /tf of the chain at q)."""
        poses = self.world_poses(q)
        out = []
        for child, parent in self._parent.items():
            if child not in poses or parent not in poses:
                continue
            rel = poses[parent].actInv(poses[child])
            quat = pin.Quaternion(rel.rotation)
            x, y, z = (float(v) for v in rel.translation)
            out.append(Transform(parent, child, (x, y, z),
                                 (float(quat.x), float(quat.y), float(quat.z), float(quat.w))))
        return out

    def handle_position(self, q: np.ndarray) -> np.ndarray:
        """The handle (``tool0``) position in the root frame at q [m]."""
        self._fk(q)
        return np.array(self.data.oMf[self.model.getFrameId(self.handle_frame)].translation)

    def skeleton(self, q: np.ndarray) -> list[np.ndarray]:
        """Link origins from the root to the handle, in the root frame [m] (drawn as a line)."""
        poses = self.world_poses(q)
        chain, link = [], self.handle_frame
        while link is not None:
            if link in poses:
                chain.append(np.array(poses[link].translation))
            link = self._parent.get(link)
        return chain[::-1]
