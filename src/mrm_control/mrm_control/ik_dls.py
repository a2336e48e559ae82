"""Damped least squares inverse kinematics of the handle position, for any n-joint chain.

Used for chains without a closed form (``chain3``, ``chain7``); see :mod:`mrm_control.ik`
for the interface and the planar closed form. Only the position of ``tool0`` is
constrained; every step is the minimum-norm (damped) one from the reference q, so a
redundant chain's null-space motion stays at the current q.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from mrm_common.errors import ParameterError


def solve3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x = A⁻¹ b for a 3×3 A by the adjugate (fast for one tiny system; falls back to lstsq if singular)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a.tolist()
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    det = a00 * c00 + a01 * c01 + a02 * c02
    scale = abs(a00) + abs(a11) + abs(a22)
    if not abs(det) > 1e-14 * scale**3:
        return np.linalg.lstsq(a, b, rcond=None)[0]
    b0, b1, b2 = b.tolist()
    inv = 1.0 / det
    return np.array([
        (c00 * b0 + (a02 * a21 - a01 * a22) * b1 + (a01 * a12 - a02 * a11) * b2) * inv,
        (c01 * b0 + (a00 * a22 - a02 * a20) * b1 + (a02 * a10 - a00 * a12) * b2) * inv,
        (c02 * b0 + (a01 * a20 - a00 * a21) * b1 + (a00 * a11 - a01 * a10) * b2) * inv,
    ])


class DampedLeastSquaresIK:
    """Position-only damped least squares IK on any n-joint model.

    Step: Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ (z − ξ(q)), from q_ref, at most ``iterations`` times or until
    |z − ξ(q)| < ``tolerance_m``. λ [m] bounds |Δq| near singularities; each step is the
    minimum-norm one, so the null space of a redundant chain stays at q_ref.

    Args:
        position, jacobian: the model's handle position (3,) and Jacobian (3 or 6, n) functions.
        n_joints: n.
        damping_m: λ [m].
        iterations: maximum Newton steps per call.
        tolerance_m: stop when the position error is below this [m].
    """

    def __init__(
        self,
        position: Callable[[np.ndarray], np.ndarray],
        jacobian: Callable[[np.ndarray], np.ndarray],
        n_joints: int,
        damping_m: float = 1e-3,
        iterations: int = 4,
        tolerance_m: float = 1e-7,
    ) -> None:
        if damping_m < 0.0 or not math.isfinite(damping_m):
            raise ParameterError("ik_damping_m", f"must be >= 0, got {damping_m!r}")
        if iterations < 1:
            raise ParameterError("ik_iterations", f"must be >= 1, got {iterations!r}")
        self._pos, self._jac = position, jacobian
        self._cache_q: tuple[float, ...] | None = None
        self._cache: tuple[np.ndarray, np.ndarray] | None = None
        self.evaluate = self._evaluate_separately
        self.n_joints = n_joints
        self.lam2 = damping_m * damping_m
        self.iterations = iterations
        self.tolerance_m = tolerance_m
        self.last_error_m = 0.0
        self.last_iterations = 0

    @classmethod
    def from_robot_model(cls, model, **kwargs) -> DampedLeastSquaresIK:
        """DLS on a ``mrm_description.model.RobotModel``, with ξ and J from one Pinocchio pass per q."""
        import pinocchio as pin

        lm = model.link_model
        data = lm.createData()
        fid = model.tool_frame_link
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

        def evaluate(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            jac = pin.computeFrameJacobian(lm, data, q, fid, lwa)[:3].copy()
            return data.oMf[fid].translation.copy(), jac  # placement updated by the same call

        self = cls(model.handle_position, model.handle_jacobian, model.n, **kwargs)
        self.evaluate = evaluate
        return self

    def _evaluate_separately(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self._pos(q), dtype=float), np.asarray(self._jac(q), dtype=float)[:3]

    def _at(self, q: Sequence[float] | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ξ(q), J(q)), cached for the last q (the estimator asks several times per cycle)."""
        key = tuple(q.tolist()) if isinstance(q, np.ndarray) else tuple(q)
        if key != self._cache_q or self._cache is None:
            self._cache = self.evaluate(np.array(key, dtype=float))
            self._cache_q = key
        return self._cache

    def position(self, q: Sequence[float]) -> list[float]:
        return self._at(q)[0].tolist()

    def jacobian(self, q: Sequence[float]) -> list[list[float]]:
        return self._at(q)[1].tolist()

    def velocity(self, q: Sequence[float], dq: Sequence[float]) -> list[float]:
        """ż = J(q) q̇ [m/s]."""
        return (self._at(q)[1] @ np.asarray(dq, dtype=float)).tolist()

    def inverse(self, z: Sequence[float], q_ref: Sequence[float]) -> list[float]:
        target = np.asarray(z, dtype=float)
        q = np.array(q_ref, dtype=float)
        eye = np.eye(3) * self.lam2
        it = 0
        pos, jac = self._at(q)
        err = target - pos
        tol2 = self.tolerance_m**2
        while it < self.iterations and float(err @ err) > tol2:
            q = q + jac.T @ solve3(jac @ jac.T + eye, err)
            pos, jac = self._at(q)
            err = target - pos
            it += 1
        self.last_error_m = float(np.sqrt(err @ err))
        self.last_iterations = it
        if not np.all(np.isfinite(q)):
            return list(q_ref)
        return q.tolist()
