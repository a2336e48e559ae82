"""Intention-estimator and force-estimate step times (``mrm bench``, section ``control``).

Each case replays a recorded-like input stream (a 1 Hz handshake of the handle with a
force that pushes towards it) through one estimator step at a time and reports the
median and 99th percentile of the wall time per step [µs], plus the 99th percentile of
the thread's CPU time (``cpu_p99_us``): on a loaded machine the wall p99 of a slow step
shows the scheduler's time slices (a ~4 ms stall every few ms), not the code.
"""

from __future__ import annotations

import math
import time

import numpy as np

from mrm_common.scenario import config_dir
from mrm_common.signals import JointStateSample, WrenchSample
from mrm_control.estimator_factory import make_kinematics
from mrm_control.force_estimate import ForceEstimator
from mrm_control.intention import IntentionEstimator, validate_params
from mrm_control.momentum_observer import MomentumObserver
from mrm_description.model import RobotModel
from mrm_description.robot_spec import load_robot

CASES = (("planar2", "auto"), ("chain3", "auto"), ("chain7", "auto"))


def _inputs(model, q0: np.ndarray, steps: int, period_s: float) -> list[tuple[JointStateSample, WrenchSample]]:
    rng = np.random.default_rng(0)
    out = []
    for k in range(steps):
        t = k * period_s
        q = q0 + 0.05 * np.sin(2 * math.pi * t + np.arange(q0.size))
        dq = 0.05 * 2 * math.pi * np.cos(2 * math.pi * t + np.arange(q0.size))
        f = np.array([0.3 * math.sin(2 * math.pi * t), 0.2 * math.cos(2 * math.pi * t), 0.1]) + 0.02 * rng.standard_normal(3)
        stamp = k * int(round(period_s * 1e9))
        out.append((JointStateSample(stamp, q, dq, np.zeros(q0.size)), WrenchSample(stamp, f)))
    return out


def _percentiles(samples_ns: list[int]) -> tuple[float, float]:
    arr = np.array(samples_ns, dtype=float) * 1e-3
    return float(np.percentile(arr, 50)), float(np.percentile(arr, 99))


def estimator_case(robot: str, steps: int) -> dict:
    """Time ``IntentionEstimator.update`` on one robot; returns a bench row."""
    spec = load_robot(config_dir() / "robots" / f"{robot}.yaml")
    model = RobotModel(spec)
    params = validate_params({})
    kin = make_kinematics(model, params)
    est = IntentionEstimator(kin, params, 1e-3, initial_position=spec.home_q,
                             joint_limits=(list(spec.lower_limits), list(spec.upper_limits)))
    inputs = _inputs(model, np.asarray(spec.home_q, float), steps, 1e-3)
    times, cpu = [], []
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    for js, wr in inputs:
        c0 = cpu_clock()
        t0 = clock()
        est.update(js, wr)
        times.append(clock() - t0)
        cpu.append(cpu_clock() - c0)
    p50, p99 = _percentiles(times[steps // 10:])
    cpu_p99 = _percentiles(cpu[steps // 10:])[1]
    return {"section": "control", "case": f"intention estimator step ({robot})",
            "p50_us": p50, "p99_us": p99, "cpu_p99_us": cpu_p99, "note": ("closed-form IK" if spec.n == 2 else "DLS IK") + ("; goal <= 30 us" if spec.n == 2 else "")}


def force_case(robot: str, steps: int) -> dict:
    """Time ``ForceEstimator.update`` (f̂ from τ_s) on one robot; returns a bench row."""
    spec = load_robot(config_dir() / "robots" / f"{robot}.yaml")
    model = RobotModel(spec)
    fe = ForceEstimator(model, 1e-3, delay_cycles=1)
    inputs = _inputs(model, np.asarray(spec.home_q, float), steps, 1e-3)
    tau = np.full(spec.n, 0.1)
    times, cpu = [], []
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    for js, _ in inputs:
        c0 = cpu_clock()
        t0 = clock()
        fe.update(js.position, js.velocity, tau)
        times.append(clock() - t0)
        cpu.append(cpu_clock() - c0)
    p50, p99 = _percentiles(times[steps // 10:])
    cpu_p99 = _percentiles(cpu[steps // 10:])[1]
    return {"section": "control", "case": f"force estimate step ({robot})", "p50_us": p50, "p99_us": p99,
            "cpu_p99_us": cpu_p99, "note": "f = J^-T(tau_link - tau_s)"}


def observer_case(robot: str, steps: int) -> dict:
    """Time ``MomentumObserver.update`` (link-side momentum observer, f̂ from τ_s) on one robot."""
    spec = load_robot(config_dir() / "robots" / f"{robot}.yaml")
    model = RobotModel(spec)
    obs = MomentumObserver(model, 1e-3, delay_cycles=1)
    inputs = _inputs(model, np.asarray(spec.home_q, float), steps, 1e-3)
    tau = np.full(spec.n, 0.1)
    # the applied efforts (the τ_s jump correction, on by default): a new command every period
    efforts = np.random.default_rng(0).normal(0.0, 0.5, (len(inputs), spec.n))
    times, cpu = [], []
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    for (js, _), eff in zip(inputs, efforts):
        c0 = cpu_clock()
        t0 = clock()
        obs.update(js.position, js.velocity, tau, eff)
        times.append(clock() - t0)
        cpu.append(cpu_clock() - c0)
    p50, p99 = _percentiles(times[steps // 10:])
    cpu_p99 = _percentiles(cpu[steps // 10:])[1]
    return {"section": "control", "case": f"momentum observer step ({robot})", "p50_us": p50, "p99_us": p99,
            "cpu_p99_us": cpu_p99, "note": "r = K(p_L - int(tau_s + C^T qd - g + r)), f = J^-T r, with the tau_s jump correction"}


def run(quick: bool = False) -> list[dict]:
    steps = 1000 if quick else 10000
    rows = [estimator_case(robot, steps) for robot, _ in CASES]
    rows += [force_case(robot, steps // 2) for robot in ("planar2", "chain7")]
    rows += [observer_case(robot, steps // 2) for robot in ("planar2", "chain3", "chain7")]
    return rows


if __name__ == "__main__":  # pragma: no cover - manual use
    for row in run(quick=True):
        print(row)
