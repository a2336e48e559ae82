"""Normalised Gaussian RBF features S(f, z, ż) for one Cartesian axis (paper eq. 9).

For axis a the input is the normalised triple

    x = (f_a / f_s,  (z_a − z_ref,a) / z_s,  ż_a / v_s)

and the features are products of per-input Gaussians on a grid of centres c_j
(the same centres for the three inputs) with one width w:

    g_j(x_d) = exp(−(x_d − c_j)² / (2 w²)) / Σ_k exp(−(x_d − c_k)² / (2 w²))
    S_{ijk}(x) = g_i(x_f) · g_j(x_z) · g_k(x_v)

Normalising per input makes Σ S = 1 (partition of unity), so S is bounded in
[0, 1], |Wᵀ S| ≤ max |W|, and a constant offset is representable. ``SᵀS`` is
returned too (it factorises the same way) for the normalised learning law.
"""

from __future__ import annotations

import math
from math import exp
from collections.abc import Sequence

from mrm_common.errors import ParameterError


class AxisRbf:
    """Separable, normalised Gaussian RBF features on a 3-input grid.

    Args:
        centres: grid c_j in normalised units (≥ 1 value, strictly increasing).
        width: w in normalised units (> 0).
        scales: (f_s [N], z_s [m], v_s [m/s]) normalising the inputs (> 0).
    """

    __slots__ = ("centres", "inv_two_w2", "inv_scales", "size", "m", "_lo", "_hi")

    def __init__(self, centres: Sequence[float], width: float, scales: Sequence[float]) -> None:
        cs = [float(c) for c in centres]
        if not cs or any(b <= a for a, b in zip(cs, cs[1:])):
            raise ParameterError("rbf_centres", f"must be a strictly increasing non-empty list, got {list(centres)!r}")
        if not (width > 0.0 and math.isfinite(width)):
            raise ParameterError("rbf_width", f"must be > 0, got {width!r}")
        if len(scales) != 3 or not all(s > 0.0 and math.isfinite(s) for s in scales):
            raise ParameterError("rbf_scales", f"need three positive scales, got {list(scales)!r}")
        self.centres = cs
        self.inv_two_w2 = 1.0 / (2.0 * width * width)
        self.inv_scales = [1.0 / s for s in scales]
        self.m = len(cs)
        self.size = self.m**3
        self._lo = cs[0] - 3.0 * width
        self._hi = cs[-1] + 3.0 * width

    def _gauss(self, x: float) -> tuple[list[float], float]:
        """Normalised 1-D Gaussians at x (clipped to the grid ± 3w) and the sum of their squares."""
        cs = self.centres
        if x < self._lo:
            x = self._lo
        elif x > self._hi:
            x = self._hi
        k = self.inv_two_w2
        if self.m == 3:  # unrolled: the default grid, on the hot path
            d0, d1, d2 = x - cs[0], x - cs[1], x - cs[2]
            e0, e1, e2 = exp(-d0 * d0 * k), exp(-d1 * d1 * k), exp(-d2 * d2 * k)
            tot = 1.0 / (e0 + e1 + e2)
            e0, e1, e2 = e0 * tot, e1 * tot, e2 * tot
            return [e0, e1, e2], e0 * e0 + e1 * e1 + e2 * e2
        g = [exp(-(x - c) * (x - c) * k) for c in cs]
        tot = 1.0 / sum(g)
        g = [v * tot for v in g]
        return g, sum([v * v for v in g])

    def features(self, force: float, position: float, velocity: float) -> tuple[list[float], float]:
        """S (flat, length m³, index (i·m + j)·m + k) and SᵀS at the (un-normalised) input.

        Each normalised input is clipped to [c_min − 3w, c_max + 3w], so the features are
        constant (never 0/0) beyond the grid.
        """
        s = self.inv_scales
        gf, nf = self._gauss(force * s[0])
        gz, nz = self._gauss(position * s[1])
        gv, nv = self._gauss(velocity * s[2])
        return [ab * c for ab in [a * b for a in gf for b in gz] for c in gv], nf * nz * nv
