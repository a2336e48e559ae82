# QoS overrides for `ros2 bag record` on Jazzy so the bag subscribes like mrm's recorder:
# the latched topics are transient-local, depth 1 (contract); everything else is the default.
/mrm/estop:
  reliability: reliable
  durability: transient_local
  history: keep_last
  depth: 1
/mrm/enable:
  reliability: reliable
  durability: transient_local
  history: keep_last
  depth: 1
/mrm/robot_description:
  reliability: reliable
  durability: transient_local
  history: keep_last
  depth: 1
/mrm/run_info:
  reliability: reliable
  durability: transient_local
  history: keep_last
  depth: 1
