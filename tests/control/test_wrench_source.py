"""The wrench source (what the bridges publish on ``wrench``), the start-up calibration and the dead band."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.errors import CalibrationError
from mrm_common.scenario import load_scenario
from mrm_common.signals import WrenchSample
from mrm_control.momentum_observer import MomentumObserver
from mrm_control.torque_calibration import TorqueOffsetCalibration
from mrm_control.wrench_source import EstimatedWrench, SensorWrench, make_wrench_source, rest_noise_std, soft_dead_band
from mrm_tools.lockstep import build

OVER = {"human.force_source": "estimated", "duration_s": 1.0, "settle_s": 0.25}


def test_estimated_source_replaces_the_sensor_reading() -> None:
    sc = load_scenario("nominal", overrides=OVER)
    _robot, plant, _players, _est = build(sc)
    assert isinstance(plant.wrench_source, EstimatedWrench)
    js, wr = plant.measure(0)
    assert wr.estimated and np.all(np.isfinite(wr.force))
    nan = WrenchSample(0, np.full(3, np.nan))
    assert np.all(np.isfinite(plant.wrench_source.update(js, nan).force))   # no handle sensor: NaN unused
    assert plant.wrench_source.state()["force_source"] == "estimated"


def test_measured_force_uses_the_sensor() -> None:
    sc = load_scenario("nominal", overrides={"duration_s": 1.0, "settle_s": 0.25})
    assert isinstance(build(sc)[1].wrench_source, SensorWrench)


def test_dead_band_is_a_continuous_shrink() -> None:
    f = np.array([0.3, 0.4, 0.0])
    assert np.allclose(soft_dead_band(f, 0.1), f * 0.8)
    assert not soft_dead_band(f * 0.1, 0.1).any()
    assert soft_dead_band(f, 0.0) is f


@pytest.mark.parametrize("human", [False, True])
def test_calibration_recovers_the_offset_at_rest_and_refuses_a_human(human: bool) -> None:
    """chain3 (gravity) held at rest by the plant with a τ_s offset: b̂ = b within the noise; a human
    pushing during the window is detected (the halves disagree or the arm moves)."""
    off = [0.05, -0.12, 0.03]
    over = {"plant.mismatch.torque_sensor_offset_nm": off, "human.force_source": "estimated", "duration_s": 1.0, "settle_s": 0.2,
            "human.handshake.amplitude": [0.0, 0.03 if human else 0.0, 0.0], "human.handshake.ramp_s": 0.0,
            "human.handshake.frequency_hz": 2.0}
    sc = load_scenario("chain3", overrides=over)
    robot, plant, players, _ = build(sc)
    obs = MomentumObserver(plant.model, sc.period_s)
    cal = TorqueOffsetCalibration(obs, sc.period_s, 200, [m.sensors.torque_noise_std for m in robot.modules])
    raw = plant.plant
    g = raw.model.gravity(raw.truth.q)
    for k in range(200):
        js, _ = raw.measure(k * 1_000_000)
        cal.add(js.position, js.velocity, js.effort)
        raw.step(g)                                        # hold against gravity (friction does the rest)
    if human:
        with pytest.raises(CalibrationError):
            cal.result()
    else:
        assert np.allclose(cal.result(), off, atol=1e-2)   # ≈ σ_τ; the arm settles under friction


def test_factory_reads_the_delay_and_the_dead_band() -> None:
    sc = load_scenario("nominal", overrides={**OVER, "human.force_observer.dead_band_n": 0.05,
                                             "human.force_observer.calibration_samples": 100})
    robot, plant, _p, _e = build(sc)
    src = make_wrench_source(sc, robot, plant.model)
    assert src.estimator.delay_cycles == robot.modules[0].sensors.torque_delay_cycles == 1
    assert src.dead_band_n == 0.05 and src.calibration is not None
    sigma = rest_noise_std(src.estimator, robot.home_q, 0.01)   # the documented basis of a dead band
    assert 0.005 < sigma < 0.1


@pytest.mark.parametrize("jump", [False, True])
def test_jump_correction_switch_passes_the_applied_effort(jump: bool) -> None:
    """``human.force_observer.jump_correction`` decides whether the observer gets the bridge's applied
    effort: the source's f̂ equals a twin observer fed with (on) or without (off) the same efforts, and
    the two settings differ once the command changes."""
    sc = load_scenario("nominal", overrides={**OVER, "human.force_observer.jump_correction": jump})
    _robot, plant, _players, _est = build(sc)
    src = plant.wrench_source
    assert src.jump_correction is jump and src.state()["jump_correction"] == str(jump)
    obs = src.estimator
    twin = MomentumObserver(obs.model, obs.period_s, gain_per_s=obs.gain_per_s, delay_cycles=obs.delay_cycles)
    other = MomentumObserver(obs.model, obs.period_s, gain_per_s=obs.gain_per_s, delay_cycles=obs.delay_cycles)
    rng = np.random.default_rng(5)
    q0 = plant.plant.initial_q
    differ = 0.0
    for k in range(30):
        js, wr = plant.plant.measure(k * 1_000_000)
        eff = plant.plant.truth.effort
        got = src.update(js, wr, eff).force
        want = twin.update(js.position, js.velocity, js.effort, eff if jump else None)
        alt = other.update(js.position, js.velocity, js.effort, None if jump else eff)
        assert np.allclose(got, want, atol=1e-12)
        differ = max(differ, float(np.abs(got - alt).max()))
        plant.plant.step(plant.plant.model.gravity(js.position) - 20.0 * (js.position - q0) + rng.normal(0, 0.2, 2))
    assert differ > 1e-3
