"""The CAN bridge core (ROS-free): frames ↔ cycle samples, commands through the safety supervisor;
``can_cycle.CanCycle`` is can_bridge's cycle for the one run lifecycle (``mrm_common.bridge_run``)."""
