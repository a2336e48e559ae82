# stiff_fast without a handle force sensor: f̂ from the joint torque sensors (link-side momentum observer, issue 13).
name: stiff_fast_estimated
description: >
  Nominal platform; stiffer, faster human C_H = 35 N·s/m, G_H = 800 N/m shaking hands 40 mm at
  1.5 Hz (±10 % frequency, ±20 % amplitude), 1 kHz control, 22 s including a 2 s settle.
robot: ../robots/planar2.yaml
duration_s: 22.0
settle_s: 2.0
seed: 1
control:
  rate_hz: 1000.0
human:
  force_source: estimated
  damping: [35.0, 35.0, 35.0]
  stiffness: [800.0, 800.0, 800.0]
  handshake:
    amplitude: [0.0, 0.04, 0.0]
    frequency_hz: 1.5
    frequency_variation: 0.1
    amplitude_variation: 0.2
controller:
  name: fuzzy_nzsg
  params: {}
