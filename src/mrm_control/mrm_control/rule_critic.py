"""The critic of eqs. (29)-(33) with fused passes: the per-cycle fast path of :class:`~mrm_control.critic.Critic`.

Both bases the players use (:class:`~mrm_control.fuzzy.FuzzyQuadraticBasis`,
:class:`~mrm_control.fuzzy.PolynomialBasis`) have rule-weighted quadratic consequents,
φ_{3k+j} = δ_k(s) m_j(s) with m = (s1², s1 s2, s2²). So a cycle needs only the active rules
(3k, δ_k, ∂δ_k/∂s1, ∂δ_k/∂s2) (``basis.rules``): :meth:`RuleCritic.policy_gradient` computes them
once, and :meth:`RuleCritic.learn` forms φ, ∇φ·ṡ, the value, the residual, the norm and the step
in one pass over those rules, instead of the reference's five per-feature lists and four loops.

Every sum is accumulated in the reference's order with the reference's expressions (δ·(2s) for
the reference's (δ·2)·s: doubling is exact, so both round the same real number), so the results
are the same floating-point numbers (``tests/control/test_rule_critic.py`` checks this
against :class:`~mrm_control.critic.Critic` on random states, weights and neighbours).
Units as in :mod:`mrm_control.critic`: s dimensionless, ṡ [1/s], the residual [1/s].
"""

from __future__ import annotations

from mrm_control.critic import Critic


class RuleCritic(Critic):
    """:class:`~mrm_control.critic.Critic` for a basis with ``rules(s1, s2)`` (fused per-cycle passes).

    Args:
        basis: ``FuzzyQuadraticBasis`` or ``PolynomialBasis`` (anything with ``n_features`` and ``rules``).
        n_neighbours, weights: as :class:`~mrm_control.critic.Critic`.
    """

    __slots__ = ("_rules", "_s1", "_s2")

    def __init__(self, basis, n_neighbours: int, weights: list[float]) -> None:
        super().__init__(basis, n_neighbours, weights)
        self._rules: list[tuple[int, float, float, float]] = []
        self._s1 = self._s2 = 0.0

    def policy_gradient(self, s1: float, s2: float, blended: bool = False) -> float:
        """As :meth:`Critic.policy_gradient`: keeps the active rules at (s1, s2) for :meth:`learn`."""
        rules = self.basis.rules(s1, s2)
        self._rules, self._s1, self._s2 = rules, s1, s2
        w = self.w
        g = 0.0
        if blended:  # δ_k ∂m/∂s2 = δ_k (0, s1, 2 s2)
            two_s2 = 2.0 * s2
            for i, delta, _, _ in rules:
                g += w[i] * 0.0  # the reference's term: keeps a non-finite weight visible
                g += w[i + 1] * (delta * s1)
                g += w[i + 2] * (delta * two_s2)
            return g
        m0, m1, m2 = s1 * s1, s1 * s2, s2 * s2
        for i, delta, _, dd2 in rules:
            g += w[i] * (dd2 * m0)
            g += w[i + 1] * (dd2 * m1 + delta * s1)
            g += w[i + 2] * (dd2 * m2 + delta * 2.0 * s2)
        return g

    def learn(self, ds1: float, ds2: float, utility: float, neighbours: list[tuple[int, float, float, float, float]],
              rate: float) -> float:
        """As :meth:`Critic.learn` (eq. 33, normalised gradient, projection onto the floors)."""
        w = self.w
        s1, s2 = self._s1, self._s2
        m0, m1, m2 = s1 * s1, s1 * s2, s2 * s2
        two_s1, two_s2 = 2.0 * s1, 2.0 * s2
        value = 0.0
        res = utility
        norm = 1.0
        own = []
        for i, delta, dd1, dd2 in self._rules:
            # σ = ∂φ/∂s1 ṡ1 + ∂φ/∂s2 ṡ2 of the rule's three features
            x0 = (dd1 * m0 + delta * two_s1) * ds1 + (dd2 * m0) * ds2
            x1 = (dd1 * m1 + delta * s2) * ds1 + (dd2 * m1 + delta * s1) * ds2
            x2 = (dd1 * m2) * ds1 + (dd2 * m2 + delta * two_s2) * ds2
            w0, w1, w2 = w[i], w[i + 1], w[i + 2]
            value += w0 * (delta * m0)
            value += w1 * (delta * m1)
            value += w2 * (delta * m2)
            res += w0 * x0
            norm += x0 * x0
            res += w1 * x1
            norm += x1 * x1
            res += w2 * x2
            norm += x2 * x2
            own.append((i, x0, x1, x2))
        nb = []
        base = self.n_own
        for slot, n1, n2, dn1, dn2 in neighbours:
            j = base + 3 * slot
            x0, x1, x2 = 2.0 * n1 * dn1, dn1 * n2 + n1 * dn2, 2.0 * n2 * dn2
            value += w[j] * n1 * n1 + w[j + 1] * n1 * n2 + w[j + 2] * n2 * n2
            nb.append((j, x0, x1, x2))
        for j, x0, x1, x2 in nb:  # after the own block, as the reference sums them
            res += w[j] * x0
            norm += x0 * x0
            res += w[j + 1] * x1
            norm += x1 * x1
            res += w[j + 2] * x2
            norm += x2 * x2
        if rate > 0.0:
            step = rate * res / norm
            floors = self.floors
            for i, x0, x1, x2 in own:
                v = w[i] - step * x0
                f = floors[i]
                w[i] = f if v < f else v  # projection onto the admissible set (positive local gains)
                v = w[i + 1] - step * x1
                f = floors[i + 1]
                w[i + 1] = f if v < f else v
                v = w[i + 2] - step * x2
                f = floors[i + 2]
                w[i + 2] = f if v < f else v
            for j, x0, x1, x2 in nb:
                w[j] -= step * x0
                w[j + 1] -= step * x1
                w[j + 2] -= step * x2
        self.value = value
        self.residual = res
        return res
