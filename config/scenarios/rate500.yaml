# Nominal handshake at 500 Hz control.
name: rate500
description: >
  Nominal handshake with the control loop (and the sensors) at 500 Hz instead of 1 kHz.
robot: ../robots/planar2.yaml
duration_s: 22.0
settle_s: 2.0
seed: 1
control:
  rate_hz: 500.0
human:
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
