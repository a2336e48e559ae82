"""Normalised Gaussian RBF features: against numpy's outer products, partition of unity, clipping."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import ParameterError
from mrm_control.rbf import AxisRbf


def numpy_features(rbf_centres, width, scales, x):
    """S = g(x_f) ⊗ g(x_z) ⊗ g(x_v) with g the normalised Gaussians, written with numpy (independent)."""
    c = np.asarray(rbf_centres, float)
    lo, hi = c[0] - 3 * width, c[-1] + 3 * width
    gs = []
    for v, s in zip(x, scales):
        e = np.exp(-(np.clip(v / s, lo, hi) - c) ** 2 / (2 * width * width))
        gs.append(e / e.sum())
    return np.einsum("i,j,k->ijk", *gs).ravel(), float(np.prod([g @ g for g in gs]))


@pytest.mark.parametrize("centres,width", [([-1.0, 0.0, 1.0], 1.0), ([-1.0, -0.3, 0.4, 1.5], 0.6), ([0.0], 2.0)])
def test_features_match_numpy_and_sum_to_one(centres, width):
    scales = (10.0, 0.03, 1.0)
    rbf = AxisRbf(centres, width, scales)
    rng = np.random.default_rng(3)
    for x in rng.normal(scale=(15.0, 0.05, 2.0), size=(200, 3)):
        s, nrm = rbf.features(*x)
        ref, ref_nrm = numpy_features(centres, width, scales, x)
        np.testing.assert_allclose(s, ref, rtol=1e-12, atol=1e-15)
        assert nrm == pytest.approx(ref_nrm, rel=1e-12)
        assert sum(s) == pytest.approx(1.0, abs=1e-12)
        assert nrm == pytest.approx(float(np.dot(s, s)), rel=1e-12)


def test_features_are_constant_beyond_the_grid():
    rbf = AxisRbf([-1.0, 0.0, 1.0], 1.0, (1.0, 1.0, 1.0))
    assert rbf.features(1e6, 0.0, 0.0) == rbf.features(4.0, 0.0, 0.0)
    assert rbf.features(-1e6, 0.0, 0.0) == rbf.features(-4.0, 0.0, 0.0)


@pytest.mark.parametrize("args,match", [(([1.0, 0.0], 1.0, (1, 1, 1)), "rbf_centres"),
                                        (([0.0, 1.0], 0.0, (1, 1, 1)), "rbf_width"),
                                        (([0.0, 1.0], 1.0, (1, 0, 1)), "rbf_scales")])
def test_bad_construction_is_refused(args, match):
    with pytest.raises(ParameterError, match=match):
        AxisRbf(*args)
