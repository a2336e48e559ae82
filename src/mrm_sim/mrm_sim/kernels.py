"""The plant's hot path: q̈ = M⁻¹(γu − h − γf_r + J_zᵀ f) at one integrator stage.

Two implementations of the same equations (the plant picks by the number of joints):

* :class:`FloatKernel` (n ≤ 3): states are Python lists of floats; Pinocchio gets numpy
  arrays, everything else (friction, the human force, the n×n solve in closed form)
  is done with floats, which for n ≤ 3 is several times faster than numpy's per-call
  overhead on tiny arrays.
* :class:`~mrm_sim.array_kernel.ArrayKernel` (n > 3): numpy arrays, Cholesky solve.

Each evaluation is four Pinocchio calls on the mimic-joint model (``RobotModel``):
``crba`` in the WORLD convention (which also leaves the joint placements and the joint
Jacobians in the data, so no separate ``computeJointJacobians``), ``nonLinearEffects``,
and, with a human, ``updateFramePlacement`` + ``getFrameJacobian`` for tool0.

Units: q [rad], q̇ [rad/s], γu and the friction ``friction_out`` on the joint-output side
[N·m], z_Hd [m], q̈ [rad/s²].
"""

from __future__ import annotations

import math
import operator

import numpy as np
import pinocchio as pin

from mrm_common.errors import ConfigError
from mrm_description.friction import FrictionModel
from mrm_description.model import RobotModel

FLOAT_KERNEL_MAX_JOINTS = 3
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_WORLD = pin.Convention.WORLD


def solve_small(M: list, b: list) -> list:
    """x = M⁻¹ b for a symmetric positive definite n×n list-of-lists, n ≤ 3 (closed form)."""
    n = len(b)
    if n == 2:
        (a, c), (_, d) = M
        b0, b1 = b
        det = a * d - c * c
        return [(d * b0 - c * b1) / det, (a * b1 - c * b0) / det]
    if n == 1:
        return [b[0] / M[0][0]]
    return matvec_small(inverse_small(M), b)


def inverse_small(M: list) -> list:
    """Inverse of an n×n list-of-lists, n ≤ 3 (cofactors)."""
    n = len(M)
    if n == 1:
        return [[1.0 / M[0][0]]]
    if n == 2:
        (a, b), (c, d) = M
        det = a * d - b * c
        return [[d / det, -b / det], [-c / det, a / det]]
    (a, b, c), (d, e, f), (g, h, i) = M
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + b * B + c * C
    return [[A / det, (c * h - b * i) / det, (b * f - c * e) / det],
            [B / det, (a * i - c * g) / det, (c * d - a * f) / det],
            [C / det, (b * g - a * h) / det, (a * e - b * d) / det]]


def matvec_small(A: list, x: list) -> list:
    """A x for a list-of-lists A and a list x."""
    mul = operator.mul
    return [sum(map(mul, row, x)) for row in A]


def friction_and_slope(rows, exact: bool, q: list, dq: list) -> tuple[list, list]:
    """(friction, max(0, ∂f/∂q̇)) per joint from ``FrictionModel._rows`` (float lists, one pass)."""
    fr, sl = [], []
    exp, tanh, sin = math.exp, math.tanh, math.sin
    for (b, c, s, t, a, k, w), x, v in zip(rows, q, dq):
        e = s * exp(-t * v * v)
        level = e + c + a * sin(k * x)
        if exact:
            sg = (v > 0.0) - (v < 0.0)
            d = b - 2.0 * t * v * e * sg
        else:
            sg = tanh(v * w)
            d = b - 2.0 * t * v * e * sg + level * (1.0 - sg * sg) * w
        fr.append(b * v + level * sg)
        sl.append(d if d > 0.0 else 0.0)
    return fr, sl


