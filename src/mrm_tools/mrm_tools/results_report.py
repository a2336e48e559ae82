"""Markdown for ``docs/results.md`` (``mrm results``): tables, acceptance checks, learning study."""

from __future__ import annotations

import math

from mrm_control.mismatch_features import MISMATCH_LABELS

CONTROLLERS = ("fuzzy_nzsg", "actor_critic", "pd_comp", "pd")
#: a run label ``<controller>@estimated``: that controller with ``human.force_source: estimated`` (no
#: handle sensor; f̂ from the joint torque sensors on ``wrench``, scored on the true force)
ESTIMATED = "fuzzy_nzsg@estimated"
_ALL = CONTROLLERS + (ESTIMATED,)
#: scenario → controllers run on it (the cold starts only matter for learning controllers)
SCENARIOS: dict[str, tuple[str, ...]] = {
    "nominal": _ALL, "stiff_fast": _ALL, "friction_off": _ALL, "friction_under": _ALL, "rate500": _ALL,
    "chain3": _ALL, "warm_start": ("fuzzy_nzsg", "actor_critic", "pd_comp", ESTIMATED),
    "cold_start": ("fuzzy_nzsg", "actor_critic", ESTIMATED),
    "cold_start_no_learning": ("fuzzy_nzsg", "actor_critic", ESTIMATED),
}

#: controller variants: name → (controller, scenario overrides)
VARIANTS: dict[str, tuple[str, dict]] = {
    "pd_comp@true": ("pd_comp", {"controller.model": "true"}),
    "fuzzy_nzsg@alpha0": ("fuzzy_nzsg", {"controller.params.learning_rate": 0.0}),
    ESTIMATED: ("fuzzy_nzsg", {"human.force_source": "estimated"}),
}
#: the model-mismatch study (issue 10): 30 s runs, metrics over the last 10 s
MISMATCH_VARIANTS = ("pd_comp@true", "pd_comp", "fuzzy_nzsg", "fuzzy_nzsg@alpha0", "actor_critic")
MISMATCH_SCENARIOS = ("mismatch_nominal", "mismatch_friction_over", "mismatch_friction_under", "mismatch_payload",
                      "mismatch_rotor_inertia", "mismatch_torque_gain", "mismatch_chain3")
SCENARIOS.update({m: MISMATCH_VARIANTS + (ESTIMATED,) for m in MISMATCH_SCENARIOS})


def _j(v, fmt: str = "{:.2f}") -> str:
    if not v:
        return "–"
    return " / ".join("NaN" if not math.isfinite(x) else fmt.format(x) for x in v)


def _get(rows: list[dict], scenario: str, controller: str) -> dict | None:
    for r in rows:
        if r["scenario"] == scenario and r["controller"] == controller:
            return r
    return None


def _table(rows: list[dict], scenario: str) -> list[str]:
    head = ("controller", "RMS vs q̂ [mrad]", "peak vs q̂ [mrad]", "RMS vs true [mrad]", "peak vs true [mrad]",
            "peak u [N·m]", "peak τ_s [N·m]", "‖f‖ peak [N]", "‖f‖ RMS [N]", "‖f‖ ≤ 0.1 N", "chatter [N·m/s]",
            "W drift [%]", "fallback", "f̂ err RMS [N]", "× real time")
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        if r["scenario"] != scenario:
            continue
        m = r["metrics"]
        out.append("| " + " | ".join([
            f"`{r['controller']}`", _j(m["track_rms_mrad"]), _j(m["track_peak_mrad"]),
            _j(m.get("true_rms_mrad"), "{:.1f}"), _j(m.get("true_peak_mrad"), "{:.1f}"),
            _j(m["motor_torque_peak_nm"], "{:.3f}"), _j(m["tau_s_peak_nm"]), f"{m['force_peak_n']:.3f}",
            f"{m['force_rms_n']:.3f}", f"{100 * m['force_comfort_fraction']:.0f} %",
            _j(m["chattering_nm_per_s"], "{:.0f}"), _j(m["weight_drift_percent"]),
            str(m.get("fallback_cycles", "–")),
            f"{m['force_estimate_error_rms_n']:.3f}" if "force_estimate_error_rms_n" in m else "–",
            f"{r['realtime_factor']:.1f}",
        ]) + " |")
    return out


