# Model mismatch (issue 10) on chain3: true friction +50 % and a 0.3 kg payload at the handle.
name: mismatch_chain3
description: >
  The chain3 robot (base yaw, tilted shoulder, skewed elbow) with the nominal human:
  the coupling estimate and the τ_s feed-forward (gravity) matter; the TRUE plant has every friction parameter +50 % and 0.3 kg at the handle (30 s).
robot: ../robots/chain3.yaml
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
controller:
  name: fuzzy_nzsg
  params: {}
plant:
  mismatch:
    friction_viscous_scale: [1.5]
    friction_coulomb_scale: [1.5]
    friction_static_scale: [1.5]
    payload_kg: 0.3
