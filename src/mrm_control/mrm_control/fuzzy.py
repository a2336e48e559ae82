"""Fuzzy basis of the critic (paper eqs. 19-21, Table 1) with Takagi–Sugeno quadratic consequents.

Inputs are the *normalised* tracking errors of one joint,
``s1 = e / E`` and ``s2 = ė / V`` (E [rad], V [rad/s] are the membership ranges).
Each input has Table 1's three fuzzy sets Positive / Zero / Negative as
triangular membership functions centred at +1, 0, −1 with shoulders beyond ±1,
so the memberships of one input always sum to 1 (a Ruspini partition).

Rule k = 3a + b is "IF e is F_a AND ė is F_b" (a, b ∈ {0: Positive, 1: Zero,
2: Negative}, Table 1's row/column order). Its firing strength is the product
δ_k = μ_a(s1) μ_b(s2) / Σ_k' μ_a'(s1) μ_b'(s2) (eq. 20; the denominator is 1
for this partition).

Consequents. The paper's singleton consequents (eq. 19, ȳ_k = max δ_G) make
the critic gradient a relay in sign(ė) that vanishes outside the MF range
(paper-notes: it diverged for 1 of 3 seeds). Here each rule has a quadratic
Takagi–Sugeno consequent ``c_k = w_k1 s1² + w_k2 s1 s2 + w_k3 s2²``, so the
critic ``J = Σ_k δ_k c_k = Wᵀ φ`` has 27 weights (eq. 21 with
φ_{3k+j} = δ_k m_j, m = (s1², s1 s2, s2²)); it is quadratic (hence gives a
linear policy) outside the MF range and represents any quadratic form exactly.

Everything is plain Python floats: for 27 weights that is ~5× faster than numpy.
"""

from __future__ import annotations

from collections.abc import Sequence

#: Table 1 fuzzy-set names of each input, in the table's order.
FUZZY_SETS: tuple[str, str, str] = ("positive", "zero", "negative")

#: Table 1 rule base: output label of rule (position set, velocity set).
TABLE1_RULES: dict[tuple[str, str], str] = {
    ("positive", "positive"): "positive big", ("positive", "zero"): "positive small",
    ("positive", "negative"): "zero",
    ("zero", "positive"): "positive small", ("zero", "zero"): "zero", ("zero", "negative"): "negative small",
    ("negative", "positive"): "zero", ("negative", "zero"): "negative small",
    ("negative", "negative"): "negative big",
}

N_RULES = 9
N_MONOMIALS = 3
N_FEATURES = N_RULES * N_MONOMIALS  # 27


def memberships(s: float) -> list[tuple[int, float, float]]:
    """Triangular memberships of one normalised input, only the sets that can be non-zero.

    Args:
        s: normalised input (e/E or ė/V), dimensionless.

    Returns:
        ``[(set index, μ, dμ/ds), ...]`` (1 or 2 entries), set index 0 = Positive,
        1 = Zero, 2 = Negative. At a kink the right-hand derivative is returned;
        an entry with μ = 0 but dμ/ds ≠ 0 is kept so gradients are exact one-sided.
    """
    if s >= 1.0:
        return [(0, 1.0, 0.0)]
    if s < -1.0:
        return [(2, 1.0, 0.0)]
    if s >= 0.0:
        return [(0, s, 1.0), (1, 1.0 - s, -1.0)]
    return [(1, 1.0 + s, 1.0), (2, -s, -1.0)]


def membership_vector(s: float) -> list[float]:
    """All three memberships (Positive, Zero, Negative) of one normalised input."""
    out = [0.0, 0.0, 0.0]
    for idx, mu, _ in memberships(s):
        out[idx] = mu
    return out


def rule_strengths(s1: float, s2: float) -> list[float]:
    """Normalised firing strengths δ_k of the 9 rules (eq. 20), k = 3a + b."""
    m1, m2 = membership_vector(s1), membership_vector(s2)
    raw = [m1[a] * m2[b] for a in range(3) for b in range(3)]
    total = sum(raw)
    return [r / total for r in raw]


def table1_output(s1: float, s2: float, label_values: dict[str, float] | None = None) -> float:
    """The paper's singleton fuzzy output y (eq. 19) with Table 1's labels (for documentation/tests).

    Args:
        label_values: value of each output label; default PB=1, PS=0.5, Z=0, NS=-0.5, NB=-1.
    """
    values = label_values or {"positive big": 1.0, "positive small": 0.5, "zero": 0.0,
                              "negative small": -0.5, "negative big": -1.0}
    delta = rule_strengths(s1, s2)
    return sum(delta[3 * a + b] * values[TABLE1_RULES[(FUZZY_SETS[a], FUZZY_SETS[b])]]
               for a in range(3) for b in range(3))


