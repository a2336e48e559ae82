"""make_players: estimates from the robot spec and the scenario, parameters, weights file, couplings."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import ParameterError
from mrm_common.scenario import load_scenario
from mrm_control.actor_critic import ActorCriticPlayer
from mrm_control.factory import (CONTROLLER_CLASSES, controller_params, coupling_estimates, joint_estimates,
                                 make_players)
from mrm_control.pd import PdCompPlayer, PdPlayer
from mrm_control.player import FuzzyNzsgPlayer
from mrm_common.schema import Field
from mrm_description.robot_spec import load_robot


def scenario(name: str = "nominal", **over):
    return load_scenario(name, over)


def test_players_of_every_controller_and_their_types():
    expected = {"fuzzy_nzsg": FuzzyNzsgPlayer, "actor_critic": ActorCriticPlayer, "pd": PdPlayer,
                "pd_comp": PdCompPlayer}
    for name, cls in expected.items():
        sc = scenario(**{"controller.name": name})
        players = make_players(sc, load_robot(sc.robot_path))
        assert [p.joint_index for p in players] == [1, 2]
        assert all(type(p) is cls for p in players)


def test_params_schemas_are_flat_fields():
    for cls in CONTROLLER_CLASSES.values():
        assert all(isinstance(f, Field) and f.kind in ("float", "int", "bool", "str", "floats")
                   for f in cls.PARAMS.values())


def test_friction_estimate_error_limits_and_period():
    sc = scenario("friction_off", **{"control.effort_limit_scale": 0.5, "control.rate_hz": 500.0})
    robot = load_robot(sc.robot_path)
    ests = joint_estimates(sc, robot)
    for e, m in zip(ests, robot.modules):
        assert e.friction_coulomb == pytest.approx(1.3 * m.friction_estimate.coulomb)
        assert e.friction_viscous == pytest.approx(1.3 * m.friction_estimate.viscous)
        assert e.friction_static == pytest.approx(1.3 * m.friction_estimate.static)
        assert e.friction_stribeck == m.friction_estimate.stribeck
        assert e.motor_torque_limit == pytest.approx(0.5 * m.effort_limit / m.gear_ratio)
    p = make_players(sc, robot)[0]
    assert p.period_s == pytest.approx(2e-3)


def test_planar_coupling_is_the_rotor_on_link_one():
    sc = scenario()
    ests = joint_estimates(sc, load_robot(sc.robot_path))
    assert dict(ests[0].coupling_d) == {} and dict(ests[1].coupling_d) == {1: pytest.approx(1.0)}
    assert not ests[1].coupling_theta


def test_chain3_couplings_match_the_axes():
    robot = load_robot(scenario("chain3").robot_path)
    from mrm_description.model import RobotModel

    q = np.asarray(robot.home_q, float)
    v_l, v_m = RobotModel(robot).joint_axes_world(q)
    D, Th = coupling_estimates(robot, q)
    assert D[2, 0] == pytest.approx(float(v_m[2] @ v_l[0]))
    assert D[2, 1] == pytest.approx(float(v_m[2] @ v_l[1]))
    assert Th[2, 0, 1] == pytest.approx(float(v_m[2] @ np.cross(v_l[0], v_l[1])))
    assert abs(Th[2, 0, 1]) > 0.1  # non-trivial here


def test_params_of_other_controllers_are_dropped_unknown_ones_named():
    assert controller_params("pd", {"learning_rate": 1.0, "bandwidth_rad_s": 150.0}) == {"bandwidth_rad_s": 150.0}
    sc = scenario("cold_start", **{"controller.name": "pd"})
    make_players(sc, load_robot(sc.robot_path))  # cold-start params do not break pd
    sc = scenario(**{"controller.params": {"no_such_key": 1.0}})
    with pytest.raises(ParameterError, match="no_such_key"):
        make_players(sc, load_robot(sc.robot_path))
    sc = scenario(**{"controller.params": {"learning_rate": -3.0}})
    with pytest.raises(ParameterError, match="learning_rate.*>= 0"):
        make_players(sc, load_robot(sc.robot_path))


def test_cold_start_scales_the_initial_critic():
    sc = scenario("cold_start")
    p = make_players(sc, load_robot(sc.robot_path))[0]
    np.testing.assert_allclose(p.critic.w, 0.3 * np.array(p.optimum))


def test_weights_file_is_loaded(tmp_path):
    sc = scenario("cold_start")
    robot = load_robot(sc.robot_path)
    trained = make_players(sc, robot)
    for p in trained:
        p.critic.w = [w * 2.5 for w in p.critic.w]
        p.save_weights(tmp_path / "w.npz")
    sc2 = scenario("cold_start", **{"controller.weights_file": str(tmp_path / "w.npz")})
    loaded = make_players(sc2, robot)
    for a, b in zip(trained, loaded):
        assert a.critic.w == b.critic.w


def test_a_missing_weights_file_is_an_error(tmp_path):
    from mrm_control.weights import WeightsFileError

    sc = scenario(**{"controller.weights_file": str(tmp_path / "nope.npz")})
    with pytest.raises(WeightsFileError, match="not found"):
        make_players(sc, load_robot(sc.robot_path))
    sc = scenario(**{"controller.weights_file": str(tmp_path / "nope.npz"), "controller.name": "pd"})
    make_players(sc, load_robot(sc.robot_path))  # controllers without a critic ignore it
