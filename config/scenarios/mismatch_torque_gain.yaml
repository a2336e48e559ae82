# Model mismatch (issue 10): the TRUE plant differs from the controllers' model (planar2).
name: mismatch_torque_gain
description: >
  Nominal handshake on planar2, but every joint-torque sensor reading 10 % low (gain 0.9); 30 s, metrics over the last 10 s
  (docs/results.md, mismatch table).
robot: ../robots/planar2.yaml
duration_s: 30.0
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
  mismatch:
    torque_sensor_gain: [0.9]
controller:
  name: fuzzy_nzsg
  params: {}
