# chain7: module chain for mrm (values and their origin: docs/robots.md).
name: chain7
description: Seven modules (alternating yaw/pitch axes) under gravity, for scaling benchmarks; not a specific product.
gravity: [0.0, 0.0, -9.81]
home_q: [0.0, 0.5, 0.0, -1.0, 0.0, 0.6, 0.0]
handle:
  xyz: [0.0, 0.0, 0.06]
modules:
- name: module_1
  joint:
    axis: [0.0, 0.0, 1.0]
    origin:
      xyz: [0.0, 0.0, 0.08]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 60.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 1.6
    com: [0.0, 0.0, 0.05]
    inertia: [0.001973333, 0.0, 0.0, 0.001973333, 0.0, 0.00128]
  actuator: {rotor_inertia: 3.3e-05, gear_ratio: 160.0}
  friction: &id001 {viscous: 0.0135, coulomb: 0.033, static: 0.044, stribeck: 17.0, ripple_amplitude: 0.003, ripple_period: 0.06283185307179587}
- name: module_2
  joint:
    axis: [0.0, 1.0, 0.0]
    origin:
      xyz: [0.0, 0.0, 0.1]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 60.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 1.4
    com: [0.0, 0.0, 0.1]
    inertia: [0.005226667, 0.0, 0.0, 0.005226667, 0.0, 0.00112]
  actuator: {rotor_inertia: 3.3e-05, gear_ratio: 160.0}
  friction: &id002 {viscous: 0.011, coulomb: 0.027, static: 0.037, stribeck: 23.0, ripple_amplitude: 0.002, ripple_period: 0.06283185307179587}
- name: module_3
  joint:
    axis: [0.0, 0.0, 1.0]
    origin:
      xyz: [0.0, 0.0, 0.2]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 30.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 1.2
    com: [0.0, 0.0, 0.09]
    inertia: [0.00351, 0.0, 0.0, 0.00351, 0.0, 0.00054]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: &id003 {viscous: 0.013, coulomb: 0.031, static: 0.036, stribeck: 21.0, ripple_amplitude: 0.0025, ripple_period: 0.06283185307179587}
- name: module_4
  joint:
    axis: [0.0, 1.0, 0.0]
    origin:
      xyz: [0.0, 0.0, 0.18]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 30.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 1.0
    com: [0.0, 0.0, 0.09]
    inertia: [0.002925, 0.0, 0.0, 0.002925, 0.0, 0.00045]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: *id001
- name: module_5
  joint:
    axis: [0.0, 0.0, 1.0]
    origin:
      xyz: [0.0, 0.0, 0.18]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 15.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 0.8
    com: [0.0, 0.0, 0.075]
    inertia: [0.00168, 0.0, 0.0, 0.00168, 0.0, 0.00036]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: *id002
- name: module_6
  joint:
    axis: [0.0, 1.0, 0.0]
    origin:
      xyz: [0.0, 0.0, 0.15]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 15.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 0.6
    com: [0.0, 0.0, 0.06]
    inertia: [0.000855, 0.0, 0.0, 0.000855, 0.0, 0.00027]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: *id003
- name: module_7
  joint:
    axis: [0.0, 0.0, 1.0]
    origin:
      xyz: [0.0, 0.0, 0.12]
      rpy: [0.0, 0.0, 0.0]
    limits: {effort: 8.0, velocity: 3.0, lower: -2.9, upper: 2.9}
  link:
    mass: 0.4
    com: [0.0, 0.0, 0.04]
    inertia: [0.000303333, 0.0, 0.0, 0.000303333, 0.0, 0.00018]
  actuator: {rotor_inertia: 1.2e-05, gear_ratio: 100.0}
  friction: *id001
