"""RuleCritic (fused fast path) against the reference Critic: the same numbers, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_control.critic import Critic
from mrm_control.fuzzy import FuzzyQuadraticBasis, PolynomialBasis, quadratic_weights
from mrm_control.rule_critic import RuleCritic


def _states(rng, n):
    """Normalised states inside, at the kinks of and beyond the membership range."""
    s = list(rng.uniform(-2.5, 2.5, size=(n, 2)))
    s += [(k1, k2) for k1 in (-1.0, 0.0, 1.0, -0.0) for k2 in (-1.0, 0.0, 1.0, 0.3)]
    return s


@pytest.mark.parametrize("basis,n_nb", [(FuzzyQuadraticBasis, 0), (FuzzyQuadraticBasis, 1),
                                        (FuzzyQuadraticBasis, 6), (PolynomialBasis, 0)])
@pytest.mark.parametrize("blended", [True, False])
def test_fused_critic_reproduces_the_reference_exactly(basis, n_nb, blended):
    rng = np.random.default_rng(11 + n_nb)
    n = basis.n_features + 3 * n_nb
    w0 = list(rng.uniform(0.2, 2.0, size=n))
    ref, fast = Critic(basis, n_nb, w0), RuleCritic(basis, n_nb, w0)
    floors = list(rng.uniform(0.1, 0.6, size=basis.n_features))
    ref.floors, fast.floors = list(floors), list(floors)
    for s1, s2 in _states(rng, 400):
        g_ref, g_fast = ref.policy_gradient(s1, s2, blended), fast.policy_gradient(s1, s2, blended)
        assert g_fast == g_ref
        ds1, ds2, util = rng.normal(scale=30.0, size=3)
        util = abs(util)
        heard = [m for m in range(n_nb) if rng.random() < 0.8]  # some neighbours not heard this cycle
        nb = [(m, *rng.normal(scale=1.5, size=2), *rng.normal(scale=40.0, size=2)) for m in heard]
        rate = float(rng.choice([0.0, 0.01, 5.0]))  # 5: big steps, the projection is active
        r_ref, r_fast = ref.learn(ds1, ds2, util, nb, rate), fast.learn(ds1, ds2, util, nb, rate)
        assert r_fast == r_ref and fast.value == ref.value and fast.residual == ref.residual
        assert fast.w == ref.w
    assert ref.w != w0  # it learned, and the floors were hit
    assert any(a == f for a, f in zip(fast.w, floors))


def test_fused_critic_at_the_quadratic_optimum_gives_the_quadratic_gradient():
    """Independent of both implementations: equal rules ⇒ ∂Ĵ/∂s2 = w2 s1 + 2 w3 s2 everywhere."""
    c = RuleCritic(FuzzyQuadraticBasis, 0, quadratic_weights(1.5, 0.7, 0.4))
    for s1, s2 in np.random.default_rng(2).uniform(-3, 3, size=(100, 2)):
        for blended in (True, False):
            assert c.policy_gradient(s1, s2, blended) == pytest.approx(0.7 * s1 + 0.8 * s2, rel=1e-12, abs=1e-12)
        c.learn(0.0, 0.0, 0.0, [], 0.0)
        assert c.value == pytest.approx(1.5 * s1 * s1 + 0.7 * s1 * s2 + 0.4 * s2 * s2, rel=1e-12)
