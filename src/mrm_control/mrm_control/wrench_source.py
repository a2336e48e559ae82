"""What a bridge publishes on ``wrench``: the handle sensor's reading, or f̂ from the joint torque sensors.

The seam between the bridges (``sim_bridge``, ``can_bridge``, the lockstep runner ``mrm sim``)
and force estimation: every tick the bridge core calls ``source.update(joint_state, wrench)``
with its sampled joint state and the force sensor's reading (NaN where there is none) and
publishes what comes back. So with ``human.force_source: estimated`` the intention estimator,
the safety supervisor's force monitor, the recorder and the CAN bench all see the same f̂,
and the true force stays on the evaluation topic ``human/force_true``.

:class:`EstimatedWrench` runs, in order: the start-up torque-offset calibration
(:mod:`mrm_control.torque_calibration`; f̂ = 0 is published meanwhile), then the estimator
(:class:`~mrm_control.momentum_observer.MomentumObserver` by default, or the filtered
inverse dynamics :class:`~mrm_control.force_estimate.ForceEstimator`), then the dead band.
:meth:`WrenchSource.state` feeds ``/diagnostics``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from mrm_common.errors import CalibrationError, ParameterError
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_control.force_estimate import ForceEstimator
from mrm_control.momentum_observer import MomentumObserver
from mrm_control.torque_calibration import TorqueOffsetCalibration

#: Dead band default = this many standard deviations of f̂'s noise at rest (from σ_τ, K, J; see
#: :func:`rest_noise_std`): noise alone then passes the band in ≈ 1 % of the cycles.
DEAD_BAND_SIGMAS = 2.5


def soft_dead_band(force: np.ndarray, width_n: float) -> np.ndarray:
    """f·max(0, 1 − d/|f|): zero inside |f| ≤ d, continuous, shrinks |f| by d outside [N]."""
    if width_n <= 0.0:
        return force
    norm = float(np.sqrt(force @ force))
    if norm <= width_n:
        return np.zeros_like(force)
    return force * (1.0 - width_n / norm)


class WrenchSource(ABC):
    """Turns the bridge's sampled joint state and force reading into the ``wrench`` it publishes."""

    @abstractmethod
    def update(self, joint_state: JointStateSample, wrench: WrenchSample, applied_effort=None) -> WrenchSample:
        """This tick's wrench (same stamp as ``joint_state``); never raises on bad numbers.

        ``applied_effort``: the joint-output torques γu [N·m] the bridge applied over the last period
        [t_{k−1}, t_k) (None if it does not know them); the observer uses them for the τ_s jump.
        """

    def state(self) -> dict[str, str]:
        """Key/values for ``/diagnostics``."""
        return {"force_source": "measured"}

    def reset(self) -> None:
        """Start again (a new run)."""


class SensorWrench(WrenchSource):
    """The handle force sensor's reading, unchanged."""

    def update(self, joint_state: JointStateSample, wrench: WrenchSample, applied_effort=None) -> WrenchSample:
        return wrench


def rest_noise_std(observer: MomentumObserver, q, noise_std_nm) -> float:
    """σ of one axis of f̂ at rest from the τ_s noise alone [N]: r's noise is σ_τ √((1−a)/(1+a)) per joint
    (first-order discrete low-pass of white noise), mapped by the damped J⁻ᵀ at ``q``; the RMS over the
    axes the handle can move along."""
    a = observer.a
    sig = np.broadcast_to(np.asarray(noise_std_nm, dtype=float), (observer.n,)) * math.sqrt((1.0 - a) / (1.0 + a))
    j = np.asarray(observer.model.handle_jacobian(np.asarray(q, dtype=float)))[:3]
    pinv = np.linalg.solve(j @ j.T + observer.lam2 * np.eye(3), j)
    cov = pinv @ np.diag(sig ** 2) @ pinv.T
    moving = np.linalg.norm(j, axis=1) > 1e-6
    return float(math.sqrt(np.trace(cov) / max(1, int(moving.sum()))))