class FuzzyQuadraticBasis:
    """φ(s1, s2) of 27 features and its gradient, returned sparsely (only active rules)."""

    n_features = N_FEATURES

    @staticmethod
    def features(s1: float, s2: float) -> tuple[list[int], list[float], list[float], list[float]]:
        """Active features of the critic at (s1, s2).

        Returns:
            ``(idx, phi, dphi_ds1, dphi_ds2)``: feature indices (into the 27) and the values of
            φ and of ∂φ/∂s1, ∂φ/∂s2 at those indices. Features not listed are zero with zero
            gradient.
        """
        return FuzzyQuadraticBasis.features_pdc(s1, s2)[:4]

    @staticmethod
    def features_pdc(s1: float, s2: float) -> tuple[list[int], list[float], list[float], list[float], list[float]]:
        """As :meth:`features`, plus δ_k ∂m_j/∂s2: the consequents' gradient blended by the firing
        strengths (parallel distributed compensation), without the ∂δ_k/∂s2 terms."""
        m0, m1, m2 = s1 * s1, s1 * s2, s2 * s2
        idx: list[int] = []
        phi: list[float] = []
        d1: list[float] = []
        d2: list[float] = []
        loc: list[float] = []
        mu2 = memberships(s2)
        for a, ma, dma in memberships(s1):
            for b, mb, dmb in mu2:
                base = 3 * (3 * a + b)
                delta = ma * mb
                dd1 = dma * mb
                dd2 = ma * dmb
                idx += (base, base + 1, base + 2)
                phi += (delta * m0, delta * m1, delta * m2)
                d1 += (dd1 * m0 + delta * 2.0 * s1, dd1 * m1 + delta * s2, dd1 * m2)
                d2 += (dd2 * m0, dd2 * m1 + delta * s1, dd2 * m2 + delta * 2.0 * s2)
                loc += (0.0, delta * s1, delta * 2.0 * s2)
        return idx, phi, d1, d2, loc


    @staticmethod
    def rules(s1: float, s2: float) -> list[tuple[int, float, float, float]]:
        """The active rules at (s1, s2), for the fused critic (:mod:`mrm_control.rule_critic`).

        Returns:
            ``[(3k, δ_k, ∂δ_k/∂s1, ∂δ_k/∂s2), ...]``: the index of rule k's first feature and its
            firing strength with its gradient, in the order :meth:`features_pdc` lists them.
        """
        mu2 = memberships(s2)
        return [(3 * (3 * a + b), ma * mb, dma * mb, ma * dmb) for a, ma, dma in memberships(s1) for b, mb, dmb in mu2]


class PolynomialBasis:
    """Plain quadratic polynomial features (s1², s1 s2, s2²): the critic without fuzzy logic."""

    n_features = N_MONOMIALS

    @staticmethod
    def features(s1: float, s2: float) -> tuple[list[int], list[float], list[float], list[float]]:
        """Same contract as :meth:`FuzzyQuadraticBasis.features`."""
        return ([0, 1, 2], [s1 * s1, s1 * s2, s2 * s2], [2.0 * s1, s2, 0.0], [0.0, s1, 2.0 * s2])

    @staticmethod
    def features_pdc(s1: float, s2: float) -> tuple[list[int], list[float], list[float], list[float], list[float]]:
        """Same contract as :meth:`FuzzyQuadraticBasis.features_pdc` (one rule: both gradients agree)."""
        d2 = [0.0, s1, 2.0 * s2]
        return ([0, 1, 2], [s1 * s1, s1 * s2, s2 * s2], [2.0 * s1, s2, 0.0], d2, d2)

    @staticmethod
    def rules(s1: float, s2: float) -> list[tuple[int, float, float, float]]:
        """Same contract as :meth:`FuzzyQuadraticBasis.rules`: one rule, δ = 1 everywhere."""
        return [(0, 1.0, 0.0, 0.0)]


def dense(idx: Sequence[int], values: Sequence[float], n: int) -> list[float]:
    """Scatter sparse feature values into a dense list of length n (tests, diagnostics)."""
    out = [0.0] * n
    for i, v in zip(idx, values):
        out[i] += v
    return out


def quadratic_weights(w1: float, w2: float, w3: float, n_rules: int = N_RULES) -> list[float]:
    """Weights giving every rule the same consequent w1 s1² + w2 s1 s2 + w3 s2²."""
    return [w1, w2, w3] * n_rules
