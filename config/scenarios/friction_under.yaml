# Friction estimates 30 % low (controllers believe 0.7 × the nominal estimate).
name: friction_under
description: >
  Nominal handshake, but every controller's friction estimate is 30 % below the module's
  nominal estimate (under-compensation), plant.friction_estimate_error = -0.3.
robot: ../robots/planar2.yaml
duration_s: 22.0
settle_s: 2.0
seed: 1
control:
  rate_hz: 1000.0
human:
  damping: [20.0, 20.0, 20.0]
  stiffness: [300.0, 300.0, 300.0]
  handshake:
    amplitude: [0.0, 0.03, 0.0]
    frequency_hz: 1.0
    frequency_variation: 0.1
    amplitude_variation: 0.2
plant:
  friction_estimate_error: -0.3
controller:
  name: fuzzy_nzsg
  params: {}
