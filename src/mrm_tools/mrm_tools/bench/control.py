"""Joint-player step times (``mrm bench``, section ``control``): p50/p99 µs per controller.

Each case builds the nominal scenario's players for the planar2 robot (and fuzzy_nzsg for
chain7) and feeds joint 2's player (joint 7 for chain7: most neighbours and couplings) a
synthetic handshake stream with neighbour states, timing one ``update`` call at a time.
``cpu_p99_us`` is the thread CPU time p99 (on a loaded machine the wall p99 shows the
scheduler, not the code).
"""

from __future__ import annotations

import math
import time

import numpy as np

from mrm_common.scenario import load_scenario
from mrm_common.signals import IntentionSample, JointMeasurement, PlayerState
from mrm_control.factory import make_players
from mrm_description.robot_spec import load_robot

CASES = (("fuzzy_nzsg", "planar2"), ("actor_critic", "planar2"), ("pd", "planar2"), ("pd_comp", "planar2"),
         ("fuzzy_nzsg", "chain7"))


def _pct(ns: list[int]) -> tuple[float, float]:
    a = np.array(ns, dtype=float) * 1e-3
    return float(np.percentile(a, 50)), float(np.percentile(a, 99))


def player_case(controller: str, robot: str, steps: int) -> dict:
    """Time one player's ``update``; returns a bench row."""
    sc = load_scenario("nominal", {"controller.name": controller, "robot": f"../robots/{robot}.yaml"})
    spec = load_robot(sc.robot_path)
    players = make_players(sc, spec)
    p = players[-1]
    n = spec.n
    T = sc.period_s
    rng = np.random.default_rng(0)
    wall, cpu = [], []
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns
    i = p.joint_index - 1
    for k in range(steps):
        t = k * T
        w = 2 * math.pi
        qd = 0.03 * np.sin(w * t + np.arange(n))
        intent = IntentionSample(k, qd, 0.03 * w * np.cos(w * t + np.arange(n)),
                                 -0.03 * w * w * np.sin(w * t + np.arange(n)), np.zeros(3))
        q = float(qd[i] + 5e-4 * rng.standard_normal())
        meas = JointMeasurement(k, q, float(intent.velocity[i]), 1.0 + 0.01 * rng.standard_normal())
        nb = {j: PlayerState(k, j, float(qd[j - 1]), float(intent.velocity[j - 1]), 0.0, 1e-3) for j in p.neighbours}
        c0 = cpu_clock()
        t0 = clock()
        p.update(meas, intent, nb)
        wall.append(clock() - t0)
        cpu.append(cpu_clock() - c0)
    p50, p99 = _pct(wall[steps // 10:])
    _, cpu99 = _pct(cpu[steps // 10:])
    return {"section": "control", "case": f"{controller} player step ({robot}, joint {p.joint_index})",
            "p50_us": p50, "p99_us": p99, "cpu_p99_us": cpu99, "steps": steps}


def run(quick: bool = False) -> list[dict]:
    """All player cases (``quick``: 1 000 steps each instead of 20 000)."""
    steps = 1000 if quick else 20000
    return [player_case(c, r, steps) for c, r in CASES]
