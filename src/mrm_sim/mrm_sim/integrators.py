"""One control period of the plant: classical RK4 or a linearly implicit RK4 (Rosenbrock-W).

Both integrate ẋ = (q̇, q̈(q, q̇, γu, z_Hd(t))) over ``substeps`` steps of h = T/substeps,
with the command held and z_Hd at the stage times: ``zs`` holds the 2·substeps + 1 values
of z_Hd on the grid t_k + i·h/2 (None entries without a human). The first stage of the
period reuses the plant's truth evaluation (passed in as ``a1``).

``rk4``: classical RK4. Stable for the regularised friction only while the friction
eigenvalue λ = γ(f_s + f_c + a_p)/(w·m_eff) satisfies λh ≤ 2.78, so the plant picks the
sign width w ∝ h (docs/robots.md, section 5).

``imex``: a 4-stage Rosenbrock-W method built on RK4. The approximate Jacobian is the
friction's only, J = [[0, 0], [0, −M₀⁻¹D₀]] with D₀ = diag(max(0, ∂(γf_r)/∂q̇)) and M₀ at
the step start, so W = I − γ_d hJ is block diagonal and, with E = h(M₀ + γ_d hD₀)⁻¹D₀,
every stage is

    k_i = h q̈(Y_i) − E (γ_d h q̈(Y_i) + Σ_{j<i} Γ_ij k_j),   Y_i = x + Σ_{j<i} A_ij k_i,

(position increments h·Y_i^q̇ as in RK4) and x₁ = x + Σ b_i k_i, with A, b those of RK4 and

    γ_d = 1/4,   Γ₂₁ = 0,   Γ₃₁ = −1/32, Γ₃₂ = −23/32,   Γ₄₁ = 1/16, Γ₄₂ = 7/16, Γ₄₃ = −1/2.

These Γ satisfy the W-method order conditions up to order 3 for *any* J (bᵀΓ1 = 0,
bᵀΓc = 0, bᵀAΓ1 = 0, bᵀΓΓ1 = 0, with Γ including the diagonal γ_d), so the method is
order 3 whatever J is, and exactly RK4 (order 4) when J = 0 (friction off: the energy test).
With J exact for the stiff friction mode it is L-stable (R(∞) = bᵀ(A + Γ)⁻¹1 − 1 = 0,
|R(iy)| ≤ 1) and R(z) > 0 on the negative real axis (no sign-flipping overshoot:
R(−3) = 0.047 vs e⁻³ = 0.050). The stiff friction at q̇ ≈ 0 (λh ≈ 3 at h = 1 ms for a
0.5 ms-sized sign width) is then stable at one step per 1 ms period. tests/sim checks the
order conditions, energy, dissipation, breakaway and agreement with fine-step RK4.
"""

from __future__ import annotations

import functools

import numpy as np

from mrm_sim.kernels import inverse_small, matvec_small

GAMMA_D = 0.25
G31, G32 = -1.0 / 32.0, -23.0 / 32.0
G41, G42, G43 = 1.0 / 16.0, 7.0 / 16.0, -0.5
INTEGRATORS = ("rk4", "imex")


