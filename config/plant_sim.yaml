# Parameters of the plant_sim node (rov_adaptive_control/ros/nodes/plant.py): the paper
# mission's plant.
# ros2 run rov_adaptive_control plant_sim --ros-args --params-file config/plant_sim.yaml
# Written from the declarations (rov_adaptive_control/parameters/) by
#   python -m rov_adaptive_control.parameters.param_files config
/**:
  ros__parameters:
    # lockstep: advance to t_(n+1) only on the wrench stamped t_n; realtime: wall timer at 1/h, ZOH of the latest wrench; one of: lockstep, realtime; lockstep needs publish_clock; read-only
    mode: lockstep
    # vehicle description file: a name in config/vehicles/ or a path (docs/vehicles.md); every node of a mission takes the same one; a vehicle file that passes its checks (known: bluerov2_heavy, paper_rov); read-only
    vehicle: paper_rov
    # reference path: the reference node serves it, the plant starts at its eta_r(0) + initial_offset; one of: paper_mission, helix, lawnmower, waypoints; read-only
    path: paper_mission
    # size of the path: every length and depth of its geometry times this (a BlueROV2: 0.25, the paper mission a quarter of its size); every node of a mission takes the same one [dimensionless]; [0.001, 1000]; read-only
    path_scale: 1.0
    # speed along the path (the paper mission's and the helix's cruise speed, the lawnmower's mean leg speed); unset: the path's own (1, 1 and 0.5 m/s; a BlueROV2: 0.5); every node of a mission takes the same one [m/s]; [0.001, 100]; read-only
    # path_speed_mps: unset
    # YAML waypoints file of path = waypoints (NED, m, rad; limits; docs/nodes.md, Waypoints file); empty for the built-in paths; every node of a mission takes the same one; empty, or a waypoints file that loads; set exactly when path = waypoints; read-only
    waypoints_file: ''
    # eta(0) - eta_r(0): x, y, z, then phi, theta, psi [m (x3), rad (x3)]; [-1000, 1000] each; 6 elements; read-only
    initial_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    # sampling period h; every node of a mission takes the same one, and the stamps of the samples lie on the grid n h [s]; [0.0001, 10]; read-only
    h_s: 0.05
    # RK4 substeps per sample (wrench held over the sample); [1, 1000]; read-only
    substeps: 10
    # measurement noise on (Gaussian, the case study's sigmas); read-only
    noise: false
    # factor on the noise sigmas [dimensionless]; [0, 100]; read-only
    noise_scale: 1.0
    # seed of numpy.random.default_rng for the noise; [0, 2147483647]; read-only
    seed: 0
    # apply the payload mass steps of the path (Section V); read-only
    mass_events: true
    # how the plant integrates the attitude: euler (zyx angles, refused at pitch +-90 deg), quaternion (a unit quaternion, renormalised, no singularity), vehicle (the vehicle's default: euler for the paper's ROV); one of: vehicle, euler, quaternion; read-only
    attitude: vehicle
    # ocean current, constant part, NED north, east, down (the controller is not told) [m/s]; [-10, 10] each; 3 elements; read-only
    current_mean_mps: [0.0, 0.0, 0.0]
    # ocean current, stationary standard deviation of the first-order Gauss-Markov part per NED axis (seeded by seed) [m/s]; [0, 10] each; 3 elements; read-only
    current_sigma_mps: [0.0, 0.0, 0.0]
    # ocean current, time constant of the Gauss-Markov part [s]; [0.001, 1000000]; read-only
    current_time_constant_s: 60.0
    # run length; the plant stops after round(duration_s / h) samples [s]; [0.001, 10000000]; read-only
    duration_s: 300.0
    # lockstep: wall time to wait for the wrench stamped t_n before advancing without it (counted) [s]; [0.001, 3600]
    wrench_timeout_s: 30.0
    # lockstep: re-publish sample n this often (wall time) while its wrench is missing [s]; [0.001, 3600]
    republish_period_s: 1.0
    # a second wrench writer of the first one's node name (a restarted controller, the killed one still in the DDS graph) is taken as its successor when no wrench was taken for this long (wall time) before its unbroken stream (single_writer.py) [s]; [0.001, 3600]
    succession_silence_s: 1.0
    # wait for this many ground-truth readers before sample 0; [0, 100]; read-only
    min_ground_truth_subscribers: 0
    # wait for this many readers of the measured state before sample 0 (the controller, and a recorder that must hold sample 0); [1, 100]; read-only
    min_odometry_subscribers: 1
    # topics that must have a publisher before sample 0 (empty names are ignored); read-only
    start_publishers: [rov/reference/window]
    # wrench over a sample without a wrench stamped t_n: zero (a command is valid for its sample only) or hold (the previous one); one of: zero, hold; read-only
    stale_wrench_policy: zero
    # the most the vehicle applies per DOF, whoever commands: |tau_i| <= wrench_limit[i], the rest is clipped (counted); with a vehicle file that has thrusters, at most what they give (largest |(T f)_i| over the thrust limits) [N (X, Y, Z), N m (K, M, N)]; [0, 1000000000] each; 6 elements; read-only
    wrench_limit: [10000.0, 10000.0, 10000.0, 10000.0, 10000.0, 10000.0]
    # take per-thruster force commands (sensor_msgs/JointState on thruster_command_topic: name = the vehicle file's thrusters, effort in N, stamped t_n) through the thrusters' first-order dynamics instead of the wrench; needs a vehicle file with thrusters (docs/thrusters.md); read-only
    thrusters: false
    # thrusters that fail: NAME@T_S, the force is zero from the first sample at or after T_S (s); with thrusters (empty entries are ignored); each NAME@T_S, a thruster of the vehicle; read-only
    thruster_failures: ['']
    # publish /clock (mission time t_n); required in lockstep; read-only
    publish_clock: true
    # measured state (nav_msgs/Odometry); relative names resolve in the node's namespace; read-only
    odometry_topic: rov/odometry
    # true state (nav_msgs/Odometry); relative names resolve in the node's namespace; read-only
    ground_truth_topic: rov/odometry/ground_truth
    # commanded wrench (geometry_msgs/WrenchStamped); relative names resolve in the node's namespace; read-only
    wrench_topic: rov/wrench
    # thruster force commands (sensor_msgs/JointState: name = the vehicle file's thrusters, effort in N, stamped t_n); relative names resolve in the node's namespace; read-only
    thruster_command_topic: rov/thrusters/command
    # the wrench the plant applied over sample n (geometry_msgs/WrenchStamped, stamped t_n), published before sample n+1's odometry; relative names resolve in the node's namespace; read-only
    applied_wrench_topic: rov/wrench/applied
