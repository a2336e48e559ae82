# Parameters of the mrm node graph (contract: "Nodes and executables").
# One file for both: `ros2 run <pkg> <exe> --ros-args -r __node:=<name> --params-file config/params/mrm.yaml`
# on ROS 2 Jazzy, and `mrm launch` here (which writes a copy with its overrides next to the bag).
# Every parameter is declared with a description and a validated range (`ros2 param describe`);
# a value out of range stops the node at start-up naming the parameter and the allowed range.
/**:
  ros__parameters:
    scenario: nominal          # scenario YAML path, or a name under config/scenarios/
    robot: ""                  # module-chain YAML overriding the scenario's ('' = scenario's)
    controller: ""             # fuzzy_nzsg | actor_critic | pd | pd_comp ('' = scenario's)
    seed: -1                   # -1 = scenario's
    duration: 0.0              # run length [s], 0 = scenario's
    lockstep: false            # true: the bridge steps only when every command of the cycle arrived
    diagnostics_period_s: 1.0  # /diagnostics period [s]

/**/sim_bridge:
  ros__parameters:
    lockstep_timeout_s: 10.0   # lockstep: longest wait for a cycle's commands [s]; then the run stops
    command_lifetime_s: 0.01   # [s] a late command is held (counted) this long at most, then damping until a fresh one
    watchdog_s: 0.1            # [s] a joint without a fresh command this long is latched in damping (stale) until enable
    safe_damping: 0.0          # safe-torque damping [N.m.s/rad]; 0 = 5 % of the effort limit per rad/s
    command_delay_periods: 1   # real time: 1 = the command of sample k always drives [t_k+1, t_k+2) (as hardware); 0 = [t_k, t_k+1) if in time (else held)
    force_trip_cycles: 3       # ticks with |f| > b_f before the compliant stop
    late_ticks: slip           # real time, ticks the emulator itself was late for: slip (emulated time slips) | catch_up (stepped unpublished)
    command_wait_s: 0.1        # [s] real time, slip: a due tick waits this long for late answers (the watchdog; emulated time slips; on hardware: held); 0 = hold at once
    watchdog_arm_s: 0.5        # [s] of commands per joint after enable before the watchdog may latch
    exit_when_done: true       # stop after the scenario's duration
    stats_file: ""             # timing statistics (JSON) at exit, '' = none

/**/recorder:
  ros__parameters:
    out: runs/graph/bag        # bag directory (must not exist yet)
    threaded: true             # write on a background thread
    queue_depth: 2000          # reader history per topic (the contract's 10 could overflow while busy)

/**/joint_1_controller:
  ros__parameters:
    joint_index: 1
/**/joint_2_controller:
  ros__parameters:
    joint_index: 2
/**/joint_3_controller:
  ros__parameters:
    joint_index: 3
/**/joint_4_controller:
  ros__parameters:
    joint_index: 4
/**/joint_5_controller:
  ros__parameters:
    joint_index: 5
/**/joint_6_controller:
  ros__parameters:
    joint_index: 6
/**/joint_7_controller:
  ros__parameters:
    joint_index: 7
