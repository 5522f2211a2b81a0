# Parameters of the plant_sim node (rov_adaptive_control/ros/nodes/plant.py): the paper mission's plant.
# ros2 run rov_adaptive_control plant_sim --ros-args --params-file config/plant_sim.yaml
plant_sim:
  ros__parameters:
    mode: lockstep             # lockstep | realtime (read-only)
    path: paper_mission        # initial pose = eta_r(0) + initial_offset
    initial_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # m (x3), rad (x3)
    h_s: 0.05                  # s
    substeps: 10               # RK4 substeps per sample
    noise: false
    noise_scale: 1.0
    seed: 0
    mass_events: true
    duration_s: 300.0          # s
    wrench_timeout_s: 30.0     # lockstep: wall s before holding the previous wrench (counted)
    republish_period_s: 1.0    # lockstep: re-publish sample n while its wrench is missing
    min_ground_truth_subscribers: 0
    min_odometry_subscribers: 1
    stale_wrench_policy: zero  # zero | hold: thrust over a sample without its wrench
    publish_clock: true