def tableau() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, Γ incl. the diagonal γ_d, b) of the ``imex`` method (for tests and docs)."""
    A = np.zeros((4, 4))
    A[1, 0], A[2, 1], A[3, 2] = 0.5, 0.5, 1.0
    G = np.diag([GAMMA_D] * 4)
    G[2, 0], G[2, 1], G[3, 0], G[3, 1], G[3, 2] = G31, G32, G41, G42, G43
    return A, G, np.array([1.0, 2.0, 2.0, 1.0]) / 6.0


# ------------------------------------------------------------- floats (n ≤ 3)
def rk4_float(accel, q, v, gu, a1, h, substeps, zs, start=None):
    """RK4 over one period on float lists; returns (q, v). ``start`` is unused (API symmetry)."""
    h2, h6 = 0.5 * h, h / 6.0
    for s in range(substeps):
        j = 2 * s
        if s:
            a1 = accel(q, v, gu, zs[j])
        zm = zs[j + 1]
        v2 = [x + h2 * a for x, a in zip(v, a1)]
        a2 = accel([x + h2 * y for x, y in zip(q, v)], v2, gu, zm)
        v3 = [x + h2 * a for x, a in zip(v, a2)]
        a3 = accel([x + h2 * y for x, y in zip(q, v2)], v3, gu, zm)
        v4 = [x + h * a for x, a in zip(v, a3)]
        a4 = accel([x + h * y for x, y in zip(q, v3)], v4, gu, zs[j + 2])
        q = [x + h6 * (a + 2.0 * (b + c) + d) for x, a, b, c, d in zip(q, v, v2, v3, v4)]
        v = [x + h6 * (a + 2.0 * (b + c) + d) for x, a, b, c, d in zip(v, a1, a2, a3, a4)]
    return q, v


def w_matrix_float(M0: list, D0: list, h: float) -> list:
    """E = h (M₀ + γ_d h D₀)⁻¹ D₀ as a list of rows."""
    gh = GAMMA_D * h
    W = [[m + (gh * D0[i] if i == k else 0.0) for k, m in enumerate(row)] for i, row in enumerate(M0)]
    return [[h * w * d for w, d in zip(row, D0)] for row in inverse_small(W)]


def imex_float(accel, q, v, gu, a1, h, substeps, zs, start):
    """The Rosenbrock-W period on float lists. ``start`` = (M₀, D₀) at the period start, or a
    callable (q, v, gu, z_hd) -> (q̈, M, D) for later substeps when passed as ``start[2]``."""
    h2, h6, g = 0.5 * h, h / 6.0, GAMMA_D
    M0, D0, at = start
    for s in range(substeps):
        j = 2 * s
        if s:
            a1, M0, D0 = at(q, v, gu, zs[j])
        E = w_matrix_float(M0, D0, h)
        zm = zs[j + 1]
        k1 = [h * a for a in a1]
        k1 = [x - y for x, y in zip(k1, matvec_small(E, [g * x for x in k1]))]
        v2 = [x + 0.5 * k for x, k in zip(v, k1)]
        k2 = [h * a for a in accel([x + h2 * y for x, y in zip(q, v)], v2, gu, zm)]
        k2 = [x - y for x, y in zip(k2, matvec_small(E, [g * x for x in k2]))]
        v3 = [x + 0.5 * k for x, k in zip(v, k2)]
        k3 = [h * a for a in accel([x + h2 * y for x, y in zip(q, v2)], v3, gu, zm)]
        k3 = [x - y for x, y in zip(k3, matvec_small(E, [g * x + G31 * a + G32 * b for x, a, b in zip(k3, k1, k2)]))]
        v4 = [x + k for x, k in zip(v, k3)]
        k4 = [h * a for a in accel([x + h * y for x, y in zip(q, v3)], v4, gu, zs[j + 2])]
        k4 = [x - y for x, y in zip(k4, matvec_small(
            E, [g * x + G41 * a + G42 * b + G43 * c for x, a, b, c in zip(k4, k1, k2, k3)]))]
        q = [x + h6 * (a + 2.0 * (b + c) + d) for x, a, b, c, d in zip(q, v, v2, v3, v4)]
        v = [x + (a + 2.0 * (b + c) + d) / 6.0 for x, a, b, c, d in zip(v, k1, k2, k3, k4)]
    return q, v


def imex_float2(accel, q, v, gu, a1, h, substeps, zs, start):
    """:func:`imex_float` unrolled for two joints (the same arithmetic, fewer list operations)."""
    h2, h6, g, gh = 0.5 * h, h / 6.0, GAMMA_D, GAMMA_D * h
    M0, D0, at = start
    q0, q1 = q
    v0, v1 = v
    for s in range(substeps):
        j = 2 * s
        if s:
            a1, M0, D0 = at([q0, q1], [v0, v1], gu, zs[j])
        (m00, m01), (m10, m11) = M0
        d0, d1 = D0
        w00, w11 = m00 + gh * d0, m11 + gh * d1
        det = w00 * w11 - m01 * m10
        e00, e01, e10, e11 = h * w11 * d0 / det, -h * m01 * d1 / det, -h * m10 * d0 / det, h * w00 * d1 / det
        zm = zs[j + 1]
        x0, x1 = h * a1[0], h * a1[1]
        r0, r1 = g * x0, g * x1
        k10, k11 = x0 - e00 * r0 - e01 * r1, x1 - e10 * r0 - e11 * r1
        u0, u1 = v0 + 0.5 * k10, v1 + 0.5 * k11
        x0, x1 = accel([q0 + h2 * v0, q1 + h2 * v1], [u0, u1], gu, zm)
        x0, x1 = h * x0, h * x1
        r0, r1 = g * x0, g * x1
        k20, k21 = x0 - e00 * r0 - e01 * r1, x1 - e10 * r0 - e11 * r1
        w0, w1 = v0 + 0.5 * k20, v1 + 0.5 * k21
        x0, x1 = accel([q0 + h2 * u0, q1 + h2 * u1], [w0, w1], gu, zm)
        x0, x1 = h * x0, h * x1
        r0, r1 = g * x0 + G31 * k10 + G32 * k20, g * x1 + G31 * k11 + G32 * k21
        k30, k31 = x0 - e00 * r0 - e01 * r1, x1 - e10 * r0 - e11 * r1
        y0, y1 = v0 + k30, v1 + k31
        x0, x1 = accel([q0 + h * w0, q1 + h * w1], [y0, y1], gu, zs[j + 2])
        x0, x1 = h * x0, h * x1
        r0 = g * x0 + G41 * k10 + G42 * k20 + G43 * k30
        r1 = g * x1 + G41 * k11 + G42 * k21 + G43 * k31
        k40, k41 = x0 - e00 * r0 - e01 * r1, x1 - e10 * r0 - e11 * r1
        q0, q1 = q0 + h6 * (v0 + 2.0 * (u0 + w0) + y0), q1 + h6 * (v1 + 2.0 * (u1 + w1) + y1)
        v0, v1 = v0 + (k10 + 2.0 * (k20 + k30) + k40) / 6.0, v1 + (k11 + 2.0 * (k21 + k31) + k41) / 6.0
    return [q0, q1], [v0, v1]


def imex_float3(accel, q, v, gu, a1, h, substeps, zs, start):
    """:func:`imex_float` unrolled for three joints (q = (q0, q1, q2), q̇ = (p0, p1, p2))."""
    h2, h6, g = 0.5 * h, h / 6.0, GAMMA_D
    M0, D0, at = start
    q0, q1, q2 = q
    p0, p1, p2 = v
    for s in range(substeps):
        j = 2 * s
        if s:
            a1, M0, D0 = at([q0, q1, q2], [p0, p1, p2], gu, zs[j])
        (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = w_matrix_float(M0, D0, h)
        zm = zs[j + 1]
        x0, x1, x2 = h * a1[0], h * a1[1], h * a1[2]
        r0, r1, r2 = g * x0, g * x1, g * x2
        k10, k11, k12 = (x0 - e00 * r0 - e01 * r1 - e02 * r2, x1 - e10 * r0 - e11 * r1 - e12 * r2,
                         x2 - e20 * r0 - e21 * r1 - e22 * r2)
        u0, u1, u2 = p0 + 0.5 * k10, p1 + 0.5 * k11, p2 + 0.5 * k12
        x0, x1, x2 = accel([q0 + h2 * p0, q1 + h2 * p1, q2 + h2 * p2], [u0, u1, u2], gu, zm)
        x0, x1, x2 = h * x0, h * x1, h * x2
        r0, r1, r2 = g * x0, g * x1, g * x2
        k20, k21, k22 = (x0 - e00 * r0 - e01 * r1 - e02 * r2, x1 - e10 * r0 - e11 * r1 - e12 * r2,
                         x2 - e20 * r0 - e21 * r1 - e22 * r2)
        w0, w1, w2 = p0 + 0.5 * k20, p1 + 0.5 * k21, p2 + 0.5 * k22
        x0, x1, x2 = accel([q0 + h2 * u0, q1 + h2 * u1, q2 + h2 * u2], [w0, w1, w2], gu, zm)
        x0, x1, x2 = h * x0, h * x1, h * x2
        r0, r1, r2 = (g * x0 + G31 * k10 + G32 * k20, g * x1 + G31 * k11 + G32 * k21,
                      g * x2 + G31 * k12 + G32 * k22)
        k30, k31, k32 = (x0 - e00 * r0 - e01 * r1 - e02 * r2, x1 - e10 * r0 - e11 * r1 - e12 * r2,
                         x2 - e20 * r0 - e21 * r1 - e22 * r2)
        y0, y1, y2 = p0 + k30, p1 + k31, p2 + k32
        x0, x1, x2 = accel([q0 + h * w0, q1 + h * w1, q2 + h * w2], [y0, y1, y2], gu, zs[j + 2])
        x0, x1, x2 = h * x0, h * x1, h * x2
        r0 = g * x0 + G41 * k10 + G42 * k20 + G43 * k30
        r1 = g * x1 + G41 * k11 + G42 * k21 + G43 * k31
        r2 = g * x2 + G41 * k12 + G42 * k22 + G43 * k32
        k40, k41, k42 = (x0 - e00 * r0 - e01 * r1 - e02 * r2, x1 - e10 * r0 - e11 * r1 - e12 * r2,
                         x2 - e20 * r0 - e21 * r1 - e22 * r2)
        q0, q1, q2 = (q0 + h6 * (p0 + 2.0 * (u0 + w0) + y0), q1 + h6 * (p1 + 2.0 * (u1 + w1) + y1),
                      q2 + h6 * (p2 + 2.0 * (u2 + w2) + y2))
        p0, p1, p2 = (p0 + (k10 + 2.0 * (k20 + k30) + k40) / 6.0, p1 + (k11 + 2.0 * (k21 + k31) + k41) / 6.0,
                      p2 + (k12 + 2.0 * (k22 + k32) + k42) / 6.0)
    return [q0, q1, q2], [p0, p1, p2]


# ------------------------------------------------------------- numpy (any n)
def rk4_array(accel, q, v, gu, a1, h, substeps, zs, start=None):
    """RK4 over one period on numpy arrays; returns (q, v)."""
    h2, h6 = 0.5 * h, h / 6.0
    for s in range(substeps):
        j = 2 * s
        if s:
            a1 = accel(q, v, gu, zs[j])
        zm = zs[j + 1]
        v2 = v + h2 * a1
        a2 = accel(q + h2 * v, v2, gu, zm)
        v3 = v + h2 * a2
        a3 = accel(q + h2 * v2, v3, gu, zm)
        v4 = v + h * a3
        a4 = accel(q + h * v3, v4, gu, zs[j + 2])
        q = q + h6 * (v + 2.0 * (v2 + v3) + v4)
        v = v + h6 * (a1 + 2.0 * (a2 + a3) + a4)
    return q, v


def imex_array(accel, q, v, gu, a1, h, substeps, zs, start, inverse=np.linalg.inv):
    """The Rosenbrock-W period on numpy arrays (see :func:`imex_float`); ``inverse`` inverts
    an SPD matrix. Written with P = h W⁻¹ = h(M₀ + γ_d hD₀)⁻¹M₀ = h(I − γ_d E):
    k_i = P q̈(Y_i) − E Σ_{j<i} Γ_ij k_j, and RK4's sums simplified (Y₃ = Y₂ + ¼h k₁,
    q₁ = q + h v + (h/6)(k₁ + k₂ + k₃)), the same method up to round-off."""
    h2, h4, h6, g = 0.5 * h, 0.25 * h, h / 6.0, GAMMA_D
    M0, D0, at = start
    for s in range(substeps):
        j = 2 * s
        if s:
            a1, M0, D0 = at(q, v, gu, zs[j])
        hD = h * D0
        Winv = inverse(M0 + np.diag(g * hD))
        E, P = Winv * hD, Winv @ (h * M0)
        zm = zs[j + 1]
        hv = h * v
        y2 = q + 0.5 * hv
        k1 = P @ a1
        v2 = v + 0.5 * k1
        k2 = P @ accel(y2, v2, gu, zm)
        v3 = v + 0.5 * k2
        k3 = P @ accel(y2 + h4 * k1, v3, gu, zm) - E @ (G31 * k1 + G32 * k2)
        k4 = P @ accel(q + hv + h2 * k2, v + k3, gu, zs[j + 2]) - E @ (G41 * k1 + G42 * k2 + G43 * k3)
        q = q + hv + h6 * (k1 + k2 + k3)
        v = v + (k1 + 2.0 * (k2 + k3) + k4) / 6.0
    return q, v


def period_function(integrator: str, n: int, floats: bool, inverse=None):
    """The period integrator for a method, n joints and the kernel's number format
    (``inverse``: the array kernel's SPD inverse)."""
    if integrator == "rk4":
        return rk4_float if floats else rk4_array
    if floats:
        return {2: imex_float2, 3: imex_float3}.get(n, imex_float)
    return functools.partial(imex_array, inverse=inverse or np.linalg.inv)
