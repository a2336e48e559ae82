"""Probe: start nodes with bad parameters (concurrently); report exit codes and stderr."""

from __future__ import annotations

import subprocess

from mrm_tools.graph_procs import resolve_executable
from probe_util import result

CASES = {
    "bridge_command_lifetime": ("sim_bridge", ["-p", "command_lifetime_s:=-0.5"]),
    "controller_joint_index": ("joint_controller", ["-r", "__node:=joint_5_controller", "-p", "joint_index:=5"]),
    "controller_gain": ("joint_controller", ["-p", "controller.bandwidth_rad_s:=5000.0"]),
    "estimator_type": ("intention_estimator", ["-p", "seed:=not_a_number"]),
    "recorder_scenario": ("recorder", ["-p", "scenario:=no_such_scenario", "-p", "out:=/tmp/never"]),
}
procs = {k: subprocess.Popen([*resolve_executable(exe), "--ros-args", *args], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True) for k, (exe, args) in CASES.items()}
out = {}
for k, p in procs.items():
    text, _ = p.communicate(timeout=60)
    out[k] = {"code": p.returncode, "output": text[-2000:]}
result(out)
