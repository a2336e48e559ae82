"""E11 in the loop: a damped human (50 N·s/m) and the commands applied one period late (real time). Without
the bound the force loop rings; with it the identified damping lowers the gain and the handshake stays
comfortable. Lockstep, where the loop has the margin, the bound leaves the gain alone."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.scenario import load_scenario
from mrm_control.estimator_factory import make_estimator
from mrm_control.factory import make_players
from mrm_tools.lockstep import build, run_scenario


class _OnePeriodLate:
    """The plant driven by the previous cycle's commands (sim_bridge's command_delay_periods 1)."""

    def __init__(self, plant, n: int) -> None:
        self.plant, self.pending = plant, np.zeros(n)

    def step(self, cmd) -> None:
        self.plant.step(self.pending)
        self.pending = np.array(cmd)

    def __getattr__(self, name):
        return getattr(self.plant, name)


def _run(real_time: bool, bound: bool):
    over = {"duration_s": 5.0, "settle_s": 2.0, "human.damping": [50.0] * 3, "human.stiffness": [1200.0] * 3}
    if not bound:
        over["estimator.params.force_loop_delay_periods"] = 0.0
    sc = load_scenario("stiff_fast", over)
    robot, plant, players, est = build(sc)
    if real_time:
        est, players = make_estimator(sc, robot, lockstep=False), make_players(sc, robot, lockstep=False)
        plant = _OnePeriodLate(plant, robot.n)
    return run_scenario(sc, components=(robot, plant, players, est)).metrics, est


@pytest.mark.slow
def test_damped_human_in_real_time_rings_without_the_bound_and_not_with_it():
    off, _ = _run(True, False)
    on, est = _run(True, True)
    assert off["force_rms_n"] > 0.4, off["force_rms_n"]          # the ring (0.8 N RMS over 10 s, E11)
    assert on["force_rms_n"] < 0.2, on["force_rms_n"]
    b = est.force_loop
    assert max(b.damping) == pytest.approx(50.0, rel=0.25) and b.scale < 0.7


@pytest.mark.slow
def test_lockstep_gain_left_alone():
    on, est = _run(False, True)
    assert est.force_loop.scale == 1.0 and on["force_rms_n"] < 0.1
