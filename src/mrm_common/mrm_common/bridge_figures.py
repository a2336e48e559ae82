"""The figures of a bridge's run, ROS-free: its ``/diagnostics`` values, stats file and run-complete line.

Read from a :class:`~mrm_common.bridge_run.BridgeRun` (its supervisor, tick monitor, latency and
command wait); nothing here changes the run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mrm_common.bridge_run import BridgeRun


def run_values(run: "BridgeRun") -> dict[str, str]:
    """Key values for /diagnostics: mode, cycle, missed and held cycles, latency, supervisor status."""
    kv = {"mode": "lockstep" if run.lockstep else "realtime", "cycle": str(run.cycle.cycle),
          "cycles_total": str(run.cycle.n_cycles), "started": str(run.started).lower(),
          "missed_cycles": str(run.missed), **run.sup.status(), **run.latency.values(),
          **run.command_wait.values()}
    if run.cycle.slips and not run.lockstep:
        kv["slipped_cycles"] = str(run.ticks.slipped_count)
    if not run.lockstep:
        kv["cpu_latency"] = run.cpu_latency.status()
    for j, count in run.stale_published.items():
        kv[f"joint_{j}_stale_after_published_cycles"] = str(count)
    if run.sup.estop_at_ns is not None and run.sup.torque_off_at_ns is not None:
        # estop_at = newest published tick at receipt, torque_off_at = the cycle the zero torque starts
        kv["estop_to_torque_off_s"] = f"{(run.sup.torque_off_at_ns - run.sup.estop_at_ns) * 1e-9:.6f}"
        if run.estop_reaction_wall_s is not None:
            kv["estop_reaction_wall_s"] = f"{run.estop_reaction_wall_s:.6f}"
    return kv


def _wall_s(run: "BridgeRun") -> float:
    """Wall time of the run [s]: from its first cycle to its last (or to now while it runs)."""
    end = run.t_done if run.t_done is not None else run.monotonic()
    return end - run.t_start if run.t_start is not None else 0.0


def real_time_factor(run: "BridgeRun") -> float | None:
    """Emulated seconds per wall second since the start (1 unless the emulator slipped), or None
    before the first cycle."""
    if run.t_start is None or run.cycle.cycle <= 0:
        return None
    wall = _wall_s(run)
    return run.cycle.cycle * run.T * 1e-9 / wall if wall > 0 else None


def run_stats(run: "BridgeRun") -> dict:
    """Run statistics (the bridge's ``stats_file``; run_info/metrics take the held cycles from here)."""
    c = run.sup.counters
    out = {"rate_hz": 1e9 / run.T, "cycles": run.cycle.cycle + 1, "published_cycles": run.published,
           "missed_cycles": run.missed, "held_cycles": run.sup.held_cycles,
           "held_cycles_per_joint": {str(j): int(c.held[j]) for j in range(1, run.sup.limits.n + 1)},
           "longest_hold_cycles": int(max(c.longest_hold.values(), default=0)),
           "command_lifetime_s": run.sup.config.command_lifetime_s,
           "expired_cycles": int(sum(c.expired.values())), "watchdog_s": run.sup.config.watchdog_s,
           "stale_events": c.stale_events, "supervisor_state": run.sup.state,
           **run.ticks.summary(), **run.latency.summary(), **run.command_wait.summary()}
    if run.t_start is not None:
        out["wall_s"] = _wall_s(run)
        rtf = real_time_factor(run)
        if rtf is not None:
            out["real_time_factor"] = rtf
    if run.end is not None:
        out["end"] = {"code": run.end.code, "message": run.end.message}
    return out


def completion_line(run: "BridgeRun") -> str:
    """The "run complete" log line: cycles, missed, slipped (with the emulation's speed), waited, held, expired."""
    parts = [f"{run.cycle.n_cycles} cycles", f"{run.missed} missed"]
    rtf = real_time_factor(run)
    if run.ticks.slipped_count and rtf is not None:
        parts.append(f"{run.ticks.slipped_count} slipped (emulation at {rtf:.2f}× real time)")
    w = run.command_wait
    if w.waited_cycles:
        parts.append(f"{w.waited_cycles} waited for late commands (longest {w.worst_s * 1e3:.1f} ms; on hardware: held)")
    parts += [f"{run.sup.held_cycles} held", f"{int(sum(run.sup.counters.expired.values()))} expired"]
    return "run complete: " + ", ".join(parts)
