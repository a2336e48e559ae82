"""Lockstep: the CiA 402 profile gives the mrm profile's commands within the two encodings' quantisation, and
the run metrics agree (in-process CAN path, the scenario's plant and players)."""

from __future__ import annotations

import numpy as np
import pytest

from mrm_common.scenario import load_scenario


@pytest.mark.slow
def test_cia402_commands_equal_mrm_within_quantisation() -> None:
    from mrm_tools.can_inprocess import can_components
    from mrm_tools.lockstep import run_scenario

    def both(sc):
        runs, unit = {}, None
        for protocol in ("mrm", "cia402"):
            rig = can_components(sc, protocol=protocol)
            try:
                runs[protocol] = run_scenario(sc, components=rig.components)
                if protocol == "cia402":
                    unit = rig.core.codec.scaling[1].nm_per_permille
            finally:
                rig.close()
            assert rig.components[1].incomplete == 0
        return runs, unit

    # the command path on the plain reference: the estimator's reaction to the two position encodings
    # (≈ 5e-7 rad apart; its residual differencing amplifies them by 1/T) reaches the commands at once when
    # a tick uses its own q̂ (docs/algorithm.md D11), and within a few cycles through the lead of D10 —
    # before any command quantum shows; so this check takes q̂(k−1) as published
    runs, unit = both(load_scenario("nominal", {"duration_s": 0.4, "settle_s": 0.1,
                                                "control.intention_lag_ticks": 1,
                                                "controller.params.intention_extrapolation": False}))
    a, b = runs["mrm"].series.effort, runs["cia402"].series.effort
    d = np.abs(a - b)
    # until the loop's discontinuities (friction compensation switching at a different cycle) amplify
    # them, the commands differ by less than one command quantum of either encoding (1 mN·m, unit ‰)
    early = d[:20].max()
    print(f"max |Δu| first 20 cycles {early:.2e} N·m (‰ = {unit * 1e3:.1f} mN·m), whole run {d.max():.3f} N·m, "
          f"RMS {np.sqrt((d ** 2).mean()):.3f} N·m over {len(d)} cycles")
    assert early < unit
    # the run metrics agree with the defaults (lead on)
    runs, _ = both(load_scenario("nominal", {"duration_s": 0.4, "settle_s": 0.1}))
    ma, mb = runs["mrm"].metrics, runs["cia402"].metrics
    np.testing.assert_allclose(mb["track_rms_mrad"], ma["track_rms_mrad"], rtol=0.05, atol=0.02)
    assert abs(mb["force_rms_n"] - ma["force_rms_n"]) <= 0.1 * ma["force_rms_n"] + 0.005
    assert max(mb["track_rms_mrad"]) <= 1.0 and mb["force_rms_n"] <= 0.15
