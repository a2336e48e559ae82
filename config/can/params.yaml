# can_bridge and module_emulator parameters (ROS 2 --params-file form; mrm launch / mrm can-bench read the same).
# Every parameter is documented in docs/can.md and validated at start-up.
can_bridge:
  ros__parameters:
    scenario: nominal
    rate_hz: 0.0               # 0 = the scenario's control rate
    lockstep: false
    interface: mrm_loopback    # real bus: socketcan (channel can0), pcan, kvaser, slcan, ...
    channel: "127.0.0.1:47500"
    bitrate: 1000000
    interface_args: "index=0, size=2"
    module_ids: [0]            # [0] = node ids 1..n in joint order
    force_node_id: 16
    feedback_deadline: 0.5
    feedback_loss_cycles: 10
    stale_periods: 2
    lockstep_timeout_s: 10.0
    can_log: ""
    diagnostics_period_s: 1.0

module_emulator:
  ros__parameters:
    scenario: nominal
    rate_hz: 0.0
    lockstep: false
    interface: mrm_loopback
    channel: "127.0.0.1:47500"
    bitrate: 1000000
    interface_args: "index=1, size=2"
    module_ids: [0]
    force_node_id: 16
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