def _check(ok: bool) -> str:
    return "PASS" if ok else "**FAIL**"


def acceptance(rows: list[dict]) -> list[str]:
    """The issue-3 acceptance criteria, evaluated on these runs (missing runs are skipped)."""
    out = ["| criterion | measured | result |", "|---|---|---|"]

    def add(name: str, measured: str, ok: bool) -> None:
        out.append(f"| {name} | {measured} | {_check(ok)} |")

    fz, ac = _get(rows, "nominal", "fuzzy_nzsg"), _get(rows, "nominal", "actor_critic")
    if fz:
        m = fz["metrics"]
        add("nominal: RMS vs q̂ ≤ 1 mrad per joint", _j(m["track_rms_mrad"]) + " mrad",
            max(m["track_rms_mrad"]) <= 1.0)
        add("nominal: peak vs q̂ ≤ 4 mrad per joint", _j(m["track_peak_mrad"]) + " mrad",
            max(m["track_peak_mrad"]) <= 4.0)
        add("nominal: peak τ_s ≤ 4.5 N·m (goal < 4)", _j(m["tau_s_peak_nm"]) + " N·m", max(m["tau_s_peak_nm"]) <= 4.5)
        add("nominal: force RMS ≤ 0.15 N", f"{m['force_rms_n']:.3f} N", m["force_rms_n"] <= 0.15)
        add("nominal: force peak ≤ 1 N", f"{m['force_peak_n']:.3f} N", m["force_peak_n"] <= 1.0)
        add("nominal: ‖f‖ ≤ 0.1 N at least 80 % of the time", f"{100 * m['force_comfort_fraction']:.1f} %",
            m["force_comfort_fraction"] >= 0.8)
        add("nominal: weight drift < 5 % (last quarter)", _j(m["weight_drift_percent"]) + " %",
            bool(m["weight_drift_percent"]) and max(m["weight_drift_percent"]) < 5.0)
        if ac:
            ratio = [a / b for a, b in zip(m["chattering_nm_per_s"], ac["metrics"]["chattering_nm_per_s"])]
            add("nominal: chattering ≤ 1.0 × actor_critic", "ratio " + _j(ratio), max(ratio) <= 1.0)
    sf = _get(rows, "stiff_fast", "fuzzy_nzsg")
    if sf:
        m = sf["metrics"]
        add("stiff/fast: RMS ≤ 2 mrad, peak ≤ 8 mrad",
            f"RMS {_j(m['track_rms_mrad'])}, peak {_j(m['track_peak_mrad'])} mrad",
            max(m["track_rms_mrad"]) <= 2.0 and max(m["track_peak_mrad"]) <= 8.0)
    for scen in ("nominal", "chain3", "stiff_fast"):       # issue 13: no handle sensor
        est = _get(rows, scen, ESTIMATED)
        if est:
            m = est["metrics"]
            err = m.get("force_estimate_error_rms_n", math.nan)
            add(f"{scen}, f̂ (no handle sensor): force RMS ≤ 0.15 N, ≥ 80 % ≤ 0.1 N, RMS vs q̂ ≤ 1 mrad, "
                "f̂ error ≤ 0.05 N RMS",
                f"{m['force_rms_n']:.3f} N, {100 * m['force_comfort_fraction']:.0f} %, {_j(m['track_rms_mrad'])} mrad, "
                f"{err:.3f} N", m["force_rms_n"] <= 0.15 and m["force_comfort_fraction"] >= 0.8
                and max(m["track_rms_mrad"]) <= 1.0 and err <= 0.05)
    bad = [f"{r['scenario']}/{r['controller']}" for r in rows if not r["metrics"]["finite"]]
    add("every run reaches the end without NaN", f"{len(rows) - len(bad)}/{len(rows)} finite" +
        (f" (not: {', '.join(bad)})" if bad else ""), not bad)
    for s in SCENARIOS:
        f, a = _get(rows, s, "fuzzy_nzsg"), _get(rows, s, "actor_critic")
        if not (f and a):
            continue
        fr, ar = f["metrics"], a["metrics"]
        better = all(x < y for x, y in zip(fr["track_rms_mrad"], ar["track_rms_mrad"]))
        force_ok = fr["force_rms_n"] <= 1.05 * ar["force_rms_n"]
        add(f"{s}: fuzzy_nzsg RMS < actor_critic, force RMS ≤ 1.05×",
            f"RMS {_j(fr['track_rms_mrad'])} vs {_j(ar['track_rms_mrad'])} mrad; force {fr['force_rms_n']:.3f} vs "
            f"{ar['force_rms_n']:.3f} N", better and force_ok)
    cold, warm = _get(rows, "cold_start", "fuzzy_nzsg"), _get(rows, "warm_start", "fuzzy_nzsg")
    off = _get(rows, "cold_start_no_learning", "fuzzy_nzsg")
    if cold:
        w = cold["windows_mrad"]
        falls = bool(w) and w[-1] < w[0] and max(w) == w[0]
        add("cold start: RMS per 2 s window falls", " → ".join(f"{x:.2f}" for x in w) + " mrad", falls)
        if warm:
            r = cold["last5_rms_mrad"] / warm["last5_rms_mrad"]
            add("cold start: last 5 s within 1.25× warm start",
                f"{cold['last5_rms_mrad']:.3f} vs {warm['last5_rms_mrad']:.3f} mrad ({r:.2f}×)", r <= 1.25)
        if off:
            r = off["last5_rms_mrad"] / cold["last5_rms_mrad"]
            add("cold start: last 5 s ≥ 2× better than learning off (α = 0)",
                f"{cold['last5_rms_mrad']:.3f} vs {off['last5_rms_mrad']:.3f} mrad ({r:.2f}×)", r >= 2.0)
    return out


