"""plant.mismatch in the emulated plant: the τ_s sensor's gain and offset, errors named."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import ScenarioError
from mrm_common.scenario import load_scenario
from mrm_description.mismatch import torque_sensor_calibration
from mrm_sim.scenario_plant import make_plant


def test_torque_sensor_gain_and_offset_reach_the_reading():
    over = {"plant.sensor_noise": False, "plant.mismatch.torque_sensor_gain": [0.9],
            "plant.mismatch.torque_sensor_offset_nm": [0.0, 0.05]}
    sc = load_scenario("nominal", over)
    gain, offset = torque_sensor_calibration(2, sc["plant"])
    assert gain.tolist() == [0.9, 0.9] and offset.tolist() == [0.0, 0.05]
    plant, ref = make_plant(sc), make_plant(load_scenario("nominal", {"plant.sensor_noise": False}))
    for p in (plant, ref):
        p.step(np.array([0.5, -0.3]))
    js, _ = plant.measure(0)
    js0, _ = ref.measure(0)
    assert js.effort == pytest.approx(0.9 * js0.effort + np.array([0.0, 0.05]), abs=1e-12)


def test_bad_mismatch_is_named():
    with pytest.raises(ScenarioError, match="plant.mismatch.payload_kg"):
        load_scenario("nominal", {"plant.mismatch.payload_kg": -1.0})
    with pytest.raises(ScenarioError, match="plant.mismatch.bogus"):
        load_scenario("nominal", {"plant.mismatch.bogus": 1.0})
    sc = load_scenario("nominal", {"plant.mismatch.torque_sensor_delay_cycles": [1.5]})
    with pytest.raises(ScenarioError, match="whole periods"):
        make_plant(sc)
