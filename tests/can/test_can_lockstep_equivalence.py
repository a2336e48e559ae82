"""Lockstep through CAN equals mrm sim when the plant's DBC quantisation is on (same scenario, seed)."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.scenario import Scenario, load_scenario
from mrm_tools.can_inprocess import can_components
from mrm_tools.lockstep import run_scenario


def sim_and_can(sc: Scenario, can_log: str | None = None):
    """(mrm sim's run, the same loop with the plant behind the CAN path, the CAN rig)."""
    ref = run_scenario(sc)
    rig = can_components(sc, can_log=can_log)
    try:
        got = run_scenario(sc, components=rig.components)
    finally:
        rig.close()
    return ref, got, rig


@pytest.mark.parametrize("controller", ["pd_comp", "fuzzy_nzsg"])
def test_can_lockstep_commands_equal_sim(controller, tmp_path) -> None:
    over = {"duration_s": 0.4, "settle_s": 0.1, "plant.dbc_quantisation": True, "controller.name": controller}
    ref, got, rig = sim_and_can(load_scenario("nominal", over), can_log=str(tmp_path / "can.asc"))
    assert rig.components[1].incomplete == 0
    diff = np.abs(got.series.effort - ref.series.effort).max()
    print(f"{controller}: max |effort_CAN − effort_sim| = {diff:.3g} N·m over {len(ref.series.t)} cycles")
    assert diff <= 1e-9
    assert np.abs(got.series.q - ref.series.q).max() <= 1e-9
    assert (tmp_path / "can.asc").stat().st_size > 0


def test_without_dbc_quantisation_the_can_path_differs() -> None:
    """The same comparison can fail: without the plant's quantisation only the CAN path rounds to the DBC."""
    ref, got, _ = sim_and_can(load_scenario("nominal", {"duration_s": 0.2, "settle_s": 0.05,
                                                        "controller.name": "pd_comp"}))
    diff = np.abs(got.series.effort - ref.series.effort).max()
    assert diff > 0  # (the loop amplifies the rounding: friction compensation switches at different cycles)


@pytest.mark.parametrize("scenario", ["nominal_estimated", "chain3_estimated"])
def test_can_lockstep_with_the_estimated_force_equals_sim(scenario) -> None:
    """No handle sensor: the CAN bridge's f̂ takes the τ_s jump of each command from the torques its frames
    carried (docs/algorithm.md E9), as mrm sim takes the plant's; without them chain3 parted from mrm sim at
    cycle 4 (27 mrad in 0.3 s)."""
    ref, got, _ = sim_and_can(load_scenario(scenario, {"duration_s": 0.3, "settle_s": 0.1,
                                                       "plant.dbc_quantisation": True}))
    assert np.abs(got.series.force - ref.series.force).max() <= 1e-9
    assert np.abs(got.series.effort - ref.series.effort).max() <= 1e-9
    assert np.abs(got.series.q - ref.series.q).max() <= 1e-9
