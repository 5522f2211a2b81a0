"""Command-line entry points that need no ROS: rov-sim and its plot command."""
