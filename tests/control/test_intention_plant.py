"""The intention estimator in the loop with the emulated plant (friction, noise, delays) and PD players."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.scenario import load_scenario
from mrm_common.signals import JointMeasurement
from mrm_control.estimator_factory import make_estimator
from mrm_control.factory import make_players
from mrm_description.model import RobotModel
from mrm_sim.scenario_plant import make_plant
from mrm_description.robot_spec import load_robot


def run(controller: str, offset, seconds: float, stiffness: float = 300.0, damping: float = 20.0):
    """Lockstep loop (contract v3 order: the players on q̂(k−1)) against a human holding a static target z_Hd = z(0) + offset."""
    probe = load_scenario("nominal")
    robot = load_robot(probe.robot_path)
    z0 = RobotModel(robot).handle_position(np.asarray(robot.home_q, float))
    sc = load_scenario("nominal", overrides={
        "controller.name": controller, "duration_s": seconds, "settle_s": 0.0,
        "human.handshake.amplitude": [0.0, 0.0, 0.0], "human.handshake.centre": (z0 + offset).tolist(),
        "human.handshake.ramp_s": 0.0, "human.stiffness": [stiffness] * 3, "human.damping": [damping] * 3})
    plant, players, est = make_plant(sc), make_players(sc, robot), make_estimator(sc, robot)
    prev_intent, prev_states = None, {}
    forces, z_hat, z_hd = [], [], []
    for k in range(sc.n_cycles):
        stamp = k * 1_000_000
        js, wr = plant.measure(stamp)
        intent = est.update(js, wr)
        outs = [p.update(JointMeasurement(stamp, float(js.position[p.joint_index - 1]),
                                          float(js.velocity[p.joint_index - 1]), float(js.effort[p.joint_index - 1])),
                         prev_intent, {j: prev_states[j] for j in p.neighbours if j in prev_states}) for p in players]
        truth = plant.truth
        forces.append(np.linalg.norm(truth.f))
        z_hat.append(intent.cartesian.copy())
        z_hd.append(truth.z_hd.copy())
        plant.step(np.array([o.command.effort for o in outs]))
        prev_intent, prev_states = intent, {o.player_state.joint_index: o.player_state for o in outs}
    return np.array(forces), np.array(z_hat), np.array(z_hd), est


@pytest.mark.parametrize("controller", ["pd_comp", "pd"])
def test_force_falls_against_a_static_target_on_the_plant(controller: str) -> None:
    offset = np.array([0.015, -0.01, 0.0])
    forces, z_hat, z_hd, est = run(controller, offset, 2.0)
    f0 = forces[:5].max()
    assert f0 == pytest.approx(300.0 * np.linalg.norm(offset), rel=0.05)  # G_H·|z_Hd − z(0)| at the start
    assert np.sqrt(np.mean(forces[-500:] ** 2)) < 0.02 * f0               # |f| fell by > 50× (noise, stiction)
    assert np.linalg.norm((z_hat[-500:] - z_hd[-500:])[:, :2], axis=1).max() < 0.5e-3   # ẑ → z_Hd (in plane)
    assert est.counts["rejected_inputs"] == 0


def test_stiff_human_static_target_stays_stable() -> None:
    forces, z_hat, z_hd, _ = run("pd_comp", np.array([0.0, 0.02, 0.0]), 2.0, stiffness=800.0, damping=35.0)
    assert np.sqrt(np.mean(forces[-500:] ** 2)) < 0.02 * forces[0]
    assert np.isfinite(z_hat).all()
