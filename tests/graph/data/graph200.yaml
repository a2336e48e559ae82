# Graph tests on a loaded 2-core CI machine: the nominal handshake at 200 Hz with gains
# scaled to the rate (the 1 kHz design bandwidth would be unstable at 200 Hz).
name: graph200
description: Nominal handshake at 200 Hz for the real-time graph tests.
robot: planar2.yaml
duration_s: 22.0
settle_s: 0.5
seed: 3
control:
  rate_hz: 200.0
controller:
  name: fuzzy_nzsg
  params:
    bandwidth_rad_s: 60.0
human:
  force_bound_n: 10.0   # b_f: above the 2.3 N peak of this slower loop, so only a fault trips it
