"""The plant's hot path for n > 3 joints: numpy arrays, Cholesky solves (see ``mrm_sim.kernels``)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from mrm_description.friction import FrictionModel
from mrm_sim.kernels import friction_and_slope
from mrm_description.model import RobotModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_WORLD = pin.Convention.WORLD


def make_spd_solver(model: RobotModel):
    """(solve(M, b) -> x, inverse(M) -> M⁻¹) for the n×n SPD matrices of the plant.

    For a serial chain (every joint's parent is the previous one, as all module chains are)
    Pinocchio's sparse LDLᵀ on a scratch copy of the link model's data is a dense Cholesky
    of any n×n SPD matrix, ≈ 3× faster than ``numpy.linalg.solve`` from Python for n = 7;
    otherwise numpy.
    """
    lm = model.link_model
    if any(lm.parents[j] != j - 1 for j in range(1, lm.njoints)):
        return np.linalg.solve, np.linalg.inv
    ld = lm.createData()
    Md = ld.M
    decompose, chol_solve, chol_inv = pin.cholesky.decompose, pin.cholesky.solve, pin.cholesky.computeMinv

    def solve(M: np.ndarray, b: np.ndarray) -> np.ndarray:
        Md[:, :] = M
        decompose(lm, ld)
        return chol_solve(lm, ld, b)

    def inverse(M: np.ndarray) -> np.ndarray:
        Md[:, :] = M
        decompose(lm, ld)
        return chol_inv(lm, ld).copy()

    return solve, inverse


class ArrayKernel:
    """The same as :class:`FloatKernel` with numpy arrays (any n; used for n > 3)."""

    def __init__(self, model: RobotModel, friction: FrictionModel | None, stiffness, damping) -> None:
        self.n = model.n
        self._fm, self._fd, self._fid = model._fast_model, model._fast_data, model._fast_frame
        self.solve, self.inverse = make_spd_solver(model)
        self._friction = friction
        self._G = None if stiffness is None else np.asarray(stiffness, dtype=float)
        self._C = None if damping is None else np.asarray(damping, dtype=float)
        self.accel = self._make_accel()

    def friction(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Friction per joint [N·m] (output side), a fresh array; zeros when frictionless."""
        return np.zeros(self.n) if self._friction is None else np.array(self._friction(q, dq))

    def friction_slope(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """max(0, ∂f/∂q̇) per joint [N·m·s/rad] (output side)."""
        if self._friction is None:
            return np.zeros(self.n)
        return np.maximum(self._friction.slope(q, dq), 0.0)

    def truth_terms(self, q: np.ndarray, dq: np.ndarray, gu: np.ndarray, z_hd, slope: bool):
        """At one state: (M, q̈, D, friction, γu − friction, f, z, ż, z_Hd) [SI, output side].

        M and q̈ in the kernel's own format (kept for the next period's first stage), D the
        friction slope (or None unless ``slope``), f the human force (zeros without a human),
        z_Hd = z without a human. All fresh objects.
        """
        fm, fd, fid = self._fm, self._fd, self._fid
        M = pin.crba(fm, fd, q, _WORLD).copy()
        bias = pin.nonLinearEffects(fm, fd, q, dq)
        z = pin.updateFramePlacement(fm, fd, fid).translation.copy()
        J = pin.getFrameJacobian(fm, fd, fid, _LWA)[:3]
        if self._friction is None:
            fr, D = np.zeros(self.n), (np.zeros(self.n) if slope else None)
        elif slope:
            fr_list, D_list = friction_and_slope(self._friction._rows, self._friction.exact, q.tolist(), dq.tolist())
            fr, D = np.array(fr_list), np.array(D_list)
        else:
            fr, D = self.friction(q, dq), None
        dz = J @ dq
        net = gu - fr
        if z_hd is None:
            f, z_hd = np.zeros(3), z.copy()
            rhs = net - bias
        else:
            f = self._G * (z_hd - z) - self._C * dz
            rhs = net - bias + J.T @ f
            z_hd = np.array(z_hd)
        return M, self.solve(M, rhs), D, fr, net, f, z, dz, z_hd

    def _make_accel(self):
        fm, fd, fid = self._fm, self._fd, self._fid
        crba, nle, ufp, gfj = pin.crba, pin.nonLinearEffects, pin.updateFramePlacement, pin.getFrameJacobian
        world, lwa, solve, dot = _WORLD, _LWA, self.solve, np.dot
        friction = self._friction
        human = self._G is not None
        G0, G1, G2 = self._G.tolist() if human else (0.0, 0.0, 0.0)
        C0, C1, C2 = self._C.tolist() if human else (0.0, 0.0, 0.0)

        rows = friction._rows if friction is not None and not friction.exact else None
        tanh, exp, sin, array = math.tanh, math.exp, math.sin, np.array

        def accel(q: np.ndarray, dq: np.ndarray, gu: np.ndarray, z_hd) -> np.ndarray:
            M = crba(fm, fd, q, world)
            if rows is not None:   # γu − h − friction in one pass over the joints
                tau = array([g - c - b * v - (s * exp(-t * v * v) + fc + a * sin(k * x)) * tanh(v * w)
                             for g, c, (b, fc, s, t, a, k, w), x, v in
                             zip(gu.tolist(), nle(fm, fd, q, dq).tolist(), rows, q.tolist(), dq.tolist())])
            else:
                tau = gu - nle(fm, fd, q, dq)
                if friction is not None:
                    tau -= friction(q, dq)
            if z_hd is not None:
                z0, z1, z2 = ufp(fm, fd, fid).translation.tolist()
                J = gfj(fm, fd, fid, lwa)[:3]
                d0, d1, d2 = (J @ dq).tolist()
                tau += dot((G0 * (z_hd[0] - z0) - C0 * d0, G1 * (z_hd[1] - z1) - C1 * d1,
                            G2 * (z_hd[2] - z2) - C2 * d2), J)
            return solve(M, tau)

        return accel
