"""Short lockstep bags (the in-process twin of ``mrm sim``) for the replay and report tests."""

from __future__ import annotations

from pathlib import Path

from mrm_common.scenario import load_scenario


def record_sim_bag(path: Path, scenario: str = "nominal", duration_s: float = 0.3, controller: str | None = None,
                   prepare=None) -> Path:
    """Run ``scenario`` in lockstep for ``duration_s`` and record the contract bag at ``path``.

    ``prepare(components)`` may change the players before the run (e.g. their initial weights).
    """
    from mrm_tools.lockstep import build, run_scenario
    from mrm_tools.sim_recorder import SimRecorder

    over = {"duration_s": duration_s, "settle_s": duration_s / 4}
    if controller:
        over["controller.name"] = controller
    sc = load_scenario(scenario, overrides=over)
    comps = build(sc)
    if prepare is not None:
        prepare(comps)
    rec = SimRecorder(path, sc, comps)
    try:
        run_scenario(sc, observer=rec, components=comps, true_intention_ik=lambda z, q: q)
    finally:
        rec.close()
    return path
