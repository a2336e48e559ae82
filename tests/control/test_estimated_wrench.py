"""human.force_source: estimated — the estimator runs on f̂ from τ_s (never the wrench input)."""

from __future__ import annotations

import numpy as np

from mrm_common.scenario import load_scenario
from mrm_common.signals import WrenchSample
from mrm_control.estimated_wrench import EstimatedForceIntention
from mrm_tools.lockstep import build, run_scenario

OVER = {"human.force_source": "estimated", "duration_s": 1.0, "settle_s": 0.25}


def test_factory_wraps_and_ignores_the_wrench_input():
    sc = load_scenario("nominal", overrides=OVER)
    _robot, plant, _players, est = build(sc)
    assert isinstance(est, EstimatedForceIntention)
    assert callable(est.inverse_kinematics)          # the inner estimator's API stays reachable
    js, wr = plant.measure(0)
    nan = WrenchSample(0, np.full(3, np.nan))
    a = est.update(js, nan)                           # no force sensor: NaN wrench is not used
    assert np.all(np.isfinite(a.position))
    assert est.counts["rejected_inputs"] == 0


def test_closed_loop_on_estimated_force_stays_bounded():
    sc = load_scenario("nominal", overrides=OVER)
    run = run_scenario(sc, true_intention_ik=lambda z, q: q)
    assert run.metrics["finite"]
    assert run.metrics["force_rms_n"] < 1.0           # f̂ is noisier than a sensor (docs/algorithm.md E8)


def test_measured_force_uses_the_sensor():
    sc = load_scenario("nominal", overrides={"duration_s": 1.0, "settle_s": 0.25})
    est = build(sc)[3]
    assert not isinstance(est, EstimatedForceIntention)
