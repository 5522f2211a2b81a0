"""Sim layer: the plant, scenarios, the closed loop, metrics, reference paths. No ROS."""
