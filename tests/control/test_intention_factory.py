"""make_estimator: the scenario's estimator, its kinematics and its parameter errors."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import ParameterError
from mrm_common.scenario import load_scenario
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_control.base import IntentionEstimatorBase
from mrm_control.estimator_factory import ESTIMATED_FORCE_LEARNING_RATE, make_estimator
from mrm_control.ik import DampedLeastSquaresIK, Planar2Link
from mrm_description.robot_spec import load_robot


def build(overrides: dict | None = None):
    sc = load_scenario("nominal", overrides=overrides)
    return sc, load_robot(sc.robot_path)


def test_planar2_gets_the_closed_form_and_publishes_the_home_pose() -> None:
    sc, robot = build()
    est = make_estimator(sc, robot)
    assert isinstance(est, IntentionEstimatorBase)
    assert isinstance(est.kin, Planar2Link)
    q0 = np.asarray(robot.home_q, float)
    out = est.update(JointStateSample(0, q0, np.zeros(2), np.zeros(2)), WrenchSample(0, np.zeros(3)))
    assert np.allclose(out.position, q0) and out.stamp_ns == 0
    assert est.params["learning_rate"] == pytest.approx(0.07)
    assert np.allclose(est.inverse_kinematics(out.cartesian, q0 + 0.01), q0, atol=1e-12)


def test_chain3_gets_damped_least_squares() -> None:
    sc, robot = build({"robot": "../robots/chain3.yaml"})
    est = make_estimator(sc, robot)
    assert isinstance(est.kin, DampedLeastSquaresIK)
    q0 = np.asarray(robot.home_q, float)
    out = est.update(JointStateSample(0, q0, np.zeros(3), np.zeros(3)), WrenchSample(0, np.array([0.2, 0.0, 0.1])))
    assert np.isfinite(out.position).all() and est.axes == (0, 1, 2)


def test_estimated_force_lowers_the_default_learning_rate() -> None:
    sc, robot = build({"human.force_source": "estimated"})
    assert make_estimator(sc, robot).params["learning_rate"] == ESTIMATED_FORCE_LEARNING_RATE
    sc, robot = build({"human.force_source": "estimated", "estimator.params": {"learning_rate": 0.05}})
    assert make_estimator(sc, robot).params["learning_rate"] == 0.05  # an explicit value wins


@pytest.mark.parametrize("params,key", [({"learning_rate": -0.1}, "estimator.params.learning_rate"),
                                        ({"bogus": 1}, "estimator.params.bogus"),
                                        ({"max_offset_m": 0.0}, "estimator.params.max_offset_m")])
def test_bad_scenario_parameter_is_named(params, key) -> None:
    sc, robot = build({"estimator.params": params})
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
        make_estimator(sc, robot)


def test_analytic_ik_refused_on_a_spatial_chain() -> None:
    sc, robot = build({"robot": "../robots/chain3.yaml", "estimator.params": {"ik": "analytic"}})
    with pytest.raises(ParameterError, match=r"estimator\.params\.ik"):
        make_estimator(sc, robot)