def learning_vs_pd_comp(rows: list[dict]) -> list[str]:
    out = ["| scenario | fuzzy_nzsg RMS [mrad] | pd_comp RMS [mrad] | fuzzy / pd_comp |", "|---|---|---|---|"]
    for s in SCENARIOS:
        f, p = _get(rows, s, "fuzzy_nzsg"), _get(rows, s, "pd_comp")
        if f and p:
            a, b = f["metrics"]["track_rms_mrad"], p["metrics"]["track_rms_mrad"]
            out.append(f"| {s} | {_j(a)} | {_j(b)} | {_j([x / y for x, y in zip(a, b)], '{:.3f}')} |")
    return out


def _loss(a: float, ref: float) -> float:
    return a / ref - 1.0


def mismatch_table(rows: list[dict]) -> list[str]:
    """Issue-10 acceptance per mismatch scenario (last 10 s): where the mismatch costs pd_comp ≥ 20 %
    against pd_comp on the true model, fuzzy_nzsg wins back ≥ half of it; nowhere is fuzzy_nzsg > 5 %
    worse than pd_comp; learning off (α = 0) loses the gain."""
    out = ["| scenario | metric | pd_comp true model | pd_comp | fuzzy_nzsg | α = 0 | actor_critic | mismatch cost | "
           "won back (α = 0) | result |", "|---|---|---|---|---|---|---|---|---|---|"]
    for sname in MISMATCH_SCENARIOS:
        got = {v: _get(rows, sname, v) for v in MISMATCH_VARIANTS}
        if not (got["pd_comp@true"] and got["pd_comp"] and got["fuzzy_nzsg"]):
            continue
        for key, label, fmt in (("last10_rms_mrad", "tracking RMS [mrad]", "{:.3f}"),
                                ("last10_force_rms_n", "force RMS [N]", "{:.4f}")):
            val = {v: (float(r.get(key, math.nan)) if r else math.nan) for v, r in got.items()}
            ref, pc, fz, off = val["pd_comp@true"], val["pd_comp"], val["fuzzy_nzsg"], val["fuzzy_nzsg@alpha0"]
            if not all(math.isfinite(x) and x > 0.0 for x in (ref, pc, fz)):
                continue
            cost = _loss(pc, ref)
            won = (pc - fz) / (pc - ref) if pc != ref else math.nan
            won_off = (pc - off) / (pc - ref) if pc != ref and math.isfinite(off) else math.nan
            ok = fz <= 1.05 * pc and (cost < 0.2 or won >= 0.5)
            if cost >= 0.2 and math.isfinite(off):
                ok = ok and won_off < 0.5
            cells = [fmt.format(val[v]) if math.isfinite(val[v]) else "–" for v in MISMATCH_VARIANTS]
            out.append(f"| {sname} | {label} | " + " | ".join(cells) + f" | {100 * cost:+.0f} % | "
                       + (f"{100 * won:.0f} % (" + (f"{100 * won_off:.0f} %" if math.isfinite(won_off) else "–") + ")"
                          if cost >= 0.2 else "–") + f" | {_check(ok)} |")
    return out


