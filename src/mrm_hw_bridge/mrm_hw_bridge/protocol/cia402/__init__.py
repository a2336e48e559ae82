"""CANopen CiA 402 drive profile (cyclic synchronous torque) for the bridge and the module emulator.

``Cia402Master`` (bridge end), ``Cia402Emulated`` (module end), the CiA 402 state machine, the drive
scaling, the objects and PDO layout, a thread-free canopen network, and a CAN-log decoder (docs/can.md).
"""

from mrm_hw_bridge.protocol.cia402.emulated import Cia402Emulated
from mrm_hw_bridge.protocol.cia402.master import Cia402Master
from mrm_hw_bridge.protocol.cia402.network import LockstepNetwork
from mrm_hw_bridge.protocol.cia402.scaling import DriveScaling
from mrm_hw_bridge.protocol.cia402.statemachine import DriveState, controlword_toward, next_state, statusword

__all__ = ["Cia402Emulated", "Cia402Master", "DriveScaling", "DriveState", "LockstepNetwork", "controlword_toward",
           "next_state", "statusword"]
