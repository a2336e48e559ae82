"""Handle kinematics: closed-form planar 2-link and damped least squares on the Pinocchio model."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mrm_common.errors import ModelError, ParameterError
from mrm_control.ik import DampedLeastSquaresIK, Planar2Link, unwrap_near
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot

ROBOTS = Path(__file__).resolve().parents[2] / "config" / "robots"


@pytest.fixture(scope="module")
def models() -> dict[str, RobotModel]:
    return {name: RobotModel(load_robot(ROBOTS / f"{name}.yaml")) for name in ("planar2", "chain3", "chain7")}


def tilted_arm() -> Planar2Link:
    """A planar arm in a tilted plane with joint offsets and a handle height, to exercise the frame maths."""
    e1 = np.array([1.0, 1.0, 0.5]) / 1.5
    e2 = np.cross([0.2, -0.3, 1.0], e1)
    e2 /= np.linalg.norm(e2)
    return Planar2Link(0.28, 0.25, (0.2, -0.4), (0.1, -0.2, 0.3), e1, e2, 0.07)


def test_planar_forward_matches_textbook_formula() -> None:
    arm = Planar2Link(0.28, 0.25)
    q = [0.4, 1.1]
    x = 0.28 * math.cos(0.4) + 0.25 * math.cos(1.5)
    y = 0.28 * math.sin(0.4) + 0.25 * math.sin(1.5)
    assert arm.position(q) == pytest.approx([x, y, 0.0], abs=1e-15)


@pytest.mark.parametrize("arm", [Planar2Link(0.28, 0.25), tilted_arm()], ids=["xy", "tilted"])
def test_planar_round_trip_and_branch(arm: Planar2Link) -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.uniform(-3.0, 3.0, 2)
        if abs(math.sin(q[1] + arm.d2)) < 1e-3:
            continue
        z = arm.position(q)
        ref = q + rng.uniform(-0.3, 0.3, 2)
        if math.sin(ref[1] + arm.d2) * math.sin(q[1] + arm.d2) <= 0.0:
            continue  # the reference is on the other elbow branch
        q_back = arm.inverse(z, ref)
        assert np.allclose(q_back, q, atol=1e-9)  # same branch, unwrapped next to ref
        assert np.allclose(arm.position(q_back), z, atol=1e-12)


def test_planar_other_branch_when_reference_is_mirrored() -> None:
    arm = Planar2Link(0.28, 0.25)
    q = np.array([0.3, 1.0])
    q_back = arm.inverse(arm.position(q), [0.0, -0.5])
    assert q_back[1] == pytest.approx(-1.0, abs=1e-12)
    assert np.allclose(arm.position(q_back), arm.position(q), atol=1e-12)


def test_planar_out_of_reach_goes_to_the_boundary() -> None:
    arm = Planar2Link(0.28, 0.25)
    q = arm.inverse([1.0, 0.0, 0.0], [0.1, 0.2])
    assert np.isfinite(q).all()
    assert q[1] == pytest.approx(0.0, abs=1e-12)  # stretched towards the target
    assert arm.position(q)[0] == pytest.approx(0.53, abs=1e-12)


@pytest.mark.parametrize("arm", [Planar2Link(0.28, 0.25), tilted_arm()], ids=["xy", "tilted"])
def test_planar_jacobian_and_velocity_vs_finite_differences(arm: Planar2Link) -> None:
    rng = np.random.default_rng(5)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-3, 3, 2)
        jac = np.array(arm.jacobian(q))
        fd = np.column_stack([(np.array(arm.position(q + h * e)) - np.array(arm.position(q - h * e))) / (2 * h)
                              for e in np.eye(2)])
        assert np.allclose(jac, fd, atol=1e-8)
        dq = rng.normal(size=2)
        assert np.allclose(arm.velocity(q, dq), jac @ dq, atol=1e-12)


def test_planar_identified_from_pinocchio_model(models) -> None:
    m = models["planar2"]
    arm = Planar2Link.from_model(m.handle_position, m.handle_jacobian)
    assert (arm.l1, arm.l2) == pytest.approx((0.28, 0.25), abs=1e-12)  # planar2.yaml link lengths
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = rng.uniform(-2.5, 2.5, 2)
        assert np.allclose(arm.position(q), m.handle_position(q), atol=1e-12)
        assert np.allclose(arm.jacobian(q), m.handle_jacobian(q), atol=1e-12)


def test_planar_identification_refuses_a_spatial_chain(models) -> None:
    m = models["chain3"]
    with pytest.raises(ModelError):
        Planar2Link.from_model(m.handle_position, m.handle_jacobian)


@pytest.mark.parametrize("name", ["chain3", "chain7"])
def test_dls_round_trip_on_model(models, name: str) -> None:
    m = models[name]
    spec = m.spec
    ik = DampedLeastSquaresIK(m.handle_position, m.handle_jacobian, m.n, damping_m=1e-4, iterations=20,
                              tolerance_m=1e-10)
    rng = np.random.default_rng(11)
    for _ in range(20):
        q_ref = spec.home_q + rng.uniform(-0.3, 0.3, m.n)
        q_true = q_ref + rng.uniform(-0.05, 0.05, m.n)
        z = m.handle_position(q_true)
        q = np.array(ik.inverse(z, q_ref))
        assert np.allclose(m.handle_position(q), z, atol=1e-8), ik.last_error_m
        if m.n > 3:
            # minimum-norm: the redundant chain moves no more than the configuration that made z
            assert np.linalg.norm(q - q_ref) <= np.linalg.norm(q_true - q_ref) + 1e-9


def test_dls_small_step_is_the_minimum_norm_one(models) -> None:
    """One undamped step from q_ref solves J Δq = e with Δq in the row space of J (null space untouched)."""
    m = models["chain7"]
    q_ref = m.spec.home_q + 0.1
    ik = DampedLeastSquaresIK(m.handle_position, m.handle_jacobian, m.n, damping_m=0.0, iterations=1)
    e = np.array([1e-5, -2e-5, 1.5e-5])
    dq = np.array(ik.inverse(m.handle_position(q_ref) + e, q_ref)) - q_ref
    jac = m.handle_jacobian(q_ref)
    assert np.allclose(dq, np.linalg.pinv(jac) @ e, rtol=1e-6, atol=1e-12)


def test_dls_planar_ignores_the_unreachable_axis(models) -> None:
    m = models["planar2"]
    ik = DampedLeastSquaresIK(m.handle_position, m.handle_jacobian, 2, iterations=10)
    q_ref = np.array([0.1, 1.4])
    z = m.handle_position(q_ref + [0.01, -0.02]) + [0.0, 0.0, 0.05]
    q = np.array(ik.inverse(z, q_ref))
    assert np.allclose(q, q_ref + [0.01, -0.02], atol=1e-7)


def test_bad_parameters() -> None:
    with pytest.raises(ParameterError, match="link_lengths"):
        Planar2Link(-0.1, 0.2)
    with pytest.raises(ParameterError, match="ik_damping_m"):
        DampedLeastSquaresIK(lambda q: q, lambda q: q, 2, damping_m=float("nan"))


def test_unwrap_near() -> None:
    assert unwrap_near(3.0, -3.0) == pytest.approx(3.0 - 2 * math.pi)
    assert unwrap_near(0.1, 12.6) == pytest.approx(0.1 + 4 * math.pi)
