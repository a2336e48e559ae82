"""python-can bridge to joint-torque-sensor modules and a CAN module emulator."""