class EstimatedWrench(WrenchSource):
    """f̂ from q, q̇, τ_s (``WrenchSample(estimated=True)``): calibration, estimator, dead band.

    Args:
        estimator: a ``MomentumObserver`` or a ``ForceEstimator`` (anything with ``update(q, dq, tau_s)``).
        calibration: a ``TorqueOffsetCalibration`` or None (no start-up calibration).
        dead_band_n: soft dead band on |f̂| [N] (applied here, after the estimator).
        jump_correction: pass the bridge's applied effort to a ``MomentumObserver`` (the τ_s jump at
            each command change, :meth:`~mrm_control.momentum_observer.MomentumObserver.jump_matrix`).

    Attributes:
        calibration_error: the message of a failed calibration (the offsets stay zero), or None.
    """

    def __init__(self, estimator: Any, calibration: TorqueOffsetCalibration | None = None,
                 dead_band_n: float = 0.0, jump_correction: bool = True) -> None:
        if not (math.isfinite(dead_band_n) and dead_band_n >= 0.0):
            raise ParameterError("human.force_observer.dead_band_n", f"must be >= 0, got {dead_band_n!r}")
        self.estimator = estimator
        self.calibration = calibration
        self.dead_band_n = float(dead_band_n)
        self.jump_correction = bool(jump_correction)
        self.offset = np.zeros(int(estimator.model.n))
        self.calibration_error: str | None = None
        self.calibrated = calibration is None
        self.cycles = 0
        self.dead_band_cycles = 0
        self.last_raw = np.zeros(3)

    def reset(self) -> None:
        self.estimator.reset()
        if self.calibration is not None:
            self.calibration = TorqueOffsetCalibration(
                self.calibration.observer, self.calibration.period_s, self.calibration.samples,
                self.calibration.noise_std, self.calibration.max_speed, self.calibration.sigmas,
                self.calibration.floor, self.calibration.max_offset)
            self.calibrated = False
        self.offset = np.zeros_like(self.offset)
        self.calibration_error = None

    def _calibrate(self, js: JointStateSample) -> None:
        cal = self.calibration
        if cal is None:  # no calibration configured: nothing to learn
            return
        cal.add(js.position, js.velocity, js.effort)
        if not cal.done:
            return
        try:
            self.offset = cal.result()
        except CalibrationError as exc:
            self.calibration_error = str(exc)
        self.calibrated = True
        self.estimator.reset()

    def update(self, joint_state: JointStateSample, wrench: WrenchSample, applied_effort=None) -> WrenchSample:
        self.cycles += 1
        if not self.calibrated:
            self._calibrate(joint_state)
            return WrenchSample(joint_state.stamp_ns, np.zeros(3), True)
        tau = np.asarray(joint_state.effort, dtype=float) - self.offset
        if isinstance(self.estimator, MomentumObserver):
            eff = applied_effort if self.jump_correction else None
            raw = self.estimator.update(joint_state.position, joint_state.velocity, tau, eff)
        else:
            raw = self.estimator.update(joint_state.position, joint_state.velocity, tau)
        self.last_raw = raw
        f = soft_dead_band(raw, self.dead_band_n)
        if self.dead_band_n > 0.0 and not f.any():
            self.dead_band_cycles += 1
        return WrenchSample(joint_state.stamp_ns, f, True)

    def state(self) -> dict[str, str]:
        est = self.estimator
        out = {"force_source": "estimated", "force_estimator": type(est).__name__,
               "calibrated": str(self.calibrated), "calibration_error": self.calibration_error or "",
               "torque_offset_nm": " ".join(f"{v:.4f}" for v in self.offset),
               "dead_band_n": f"{self.dead_band_n:.4f}", "jump_correction": str(self.jump_correction),
               "dead_band_fraction": f"{self.dead_band_cycles / max(1, self.cycles):.3f}",
               "force_raw_n": " ".join(f"{v:.4f}" for v in self.last_raw),
               "rejected_inputs": str(est.rejected_inputs)}
        if isinstance(est, MomentumObserver):
            out.update(gain_per_s=f"{est.gain_per_s:.1f}", delay_cycles=str(est.delay_cycles),
                       residual_nm=" ".join(f"{v:.4f}" for v in est.residual))
        return out


def make_wrench_source(scenario, robot_spec, model: Any) -> WrenchSource:
    """The scenario's wrench source for a chain (``human.force_source``, ``human.force_estimator``,
    ``human.force_observer``; τ_s delay and noise from the robot file's sensors — a ``plant.mismatch``
    of the τ_s delay, gain or offset is a true-plant property the observer does not know).

    Args:
        scenario: a validated scenario.
        robot_spec: the module chain (its sensors' τ_s delay and noise).
        model: the chain's ``RobotModel`` (links + rotors).
    """
    h = scenario["human"]
    if h["force_source"] != "estimated":
        return SensorWrench()
    T = scenario.period_s
    mods = robot_spec.modules           # the robot file: what the observer may know (not plant.mismatch)
    delay = max(int(m.sensors.torque_delay_cycles) for m in mods) if scenario["plant"]["sensor_noise"] else 0
    noise = [m.sensors.torque_noise_std for m in mods]
    fo = h["force_observer"]
    obs = MomentumObserver(model, T, gain_per_s=fo["gain_times_period"] / T, delay_cycles=int(delay))
    if h["force_estimator"] == "momentum_observer":
        est: Any = obs
    else:
        est = ForceEstimator(model, T)   # its measured best: no delay alignment (docs/algorithm.md E8)
    band = fo["dead_band_n"]
    if band is None:
        q0 = scenario["initial_q"] if scenario["initial_q"] is not None else robot_spec.home_q
        band = DEAD_BAND_SIGMAS * rest_noise_std(obs, q0, noise)
    n_cal = int(fo["calibration_samples"])
    cal = None
    if n_cal > 0:
        cal = TorqueOffsetCalibration(obs, T, max(20, n_cal + n_cal % 2), [max(v, 1e-4) for v in noise])
    return EstimatedWrench(est, cal, band, bool(fo["jump_correction"]))
