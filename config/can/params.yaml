# can_bridge and module_emulator parameters (ROS 2 --params-file form; `mrm can-bench` passes the same).
# Use together with config/params/mrm.yaml (the graph's common parameters: scenario, robot, controller,
# seed, duration, lockstep, diagnostics_period_s). Every parameter is documented in docs/can.md
# and validated at start-up (a bad value stops the node naming the parameter and its range).
/**:
  ros__parameters:
    scenario: nominal
    lockstep: false

/**/can_bridge:
  ros__parameters:
    interface: mrm_loopback    # real bus: socketcan (channel can0), pcan, kvaser, slcan, ...
    channel: "127.0.0.1:47500"
    bitrate: 1000000
    interface_args: "index=0, size=2"
    module_ids: ""             # "" = node ids 1..n in joint order, else e.g. "1, 2, 3"
    force_node_id: 16          # 0 = no force sensor
    rate_hz: 0.0               # 0 = the scenario's control rate
    protocol: ""               # mrm | cia402 | "" = the robot description's can.protocol (default mrm)
    eds: ""                    # cia402: the drives' EDS ("" = the description's can.eds)
    feedback_deadline: 0.5
    feedback_loss_cycles: 10
    command_lifetime_s: 0.01   # [s] a late command is held (counted) this long at most, then damping until a fresh one
    watchdog_s: 0.1            # [s] a joint without a fresh command this long is latched in damping (stale) until enable
    lockstep_timeout_s: 10.0
    lockstep_feedback_wait_s: 0.0   # 0 = lockstep_timeout_s; > 0 (e.g. 0.2) when frames may be lost (faults)
    can_log: ""
    exit_when_done: true

/**/module_emulator:
  ros__parameters:
    interface: mrm_loopback
    channel: "127.0.0.1:47500"
    bitrate: 1000000
    interface_args: "index=1, size=2"
    module_ids: ""
    force_node_id: 16
    rate_hz: 0.0
    command_timeout_s: 0.02
    stale_cycles: 2
    heartbeat_period_s: 0.1
    fault_drop_rate: 0.0
    fault_delay_s: 0.0
    fault_corrupt_rate: 0.0
    fault_unknown_rate: 0.0
    fault_reset_node: 0
    fault_reset_cycle: 0
    fault_bus_off_cycle: -1
    fault_bus_off_s: 0.05
    fault_seed: 0
