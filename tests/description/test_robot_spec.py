"""Module-chain YAML: the shipped robots load, and bad files fail naming the key."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from mrm_common.errors import ConfigError, RobotDescriptionError
from mrm_description.robot_spec import load_robot, robot_from_dict

from description_helpers import robot_dict


@pytest.mark.parametrize("name,n", [("planar2", 2), ("chain3", 3), ("chain7", 7)])
def test_shipped_robots_load(name, n):
    spec = load_robot(name)
    assert spec.n == n and spec.name == name
    assert spec.home_q.shape == (n,)
    for m in spec.modules:
        assert abs(np.linalg.norm(m.axis) - 1.0) < 1e-12
        assert np.all(np.linalg.eigvalsh(m.inertia) > 0)


def test_planar2_matches_the_paper():
    spec = load_robot("planar2")
    assert [m.mass for m in spec.modules] == [0.9, 0.5]
    assert spec.modules[1].origin_xyz[0] == pytest.approx(0.28)
    assert spec.handle_xyz[0] == pytest.approx(0.25)
    assert np.all(spec.gear_ratios == 100.0)
    assert np.allclose(spec.rotor_inertias, 120e-7)  # 120 g·cm²
    for m in spec.modules:
        e = m.friction_estimate
        assert (e.viscous, e.coulomb, e.static, e.stribeck) == (0.012, 0.030, 0.040, 20.0)
        assert np.all(m.axis == [0, 0, 1])
        # the truth differs modestly from the estimate
        assert 0.05 < abs(m.friction.coulomb / e.coulomb - 1.0) < 0.3


def _expect(edit, key_fragment):
    d = robot_dict("chain3")
    edit(d)
    with pytest.raises(RobotDescriptionError) as exc:
        robot_from_dict(d, "chain3.yaml")
    assert key_fragment in str(exc.value), str(exc.value)
    assert isinstance(exc.value, ConfigError)
    return exc.value


def test_unknown_top_level_key():
    e = _expect(lambda d: d.update(gravityy=[0, 0, -9.81]), "'gravityy'")
    assert "unknown key" in str(e)


def test_unknown_module_key_is_named_with_its_path():
    _expect(lambda d: d["modules"][1]["friction"].update(viscus=0.1), "modules[1].friction.viscus")


@pytest.mark.parametrize(
    "edit,key",
    [
        (lambda d: d["modules"][0]["link"].update(mass=-1.0), "modules[0].link.mass"),
        (lambda d: d["modules"][2]["joint"].update(axis=[0.0, 0.5, 0.5]), "modules[2].joint.axis"),
        (lambda d: d["modules"][1]["actuator"].update(gear_ratio="lots"), "modules[1].actuator.gear_ratio"),
        (lambda d: d["modules"][1]["link"].update(inertia=[1.0, 0, 0, 1.0, 0, -1.0]), "modules[1].link.inertia"),
        (lambda d: d["modules"][1]["link"].update(inertia=[1.0, 0, 0, 0.1, 0, 0.1]), "modules[1].link.inertia"),
        (lambda d: d["modules"][0]["friction"].update(ripple_amplitude=1.0), "modules[0].friction.ripple_amplitude"),
        (lambda d: d["modules"][0]["joint"]["limits"].update(lower=3.0), "modules[0].joint.limits.lower"),
        (lambda d: d["modules"][0].setdefault("sensors", {}).update(torque_delay_cycles=1.5), "modules[0].sensors.torque_delay_cycles"),
        (lambda d: d.update(home_q=[0.0, 0.1]), "home_q"),
        (lambda d: d.update(home_q=[0.0, 0.1, 9.0]), "home_q[2]"),
        (lambda d: d.update(modules=[]), "modules"),
        (lambda d: d["handle"].update(xyz=[0.0, float("nan"), 0.0]), "handle.xyz[1]"),
        (lambda d: d["modules"][0]["joint"].pop("axis"), "modules[0].joint.axis"),
    ],
)
def test_bad_values_name_the_key(edit, key):
    _expect(edit, key)


def test_bad_yaml_and_missing_file(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(RobotDescriptionError, match="YAML"):
        load_robot(p)
    with pytest.raises(RobotDescriptionError, match="not found"):
        load_robot(tmp_path / "nope.yaml")


def test_defaults_fill_the_paper_estimate_and_sensors(tmp_path):
    d = robot_dict("chain3")
    for m in d["modules"]:
        m.pop("friction_estimate", None)
        m.pop("sensors", None)
    p = tmp_path / "r.yaml"
    p.write_text(yaml.safe_dump(d))
    spec = load_robot(p)
    m = spec.modules[0]
    assert m.friction_estimate.coulomb == 0.030 and m.sensors.torque_delay_cycles == 1
    assert m.sensors.torque_noise_std == 0.01
