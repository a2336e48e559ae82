"""run_info carries what a regression needs: scenario, seed, initial weights, versions."""

from __future__ import annotations

import yaml

from mrm_common.scenario import load_scenario, scenario_from_dict
from mrm_tools.lockstep import build
from mrm_tools.run_info import make_run_info, run_info_yaml


def test_run_info_round_trips_and_has_initial_weights():
    sc = load_scenario("nominal", overrides={"duration_s": 1.0, "settle_s": 0.2})
    _robot, _plant, players, _est = build(sc)
    info = yaml.safe_load(run_info_yaml(make_run_info(sc, players, "sim")))
    assert info["seed"] == sc["seed"] and info["controller"] == "fuzzy_nzsg"
    assert scenario_from_dict(info["scenario"]).data == sc.data
    assert set(info["initial_weights"]) == {"joint_1", "joint_2"}
    # everything the player learns: the critic's weights, then the mismatch weights θ (0 at the start)
    assert info["initial_weights"]["joint_1"] == [float(x) for x in players[0].critic.w] + [0.0] * 8
    assert "numpy" in info["versions"] and "python" in info["versions"]


def test_pd_has_no_weights():
    sc = load_scenario("nominal", overrides={"controller.name": "pd", "duration_s": 1.0, "settle_s": 0.2})
    _robot, _plant, players, _est = build(sc)
    assert make_run_info(sc, players, "sim")["initial_weights"] == {}
