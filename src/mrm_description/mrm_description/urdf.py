"""URDF of a module chain, and the mrm tags that make it self-contained.

Layout: ``base_link`` → ``joint_1`` (revolute) → ``link_1`` → … → ``link_n`` →
``tool0_joint`` (fixed) → ``tool0``. The standard parts carry the links, joints
and limits; per joint a ``<transmission>`` (ros_control SimpleTransmission)
carries γ as ``mechanicalReduction`` and the mrm extension

    <mrm:rotor inertia="I_m [kg·m²]" axis="x y z (joint frame)"/>

inside its ``<actuator>``, and ``<mrm:gravity xyz="…"/>`` gives the gravity
vector. Standard URDF parsers ignore the ``mrm:`` elements, so
``robot_description`` can be used by any tool, and :func:`read_rotors` reads them
back so the dynamics are built from the same text (``mrm_description.model``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from mrm_common.errors import RobotDescriptionError

MRM_NS = "https://github.com/mrm-robotics/mrm/urdf"
_MRM = f"{{{MRM_NS}}}"


def _f(x: float) -> str:
    return repr(float(x))


def _v(a) -> str:
    return " ".join(_f(x) for x in a)


def spec_to_urdf(spec) -> str:
    """URDF text of a :class:`~mrm_description.robot_spec.RobotSpec` (full float precision)."""
    ET.register_namespace("mrm", MRM_NS)
    robot = ET.Element("robot", {"name": spec.name})
    ET.SubElement(robot, _MRM + "gravity", {"xyz": _v(spec.gravity)})
    ET.SubElement(robot, "link", {"name": "base_link"})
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
        I = m.inertia
        ET.SubElement(inertial, "inertia", {
            "ixx": _f(I[0, 0]), "ixy": _f(I[0, 1]), "ixz": _f(I[0, 2]),
            "iyy": _f(I[1, 1]), "iyz": _f(I[1, 2]), "izz": _f(I[2, 2]),
        })
        parent = f"link_{i}"
    tj = ET.SubElement(robot, "joint", {"name": "tool0_joint", "type": "fixed"})
    ET.SubElement(tj, "parent", {"link": parent})
    ET.SubElement(tj, "child", {"link": "tool0"})
    ET.SubElement(tj, "origin", {"xyz": _v(spec.handle_xyz), "rpy": _v(spec.handle_rpy)})
    ET.SubElement(robot, "link", {"name": "tool0"})
    for i, m in enumerate(spec.modules, start=1):
        t = ET.SubElement(robot, "transmission", {"name": f"joint_{i}_transmission"})
        ET.SubElement(t, "type").text = "transmission_interface/SimpleTransmission"
        tj = ET.SubElement(t, "joint", {"name": f"joint_{i}"})
        ET.SubElement(tj, "hardwareInterface").text = "hardware_interface/EffortJointInterface"
        act = ET.SubElement(t, "actuator", {"name": f"motor_{i}"})
        ET.SubElement(act, "mechanicalReduction").text = _f(m.gear_ratio)
        ET.SubElement(act, _MRM + "rotor", {"inertia": _f(m.rotor_inertia), "axis": _v(m.rotor_axis)})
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
    for t in root.findall("transmission"):
        j = t.find("joint")
        act = t.find("actuator")
        if j is None or act is None:
            continue
        name = j.get("name", "")
        red = act.find("mechanicalReduction")
        rot = act.find(_MRM + "rotor")
        if red is None or rot is None:
            raise RobotDescriptionError(f"transmission {t.get('name')}", "needs mechanicalReduction and mrm:rotor")
        gamma = float(_floats(red.text, 1, f"{name}.mechanicalReduction")[0])
        inertia = float(_floats(rot.get("inertia"), 1, f"{name}.mrm:rotor.inertia")[0])
        axis = _floats(rot.get("axis"), 3, f"{name}.mrm:rotor.axis")
        rotors[name] = RotorInfo(name, gamma, inertia, axis / np.linalg.norm(axis))
    return rotors, gravity
