# Cold start: critic (and actor) weights at 30 % of their optimum, learning on.
name: cold_start
description: >
  Nominal handshake; every learning controller starts from 0.3 × the nominal optimum of its critic
  (and actor).
  The learning study runs at ω_n = 100 rad/s (paper-notes' design): at the default ω_n = 200 the
  compensated loop barely depends on the critic (a 30 % critic tracks within 1.5× of the optimum).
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
    bandwidth_rad_s: 100.0
    initial_weight_scale: 0.3
