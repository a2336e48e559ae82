"""Probe: kill a controller mid-run (stale → damping → ERROR; restart resumes only after
enable), then estop (torque off within one cycle) and a restarted bridge that still sees
the latched estop. Args: SCENARIO. Prints the measured times."""

from __future__ import annotations

import signal
import sys
import time

import rclpy
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from mrm_common import topics as T
from mrm_common.ros.qos import topic_qos
from probe_util import result, session, wait_diag

scenario = sys.argv[1]
out: dict = {}
with session(scenario, duration=120.0) as g:
    period_ns = int(round(1e9 / g.scenario.rate_hz))
    out["period_s"] = period_ns * 1e-9
    op = g.op
    last_cmd = {}

    def on_cmd(msg: JointState) -> None:
        last_cmd["stamp"] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        last_cmd["t"] = time.monotonic()
        last_cmd["n"] = last_cmd.get("n", 0) + 1

    op.create_subscription(JointState, T.EFFORT_COMMAND.for_joint(2).name, on_cmd, topic_qos(T.EFFORT_COMMAND))
    force = {"low_since": None}
    bound = float(g.scenario["human"]["force_bound_n"])

    def on_wrench(msg: WrenchStamped) -> None:   # what the bridge's force monitor sees (the handle sensor)
        f = msg.wrench.force
        low = (f.x * f.x + f.y * f.y + f.z * f.z) ** 0.5 < 0.5 * bound
        force["low_since"] = (force["low_since"] or time.monotonic()) if low else None

    op.create_subscription(WrenchStamped, T.WRENCH.name, on_wrench, topic_qos(T.WRENCH))
    g.enable()
    d = wait_diag(op, "sim_bridge", lambda d: d[3].get("modes") == "command,command", 10.0)
    out["running_ok"] = d is not None and d[1] == 0
    op.spin_for(1.0)
    # a loaded CI machine may have latched a stale joint already: start the fault from a clean state.
    # Only a status that counts this enable proves it: one received later may still predate it (a CI
    # run and a loaded run here saw "armed" from before the enable; the enable, applied after the kill,
    # restarted the arming count, and the dead joint never armed)
    enables = int((op.diagnostics.get("sim_bridge") or (0, 0, "", {}))[3].get("enables", 0))
    t_clean = time.monotonic()
    op.enable(True)

    def this_enable(d) -> bool:
        return int(d[3].get("enables", 0)) > enables

    d = wait_diag(op, "sim_bridge", lambda d: this_enable(d) and d[3].get("modes") == "command,command", 10.0,
                  after=t_clean)
    out["clean_before_kill"] = d is not None and d[3].get("stale_joints") == ""
    # the watchdog arms after a count of accepted commands (watchdog_arm_s at the rate): on a loaded
    # machine that takes longer than its nominal 0.5 s — wait for the bridge to say so
    d = wait_diag(op, "sim_bridge", lambda d: this_enable(d) and d[3].get("watchdog_armed") == "1,2", 20.0,
                  after=t_clean)
    out["armed_before_kill"] = d is not None

    # 1. kill joint_2_controller (SIGKILL: a crash, no goodbye)
    victim = g.graph.procs["joint_2_controller"]
    t_kill = time.monotonic()
    victim.signal(signal.SIGKILL)
    victim.wait(5.0)
    d = wait_diag(op, "sim_bridge", lambda d: "2" in d[3].get("stale_joints", "").split(","), 5.0, after=t_kill)
    out["stale_detected"] = d is not None
    if d is None:  # say what the bridge reported instead (a CI run once saw no stale joint within 5 s)
        last = op.diagnostics.get("sim_bridge")
        out["no_detection"] = None if last is None else {
            "age_s": round(time.monotonic() - last[0], 3), "since_kill_s": round(last[0] - t_kill, 3),
            "level": last[1], "message": last[2],
            **{k: last[3].get(k) for k in ("cycle", "supervisor_state", "modes", "stale_joints", "watchdog_armed",
                                           "expired_cycles", "joint_2_expired_cycles", "slipped_cycles",
                                           "missed_cycles", "rejected_stale", "enables")}}
    if d is not None:
        kv = d[3]
        stale_at = int(kv["joint_2_stale_at_ns"])
        out["last_command_stamp_ns"] = last_cmd.get("stamp")
        out["joint_2_stale_at_ns"] = stale_at
        out["missed_grid_cycles_at_detection"] = (stale_at - last_cmd["stamp"]) // period_ns - 1
        out["missed_cycles_at_detection"] = int(kv.get("joint_2_stale_after_published_cycles", -1))
        out["detect_level"] = d[1]
        out["detect_message"] = d[2]
        out["modes_after_kill"] = kv["modes"]
        out["detect_wall_s"] = d[0] - t_kill
    op.spin_for(0.3)

    # 2. restart it: commands flow again, but the joint stays in damping until enable
    n_before = last_cmd.get("n", 0)
    t_restart = time.monotonic()
    g.graph.start("joint_2_controller")
    op.spin_for(30.0, lambda: last_cmd.get("n", 0) > n_before + 20)
    out["restart_commands"] = last_cmd.get("n", 0) - n_before
    out["restart_to_commands_s"] = time.monotonic() - t_restart
    t_check = time.monotonic()
    d = wait_diag(op, "sim_bridge", lambda d: True, 2.0, after=t_check)
    out["modes_after_restart"] = d[3]["modes"] if d else None
    out["level_after_restart"] = d[1] if d else None
    # enable as an operator would: while the human is not pushing near the force bound. The damped joint
    # was dragged for seconds; enabling at a moment above b_f trips the force monitor again at once (the
    # compliant stop is right then, and it was this test's intermittent failure)
    op.spin_for(5.0, lambda: force["low_since"] is not None and time.monotonic() - force["low_since"] > 0.05)
    out["force_low_at_enable"] = force["low_since"] is not None
    t_enable = time.monotonic()
    op.enable(True)
    d = wait_diag(op, "sim_bridge", lambda d: d[3].get("modes") == "command,command", 5.0, after=t_enable)
    out["resumed_after_enable"] = d is not None
    out["enable_to_resume_s"] = (d[0] - t_enable) if d else None
    out["level_after_enable"] = d[1] if d else None
    if d is None or d[1] != 0:  # what the bridge said instead (an intermittent failure in CI: for the next look)
        last = op.diagnostics.get("sim_bridge")
        keys = ("supervisor_state", "force_trips", "modes", "stale_joints", "watchdog_armed", "enables", "held_cycles",
                "expired_cycles", "rejected_stale", "rejected_old", "rejected_future", "rejected_off_grid")
        out["after_enable_status"] = None if last is None else {
            "age_s": time.monotonic() - last[0], "level": last[1], "message": last[2],
            **{k: last[3].get(k) for k in keys}}

    # 3. estop: torque off within one cycle
    t_estop = time.monotonic()
    op.estop(True)
    d = wait_diag(op, "sim_bridge", lambda d: "estop_to_torque_off_s" in d[3], 5.0, after=t_estop)
    if d is not None:
        out["estop_to_torque_off_s"] = float(d[3]["estop_to_torque_off_s"])
        out["estop_reaction_wall_s"] = float(d[3]["estop_reaction_wall_s"])
        out["estop_modes"] = d[3]["modes"]
        out["estop_applied"] = d[3].get("applied_effort")
        out["estop_level"] = d[1]

    # 4. restart the bridge: the new one still sees the latched estop
    bridge = g.graph.procs["sim_bridge"]
    bridge.signal(signal.SIGINT)
    bridge.wait(10.0)
    t_b = time.monotonic()
    g.graph.start("sim_bridge")
    d = wait_diag(op, "sim_bridge", lambda d: d[3].get("estop_latched") == "true", 30.0, after=t_b)
    out["restarted_bridge_sees_estop"] = d is not None
    if d is not None:
        out["restarted_bridge_state"] = d[3]["supervisor_state"]
        out["restarted_bridge_cycle"] = d[3]["cycle"]
        out["restarted_bridge_refused_enables"] = d[3]["refused_enables"]
    op.spin_for(0.5)
    d = op.diagnostics.get("sim_bridge")
    out["restarted_bridge_modes_later"] = d[3]["modes"] if d else None

    # 5. clear the estop and enable: the restarted bridge starts a new run (new stamp origin) and
    #    the running players and estimator follow it (they recognise the new run and reset)
    t_go = time.monotonic()
    op.estop(False)
    op.enable(True)
    d = wait_diag(op, "sim_bridge", lambda d: d[3].get("modes") == "command,command"
                  and int(d[3].get("cycle", -1)) > 50, 15.0, after=t_go)
    out["new_run_commands_applied"] = d is not None
    last = op.diagnostics.get("sim_bridge")
    out["new_run_last_status"] = {k: last[3].get(k) for k in ("supervisor_state", "modes", "cycle", "stale_joints",
                                                             "force_trips", "missed_cycles")} if last else None
    d = wait_diag(op, "joint_1_controller", lambda d: int(d[3].get("new_runs", 0)) >= 1, 5.0, after=t_go)
    out["player_saw_new_run"] = d is not None
result(out)
