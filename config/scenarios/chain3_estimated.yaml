# chain3 without a handle force sensor: f̂ from the joint torque sensors (link-side momentum observer, issue 13).
name: chain3_estimated
description: >
  The chain3 robot (base yaw, tilted shoulder, skewed elbow) with the nominal human:
  the coupling estimate Î_c and the τ_s feed-forward (gravity) matter here.
robot: ../robots/chain3.yaml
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
