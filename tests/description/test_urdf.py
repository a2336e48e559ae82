"""The generated URDF round-trips into the same Pinocchio model as the YAML says."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot
from mrm_description.urdf import read_rotors
from description_helpers import rpy_matrix


@pytest.fixture(params=["planar2", "chain3", "chain7"])
def spec(request):
    return load_robot(request.param)


def test_urdf_structure(spec):
    root = ET.fromstring(spec.to_urdf())
    links = [e.get("name") for e in root.findall("link")]
    joints = {e.get("name"): e for e in root.findall("joint")}
    assert links == ["base_link"] + [f"link_{i}" for i in range(1, spec.n + 1)] + ["tool0"]
    assert set(joints) == {f"joint_{i}" for i in range(1, spec.n + 1)} | {"tool0_joint"}
    assert joints["tool0_joint"].get("type") == "fixed"
    assert all(joints[f"joint_{i}"].get("type") == "revolute" for i in range(1, spec.n + 1))
    assert len(root.findall("ros2_control/transmission")) == spec.n and not root.findall("transmission")


def test_round_trip_into_pinocchio(spec):
    model = pin.buildModelFromXML(spec.to_urdf())
    assert model.nq == model.nv == spec.n
    for i, m in enumerate(spec.modules, start=1):
        jid = model.getJointId(f"joint_{i}")
        assert jid == i and model.parents[jid] == i - 1
        Y = model.inertias[jid]
        assert Y.mass == pytest.approx(m.mass, rel=1e-14)
        assert np.allclose(Y.lever, m.com, atol=1e-15)
        # Pinocchio stores the rotational inertia about the COM
        assert np.allclose(Y.inertia, m.inertia, atol=1e-15)
        X = model.jointPlacements[jid]
        assert np.allclose(X.translation, m.origin_xyz, atol=1e-15)
        assert np.allclose(X.rotation, rpy_matrix(*m.origin_rpy), atol=1e-14)
        assert model.effortLimit[i - 1] == pytest.approx(m.effort_limit)
        assert model.velocityLimit[i - 1] == pytest.approx(m.velocity_limit)
        assert model.lowerPositionLimit[i - 1] == pytest.approx(m.lower)
        assert model.upperPositionLimit[i - 1] == pytest.approx(m.upper)
    tool = model.frames[model.getFrameId("tool0")]
    assert tool.parentJoint == spec.n
    assert np.allclose(tool.placement.translation, spec.handle_xyz)
    # joint axes (motion subspace) equal the YAML axes
    rm = RobotModel(spec)
    assert np.allclose(rm.joint_axes_local, [m.axis for m in spec.modules], atol=1e-15)


def test_mrm_tags_read_back(spec):
    rotors, gravity = read_rotors(spec.to_urdf())
    assert np.allclose(gravity, spec.gravity)
    for i, m in enumerate(spec.modules, start=1):
        r = rotors[f"joint_{i}"]
        assert r.gear_ratio == m.gear_ratio and r.inertia == m.rotor_inertia
        assert np.allclose(r.axis, m.rotor_axis)


def test_model_from_urdf_text_alone_is_the_same(spec):
    a, b = RobotModel(spec), RobotModel.from_urdf(spec.to_urdf())
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq = rng.uniform(-1, 1, spec.n), rng.uniform(-1, 1, spec.n)
        assert np.array_equal(a.mass_matrix(q), b.mass_matrix(q))
        assert np.array_equal(a.bias(q, dq), b.bias(q, dq))
    assert np.array_equal(a.gear_ratios, b.gear_ratios)


def test_ros1_style_transmissions_are_still_read(spec):
    """URDFs written before the ros2_control tag (old bags) keep their γ and rotor inertia."""
    root = ET.fromstring(spec.to_urdf())
    rc = root.find("ros2_control")
    for t in rc.findall("transmission"):
        old = ET.SubElement(root, "transmission", {"name": t.get("name")})
        j = t.find("joint")
        ET.SubElement(old, "joint", {"name": j.get("name")})
        act = ET.SubElement(old, "actuator", {"name": t.find("actuator").get("name")})
        ET.SubElement(act, "mechanicalReduction").text = j.find("mechanical_reduction").text
        act.append(t.find("actuator")[0])
    root.remove(rc)
    rotors, _ = read_rotors(ET.tostring(root, encoding="unicode"))
    assert [rotors[f"joint_{i}"].gear_ratio for i in range(1, spec.n + 1)] == list(spec.gear_ratios)
    assert [rotors[f"joint_{i}"].inertia for i in range(1, spec.n + 1)] == list(spec.rotor_inertias)
