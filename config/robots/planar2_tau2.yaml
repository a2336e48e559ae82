# planar2 with slower, noisier joint torque sensors: τ_s 2 periods old, 0.02 N·m noise (issue 13 acceptance case).
# Values the paper does not give are documented, with their origin, in docs/robots.md.
name: planar2_tau2
description: >
  Two joint-torque-sensor modules with parallel vertical axes moving the handle in
  the horizontal plane (links 0.28 m / 0.25 m, 0.9 kg / 0.5 kg, harmonic drive γ = 100,
  I_m = 120 g·cm²). Gravity is along the axes and does no work.
gravity: [0.0, 0.0, -9.81]
home_q: [0.0, 1.5]
handle:
  xyz: [0.25, 0.0, 0.0]           # tool0 at the tip of link 2
  force_noise_std: 0.02           # N, paper-notes
modules:
  - name: shoulder
    joint:
      axis: [0.0, 0.0, 1.0]
      origin: {xyz: [0.0, 0.0, 0.10], rpy: [0.0, 0.0, 0.0]}
      limits: {effort: 12.0, velocity: 3.0, lower: -2.9, upper: 2.9}
    link:
      mass: 0.9
      com: [0.15, 0.0, 0.0]
      inertia: [4.05e-4, 0.0, 0.0, 6.0825e-3, 0.0, 6.0825e-3]
    actuator: {rotor_inertia: 1.2e-5, gear_ratio: 100.0}
    friction:                       # true (motor side), ~+10 % of the nominal estimate
      viscous: 0.0135
      coulomb: 0.033
      static: 0.044
      stribeck: 17.0
      ripple_amplitude: 0.003
      ripple_period: 0.06283185307179587   # 2π/γ: once per motor revolution
    friction_estimate: {viscous: 0.012, coulomb: 0.030, static: 0.040, stribeck: 20.0}
    sensors:
      encoder_resolution: 1.1984224905356572e-05   # 2π / 2^19 (19-bit absolute encoder)
      velocity_cutoff_hz: 100.0
      torque_noise_std: 0.02
      torque_delay_cycles: 2
  - name: elbow
    joint:
      axis: [0.0, 0.0, 1.0]
      origin: {xyz: [0.28, 0.0, 0.0], rpy: [0.0, 0.0, 0.0]}
      limits: {effort: 12.0, velocity: 3.0, lower: -2.6, upper: 2.6}
    link:
      mass: 0.5
      com: [0.12, 0.0, 0.0]
      inertia: [1.5625e-4, 0.0, 0.0, 2.6823e-3, 0.0, 2.6823e-3]
    actuator: {rotor_inertia: 1.2e-5, gear_ratio: 100.0}
    friction:                       # true (motor side), ~−10 % of the nominal estimate
      viscous: 0.011
      coulomb: 0.027
      static: 0.037
      stribeck: 23.0
      ripple_amplitude: 0.002
      ripple_period: 0.06283185307179587
    friction_estimate: {viscous: 0.012, coulomb: 0.030, static: 0.040, stribeck: 20.0}
    sensors:
      encoder_resolution: 1.1984224905356572e-05
      velocity_cutoff_hz: 100.0
      torque_noise_std: 0.02
      torque_delay_cycles: 2
