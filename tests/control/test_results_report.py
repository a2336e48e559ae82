"""docs/results.md rendering: the acceptance checks compute PASS/FAIL from the numbers."""

from __future__ import annotations

from mrm_tools.results_report import SCENARIOS, acceptance, mismatch_table, render_markdown


def metrics(rms, peak=(1.0, 1.0), chat=(100.0, 100.0), force_rms=0.05, frac=0.9, drift=(0.0, 0.0), finite=True):
    return {"track_rms_mrad": list(rms), "track_peak_mrad": list(peak), "true_rms_mrad": [30.0, 30.0],
            "true_peak_mrad": [45.0, 45.0], "motor_torque_peak_nm": [0.1, 0.1], "tau_s_peak_nm": [1.0, 0.5],
            "force_peak_n": 0.4, "force_rms_n": force_rms, "force_comfort_fraction": frac,
            "chattering_nm_per_s": list(chat), "weight_drift_percent": list(drift), "fallback_cycles": 0,
            "finite": finite}


def row(scenario, controller, m, windows=(1.0, 0.8), last5=0.5):
    return {"scenario": scenario, "controller": controller, "metrics": m, "windows_mrad": list(windows),
            "last5_rms_mrad": last5, "realtime_factor": 3.0, "duration_s": 22.0, "rate_hz": 1000.0,
            "description": "test"}


def verdicts(lines):
    return {ln.split(" | ")[0].lstrip("| "): ln.rstrip(" |").split(" | ")[-1] for ln in lines[2:]}


def test_nominal_passes_and_fails_on_the_numbers():
    rows = [row("nominal", "fuzzy_nzsg", metrics((0.5, 0.4), chat=(90.0, 110.0))),
            row("nominal", "actor_critic", metrics((1.3, 1.1), chat=(100.0, 100.0), force_rms=0.1))]
    v = verdicts(acceptance(rows))
    assert v["nominal: RMS vs q̂ ≤ 1 mrad per joint"] == "PASS"
    assert v["nominal: chattering ≤ 1.0 × actor_critic"] == "**FAIL**"  # joint 2 is 1.1×
    assert v["nominal: fuzzy_nzsg RMS < actor_critic, force RMS ≤ 1.05×"] == "PASS"
    rows[0]["metrics"]["force_rms_n"] = 0.2
    assert verdicts(acceptance(rows))["nominal: force RMS ≤ 0.15 N"] == "**FAIL**"


def test_learning_study_checks():
    rows = [row("warm_start", "fuzzy_nzsg", metrics((0.6, 0.3)), last5=0.6),
            row("cold_start", "fuzzy_nzsg", metrics((1.0, 0.7)), windows=(1.4, 1.0, 0.7), last5=0.7),
            row("cold_start_no_learning", "fuzzy_nzsg", metrics((3.0, 2.0)), last5=3.0)]
    v = verdicts(acceptance(rows))
    assert v["cold start: RMS per 2 s window falls"] == "PASS"
    assert v["cold start: last 5 s within 1.25× warm start"] == "PASS"
    assert v["cold start: last 5 s ≥ 2× better than learning off (α = 0)"] == "PASS"
    rows[1]["windows_mrad"] = [1.0, 1.2, 0.7]
    rows[1]["last5_rms_mrad"] = 0.8
    v = verdicts(acceptance(rows))
    assert v["cold start: RMS per 2 s window falls"] == "**FAIL**"
    assert v["cold start: last 5 s within 1.25× warm start"] == "**FAIL**"


def test_markdown_has_every_scenario_table_and_no_broken_columns():
    rows = [row(s, c, metrics((0.5, 0.4))) for s, cs in SCENARIOS.items() for c in cs]
    md = render_markdown(rows, {"commit": "abc", "date": "now", "wall_s": 1.0, "duration_override_s": None})
    for s in SCENARIOS:
        assert f"### `{s}`" in md
    per = md[md.index("## Per scenario"):].splitlines()
    header = next(ln for ln in per if ln.startswith("| controller"))
    body = [ln for ln in per if ln.startswith("| `")]
    assert len(body) == len(rows)
    assert all(ln.count(" | ") == header.count(" | ") for ln in body)  # no stray pipes in the cells
    assert "| NaN" not in md and "NaN /" not in md


def test_mismatch_verdicts_follow_the_issue_10_rule():
    def r(c, trk, force):
        out = row("mismatch_friction_over", c, metrics((0.5, 0.4)))
        out.update(last10_rms_mrad=trk, last10_force_rms_n=force)
        return out

    # tracking: the mismatch costs 100 % (0.9 vs 0.45); fuzzy wins back 89 %, α = 0 nothing → PASS
    # force: costs 10 % only; fuzzy 4 % worse than pd_comp is allowed (≤ 5 %) → PASS
    rows = [r("pd_comp@true", 0.45, 0.100), r("pd_comp", 0.9, 0.110), r("fuzzy_nzsg", 0.5, 0.114),
            r("fuzzy_nzsg@alpha0", 0.9, 0.110), r("actor_critic", 1.0, 0.2)]
    lines = mismatch_table(rows)
    assert [ln.rstrip(" |").split(" | ")[-1] for ln in lines[2:]] == ["PASS", "PASS"]
    assert "+100 %" in lines[2] and "89 % (0 %)" in lines[2]
    rows[2]["last10_rms_mrad"] = 0.7           # wins back only 44 %
    rows[2]["last10_force_rms_n"] = 0.116      # 5.5 % worse than pd_comp
    assert [ln.rstrip(" |").split(" | ")[-1] for ln in mismatch_table(rows)[2:]] == ["**FAIL**", "**FAIL**"]