def learning_curves(rows: list[dict]) -> list[str]:
    """Tracking RMS per 2 s window of the learning controllers on the mismatch scenarios."""
    out = ["| run | RMS per 2 s window [mrad] (joints pooled) |", "|---|---|"]
    for sname in MISMATCH_SCENARIOS:
        for v in ("fuzzy_nzsg", "fuzzy_nzsg@alpha0", "actor_critic"):
            r = _get(rows, sname, v)
            if r and r.get("windows_mrad"):
                out.append(f"| {sname}/`{v}` | {' → '.join(f'{x:.2f}' for x in r['windows_mrad'])} |")
    return out


def mismatch_weights(rows: list[dict]) -> list[str]:
    """Fig. 7 in numbers: fuzzy_nzsg's mismatch weights θ per joint at 2 s, ¼, ½ and the end of the run."""
    out = ["| run | joint | t [s] | θ (" + ", ".join(MISMATCH_LABELS) + ") |", "|---|---|---|---|"]
    for sname in MISMATCH_SCENARIOS:
        r = _get(rows, sname, "fuzzy_nzsg")
        if not (r and r.get("identifier_windows")):
            continue
        for j, win in enumerate(r["identifier_windows"]):
            if not win:
                continue
            picks = sorted({0, len(win) // 4, len(win) // 2, len(win) - 1})
            for i in picks:
                out.append(f"| {sname} | {j + 1} | {2.0 * (i + 1):g} | " + ", ".join(f"{x:+.2f}" for x in win[i]) + " |")
    return out


def render_mismatch(rows: list[dict]) -> list[str]:
    """The model-mismatch section (issue 10) of docs/results.md."""
    if not any(r["scenario"] in MISMATCH_SCENARIOS for r in rows):
        return []
    return ["## Model mismatch (issue 10): the true plant differs from the controllers' model", "",
            "30 s runs, metrics over the last 10 s, from the default (nominal-model) start. `pd_comp true model` =",
            "`controller.model: true` (the controllers know the true plant: friction, I_m, τ_s calibration); the",
            "mismatch cost is pd_comp against it; *won back* = (pd_comp − fuzzy_nzsg)/(pd_comp − true model), in",
            "brackets the same for learning off (α = 0). PASS: fuzzy_nzsg ≤ 1.05 × pd_comp, and where the cost is",
            "≥ 20 % it wins back ≥ 50 % while α = 0 does not.", "",
            *mismatch_table(rows), "", "### Learning curves", "",
            "After the first window the curves follow the human's ±20 % amplitude variation (the same pattern with",
            "and without learning); the mismatch is learned within the first 2 s (α = 10 /s).", "",
            *learning_curves(rows), "",
            "### The learned mismatch weights θ (Fig. 7 in numbers: they move, then settle)", "",
            "θ_j = the relative error of model term j the identifier found (0 = the model is right; +0.5 = the",
            "plant has 50 % more of it). The critic's Table-1 weights stay at the design optimum (D9).", "",
            *mismatch_weights(rows), ""]


def render_markdown(rows: list[dict], meta: dict) -> str:
    lines = [
        "# Results: the handshake scenarios, every controller",
        "",
        "Generated by `mrm results` (`.venv/bin/mrm results [--jobs 2]`) — do not edit by hand.",
        f"Commit `{meta['commit']}`, {meta['date']}, {meta['wall_s']:.0f} s wall"
        + (f", every run shortened to {meta['duration_override_s']:g} s" if meta.get("duration_override_s") else "")
        + ". Lockstep runner (`mrm_tools.lockstep.run_scenario`), emulated plant with sensor noise, quantisation",
        "and delay. Metrics after the settle time; per-joint values are `joint 1 / joint 2 [/ joint 3]`.",
        "Tracking vs q̂ is q(t_k) − q̂(t_k), the estimated intention the players track (the estimator answers each",
        "sample before the players, docs/algorithm.md D11); vs true is against the IK of the",
        "human's true z_Hd (includes the ≈ C_H/G_H lag of a force-only estimator, see paper-notes).",
        "Chattering = total variation of the joint-side torque command per second. Drift = ‖W(end) − W(¾)‖/‖W(¾)‖.",
        "",
        "## Acceptance (issue 3)",
        "",
        *acceptance(rows),
        "",
        "## Learning vs the same loop without learning (`pd_comp` = PD + eq. 24 at the nominal LQR gains)",
        "",
        "`fuzzy_nzsg` = the Table-1 critic (from the nominal optimum, the PD of `pd_comp`) plus the mismatch it",
        "identifies from measured data (docs/algorithm.md D9): where the robot file's friction, inertia or τ_s",
        "calibration differ from the plant (every scenario: the emulated modules' friction is not their",
        "estimate) it learns the difference, so it tracks better than `pd_comp` with the same compensator",
        "(ratio < 1). Every controller tracks the intention of its own tick (D11). Learning also pays where",
        "the start is poor (cold start) — see the acceptance rows above and the 2 s windows below. The learning",
        "study (`warm_start`, `cold_start`, `cold_start_no_learning`) runs at ω_n = 100 rad/s: at the default",
        "ω_n = 200 rad/s a 30 % critic already tracks within 1.5× of the optimum (docs/algorithm.md, D3).",
        "",
        *learning_vs_pd_comp(rows),
        "",
    ]
    cold_rows = [r for r in rows if r["scenario"] in ("warm_start", "cold_start", "cold_start_no_learning")
                 and r["controller"] in ("fuzzy_nzsg", "actor_critic")]
    if cold_rows:
        lines += ["### Tracking RMS per 2 s window [mrad] (joints pooled)", "",
                  "| run | windows | last 5 s |", "|---|---|---|"]
        for r in cold_rows:
            lines.append(f"| {r['scenario']}/`{r['controller']}` | {' → '.join(f'{x:.2f}' for x in r['windows_mrad'])}"
                         f" | {r['last5_rms_mrad']:.3f} |")
        lines.append("")
    lines += render_mismatch(rows)
    lines += ["## Per scenario", ""]
    for s in SCENARIOS:
        sel = [r for r in rows if r["scenario"] == s]
        if not sel:
            continue
        lines += [f"### `{s}`", "", sel[0]["description"].replace("\n", " "), "",
                  f"{sel[0]['rate_hz']:g} Hz control, {sel[0]['duration_s']:g} s.", "", *_table(rows, s), ""]
    return "\n".join(lines) + "\n"
