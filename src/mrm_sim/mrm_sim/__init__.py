"""Pinocchio emulation of joint-torque-sensor robot modules and the human, plus the sim_bridge node."""
