# nominal without a handle force sensor: f̂ from the joint torque sensors (link-side momentum observer, issue 13).
name: nominal_estimated
description: >
  2-DoF parallel-axis platform, human C_H = 20 N·s/m, G_H = 300 N/m shaking hands 30 mm at
  1 Hz (±10 % frequency, ±20 % amplitude), 1 kHz control, 22 s including a 2 s settle.
robot: ../robots/planar2.yaml
duration_s: 22.0
settle_s: 2.0
seed: 1
control:
  rate_hz: 1000.0
human:
  force_source: estimated
  damping: [20.0, 20.0, 20.0]
  stiffness: [300.0, 300.0, 300.0]
  handshake:
    amplitude: [0.0, 0.03, 0.0]
    frequency_hz: 1.0
    frequency_variation: 0.1
    amplitude_variation: 0.2
controller:
  name: fuzzy_nzsg
  params: {}
