"""human.force_source: estimated — mrm sim runs on f̂ from τ_s; sim_bridge refuses it clearly."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import ScenarioError
from mrm_common.scenario import load_scenario
from mrm_tools.lockstep import build, run_scenario


def test_lockstep_uses_the_estimated_force():
    sc = load_scenario("nominal", overrides={"human.force_source": "estimated", "duration_s": 1.0, "settle_s": 0.25})
    comps = build(sc)
    plant = comps[1]
    js, wr = plant.measure(0)
    assert wr.estimated and wr.force.shape == (3,)
    run = run_scenario(sc, components=comps, true_intention_ik=lambda z, q: q)
    assert run.metrics["finite"]
    # the estimate follows the true force (0.5 N scale bound: f̂ is noisy, see docs/algorithm.md E8)
    assert run.metrics["force_rms_n"] < 1.0


def test_sim_bridge_refuses_estimated_force():
    from mrm_sim.nodes.bridge_core import SimBridgeCore

    sc = load_scenario("nominal", overrides={"human.force_source": "estimated", "duration_s": 1.0, "settle_s": 0.25})
    with pytest.raises(ScenarioError, match="human.force_source"):
        SimBridgeCore(sc)


def test_measured_force_is_the_sensor():
    sc = load_scenario("nominal", overrides={"duration_s": 1.0, "settle_s": 0.25})
    _js, wr = build(sc)[1].measure(0)
    assert not wr.estimated and np.all(np.isfinite(wr.force))
