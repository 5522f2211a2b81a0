"""Control layer: gains, tracking errors, DAC and DAAC, their shared update, robust options,
baselines, the safety supervisor and its limits. No ROS."""
