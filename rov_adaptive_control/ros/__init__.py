"""ROS 2 layer: message conversions, parameters, QoS, the executor, the nodes and rov-mission."""
