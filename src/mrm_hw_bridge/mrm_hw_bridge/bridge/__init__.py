"""The CAN bridge core (ROS-free): frames ↔ cycle samples, commands through the safety supervisor."""
