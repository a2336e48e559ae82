"""Lockstep speed: × real time of the in-process closed loop (plant + estimator + players)."""

from __future__ import annotations

import time

from mrm_common.scenario import load_scenario
from mrm_tools.lockstep import build, run_scenario
from mrm_tools.sim_recorder import SimRecorder

CASES = (
    ("planar2", "nominal", "pd"),
    ("planar2", "nominal", "pd_comp"),
    ("planar2", "nominal", "fuzzy_nzsg"),
    ("planar2", "nominal", "actor_critic"),
    ("chain7", "nominal", "pd"),
    ("chain7", "nominal", "fuzzy_nzsg"),
)


RECORDED = (("planar2", "nominal", "fuzzy_nzsg"),)
"""Cases also timed as ``mrm sim`` runs them: recording the contract bag."""


def lockstep_case(robot: str, scenario: str, controller: str, duration_s: float, record: bool = False) -> dict:
    """Time one lockstep run (with ``record``: writing the bag like ``mrm sim``); returns a bench row."""
    import tempfile
    from pathlib import Path


    over = {"controller.name": controller, "duration_s": duration_s, "settle_s": 0.0}
    if robot != "planar2":
        over["robot"] = f"{robot}.yaml"
    sc = load_scenario(scenario, overrides=over)
    t0 = time.perf_counter()
    comps = build(sc)
    build_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        rec = SimRecorder(Path(tmp) / "bag", sc, comps) if record else None
        run = run_scenario(sc, observer=rec, components=comps, true_intention_ik=lambda z, q: q)
        t0 = time.perf_counter()
        if rec is not None:
            rec.close()
        wall = run.wall_s + time.perf_counter() - t0  # the cycle loop, and the bag finalised
    per_cycle_us = 1e6 * wall / sc.n_cycles
    return {"section": "lockstep", "case": f"{robot} {controller} @ {sc.rate_hz:g} Hz" + (" recorded" if record else ""),
            "x_real_time": sc["duration_s"] / wall, "cycle_us": per_cycle_us, "build_s": build_s,
            "note": ("bag recorded (mrm sim)" if record else "no recording")
            + ("" if run.metrics["finite"] else "; NON-FINITE")}


def run(quick: bool = False) -> list[dict]:
    duration = 1.0 if quick else 4.0
    rows = [lockstep_case(r, s, c, duration) for r, s, c in CASES]
    return rows + [lockstep_case(r, s, c, duration, record=True) for r, s, c in RECORDED]
