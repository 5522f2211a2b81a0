# Parameters of the adaptive_controller node (rov_adaptive_control/ros/nodes/controller.py).
# K_p and K_v are left unset here: unset means the note's choice scaled to h
# (K_p = I/h, K_v = M_lower/h); set them (6 floats each) to tune.
adaptive_controller:
  ros__parameters:
    use_sim_time: true
    design: DAC                # DAC | DAAC
    h_s: 0.05                  # s (read-only; must match the plant's stamps)
    M_lower: [60.0, 60.0, 60.0, 5.0, 10.0, 10.0]   # kg (x3), kg m^2 (x3), eq. (60)
    gamma: [1.0]               # Gamma_i = gamma I for every block (or 15 / 16 values)
    tau2_rule: paper           # paper | vertex
    tau_max: [10000.0, 10000.0, 10000.0, 10000.0, 10000.0, 10000.0]   # N (x3), N m (x3)
    enforce_sampling_conditions: true
    # Robust adaptation (robust_adaptation.py), all off = the paper's law.
    projection_bound: 0.0      # radius of ||U_i - U_i(0)||_F per block; 0 = off
    sigma: 0.0                 # leakage towards U(0), 1/s; 0 = off
    dead_zone: 0.0             # no update while |nu~| < this; 0 = off
    # Safety layer: failsafe (zero wrench, latched until ~/arm) on stale or runaway data.
    lock_safety_limits: false  # true: the limits below and tau_max are read-only
    input_timeout_samples: 3   # odometry gap > 3 samples (mission time)
    reference_timeout_samples: 8   # newest window older than 8 samples at t_n
    odometry_timeout_s: 2.0    # wall s without new odometry (dead plant / stopped clock)
    reference_timeout_s: 2.0   # wall s an odometry waited for its reference
    max_abs_position_m: 10000000.0   # inputs beyond are refused, m
    max_abs_velocity: 1000.0   # inputs beyond are refused, m/s and rad/s
    max_estimate_deviation: 1000000.0  # runaway adaptation trips the failsafe
