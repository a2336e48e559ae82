# Cold start: critic weights at 30 % of their optimum, learning on.
name: cold_start
description: >
  Nominal handshake; every learning controller starts from 0.3 × the nominal optimum
  of its critic (and actor). Shows what learning recovers.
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
controller:
  name: fuzzy_nzsg
  params:
    initial_weight_scale: 0.3
