"""Foxglove messages of the 3D view (FrameTransforms, SceneUpdate): robot, handle, q̂, z_Hd, force arrow.

Conventions (docs/viewing.md): every marker is in ``base_link``; the force arrow starts at the
handle, points along f and is ``FORCE_ARROW_M_PER_N`` · |f| long (shaft + head); entity
metadata repeats the numbers (``force_n``, ``stamp_ns``) so a client can check them.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from foxglove.messages import (ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms,
                               KeyValuePair, LinePrimitive, ModelPrimitive, Point3, Pose, Quaternion, SceneEntity,
                               SceneUpdate, SpherePrimitive, Timestamp, Vector3)

from mrm_tools.view.display import CycleFrame
from mrm_tools.view.robot_scene import ROOT_FRAME, RobotScene

FORCE_ARROW_M_PER_N = 0.02
"""Force arrow length per newton [m/N] (10 N → 0.2 m, the size of a module)."""
MARKER_DIAMETER_M = 0.04
HANDLE_RGBA, INTENT_RGBA, TRUE_RGBA, FORCE_RGBA = (0.1, 0.5, 1, 1), (1, 0.6, 0, 0.8), (0.1, 0.8, 0.2, 0.8), (0.9, 0.1, 0.1, 1)


def stamp(ns: int) -> Timestamp:
    return Timestamp(sec=int(ns) // 1_000_000_000, nsec=int(ns) % 1_000_000_000)


def _color(rgba) -> Color:
    r, g, b, a = (float(x) for x in rgba)
    return Color(r=r, g=g, b=b, a=a)


def _pose(xyz, quat=(0.0, 0.0, 0.0, 1.0)) -> Pose:
    x, y, z = (float(v) for v in xyz)
    qx, qy, qz, qw = (float(v) for v in quat)
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def transforms_message(scene: RobotScene, frame: CycleFrame) -> FrameTransforms:
    """The /tf of the chain at the frame's q."""
    ts = stamp(frame.stamp_ns)
    return FrameTransforms(transforms=[
        FrameTransform(timestamp=ts, parent_frame_id=t.parent, child_frame_id=t.child,
                       translation=Vector3(x=t.translation[0], y=t.translation[1], z=t.translation[2]),
                       rotation=Quaternion(x=t.rotation[0], y=t.rotation[1], z=t.rotation[2], w=t.rotation[3]))
        for t in scene.transforms(frame.position)])


def robot_message(scene: RobotScene, stamp_ns: int) -> SceneUpdate:
    """The URDF's visual shapes, one entity per link, each in its link frame (moves with /tf)."""
    entities = []
    for link in dict.fromkeys(v.link for v in scene.visuals):
        cubes, cylinders, spheres, models = [], [], [], []
        for v in (s for s in scene.visuals if s.link == link):
            pose, size, color = _pose(v.xyz, v.quat), Vector3(x=v.size[0], y=v.size[1], z=v.size[2]), _color(v.rgba)
            if v.kind == "box":
                cubes.append(CubePrimitive(pose=pose, size=size, color=color))
            elif v.kind == "cylinder":
                cylinders.append(CylinderPrimitive(pose=pose, size=size, bottom_scale=1.0, top_scale=1.0, color=color))
            elif v.kind == "sphere":
                spheres.append(SpherePrimitive(pose=pose, size=size, color=color))
            else:
                models.append(ModelPrimitive(pose=pose, scale=size, color=color, url=v.url))
        entities.append(SceneEntity(timestamp=stamp(stamp_ns), frame_id=link, id=f"robot/{link}", frame_locked=True,
                                    cubes=cubes, cylinders=cylinders, spheres=spheres, models=models))
    return SceneUpdate(entities=entities)


def _sphere(xyz, rgba) -> SpherePrimitive:
    d = MARKER_DIAMETER_M
    return SpherePrimitive(pose=_pose(xyz), size=Vector3(x=d, y=d, z=d), color=_color(rgba))


def arrow_orientation(direction: np.ndarray) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) turning +x onto ``direction`` (identity for a zero vector)."""
    n = float(np.linalg.norm(direction))
    if n == 0.0:
        return (0.0, 0.0, 0.0, 1.0)
    q = pin.Quaternion.FromTwoVectors(np.array([1.0, 0.0, 0.0]), np.asarray(direction, dtype=float) / n)
    return (q.x, q.y, q.z, q.w)


def markers_message(scene: RobotScene, frame: CycleFrame) -> SceneUpdate:
    """Handle (at q), the handle at q̂, the true intention z_Hd, the skeleton and the force arrow."""
    ts = stamp(frame.stamp_ns)
    handle = scene.handle_position(frame.position)
    entities = []

    def entity(eid, meta=(), **prims):
        entities.append(SceneEntity(timestamp=ts, frame_id=ROOT_FRAME, id=eid,
                                    metadata=[KeyValuePair(key=k, value=v) for k, v in
                                              (("stamp_ns", str(frame.stamp_ns)), *meta)], **prims))

    chain = scene.skeleton(frame.position)
    entity("skeleton", lines=[LinePrimitive(thickness=0.01, points=[Point3(x=p[0], y=p[1], z=p[2]) for p in chain],
                                            color=_color((0.6, 0.6, 0.6, 1)))])
    entity("handle", (("position_m", " ".join(f"{x:.9g}" for x in handle)),), spheres=[_sphere(handle, HANDLE_RGBA)])
    if frame.intention is not None and frame.intention.shape == (scene.n,) and np.all(np.isfinite(frame.intention)):
        entity("intention_estimate", spheres=[_sphere(scene.handle_position(frame.intention), INTENT_RGBA)])
    if frame.intention_true is not None and np.all(np.isfinite(frame.intention_true)):
        entity("intention_true", spheres=[_sphere(frame.intention_true, TRUE_RGBA)])
    f = np.asarray(frame.force, dtype=float)
    length = FORCE_ARROW_M_PER_N * float(np.linalg.norm(f)) if np.all(np.isfinite(f)) else 0.0
    head = min(0.3 * length, 0.03)
    arrow = ArrowPrimitive(pose=_pose(handle, arrow_orientation(f) if length else (0, 0, 0, 1)),
                           shaft_length=length - head, shaft_diameter=0.01, head_length=head, head_diameter=0.025,
                           color=_color(FORCE_RGBA))
    entity("force", (("force_n", " ".join(f"{x:.9g}" for x in f)), ("m_per_n", f"{FORCE_ARROW_M_PER_N:g}")),
           arrows=[arrow])
    return SceneUpdate(entities=entities)
