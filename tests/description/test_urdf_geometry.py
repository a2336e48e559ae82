"""The URDF shows the robot (visual/collision per link, a handle), describes its ros2_control
interfaces, and its link tree is exactly the frame tree Pinocchio builds from it."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from description_helpers import rodrigues, rpy_matrix
from mrm_description import geometry
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot
from mrm_description.urdf import FORCE_INTERFACES, FORCE_SENSOR_NAME


@pytest.fixture(params=["planar2", "chain3", "chain7"])
def spec(request):
    return load_robot(request.param)


def _links(root):
    return {e.get("name"): e for e in root.findall("link")}


def test_every_link_has_a_visual_and_a_collision_and_tool0_is_a_handle(spec):
    root = ET.fromstring(spec.to_urdf())
    for name, link in _links(root).items():
        assert link.findall("visual") and len(link.findall("visual")) == len(link.findall("collision")), name
        for el in link.findall("visual") + link.findall("collision"):
            g = el.find("geometry")
            assert g is not None and len(g) == 1 and g[0].tag in ("cylinder", "sphere"), name
            assert float(g[0].get("radius")) > 0
    handle = _links(root)["tool0"].find("visual")
    assert handle.get("name") == "handle"
    assert float(handle.find("geometry/cylinder").get("radius")) == geometry.HANDLE_RADIUS_M


def test_link_bodies_have_the_link_mass_in_aluminium_and_reach_the_next_joint(spec):
    shapes = geometry.link_shapes(spec)
    for i, m in enumerate(spec.modules):
        body = shapes[i][1]
        nxt = spec.modules[i + 1].origin_xyz if i + 1 < spec.n else spec.handle_xyz
        R = rpy_matrix(*body.rpy)
        # the cylinder's two end caps are the link origin and the next joint
        ends = [body.xyz - 0.5 * body.length * R[:, 2], body.xyz + 0.5 * body.length * R[:, 2]]
        assert np.allclose(ends[0], 0.0, atol=1e-12) and np.allclose(ends[1], nxt, atol=1e-12)
        vol_mass = geometry.ALUMINIUM_DENSITY_KG_M3 * math.pi * body.radius**2 * body.length
        clamped = body.radius in (geometry.MIN_RADIUS_M, 0.5 * body.length)
        assert clamped or vol_mass == pytest.approx(m.mass, rel=1e-12)
        housing = shapes[i][0]
        assert np.allclose(rpy_matrix(*housing.rpy)[:, 2], m.axis, atol=1e-12)  # along the joint axis


def test_ros2_control_system_tag(spec):
    root = ET.fromstring(spec.to_urdf())
    (rc,) = root.findall("ros2_control")
    assert rc.get("type") == "system" and rc.find("hardware/plugin").text
    joints = rc.findall("joint")
    assert [j.get("name") for j in joints] == spec.joint_names
    for j, m in zip(joints, spec.modules):
        (cmd,) = j.findall("command_interface")
        assert cmd.get("name") == "effort"
        bounds = {p.get("name"): float(p.text) for p in cmd.findall("param")}
        assert bounds == {"min": -m.effort_limit, "max": m.effort_limit}
        assert [s.get("name") for s in j.findall("state_interface")] == ["position", "velocity", "effort"]
    (sensor,) = rc.findall("sensor")
    assert sensor.get("name") == FORCE_SENSOR_NAME
    assert tuple(s.get("name") for s in sensor.findall("state_interface")) == FORCE_INTERFACES
    assert {p.get("name"): p.text for p in sensor.findall("param")} == {"frame_id": "tool0"}


def test_urdf_link_tree_is_the_pinocchio_frame_tree(spec):
    root = ET.fromstring(spec.to_urdf())
    model = RobotModel(spec).link_model
    data = model.createData()
    bodies = {f.name: f for f in model.frames if f.type == pin.FrameType.BODY}
    assert set(bodies) == set(_links(root)) - {"base_link"} | ({"base_link"} & set(bodies))
    # each URDF joint connects the same two links as Pinocchio's frame tree
    parent_of = {j.find("child").get("link"): j.find("parent").get("link") for j in root.findall("joint")}
    for child, parent in parent_of.items():
        f = bodies[child]
        parent_frame = model.frames[f.parentFrame]  # the joint frame, whose parent is the parent link's body
        grand = model.frames[parent_frame.parentFrame]
        assert grand.name == parent or (parent == "base_link" and grand.name in ("universe", "base_link"))
    # and places every link where the URDF's own chain of origins and axes puts it
    rng = np.random.default_rng(5)
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    for _ in range(3):
        q = rng.uniform(spec.lower_limits, spec.upper_limits)
        pin.framesForwardKinematics(model, data, q)
        pose = {"base_link": (np.eye(3), np.zeros(3))}
        order = ["base_link"] + [f"link_{i}" for i in range(1, spec.n + 1)] + ["tool0"]
        for link in order[1:]:
            j = joints[link]
            R0, p0 = pose[j.find("parent").get("link")]
            o = j.find("origin")
            xyz = np.array(o.get("xyz").split(), float)
            Rj = R0 @ rpy_matrix(*np.array(o.get("rpy").split(), float))
            if j.get("type") == "revolute":
                Rj = Rj @ rodrigues(np.array(j.find("axis").get("xyz").split(), float), q[int(j.get("name")[6:]) - 1])
            pose[link] = (Rj, p0 + R0 @ xyz)
        for link in order[1:]:
            X = data.oMf[model.getFrameId(link)]
            assert np.allclose(X.rotation, pose[link][0], atol=1e-12), link
            assert np.allclose(X.translation, pose[link][1], atol=1e-12), link
