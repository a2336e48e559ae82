# Every key the package.xml files use, and where it resolves (checked by tests/workspace/test_rosdep_keys.py).
# Snapshot: ros/rosdistro 8468e88ccd523427f9131e39d2af0938f1c298b2 (2026-08-22).
#   rosdep/python.yaml, rosdep/base.yaml: system/pip keys; jazzy/distribution.yaml: ROS packages.
# A dependency with no key is listed under no_key with how to install it (README "On a Jazzy machine").
snapshot: 8468e88ccd523427f9131e39d2af0938f1c298b2
keys:
  canopen-pip: rosdep/python.yaml               # pip key: PyPI canopen
  python3-can: rosdep/python.yaml
  python3-cryptography: rosdep/python.yaml
  python3-cantools-pip: rosdep/python.yaml      # pip key: PyPI cantools
  python3-matplotlib: rosdep/python.yaml
  python3-numpy: rosdep/python.yaml
  python3-pytest: rosdep/python.yaml
  python3-rich: rosdep/python.yaml
  python3-rosbags-pip: rosdep/python.yaml       # pip key: PyPI rosbags
  python3-typer: rosdep/python.yaml
  python3-websockets: rosdep/python.yaml
  python3-yaml: rosdep/python.yaml
  pinocchio: jazzy/distribution.yaml
  ament_index_python: jazzy/distribution.yaml
  diagnostic_msgs: jazzy/distribution.yaml
  geometry_msgs: jazzy/distribution.yaml
  launch: jazzy/distribution.yaml
  launch_ros: jazzy/distribution.yaml
  rclpy: jazzy/distribution.yaml
  robot_state_publisher: jazzy/distribution.yaml
  rosgraph_msgs: jazzy/distribution.yaml
  sensor_msgs: jazzy/distribution.yaml
  std_msgs: jazzy/distribution.yaml
  trajectory_msgs: jazzy/distribution.yaml
workspace:  # packages of this repository (rosdep --ignore-src skips them)
  - mrm_common
  - mrm_description
  - mrm_sim
  - mrm_control
  - mrm_hw_bridge
  - mrm_tools
  - mrm_bringup
no_key:
  mcap: "pip install mcap (MCAP reader/writer; no rosdep key, no Debian/Ubuntu package in the snapshot)"
  foxglove: "pip install foxglove-sdk (mrm view; no rosdep key in the snapshot)"