class FloatKernel:
    """q̈ and the friction Jacobian with float arithmetic (n ≤ 3).

    Args:
        model: the robot dynamics (its mimic-joint model is used).
        friction: joint-output-side friction (γ·f_r), or None (frictionless).
        stiffness, damping: the human's G_H, C_H diagonals [N/m], [N·s/m], or None (no human).
    """

    def __init__(self, model: RobotModel, friction: FrictionModel | None, stiffness, damping) -> None:
        self.n = model.n
        self._fm, self._fd, self._fid = model._fast_model, model._fast_data, model._fast_frame
        self._rows = None if friction is None else friction._rows
        self._exact_sign = friction is not None and friction.exact
        self._G = None if stiffness is None else [float(x) for x in stiffness]
        self._C = None if damping is None else [float(x) for x in damping]
        self.accel = self._make_accel2() if self.n == 2 and not self._exact_sign else self._make_accel()

    def friction(self, q: list, dq: list) -> list:
        """Friction per joint [N·m] (output side); zeros when frictionless."""
        if self._rows is None:
            return [0.0] * self.n
        tanh, exp, sin = math.tanh, math.exp, math.sin
        if self._exact_sign:
            return [b * v + (s * exp(-t * v * v) + c + a * sin(k * x)) * ((v > 0.0) - (v < 0.0))
                    for (b, c, s, t, a, k, _), x, v in zip(self._rows, q, dq)]
        return [b * v + (s * exp(-t * v * v) + c + a * sin(k * x)) * tanh(v * w)
                for (b, c, s, t, a, k, w), x, v in zip(self._rows, q, dq)]

    def friction_slope(self, q: list, dq: list) -> list:
        """max(0, ∂f/∂q̇) per joint [N·m·s/rad] (output side): the integrator's diagonal Jacobian."""
        return self.friction_and_slope(q, dq)[1]

    def friction_and_slope(self, q: list, dq: list) -> tuple[list, list]:
        """(friction, max(0, ∂f/∂q̇)) per joint, output side (one pass)."""
        if self._rows is None:
            return [0.0] * self.n, [0.0] * self.n
        return friction_and_slope(self._rows, self._exact_sign, q, dq)

    def truth_terms(self, q: np.ndarray, dq: np.ndarray, gu: np.ndarray, z_hd, slope: bool, lists=None):
        """Everything the plant's truth needs at one state (floats; see ``ArrayKernel.truth_terms``);
        ``lists`` = (q, q̇, γu) as float lists when the caller has them."""
        fm, fd, fid = self._fm, self._fd, self._fid
        if self.n == 2 and z_hd is not None:
            return self._truth_terms2(q, dq, z_hd, slope, lists or (q.tolist(), dq.tolist(), gu.tolist()))
        M = pin.crba(fm, fd, q, _WORLD).tolist()
        bias = pin.nonLinearEffects(fm, fd, q, dq).tolist()
        z = pin.updateFramePlacement(fm, fd, fid).translation.tolist()
        J = pin.getFrameJacobian(fm, fd, fid, _LWA)[:3].tolist()
        ql, vl, gl = (q.tolist(), dq.tolist(), gu.tolist()) if lists is None else lists
        if slope:
            fr, D = self.friction_and_slope(ql, vl)
        else:
            fr, D = self.friction(ql, vl), None
        mul = operator.mul
        dz = [sum(map(mul, row, vl)) for row in J]
        net = [g - x for g, x in zip(gl, fr)]
        if z_hd is None:
            f, z_hd = [0.0, 0.0, 0.0], z
            rhs = [x - b for x, b in zip(net, bias)]
        else:
            G, C = self._G, self._C
            if G is None or C is None:
                raise ConfigError("human", "a human target z_Hd, but no limb stiffness and damping")
            f = [g * (zh - zz) - c * d for g, c, zh, zz, d in zip(G, C, z_hd, z, dz)]
            f0, f1, f2 = f
            J0, J1, J2 = J
            rhs = [x - b + a0 * f0 + a1 * f1 + a2 * f2 for x, b, a0, a1, a2 in zip(net, bias, J0, J1, J2)]
        a = solve_small(M, rhs)
        return M, a, D, fr, net, f, z, dz, z_hd

    def _truth_terms2(self, q, dq, z_hd, slope, lists):
        """:meth:`truth_terms` written out for two joints with a human (the same arithmetic)."""
        fm, fd, fid = self._fm, self._fd, self._fid
        M = pin.crba(fm, fd, q, _WORLD).tolist()
        h0, h1 = pin.nonLinearEffects(fm, fd, q, dq).tolist()
        z = z0, z1, z2 = pin.updateFramePlacement(fm, fd, fid).translation.tolist()
        (j00, j01), (j10, j11), (j20, j21) = pin.getFrameJacobian(fm, fd, fid, _LWA)[:3].tolist()
        ql, vl, (g0, g1) = lists
        v0, v1 = vl
        if slope:
            fr, D = self.friction_and_slope(ql, vl)
        else:
            fr, D = self.friction(ql, vl), None
        dz = d0, d1, d2 = [j00 * v0 + j01 * v1, j10 * v0 + j11 * v1, j20 * v0 + j21 * v1]
        G0, G1, G2 = self._G
        C0, C1, C2 = self._C
        f = f0, f1, f2 = [G0 * (z_hd[0] - z0) - C0 * d0, G1 * (z_hd[1] - z1) - C1 * d1, G2 * (z_hd[2] - z2) - C2 * d2]
        net = n0, n1 = [g0 - fr[0], g1 - fr[1]]
        u0 = n0 - h0 + j00 * f0 + j10 * f1 + j20 * f2
        u1 = n1 - h1 + j01 * f0 + j11 * f1 + j21 * f2
        (m00, m01), (_, m11) = M
        det = m00 * m11 - m01 * m01
        return M, [(m11 * u0 - m01 * u1) / det, (m00 * u1 - m01 * u0) / det], D, fr, net, f, z, dz, z_hd

    def _make_accel2(self):
        """:meth:`_make_accel` written out for two joints (the same arithmetic; frictionless =
        zero coefficients, which gives exactly zero friction)."""
        fm, fd, fid = self._fm, self._fd, self._fid
        crba, nle, ufp, gfj = pin.crba, pin.nonLinearEffects, pin.updateFramePlacement, pin.getFrameJacobian
        world, lwa, array = _WORLD, _LWA, np.array
        tanh, exp, sin = math.tanh, math.exp, math.sin
        zero = (0.0,) * 7
        (b0, c0, s0, t0, a0, k0, w0), (b1, c1, s1, t1, a1, k1, w1) = self._rows or (zero, zero)
        human = self._G is not None
        G0, G1, G2 = self._G if human else (0.0, 0.0, 0.0)
        C0, C1, C2 = self._C if human else (0.0, 0.0, 0.0)

        def accel(q: list, dq: list, gu: list, z_hd) -> list:
            x0, x1 = q
            v0, v1 = dq
            qa = array(q)
            (m00, m01), (_, m11) = crba(fm, fd, qa, world).tolist()
            h0, h1 = nle(fm, fd, qa, array(dq)).tolist()
            u0 = gu[0] - h0 - b0 * v0 - (s0 * exp(-t0 * v0 * v0) + c0 + a0 * sin(k0 * x0)) * tanh(v0 * w0)
            u1 = gu[1] - h1 - b1 * v1 - (s1 * exp(-t1 * v1 * v1) + c1 + a1 * sin(k1 * x1)) * tanh(v1 * w1)
            if z_hd is not None:
                z0, z1, z2 = ufp(fm, fd, fid).translation.tolist()
                (j00, j01), (j10, j11), (j20, j21) = gfj(fm, fd, fid, lwa)[:3].tolist()
                f0 = G0 * (z_hd[0] - z0) - C0 * (j00 * v0 + j01 * v1)
                f1 = G1 * (z_hd[1] - z1) - C1 * (j10 * v0 + j11 * v1)
                f2 = G2 * (z_hd[2] - z2) - C2 * (j20 * v0 + j21 * v1)
                u0 = u0 + j00 * f0 + j10 * f1 + j20 * f2
                u1 = u1 + j01 * f0 + j11 * f1 + j21 * f2
            det = m00 * m11 - m01 * m01
            return [(m11 * u0 - m01 * u1) / det, (m00 * u1 - m01 * u0) / det]

        return accel

    def _make_accel(self):
        fm, fd, fid = self._fm, self._fd, self._fid
        crba, nle, ufp, gfj = pin.crba, pin.nonLinearEffects, pin.updateFramePlacement, pin.getFrameJacobian
        world, lwa, array, mul = _WORLD, _LWA, np.array, operator.mul
        tanh, exp, sin = math.tanh, math.exp, math.sin
        rows, exact = self._rows, self._exact_sign
        human = self._G is not None
        G0, G1, G2 = self._G if human else (0.0, 0.0, 0.0)
        C0, C1, C2 = self._C if human else (0.0, 0.0, 0.0)
        solve = solve_small

        def accel(q: list, dq: list, gu: list, z_hd) -> list:
            qa, va = array(q), array(dq)
            M = crba(fm, fd, qa, world).tolist()
            bias = nle(fm, fd, qa, va).tolist()
            if rows is None:
                tau = [g - c for g, c in zip(gu, bias)]
            elif exact:
                tau = [g - c - b * v - (s * exp(-t * v * v) + fc + a * sin(k * x)) * ((v > 0.0) - (v < 0.0))
                       for g, c, (b, fc, s, t, a, k, _), x, v in zip(gu, bias, rows, q, dq)]
            else:
                tau = [g - c - b * v - (s * exp(-t * v * v) + fc + a * sin(k * x)) * tanh(v * w)
                       for g, c, (b, fc, s, t, a, k, w), x, v in zip(gu, bias, rows, q, dq)]
            if z_hd is not None:
                z0, z1, z2 = ufp(fm, fd, fid).translation.tolist()
                J0, J1, J2 = gfj(fm, fd, fid, lwa)[:3].tolist()
                f0 = G0 * (z_hd[0] - z0) - C0 * sum(map(mul, J0, dq))
                f1 = G1 * (z_hd[1] - z1) - C1 * sum(map(mul, J1, dq))
                f2 = G2 * (z_hd[2] - z2) - C2 * sum(map(mul, J2, dq))
                tau = [t + a * f0 + b * f1 + c * f2 for t, a, b, c in zip(tau, J0, J1, J2)]
            return solve(M, tau)

        return accel
