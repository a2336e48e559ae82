"""Handle kinematics z = ξ(q) and its inverse q̂ = ξ⁻¹(ẑ) (paper sec. 3.1).

Two implementations of one small interface (:class:`HandleKinematics`):

* :class:`Planar2Link` — closed-form forward/inverse kinematics and Jacobian of a
  two-joint arm with parallel axes, in plain Python floats (fast). The elbow
  branch is the one of the reference configuration (the current q), and every
  angle is unwrapped to the nearest 2π-multiple of the reference, so q̂ is
  continuous. It can be identified from any model's FK and Jacobian
  (:meth:`Planar2Link.from_model`).
* :class:`DampedLeastSquaresIK` (module :mod:`mrm_control.ik_dls`, re-exported here) — damped least squares on the handle position
  of an n-joint model (the Pinocchio ``RobotModel``): only the position of
  ``tool0`` is constrained; it starts from the reference q and every step is the
  minimum-norm (damped) one, so a redundant chain stays near the current q.

All positions are in ``base_link`` [m], joint angles [rad].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from mrm_common.errors import ModelError, ParameterError

TWO_PI = 2.0 * math.pi


class HandleKinematics(Protocol):
    """What the intention estimator needs of a chain."""

    n_joints: int

    def position(self, q: Sequence[float]) -> list[float]:
        """ξ(q): handle position [m], 3 values."""

    def jacobian(self, q: Sequence[float]) -> list[list[float]]:
        """∂ξ/∂q: 3 rows × n columns [m/rad]."""

    def velocity(self, q: Sequence[float], dq: Sequence[float]) -> list[float]:
        """ż = J(q) q̇: handle velocity [m/s], 3 values."""

    def inverse(self, z: Sequence[float], q_ref: Sequence[float]) -> list[float]:
        """ξ⁻¹(z) on the branch of, and nearest to, ``q_ref`` [rad]."""


def unwrap_near(angle: float, ref: float) -> float:
    """``angle`` + 2πk closest to ``ref``."""
    return angle + TWO_PI * round((ref - angle) / TWO_PI)


class Planar2Link:
    """Two revolute joints with parallel axes; the handle moves on a circle-annulus in a plane.

    z = c + x e₁ + y e₂ + h n with  x = l₁ cos θ₁ + l₂ cos(θ₁+θ₂),  y = l₁ sin θ₁ + l₂ sin(θ₁+θ₂),
    θ₁ = q₁ + δ₁, θ₂ = q₂ + δ₂, n = joint axis, e₂ = n × e₁.

    Args:
        l1, l2: distances axis 1 → axis 2 and axis 2 → handle, in the plane [m] (> 0).
        offsets: δ₁, δ₂ [rad].
        origin: c, a point of axis 1 [m].
        e1, e2: in-plane unit vectors (right-handed with the axis n = e₁ × e₂).
        height: h, handle offset along n [m].
    """

    n_joints = 2

    def __init__(
        self,
        l1: float,
        l2: float,
        offsets: Sequence[float] = (0.0, 0.0),
        origin: Sequence[float] = (0.0, 0.0, 0.0),
        e1: Sequence[float] = (1.0, 0.0, 0.0),
        e2: Sequence[float] = (0.0, 1.0, 0.0),
        height: float = 0.0,
    ) -> None:
        if not (l1 > 0.0 and l2 > 0.0 and math.isfinite(l1) and math.isfinite(l2)):
            raise ParameterError("link_lengths", f"must be positive, got {l1!r}, {l2!r}")
        self.l1, self.l2 = float(l1), float(l2)
        self.d1, self.d2 = float(offsets[0]), float(offsets[1])
        self.c = [float(v) for v in origin]
        self.e1 = [float(v) for v in e1]
        self.e2 = [float(v) for v in e2]
        self.n = [self.e1[1] * self.e2[2] - self.e1[2] * self.e2[1],
                  self.e1[2] * self.e2[0] - self.e1[0] * self.e2[2],
                  self.e1[0] * self.e2[1] - self.e1[1] * self.e2[0]]
        self.h = float(height)

    # -- forward ------------------------------------------------------------------------------
    def planar(self, q: Sequence[float]) -> tuple[float, float]:
        """In-plane handle coordinates (x, y) [m]."""
        t1 = q[0] + self.d1
        t12 = t1 + q[1] + self.d2
        return (self.l1 * math.cos(t1) + self.l2 * math.cos(t12),
                self.l1 * math.sin(t1) + self.l2 * math.sin(t12))

    def position(self, q: Sequence[float]) -> list[float]:
        x, y = self.planar(q)
        c, e1, e2, n, h = self.c, self.e1, self.e2, self.n, self.h
        return [c[0] + x * e1[0] + y * e2[0] + h * n[0],
                c[1] + x * e1[1] + y * e2[1] + h * n[1],
                c[2] + x * e1[2] + y * e2[2] + h * n[2]]

    def jacobian(self, q: Sequence[float]) -> list[list[float]]:
        t1 = q[0] + self.d1
        t12 = t1 + q[1] + self.d2
        a2x, a2y = -self.l2 * math.sin(t12), self.l2 * math.cos(t12)
        a1x, a1y = -self.l1 * math.sin(t1) + a2x, self.l1 * math.cos(t1) + a2y
        e1, e2 = self.e1, self.e2
        return [[a1x * e1[r] + a1y * e2[r], a2x * e1[r] + a2y * e2[r]] for r in range(3)]

    def velocity(self, q: Sequence[float], dq: Sequence[float]) -> list[float]:
        """ż = J(q) q̇ [m/s]."""
        t1 = q[0] + self.d1
        t12 = t1 + q[1] + self.d2
        w1, w12 = dq[0], dq[0] + dq[1]
        vx = -self.l1 * math.sin(t1) * w1 - self.l2 * math.sin(t12) * w12
        vy = self.l1 * math.cos(t1) * w1 + self.l2 * math.cos(t12) * w12
        e1, e2 = self.e1, self.e2
        return [vx * e1[0] + vy * e2[0], vx * e1[1] + vy * e2[1], vx * e1[2] + vy * e2[2]]

    # -- inverse ------------------------------------------------------------------------------
    def inverse(self, z: Sequence[float], q_ref: Sequence[float]) -> list[float]:
        """Closed-form ξ⁻¹: the in-plane projection of z; out-of-reach targets go to the boundary."""
        c, e1, e2 = self.c, self.e1, self.e2
        d0, d1_, d2_ = z[0] - c[0], z[1] - c[1], z[2] - c[2]
        x = d0 * e1[0] + d1_ * e1[1] + d2_ * e1[2]
        y = d0 * e2[0] + d1_ * e2[1] + d2_ * e2[2]
        l1, l2 = self.l1, self.l2
        c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        if c2 > 1.0:
            c2 = 1.0
        elif c2 < -1.0:
            c2 = -1.0
        s2 = math.sqrt(1.0 - c2 * c2)
        if math.sin(q_ref[1] + self.d2) < 0.0:  # keep the reference's elbow branch
            s2 = -s2
        t2 = math.atan2(s2, c2)
        t1 = math.atan2(y, x) - math.atan2(l2 * s2, l1 + l2 * c2)
        a1, a2 = t1 - self.d1, t2 - self.d2  # unwrap_near(a, q_ref), inlined (hot path)
        return [a1 + TWO_PI * round((q_ref[0] - a1) / TWO_PI), a2 + TWO_PI * round((q_ref[1] - a2) / TWO_PI)]

    # -- identification -----------------------------------------------------------------------
    @classmethod
    def from_model(
        cls,
        position: Callable[[np.ndarray], np.ndarray],
        jacobian: Callable[[np.ndarray], np.ndarray],
        tolerance_m: float = 1e-9,
    ) -> Planar2Link:
        """Identify the planar geometry from a 2-joint model's handle FK and position Jacobian.

        For a revolute joint i with unit axis n through p_i, column J_i = n × (z − p_i),
        so the in-plane lever is r_i = J_i × n. The axis sign is the one that makes the
        point z − r₁ − h n (on axis 1) the same at two configurations.

        Raises:
            ModelError: the chain is not a 2-joint arm with parallel axes (checked by
                comparing ξ at random configurations with the model).
        """
        qa, qb = np.array([0.3, 0.9]), np.array([-0.7, 1.6])
        try:
            za, ja = np.asarray(position(qa), float), np.asarray(jacobian(qa), float)[:3]
        except (ValueError, RuntimeError, IndexError) as exc:
            raise ModelError(f"Planar2Link needs a 2-joint chain: {exc}") from exc
        zb, jb = np.asarray(position(qb), float), np.asarray(jacobian(qb), float)[:3]
        if ja.shape != (3, 2):
            raise ModelError(f"Planar2Link needs a 2-joint chain, got a Jacobian of shape {ja.shape}")
        m = np.cross(ja[:, 0], ja[:, 1])
        if np.linalg.norm(m) < 1e-9:
            raise ModelError("Planar2Link: singular Jacobian at the identification configuration")
        best: Planar2Link | None = None
        best_err = math.inf
        for sign in (1.0, -1.0):
            n = sign * m / np.linalg.norm(m)
            r1a, r2a = np.cross(ja[:, 0], n), np.cross(ja[:, 1], n)
            r1b = np.cross(jb[:, 0], n)
            h = 0.0  # handle height along n is absorbed into the axis point
            p1a, p1b = za - r1a, zb - r1b
            if np.linalg.norm(p1a - p1b) > 1e-6 * (1.0 + np.linalg.norm(r1a)):
                continue
            a, b = r1a - r2a, r2a  # axis1→axis2 and axis2→handle, in plane
            l1, l2 = float(np.linalg.norm(a)), float(np.linalg.norm(b))
            e1 = a / l1
            e2 = np.cross(n, e1)
            t2 = math.atan2(float(b @ e2), float(b @ e1))
            # in the (e1, e2) frame θ1(qa) = 0
            cand = cls(l1, l2, (-qa[0], t2 - qa[1]), p1a.tolist(), e1.tolist(), e2.tolist(), h)
            err = max(float(np.linalg.norm(np.asarray(cand.position(q.tolist())) - np.asarray(position(q), float)))
                      for q in (np.array([0.0, 0.0]), np.array([1.1, -0.4]), np.array([-2.0, 2.5]), qb))
            if err < best_err:
                best, best_err = cand, err
        if best is None or best_err > tolerance_m:
            raise ModelError(f"Planar2Link: the chain is not a planar 2R arm (FK mismatch {best_err:.3g} m)")
        return best


# re-exported: the n-joint solver lives in its own module
from mrm_control.ik_dls import DampedLeastSquaresIK, solve3  # noqa: E402,F401
