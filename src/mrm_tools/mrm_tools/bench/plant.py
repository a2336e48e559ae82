"""Plant step times (``mrm bench``, section ``plant``): p50/p99 µs per control period.

Each case builds the nominal scenario's plant (human, friction, sensors on) for a robot,
integrator and number of substeps, and runs it in a loop with a joint PD command on the
measured state, timing one ``step`` (all substeps of one control period, plus the truth at
its end) and, separately, one ``measure``. ``cpu_p50_us``/``cpu_p99_us`` are thread CPU
times (on a loaded machine the wall-clock p99 shows the scheduler, not the code). The old
path (``rk4``, 2 substeps) and the new one (``imex``, 1 substep) run in the same call, so
their ratio is meaningful even on a noisy machine. Goal (lockstep ≥ 10× real time with the
estimator and two players): step + measure ≤ 40 µs for planar2, ≤ 100 µs for chain7.
"""

from __future__ import annotations

import time

import numpy as np

from mrm_common.safety import SafetyConfig, SafetySupervisor, limits_from_robot
from mrm_common.scenario import load_scenario
from mrm_description.robot_spec import load_robot
from mrm_sim.scenario_plant import make_plant

CASES = (("planar2", "rk4", 2), ("planar2", "imex", 1), ("chain3", "rk4", 2), ("chain3", "imex", 1),
         ("chain7", "rk4", 2), ("chain7", "imex", 1))


def _pct(ns: list[int]) -> tuple[float, float]:
    a = np.array(ns, dtype=float) * 1e-3
    return float(np.percentile(a, 50)), float(np.percentile(a, 99))


def plant_case(robot: str, integrator: str, substeps: int, steps: int, with_measure: bool = True) -> list[dict]:
    """Time ``step`` (and ``measure``) of one plant; returns the bench rows."""
    sc = load_scenario("nominal", {"robot": f"../robots/{robot}.yaml", "control.substeps": substeps})
    plant = make_plant(sc, integrator=integrator)
    n, q_ref = plant.n, plant.initial_q.copy()
    kp, kd = 40.0, 2.0
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    wall, cpu, wall_m = [], [], []
    for k in range(steps):
        t0 = clock()
        js, _ = plant.measure(k * 1_000_000)
        wall_m.append(clock() - t0)
        cmd = plant.model.gravity(js.position) - kp * (js.position - q_ref) - kd * js.velocity
        c0, t0 = cpu_clock(), clock()
        plant.step(cmd)
        wall.append(clock() - t0)
        cpu.append(cpu_clock() - c0)
    skip = steps // 10
    p50, p99 = _pct(wall[skip:])
    c50, c99 = _pct(cpu[skip:])
    m50, m99 = _pct(wall_m[skip:])
    rate = sc.rate_hz
    rows = [
        {"section": "plant", "case": f"{robot} step ({rate / 1000:g} kHz, {integrator}, substeps={substeps})", "p50_us": p50,
         "p99_us": p99, "cpu_p50_us": c50, "cpu_p99_us": c99,
         "note": f"{n} joints, h={1e6 / rate / substeps:g} µs, {100 * p50 * rate * 1e-6:.0f} % of T"},
        {"section": "plant", "case": f"{robot} measure (sensors)", "p50_us": m50, "p99_us": m99,
         "note": "all sensors"},
    ]
    return rows if with_measure else rows[:1]


def supervisor_case(robot: str, steps: int) -> dict:
    """Time one bridge tick of the safety supervisor (every joint's command offered, the force
    observed, the output): the per-tick work of ``sim_bridge`` and ``can_bridge`` besides plant and I/O."""
    sc = load_scenario("nominal", {"robot": f"../robots/{robot}.yaml"})
    spec = load_robot(sc.robot_path)
    period = int(round(1e9 / sc.rate_hz))
    sup = SafetySupervisor(limits_from_robot(spec), SafetyConfig(period_ns=period))
    sup.set_enable(True, 0)
    n = spec.n
    q, v, f = np.full(n, 0.1), np.full(n, 0.2), np.array([0.01, 0.02, 0.0])
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    wall, cpu = [], []
    for k in range(steps):
        t = k * period
        c0, t0 = cpu_clock(), clock()
        for j in range(1, n + 1):
            sup.offer_command(j, 0.01 * j, t, t)
        sup.note_published(t)
        sup.observe_force(f)
        sup.output(t, q, v)
        wall.append(clock() - t0)
        cpu.append(cpu_clock() - c0)
    skip = steps // 10
    p50, p99 = _pct(wall[skip:])
    c50, c99 = _pct(cpu[skip:])
    return {"section": "plant", "case": f"{robot} safety supervisor tick", "p50_us": p50, "p99_us": p99,
            "cpu_p50_us": c50, "cpu_p99_us": c99,
            "note": f"{n} commands offered + force + output (plain floats since session 8)"}


def run(quick: bool = False) -> list[dict]:
    """All plant cases (``quick``: fewer steps)."""
    steps = 400 if quick else 3000
    rows: list[dict] = []
    for robot, integrator, substeps in CASES:
        rows.extend(plant_case(robot, integrator, substeps, steps, with_measure=integrator == "imex"))
        if integrator == "imex":
            rows.append(supervisor_case(robot, steps))
    return rows
