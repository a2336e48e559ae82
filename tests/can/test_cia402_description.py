"""The robot description's ``can`` section, node-parameter overrides, drive scaling and the start-up checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cia402_rig import GEAR, RES, fake_robot
from mrm_common.errors import ConfigError, ProtocolError
from mrm_description.robot_spec import load_robot
from mrm_hw_bridge.protocol.bus_description import bus_description
from mrm_hw_bridge.protocol.cia402.scaling import DriveScaling
from mrm_hw_bridge.settings import BRIDGE_FIELDS, validate


def test_description_selects_the_protocol_and_parameters_override() -> None:
    robot = fake_robot(2)
    assert bus_description(robot).protocol == "cia402"
    assert bus_description(robot, protocol="mrm").protocol == "mrm"
    assert bus_description(load_robot("planar2")).protocol == "mrm"  # no can section: mrm
    with pytest.raises(Exception, match="protocol"):
        validate({"protocol": "ethercat"}, BRIDGE_FIELDS)


def test_bad_can_keys_are_named() -> None:
    robot = fake_robot(2)
    robot.raw = {"can": {"protocol": "cia402", "protcol": "x"}}
    with pytest.raises(ConfigError, match="protcol"):
        bus_description(robot)
    robot.raw = {"can": {"protocol": "cia402", "eds": "can/none.eds"}}
    with pytest.raises(ConfigError, match="eds"):
        bus_description(robot)
    robot.raw = {"can": {"protocol": "cia402", "rated_torque_nm": [0.04]}}
    with pytest.raises(ConfigError, match="rated_torque_nm"):
        bus_description(robot)


def test_scaling_from_the_description() -> None:
    s = bus_description(load_robot("planar2"), protocol="cia402").scalings[0]
    assert s.counts_per_rev == 2**19 and s.gear_ratio == 100.0
    assert s.rated_torque_nm == pytest.approx(0.040) and s.max_torque_permille == 3000  # 12 N·m effort limit
    assert s.nm_per_permille == pytest.approx(0.004)
    assert s.position(s.position_counts(1.234567)) == pytest.approx(1.234567, abs=RES / 2)
    assert s.torque(s.permille(3.0)) == pytest.approx(3.0)
    assert s.permille(0.0039999) == 0 and s.permille(-0.0079) == -1  # toward zero
    assert s.permille(1e300) == 3000 and s.permille(-1e300) == -3000
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ProtocolError):
            s.permille(bad)


def test_rated_torque_that_does_not_fit_is_an_error() -> None:
    mod = fake_robot(1).modules[0]
    with pytest.raises(ConfigError, match="rated_torque_nm"):
        DriveScaling.for_module(mod, rated_torque_nm=1e-6)  # 8 N·m would be 80 000 ‰


def test_drive_with_another_rated_torque_is_refused_at_start() -> None:
    from cia402_rig import make_rig

    rig = make_rig(start=False)
    node = rig.drives.nodes[1]
    node.set_data(0x6076, 0, node.object_dictionary[0x6076].encode_raw(99))
    with pytest.raises(ConfigError, match="0x6076 is 99 mN·m"):
        rig.loop.open()


def test_gear_ratio_enters_the_torque_unit() -> None:
    s = DriveScaling.for_module(fake_robot(1).modules[0])
    assert s.nm_per_permille == pytest.approx(GEAR * s.rated_torque_nm / 1000)
    assert np.isclose(s.rated_torque_nm, round(8.0 / (3 * GEAR) * 1000) / 1000)
