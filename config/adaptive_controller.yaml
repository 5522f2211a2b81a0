# Parameters of the adaptive_controller node (rov_adaptive_control/ros/nodes/controller.py).
# K_p and K_v are left unset: unset means K_p = I/h, K_v = M_lower/h; set them (6
# floats each) to tune.
# Written from the declarations (rov_adaptive_control/parameters/) by
#   python -m rov_adaptive_control.parameters.param_files config
/**:
  ros__parameters:
    use_sim_time: true
    # true: tau_max, the input timeouts and the input ranges are read-only for this run (set at start only); read-only
    lock_safety_limits: false
    # true: every set of the gains that can destabilise the law (design, K_p, K_v, M_lower, gamma, tau2_rule) is refused for this run (set at start only); read-only
    lock_gains: false
    # control law: DAC (Design I) or DAAC (Design II); a change restarts the estimates; one of: DAC, DAAC; refused while lock_gains is true
    design: DAC
    # sampling period h; every node of a mission takes the same one, and the stamps of the samples lie on the grid n h [s]; [0.0001, 10]; read-only
    h_s: 0.05
    # vehicle description file: a name in config/vehicles/ or a path (docs/vehicles.md); every node of a mission takes the same one; a vehicle file that passes its checks (known: bluerov2_heavy, paper_rov); read-only
    vehicle: paper_rov
    # grid: answer odometry stamped on the grid n h (lock-step, the simulation's); timer: onboard, the node's own timer at 1/h takes the latest odometry within max_odometry_age_s, stamped anywhere (an estimator at its own rate), and answers sample n = round(t / h) of the node's clock; one of: grid, timer; read-only
    sample_source: grid
    # timer mode: the oldest odometry a tick takes (its stamp against the node's clock); older: the tick is stale (counted, no step) [s]; [0.0001, 10]; read-only
    max_odometry_age_s: 0.1
    # diagonal of K_p; unset = the vehicle file's controller.K_p, else I/h [1/s]; [0, 1000000000] each; 6 elements; DAC: max < 2/h (42); refused while lock_gains is true
    # K_p: unset
    # diagonal of K_v; unset = M_lower/h [N s/m (x3), N m s/rad (x3)]; [0, 1000000000] each; 6 elements; DAC: (2/h) M_lower - K_v > 0 (43); refused while lock_gains is true
    # K_v: unset
    # diagonal of M_lower, the lower bound of M (eq. (60)); unset = the vehicle file's controller.M_lower [kg (x3), kg m^2 (x3)]; [0, 1000000000] each; 6 elements; > 0 (positive definite); refused while lock_gains is true
    # M_lower: unset
    # adaptation gains Gamma_i = gamma_i I: 1 element (all blocks) or one per block [dimensionless]; [0, 1000000000] each; 1 or 15 elements (DAC), 1 or 16 (DAAC); refused while lock_gains is true
    gamma: [1.0]
    # DAC tau2: paper (eq. (32) root, else (46)) or vertex (always (46)); one of: paper, vertex; refused while lock_gains is true
    tau2_rule: paper
    # robust adaptation: radius of ||U_i - U_i(0)||_F per block; 0 = off [units of the block's entries]; [0, 1000000000]
    projection_bound: 0.0
    # robust adaptation: leakage rate towards U(0); 0 = off [1/s]; [0, 1000000000]; h sigma < 1
    sigma: 0.0
    # robust adaptation: no update while |nu~| (the norm of the 6-vector) is below this; 0 = off [m/s and rad/s]; [0, 1000000000]
    dead_zone: 0.0
    # saturation |tau_i| <= tau_max[i]; the wrench is clamped; with a vehicle file that has thrusters, to at most what they can give (largest |(T f)_i| over the thrust limits) [N (X, Y, Z), N m (K, M, N)]; [0, 1000000000] each; 6 elements; read-only when lock_safety_limits is true
    tau_max: [10000.0, 10000.0, 10000.0, 10000.0, 10000.0, 10000.0]
    # DAC refuses gains that break (42)-(43) for h; read-only
    enforce_sampling_conditions: true
    # failsafe when the odometry skips more than this many samples (mission time); rov-mission sets the samples in 0.15 s (at least 3) in realtime [samples]; [1, 1000000]; read-only when lock_safety_limits is true
    input_timeout_samples: 3
    # failsafe when the newest reference window is older than this many samples at t_n (mission time); 8 = a 10-sample window less the two samples the law needs, so that a reference node lagging within its window is not a fault [samples]; [1, 1000000]; read-only when lock_safety_limits is true
    reference_timeout_samples: 8
    # failsafe when no new odometry sample came for this long (wall time, steady clock; mission time of /clock with use_sim_time, so that a loaded machine slows a lock-step run, never trips it) [s]; [0.001, 3600]; read-only when lock_safety_limits is true
    odometry_timeout_s: 2.0
    # failsafe when odometry n waited this long for the reference at t_n and t_(n+1) (wall time; mission time of /clock with use_sim_time, so that a slow reference node in lock-step delays the run, never trips it) [s]; [0.001, 3600]; read-only when lock_safety_limits is true
    reference_timeout_s: 2.0
    # with use_sim_time: failsafe when neither a new odometry sample nor an advance of /clock came for this long (wall time, steady clock): the plant (the clock's source) stopped [s]; [0.001, 3600]; read-only when lock_safety_limits is true
    clock_timeout_s: 30.0
    # with use_applied_wrench: how long odometry n that came before the plant's applied wrench of sample n-1 waits for it (wall time; 0: not at all, p_bar then takes the commanded wrench); rov-mission sets 5 in lockstep [s]; [0, 60]; read-only when lock_safety_limits is true
    applied_wrench_wait_s: 0.0
    # odometry / reference positions beyond +-this (NED) are refused [m]; [1, 1000000000]; read-only when lock_safety_limits is true
    max_abs_position_m: 10000000.0
    # odometry body velocities and reference rates beyond +-this are refused [m/s, rad/s]; [0.001, 1000000000]; read-only when lock_safety_limits is true
    max_abs_velocity: 1000.0
    # odometry whose position moved faster than this from the previous sample's (|delta p| / (k h), k samples apart) is refused: a real vehicle does not jump, a forged sample does [m/s]; [0.001, 1000000000]; read-only when lock_safety_limits is true
    max_speed_m_s: 10.0
    # control that starts mid-run (a restarted controller, a re-arm) follows a re-join trajectory from the measured pose to the path, at most this fast (its pose part) [m/s, rad/s]; [0.001, 1000]; read-only when lock_safety_limits is true
    rejoin_speed: 0.2
    # the re-join trajectory's acceleration bound [m/s^2, rad/s^2]; [0.0001, 1000]; read-only when lock_safety_limits is true
    rejoin_acceleration: 0.05
    # failsafe when an estimate block moved more than this (Frobenius) from its initial value: runaway adaptation, whose clamped wrench would be bounded but meaningless [units of the block's entries]; [1, 1000000000]; read-only when lock_safety_limits is true
    max_estimate_deviation: 1000000.0
    # with a vehicle file that has thrusters: allocate each wrench to them here (control/allocation.py) and publish the thruster commands on thruster_command_topic; false: a thruster_allocator node does it; read-only
    allocate: true
    # thrusters known to have failed: the allocation leaves them out from the next sample on (besides those found from the applied wrench's residual; empty entries are ignored)
    failed_thrusters: ['']
    # p_bar's tau_(n-1) is the wrench the plant applied over sample n-1 (applied_wrench_topic) when it came before odometry n; false: the commanded, clamped wrench; read-only
    use_applied_wrench: true
    # hold the node's first outputs until the writer on wrench_topic has matched this many readers (a volatile writer sends nothing to a reader it has not matched; rov-mission counts its monitor and recorder), at most 30 s; 0: no wait; [0, 100]; read-only
    min_wrench_subscribers: 0
    # hold the node's first outputs until the writer on state_topic has matched this many readers (a volatile writer sends nothing to a reader it has not matched; rov-mission counts its monitor and recorder), at most 30 s; 0: no wait; [0, 100]; read-only
    min_state_subscribers: 0
    # measured state (nav_msgs/Odometry); relative names resolve in the node's namespace; read-only
    odometry_topic: rov/odometry
    # reference window (trajectory_msgs/MultiDOFJointTrajectory); relative names resolve in the node's namespace; read-only
    window_topic: rov/reference/window
    # commanded wrench (geometry_msgs/WrenchStamped); relative names resolve in the node's namespace; read-only
    wrench_topic: rov/wrench
    # law internals (diagnostic_msgs/DiagnosticStatus); relative names resolve in the node's namespace; read-only
    state_topic: rov/controller/state
    # thruster force commands (sensor_msgs/JointState: name = the vehicle file's thrusters, effort in N, stamped t_n); relative names resolve in the node's namespace; read-only
    thruster_command_topic: rov/thrusters/command
    # the wrench the plant applied over sample n (geometry_msgs/WrenchStamped, stamped t_n), published before sample n+1's odometry; relative names resolve in the node's namespace; read-only
    applied_wrench_topic: rov/wrench/applied
