# chain3: module chain for mrm (values and their origin: docs/robots.md).
name: chain3
description: Three modules with non-parallel axes (base yaw, tilted shoulder, skewed elbow) under gravity, so D and Θ of eq.
  (4) are non-trivial.
gravity: [0.0, 0.0, -9.81]
home_q: [0.0, 0.3, 0.9]
handle:
  xyz: [0.25, 0.0, 0.0]
modules:
- name: base_yaw
  joint:
    axis: [0.0, 0.0, 1.0]
    origin:
      xyz: [0.0, 0.0, 0.08]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 25.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 1.2
    com: [0.0, 0.0, 0.06]
    inertia: [0.00192, 0.0, 0.0, 0.00192, 0.0, 0.00096]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: {viscous: 0.0135, coulomb: 0.033, static: 0.044, stribeck: 17.0, ripple_amplitude: 0.003, ripple_period: 0.06283185307179587}
- name: tilted_shoulder
  joint:
    axis: [0.0, 0.8, 0.6]
    origin:
      xyz: [0.0, 0.0, 0.12]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 25.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 0.9
    com: [0.15, 0.0, 0.0]
    inertia: [0.000405, 0.0, 0.0, 0.0069525, 0.0, 0.0069525]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: {viscous: 0.011, coulomb: 0.027, static: 0.037, stribeck: 23.0, ripple_amplitude: 0.002, ripple_period: 0.06283185307179587}
- name: skewed_elbow
  joint:
    axis: [0.6, 0.0, 0.8]
    origin:
      xyz: [0.3, 0.0, 0.0]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 12.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 0.5
    com: [0.12, 0.0, 0.0]
    inertia: [0.00015625, 0.0, 0.0, 0.002682292, 0.0, 0.002682292]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: {viscous: 0.013, coulomb: 0.031, static: 0.036, stribeck: 21.0, ripple_amplitude: 0.0025, ripple_period: 0.06283185307179587}
