"""The critic Ĵ_i = Ŵ_icᵀ φ_ic (eq. 29), its Hamiltonian residual (eq. 31) and update law (eq. 33).

Error state and cost (departure from eq. 13, see docs/algorithm.md). The paper's
cost on ė alone diverges (no position feedback); the player uses the error state
x_i = (e_i, ė_i) and, with the compensator (eq. 24) cancelling the modelled
dynamics, the nominal error model ë_i = g_i u_i2 (a double integrator). The cost
rate of player i is

    U_i = Q_e e_i² + Q_v ė_i² + Σ_m R_im u_m2²,    R_im = ρ_im r g_m⁻²

i.e. R is scaled to g so that R_im u_m2² = ρ_im r a_m² with a_m = g_m u_m2 the
commanded error acceleration [rad/s²]. Q_e, Q_v follow from a design bandwidth
ω_n and damping ζ of the resulting LQR loop: Q_e = r ω_n⁴, Q_v = r ω_n²(4ζ² − 2).

Normalisation. Features take s1 = e/E, s2 = ė/V (E, V: membership ranges) and
the critic is Ĵ = J₀ Ŵᵀφ(s) with J₀ = P₁₁E² of the nominal Riccati solution,
so weights are O(1) and the 27 weights are equally well conditioned. The
residual is divided by J₀ as well (units 1/s).

Update law (eq. 33, normalised gradient): σ = ∇φ·ṡ with the *nominal-model*
ṡ = (ė/E, g u2/V), e_ic = U/J₀ + Ŵᵀσ and  Ŵ ← Ŵ − α T e_ic σ / (1 + σᵀσ).
The measured ë in σ makes the law diverge (paper-notes).

:class:`Critic` is the reference (per-feature lists from ``basis.features_pdc``); the players run
:class:`mrm_control.rule_critic.RuleCritic`, the same numbers from the active rules in fused passes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mrm_common.errors import ParameterError


def care_double_integrator(q_e: float, q_v: float, r: float) -> tuple[float, float, float]:
    """Analytic CARE solution P for ẋ = [[0,1],[0,0]]x + [0,1]ᵀa, cost q_e e² + q_v ė² + r a².

    Returns:
        (P₁₁, P₁₂, P₂₂); the optimal policy is a = −(P₁₂ e + P₂₂ ė)/r.
    """
    if q_e <= 0.0 or q_v < 0.0 or r <= 0.0:
        raise ParameterError("cost", f"need q_e > 0, q_v >= 0, r > 0; got {q_e}, {q_v}, {r}")
    p12 = math.sqrt(q_e * r)
    p22 = math.sqrt(r * (2.0 * p12 + q_v))
    p11 = p12 * p22 / r
    return p11, p12, p22


def lyapunov_closed_loop(kp: float, kd: float, c11: float, c12: float, c22: float) -> tuple[float, float, float]:
    """P solving A_clᵀP + P A_cl + C = 0 for A_cl = [[0,1],[−kp,−kd]] (kp, kd > 0).

    This is the cost-to-go ∫ xᵀCx dt of the closed loop ë = −kp e − kd ė.
    Returns (P₁₁, P₁₂, P₂₂).
    """
    if kp <= 0.0 or kd <= 0.0:
        raise ParameterError("gains", f"closed loop must be stable (kp, kd > 0); got {kp}, {kd}")
    p12 = c11 / (2.0 * kp)
    p22 = (p12 + 0.5 * c22) / kd
    p11 = kd * p12 + kp * p22 - c12
    return p11, p12, p22


@dataclass(frozen=True)
class CostDesign:
    """Cost weights, the nominal optimum and the feature scaling of one player.

    Attributes:
        bandwidth: ω_n [rad/s]; damping: ζ; neighbour_weight: ρ (R_im = ρ R_mm).
        e_range: E [rad]; v_range: V [rad/s] (membership ranges = feature scales).
    """

    bandwidth: float
    damping: float
    neighbour_weight: float
    e_range: float
    v_range: float
    r: float = 1.0

    @property
    def q_e(self) -> float:
        return self.r * self.bandwidth ** 4

    @property
    def q_v(self) -> float:
        return self.r * self.bandwidth ** 2 * (4.0 * self.damping ** 2 - 2.0)

    @property
    def riccati(self) -> tuple[float, float, float]:
        return care_double_integrator(self.q_e, self.q_v, self.r)

    @property
    def gains(self) -> tuple[float, float]:
        """LQR acceleration gains (kp [1/s²], kd [1/s]) of the nominal optimum: a = −kp e − kd ė."""
        _, p12, p22 = self.riccati
        return p12 / self.r, p22 / self.r

    @property
    def j0(self) -> float:
        """Cost unit J₀ = P₁₁ E²."""
        return self.riccati[0] * self.e_range ** 2

    def own_weights(self) -> tuple[float, float, float]:
        """Normalised consequent (w1, w2, w3) of the nominal optimum: J* = J₀(w1 s1² + w2 s1 s2 + w3 s2²)."""
        p11, p12, p22 = self.riccati
        E, V, j0 = self.e_range, self.v_range, self.j0
        return p11 * E * E / j0, 2.0 * p12 * E * V / j0, p22 * V * V / j0

    def neighbour_weights(self) -> tuple[float, float, float]:
        """Normalised weights of a neighbour's features at the nominal Nash equilibrium.

        Player i pays ρ r a_m² for neighbour m's optimal control a_m = −kp e_m − kd ė_m,
        so its cost-to-go contains x_mᵀP'x_m with P' the Lyapunov solution for C = ρ r KᵀK
        (assumes the neighbour uses the same design; a different neighbour only changes
        where learning starts).
        """
        kp, kd = self.gains
        c = self.neighbour_weight * self.r
        p11, p12, p22 = lyapunov_closed_loop(kp, kd, c * kp * kp, c * kp * kd, c * kd * kd)
        E, V, j0 = self.e_range, self.v_range, self.j0
        return p11 * E * E / j0, 2.0 * p12 * E * V / j0, p22 * V * V / j0


class Critic:
    """Weights Ŵ_ic = [own block (basis features), 3 per neighbour] and the learning step.

    Use per cycle: :meth:`policy_gradient` at the current normalised state (caches the
    features), then :meth:`learn` with the nominal-model derivatives.

    Args:
        basis: a basis with ``n_features`` and ``features(s1, s2)`` (see :mod:`mrm_control.fuzzy`).
        n_neighbours: neighbour feature blocks (s_m1², s_m1 s_m2, s_m2²) of 3 each.
        weights: initial weights, length ``basis.n_features + 3 n_neighbours``.
    """

    __slots__ = ("basis", "n_own", "n_neighbours", "w", "floors", "_idx", "_phi", "_d1", "_d2", "value", "residual")

    def __init__(self, basis, n_neighbours: int, weights: list[float]) -> None:
        self.basis = basis
        self.n_own = basis.n_features
        self.n_neighbours = n_neighbours
        if len(weights) != self.n_own + 3 * n_neighbours:
            raise ParameterError("weights", f"need {self.n_own + 3 * n_neighbours} weights, got {len(weights)}")
        self.w = [float(x) for x in weights]
        #: per own weight, a lower bound the update projects onto (−inf = free); see :meth:`learn`
        self.floors = [-math.inf] * self.n_own
        self._idx: list[int] = []
        self._phi: list[float] = []
        self._d1: list[float] = []
        self._d2: list[float] = []
        self.value = 0.0
        self.residual = 0.0

    @property
    def labels(self) -> tuple[tuple[str, int], ...]:
        return (("own", self.n_own), ("neighbours", 3 * self.n_neighbours))

    def policy_gradient(self, s1: float, s2: float, blended: bool = False) -> float:
        """Evaluate the own features at (s1, s2); return ∂(Ŵᵀφ)/∂s2 (the policy needs it, eq. 30).

        Args:
            blended: return Σ_k δ_k ∂c_k/∂s2 (the rules' local gradients blended by their firing
                strengths, "parallel distributed compensation") instead of the exact gradient,
                which adds Σ_k (∂δ_k/∂s2) c_k: a relay in s2 wherever neighbouring rules differ.
                Both agree when all rules are equal (e.g. at the quadratic optimum).
        """
        idx, phi, d1, d2, loc = self.basis.features_pdc(s1, s2)
        self._idx, self._phi, self._d1, self._d2 = idx, phi, d1, d2
        w = self.w
        g = 0.0
        for i, dv in zip(idx, loc if blended else d2):
            g += w[i] * dv
        return g

    def learn(self, ds1: float, ds2: float, utility: float, neighbours: list[tuple[int, float, float, float, float]],
              rate: float) -> float:
        """One update of eq. (33) with the normalised gradient; returns the residual e_ic (eq. 31).

        Args:
            ds1, ds2: nominal-model ṡ = (ė/E, g u2/V) of the own state [1/s].
            utility: U_i/J₀ [1/s], including the neighbours' control costs.
            neighbours: ``(slot, s1, s2, ṡ1, ṡ2)`` per heard neighbour (slot 0..n_neighbours−1).
            rate: α·T (0 = evaluate only).
        """
        w = self.w
        idx = list(self._idx)
        sig = [a * ds1 + b * ds2 for a, b in zip(self._d1, self._d2)]
        value = 0.0
        for i, p in zip(idx, self._phi):
            value += w[i] * p
        base = self.n_own
        for slot, m1, m2, dm1, dm2 in neighbours:
            j = base + 3 * slot
            idx += (j, j + 1, j + 2)
            sig += (2.0 * m1 * dm1, dm1 * m2 + m1 * dm2, 2.0 * m2 * dm2)
            value += w[j] * m1 * m1 + w[j + 1] * m1 * m2 + w[j + 2] * m2 * m2
        res = utility
        norm = 1.0
        for i, s in zip(idx, sig):
            res += w[i] * s
            norm += s * s
        if rate > 0.0:
            step = rate * res / norm
            floors, n_own = self.floors, self.n_own
            for i, s in zip(idx, sig):
                wi = w[i] - step * s
                if i < n_own and wi < floors[i]:
                    wi = floors[i]  # projection onto the admissible set (positive local gains)
                w[i] = wi
        self.value = value
        self.residual = res
        return res
