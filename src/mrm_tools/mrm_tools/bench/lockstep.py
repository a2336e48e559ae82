"""Lockstep speed: × real time of the in-process closed loop (plant + estimator + players)."""

from __future__ import annotations

import time

from mrm_common.scenario import load_scenario

CASES = (
    ("planar2", "nominal", "pd"),
    ("planar2", "nominal", "pd_comp"),
    ("planar2", "nominal", "fuzzy_nzsg"),
    ("planar2", "nominal", "actor_critic"),
    ("chain7", "nominal", "pd"),
    ("chain7", "nominal", "fuzzy_nzsg"),
)


def lockstep_case(robot: str, scenario: str, controller: str, duration_s: float) -> dict:
    """Time one lockstep run without recording; returns a bench row."""
    from mrm_tools.lockstep import build, run_scenario

    over = {"controller.name": controller, "duration_s": duration_s, "settle_s": 0.0}
    if robot != "planar2":
        over["robot"] = f"{robot}.yaml"
    sc = load_scenario(scenario, overrides=over)
    t0 = time.perf_counter()
    comps = build(sc)
    build_s = time.perf_counter() - t0
    run = run_scenario(sc, components=comps, true_intention_ik=lambda z, q: q)
    per_cycle_us = 1e6 * run.wall_s / sc.n_cycles
    return {"section": "lockstep", "case": f"{robot} {controller} @ {sc.rate_hz:g} Hz",
            "x_real_time": run.realtime_factor, "cycle_us": per_cycle_us, "build_s": build_s,
            "note": "no recording" + ("" if run.metrics["finite"] else "; NON-FINITE")}


def run(quick: bool = False) -> list[dict]:
    duration = 1.0 if quick else 4.0
    return [lockstep_case(r, s, c, duration) for r, s, c in CASES]
