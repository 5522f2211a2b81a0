"""Files: recordings, run folders, plots. No ROS."""
