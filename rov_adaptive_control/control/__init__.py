"""Control layer: gains, tracking errors, the DAC and DAAC laws, robust options, baselines. No ROS."""
