"""plant.mismatch → the true plant's spec (payload, masses, rotor, friction per parameter, sensor delay)."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import ScenarioError
from mrm_description.mismatch import per_joint, true_friction, true_spec
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot


def test_payload_is_a_point_mass_at_the_handle():
    spec = load_robot("planar2")
    heavy = true_spec(spec, {"mismatch": {"payload_kg": 0.3}})
    m0, m1 = RobotModel(spec), RobotModel(heavy)
    q = np.array([0.3, 1.2])
    # the lumped link must add exactly m r² about each axis (the handle's distance r from the axis)
    h = m0.handle_position(q)
    base = np.array([0.0, 0.0])
    j2 = m0.handle_position(np.array([q[0], q[1]])) - 0.25 * np.array([np.cos(q.sum()), np.sin(q.sum()), 0.0])
    r1 = np.linalg.norm(h[:2] - base)
    r2 = np.linalg.norm(h[:2] - j2[:2])
    dM = m1.mass_matrix(q) - m0.mass_matrix(q)
    assert dM[0, 0] == pytest.approx(0.3 * r1 ** 2, rel=1e-6)
    assert dM[1, 1] == pytest.approx(0.3 * r2 ** 2, rel=1e-6)
    assert heavy.modules[-1].mass == pytest.approx(spec.modules[-1].mass + 0.3)
    assert spec.modules[-1].mass == 0.5  # the controllers' model is untouched


def test_scales_per_joint_and_friction_per_parameter():
    spec = load_robot("planar2")
    pl = {"friction_scale": [2.0], "mismatch": {"link_mass_scale": [1.0, 2.0], "rotor_inertia_scale": [1.4],
                                                "friction_coulomb_scale": [0.5], "friction_stribeck_scale": [2.0],
                                                "torque_sensor_delay_cycles": [3]}}
    t = true_spec(spec, pl)
    assert t.modules[1].mass == pytest.approx(2 * spec.modules[1].mass)
    assert np.allclose(t.modules[1].inertia, 2 * spec.modules[1].inertia)
    assert [m.rotor_inertia for m in t.modules] == pytest.approx([1.4 * m.rotor_inertia for m in spec.modules])
    assert [m.sensors.torque_delay_cycles for m in t.modules] == [3, 3]
    f = true_friction(spec, pl)[0]
    f0 = spec.modules[0].friction
    assert (f.viscous, f.coulomb, f.static, f.stribeck) == pytest.approx(
        (2 * f0.viscous, f0.coulomb, 2 * f0.static, 2 * f0.stribeck))
    with pytest.raises(ScenarioError, match="rotor_inertia_scale"):
        per_joint([1.0, 1.0, 1.0], 2, "plant.mismatch.rotor_inertia_scale", 1.0)
