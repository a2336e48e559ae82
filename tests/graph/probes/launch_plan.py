"""Probe: run a LaunchPlan with the inner launcher (what `mrm launch` runs in the namespace).
Args: SCENARIO OUT DURATION [lockstep] [install_dir]."""

from __future__ import annotations

import sys

from mrm_tools.launcher import LaunchPlan
from mrm_tools.launcher_node import run_plan

scenario, out, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
lockstep = len(sys.argv) > 4 and sys.argv[4] == "lockstep"
install = sys.argv[5:6]
plan = LaunchPlan(scenario=scenario, out_dir=out, lockstep=lockstep, duration=duration, install_dirs=install)
sys.exit(run_plan(plan))
