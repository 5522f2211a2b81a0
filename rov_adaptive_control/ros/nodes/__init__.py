"""The ROS 2 nodes: thin wrappers that convert messages, declare parameters and call the core."""
