"""The mrm module protocol on classic CAN (``config/can/mrm_modules.dbc``, ``docs/can.md``)."""
