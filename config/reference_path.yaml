# Parameters of the reference_path node (rov_adaptive_control/ros/nodes/reference.py).
# use_sim_time true: follow /clock (lock-step); false: a wall timer at 1/h.
# Written from the declarations (rov_adaptive_control/parameters/) by
#   python -m rov_adaptive_control.parameters.param_files config
/**:
  ros__parameters:
    use_sim_time: true
    # reference path: the reference node serves it, the plant starts at its eta_r(0) + initial_offset; one of: paper_mission, helix, lawnmower, waypoints; read-only
    path: paper_mission
    # size of the path: every length and depth of its geometry times this (a BlueROV2: 0.25, the paper mission a quarter of its size); every node of a mission takes the same one [dimensionless]; [0.001, 1000]; read-only
    path_scale: 1.0
    # speed along the path (the paper mission's and the helix's cruise speed, the lawnmower's mean leg speed); unset: the path's own (1, 1 and 0.5 m/s; a BlueROV2: 0.5); every node of a mission takes the same one [m/s]; [0.001, 100]; read-only
    # path_speed_mps: unset
    # YAML waypoints file of path = waypoints (NED, m, rad; limits; docs/nodes.md, Waypoints file); empty for the built-in paths; every node of a mission takes the same one; empty, or a waypoints file that loads; set exactly when path = waypoints; read-only
    waypoints_file: ''
    # sampling period h; every node of a mission takes the same one, and the stamps of the samples lie on the grid n h [s]; [0.0001, 10]; read-only
    h_s: 0.05
    # samples per reference window (t_n ... t_(n+k-1)); at least 3: odometry n finds t_n and t_(n+1) in the window of t_(n-1) (in real time /clock t_n follows wrench n) [samples]; [3, 10000]; read-only
    window_samples: 10
    # spacing of the published nav_msgs/Path [m]; [0.001, 1000]; read-only
    path_ds_m: 0.5
    # hold the node's first outputs until the writer on reference_topic has matched this many readers (a volatile writer sends nothing to a reader it has not matched; rov-mission counts its monitor and recorder), at most 30 s; 0: no wait; [0, 100]; read-only
    min_reference_subscribers: 0
    # hold the node's first outputs until the writer on window_topic has matched this many readers (a volatile writer sends nothing to a reader it has not matched; rov-mission counts its monitor and recorder), at most 30 s; 0: no wait; [0, 100]; read-only
    min_window_subscribers: 0
    # eta_r and v_r (nav_msgs/Odometry); relative names resolve in the node's namespace; read-only
    reference_topic: rov/reference
    # reference window (trajectory_msgs/MultiDOFJointTrajectory); relative names resolve in the node's namespace; read-only
    window_topic: rov/reference/window
    # whole path (nav_msgs/Path); relative names resolve in the node's namespace; read-only
    path_topic: rov/reference/path
    # speed limit of a path received on ~/path (nav_msgs/Path, straight segments, rest to rest at each pose) [m/s]; [0.001, 100]
    speed_max_mps: 0.5
    # acceleration limit of a path received on ~/path and of the stop of ~/hold [m/s^2]; [0.001, 100]
    accel_max_mps2: 0.1
