"""URDF of a module chain, and the mrm tags that make it self-contained.

Layout: ``base_link`` → ``joint_1`` (revolute) → ``link_1`` → … → ``link_n`` →
``tool0_joint`` (fixed) → ``tool0`` (the handle). Every link has ``<visual>`` and
``<collision>`` primitives sized from the module data (:mod:`mrm_description.geometry`),
every joint its limits. A ``<ros2_control>`` system (:data:`ROS2_CONTROL_NAME`) lists
per joint an effort command interface (bounded by the effort limit) and position,
velocity and effort state interfaces, the handle force sensor (``force.x`` …
``torque.z`` in ``tool0``), and per joint a ros2_control ``<transmission>``
(``transmission_interface/SimpleTransmission``) whose joint carries γ as
``mechanical_reduction`` and whose actuator carries the mrm extension

    <mrm:rotor inertia="I_m [kg·m²]" axis="x y z (joint frame)"/>

and ``<mrm:gravity xyz="…"/>`` gives the gravity vector. The hardware plugin named is
``mock_components/GenericSystem`` (ros2_control's own): mrm's real hardware interface is the
``can_bridge`` node, not a ros2_control plugin, so the tag describes the interfaces for tools
(and lets ``ros2_control_node`` run the description as a mock). Standard URDF parsers ignore
the ``mrm:`` elements, so ``robot_description`` can be used by any tool, and
:func:`read_rotors` reads them back so the dynamics are built from the same text
(``mrm_description.model``). ROS 1 style top-level ``<transmission>`` elements (URDFs written
before ros2_control) are still read.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from mrm_common.errors import RobotDescriptionError
from mrm_description.geometry import Shape, base_shape, handle_shape, link_shapes

MRM_NS = "https://github.com/mrm-robotics/mrm/urdf"
_MRM = f"{{{MRM_NS}}}"


def _f(x: float) -> str:
    return repr(float(x))


def _v(a) -> str:
    return " ".join(_f(x) for x in a)


ROS2_CONTROL_NAME = "mrm_modules"
FORCE_SENSOR_NAME = "handle_force_sensor"
FORCE_INTERFACES = ("force.x", "force.y", "force.z", "torque.x", "torque.y", "torque.z")


def _shape(link: ET.Element, shape: Shape) -> None:
    for tag in ("visual", "collision"):
        el = ET.SubElement(link, tag, {"name": shape.role})
        ET.SubElement(el, "origin", {"xyz": _v(shape.xyz), "rpy": _v(shape.rpy)})
        geom = ET.SubElement(el, "geometry")
        if shape.kind == "sphere":
            ET.SubElement(geom, "sphere", {"radius": _f(shape.radius)})
        else:
            ET.SubElement(geom, "cylinder", {"radius": _f(shape.radius), "length": _f(shape.length)})
        if tag == "visual":
            ET.SubElement(ET.SubElement(el, "material", {"name": f"mrm_{shape.role}"}), "color",
                          {"rgba": _COLOURS[shape.role]})


_COLOURS = {"base": "0.3 0.3 0.3 1", "housing": "0.15 0.35 0.7 1", "body": "0.75 0.75 0.78 1",
            "handle": "0.9 0.45 0.1 1"}


def _param(parent: ET.Element, name: str, value: str) -> None:
    ET.SubElement(parent, "param", {"name": name}).text = value


def _ros2_control(robot: ET.Element, spec) -> None:
    rc = ET.SubElement(robot, "ros2_control", {"name": ROS2_CONTROL_NAME, "type": "system"})
    ET.SubElement(ET.SubElement(rc, "hardware"), "plugin").text = "mock_components/GenericSystem"
    for i, m in enumerate(spec.modules, start=1):
        j = ET.SubElement(rc, "joint", {"name": f"joint_{i}"})
        cmd = ET.SubElement(j, "command_interface", {"name": "effort"})
        _param(cmd, "min", _f(-m.effort_limit))
        _param(cmd, "max", _f(m.effort_limit))
        for state in ("position", "velocity", "effort"):
            st = ET.SubElement(j, "state_interface", {"name": state})
            if state == "position":
                _param(st, "initial_value", _f(spec.home_q[i - 1]))
    sensor = ET.SubElement(rc, "sensor", {"name": FORCE_SENSOR_NAME})
    for name in FORCE_INTERFACES:
        ET.SubElement(sensor, "state_interface", {"name": name})
    _param(sensor, "frame_id", "tool0")
    for i, m in enumerate(spec.modules, start=1):
        t = ET.SubElement(rc, "transmission", {"name": f"joint_{i}_transmission"})
        ET.SubElement(t, "plugin").text = "transmission_interface/SimpleTransmission"
        act = ET.SubElement(t, "actuator", {"name": f"motor_{i}", "role": "actuator1"})
        ET.SubElement(act, _MRM + "rotor", {"inertia": _f(m.rotor_inertia), "axis": _v(m.rotor_axis)})
        tj = ET.SubElement(t, "joint", {"name": f"joint_{i}", "role": "joint1"})
        ET.SubElement(tj, "mechanical_reduction").text = _f(m.gear_ratio)


def spec_to_urdf(spec) -> str:
    """URDF text of a :class:`~mrm_description.robot_spec.RobotSpec` (full float precision)."""
    ET.register_namespace("mrm", MRM_NS)
    robot = ET.Element("robot", {"name": spec.name})
    ET.SubElement(robot, _MRM + "gravity", {"xyz": _v(spec.gravity)})
    _shape(ET.SubElement(robot, "link", {"name": "base_link"}), base_shape(spec))
    shapes = link_shapes(spec)
    parent = "base_link"
    for i, m in enumerate(spec.modules, start=1):
        j = ET.SubElement(robot, "joint", {"name": f"joint_{i}", "type": "revolute"})
        ET.SubElement(j, "parent", {"link": parent})
        ET.SubElement(j, "child", {"link": f"link_{i}"})
        ET.SubElement(j, "origin", {"xyz": _v(m.origin_xyz), "rpy": _v(m.origin_rpy)})
        ET.SubElement(j, "axis", {"xyz": _v(m.axis)})
        ET.SubElement(j, "limit", {"effort": _f(m.effort_limit), "velocity": _f(m.velocity_limit),
                                   "lower": _f(m.lower), "upper": _f(m.upper)})
        link = ET.SubElement(robot, "link", {"name": f"link_{i}"})
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", {"xyz": _v(m.com), "rpy": "0 0 0"})
        ET.SubElement(inertial, "mass", {"value": _f(m.mass)})
        I = m.inertia  # the inertia matrix
        ET.SubElement(inertial, "inertia", {
            "ixx": _f(I[0, 0]), "ixy": _f(I[0, 1]), "ixz": _f(I[0, 2]),
            "iyy": _f(I[1, 1]), "iyz": _f(I[1, 2]), "izz": _f(I[2, 2]),
        })
        for shape in shapes[i - 1]:
            _shape(link, shape)
        parent = f"link_{i}"
    tj = ET.SubElement(robot, "joint", {"name": "tool0_joint", "type": "fixed"})
    ET.SubElement(tj, "parent", {"link": parent})
    ET.SubElement(tj, "child", {"link": "tool0"})
    ET.SubElement(tj, "origin", {"xyz": _v(spec.handle_xyz), "rpy": _v(spec.handle_rpy)})
    _shape(ET.SubElement(robot, "link", {"name": "tool0"}), handle_shape())
    _ros2_control(robot, spec)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


@dataclass(frozen=True)
class RotorInfo:
    """One joint's actuator as read from the URDF.

    Attributes:
        joint: joint name (``joint_i``).
        gear_ratio: γ.
        inertia: I_m [kg·m²].
        axis: unit rotor axis in the joint frame.
    """

    joint: str
    gear_ratio: float
    inertia: float
    axis: np.ndarray


def _floats(text: str | None, n: int, what: str) -> np.ndarray:
    try:
        vals = np.array([float(x) for x in (text or "").split()])
    except ValueError as exc:
        raise RobotDescriptionError(what, f"not numbers: {text!r}") from exc
    if vals.shape != (n,) or not np.all(np.isfinite(vals)):
        raise RobotDescriptionError(what, f"needs {n} finite numbers, got {text!r}")
    return vals


def read_rotors(urdf: str) -> tuple[dict[str, RotorInfo], np.ndarray]:
    """The mrm actuator tags and gravity of a URDF written by :func:`spec_to_urdf`.

    Returns:
        (rotors by joint name, gravity [m/s²] (default (0, 0, −9.81) if absent)).

    Raises:
        RobotDescriptionError: a transmission without γ or rotor inertia.
    """
    root = ET.fromstring(urdf)
    g_el = root.find(_MRM + "gravity")
    gravity = np.array([0.0, 0.0, -9.81]) if g_el is None else _floats(g_el.get("xyz"), 3, "mrm:gravity")
    rotors: dict[str, RotorInfo] = {}
    for t in root.findall("transmission") + root.findall("ros2_control/transmission"):
        j = t.find("joint")
        act = t.find("actuator")
        if j is None or act is None:
            continue
        name = j.get("name", "")
        red = j.find("mechanical_reduction")  # ros2_control: on the joint
        red = act.find("mechanicalReduction") if red is None else red  # ROS 1 style: on the actuator
        rot = act.find(_MRM + "rotor")
        if red is None or rot is None:
            raise RobotDescriptionError(f"transmission {t.get('name')}", "needs a mechanical reduction and mrm:rotor")
        gamma = float(_floats(red.text, 1, f"{name}.mechanicalReduction")[0])
        inertia = float(_floats(rot.get("inertia"), 1, f"{name}.mrm:rotor.inertia")[0])
        axis = _floats(rot.get("axis"), 3, f"{name}.mrm:rotor.axis")
        rotors[name] = RotorInfo(name, gamma, inertia, axis / np.linalg.norm(axis))
    return rotors, gravity
