# Parameters of the adaptive_controller node (rov_adaptive_control/controller_node.py).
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
    odometry_timeout_s: 2.0
    reference_timeout_s: 2.0
