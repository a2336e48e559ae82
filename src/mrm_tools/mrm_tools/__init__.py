"""The mrm command line: lockstep sim, launcher, CAN bench, replay, report and benchmarks; launch files."""
