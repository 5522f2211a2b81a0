# Parameters of the reference_path node (rov_adaptive_control/ros/nodes/reference.py).
reference_path:
  ros__parameters:
    use_sim_time: true         # follow /clock (lock-step); false: wall timer at 1/h
    path: paper_mission        # paper_mission | helix | lawnmower
    h_s: 0.05                  # s
    window_samples: 10         # samples t_n ... t_(n+9) per window
    path_ds_m: 0.5             # m, spacing of the nav_msgs/Path
