"""Model layer: kinematics, Fossen's terms, vehicle parameters, the regressor. No ROS."""
