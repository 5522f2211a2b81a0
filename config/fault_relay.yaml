# Parameters of the fault_relay node (rov_adaptive_control/ros/nodes/fault_relay.py): seeded drops,
# delays (reorders) and duplicates on the odometry path. Start the plant with
# odometry_topic:=/rov/plant/odometry so that the relay sits between it and the controller.
fault_relay:
  ros__parameters:
    input_topic: /rov/plant/odometry
    output_topic: /rov/odometry
    message_type: nav_msgs/msg/Odometry
    seed: 0
    drop_probability: 0.3
    delay_probability: 0.1
    max_delay_messages: 2      # a delayed message comes out after 1 .. 2 later arrivals
    duplicate_probability: 0.1
