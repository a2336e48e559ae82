"""Probe: the recorder alone, stopped by SIGINT or SIGTERM: does it finalise the bag?
Args: OUT_DIR."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import rclpy
from std_msgs.msg import String

from mrm_common import topics as T
from mrm_common.ros.qos import topic_qos
from mrm_tools.graph_procs import ManagedProcess, graph_env, resolve_executable
from probe_util import result

out = Path(sys.argv[1])
rclpy.init()
node = rclpy.create_node("feeder")
pub = node.create_publisher(String, T.RUN_INFO.name, topic_qos(T.RUN_INFO))
pub.publish(String(data="mode: probe\n"))
res = {}
for sig in (signal.SIGINT, signal.SIGTERM):
    bag = out / f"bag_{sig.name}"
    proc = ManagedProcess("recorder", [*resolve_executable("recorder"), "--ros-args", "-p", f"out:={bag}"],
                          graph_env(int(os.environ["ROS_DOMAIN_ID"])), echo=None).start()
    end = time.monotonic() + 30
    while time.monotonic() < end and not any("recording" in ln for ln in proc.lines):
        rclpy.spin_once(node, timeout_sec=0.05)
    while time.monotonic() < end and pub.get_subscription_count() < 1:  # the recorder matched
        rclpy.spin_once(node, timeout_sec=0.05)
    t = time.monotonic()
    while time.monotonic() - t < 1.5:  # the latched run_info and a diagnostics message arrive
        rclpy.spin_once(node, timeout_sec=0.05)
    proc.signal(sig)
    code = proc.wait(20)
    res[sig.name] = {"code": code, "metadata": (bag / "metadata.yaml").is_file(),
                     "finalised_line": any("bag finalised" in ln for ln in proc.lines)}
node.destroy_node()
rclpy.try_shutdown()
result(res)
