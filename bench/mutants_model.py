"""Hand-picked semantic mutations of the model and the plant, for bench/mutations.py.

MUTATIONS: [(id, description, [(relative path, old text, new text), ...]), ...]. Each
`old` occurs exactly once in its file (in the unmutated tree, and still once after the
edits listed before it). A mutation is applied to every copy of the equation that the
numpy/scalar-Python paths use (and to the numba kernels where the copy is there too), so
that it is a consistent wrong model: tests that only compare the copies with each other
pass, tests against independent oracles (test/test_oracle_*.py) must fail.
"""

KIN = "rov_adaptive_control/model/kinematics.py"
STACKED = "rov_adaptive_control/model/stacked_kinematics.py"
LAWS = "rov_adaptive_control/control/compiled_laws.py"
REGRESSOR = "rov_adaptive_control/model/regressor.py"
DYN = "rov_adaptive_control/model/fossen.py"
FAST = "rov_adaptive_control/sim/fast_dynamics.py"
KERNEL = "rov_adaptive_control/sim/compiled_plant.py"
PARAMS = "rov_adaptive_control/model/vehicle.py"
PLANT = "rov_adaptive_control/sim/plant.py"
RK4 = "rov_adaptive_control/sim/integrators.py"
BASE = "rov_adaptive_control/sim/reference/base.py"
TIMING = "rov_adaptive_control/sim/reference/timing.py"
MISSION = "rov_adaptive_control/sim/reference/paper_mission.py"

MUTATIONS = [
    # --- kinematics ------------------------------------------------------------------------
    ("rzyx_r20_sign", "R_zyx[2,0] = +sin(theta) instead of -sin(theta), in every copy", [
        (KIN, "[-sth, cth * sphi, cth * cphi],", "[sth, cth * sphi, cth * cphi],"),
        (STACKED, "out[:, 0, 2] = -sth", "out[:, 0, 2] = sth"),
        (LAWS, "(-sth, cth * sphi, cth * cphi))", "(sth, cth * sphi, cth * cphi))"),
        (FAST, "z_dot = -sth * u", "z_dot = sth * u"),
        (KERNEL, "out[2] = -sth * u", "out[2] = sth * u"),
    ]),
    ("rzyx_r01_sign", "R_zyx[0,1]: +sin(psi)cos(phi) instead of -sin(psi)cos(phi)", [
        (KIN, "[cpsi * cth, -spsi * cphi + cpsi * sth * sphi,",
         "[cpsi * cth, spsi * cphi + cpsi * sth * sphi,"),
        (STACKED, "out[:, 1, 0] = -spsi * cphi + cpsi * sth * sphi",
         "out[:, 1, 0] = spsi * cphi + cpsi * sth * sphi"),
        (LAWS, "((cpsi * cth, -spsi * cphi + cpsi * sth * sphi,",
         "((cpsi * cth, spsi * cphi + cpsi * sth * sphi,"),
        (FAST, "(cpsi * sth * sphi - spsi * cphi) * v", "(cpsi * sth * sphi + spsi * cphi) * v"),
        (KERNEL, "(cpsi * sth * sphi - spsi * cphi) * v", "(cpsi * sth * sphi + spsi * cphi) * v"),
    ]),
    ("T_12_sign", "T(phi, theta)[1,2] = +sin(phi) instead of -sin(phi) (theta_dot = c q + s r)", [
        (KIN, "[0.0, cphi, -sphi], [0.0, sphi / cth", "[0.0, cphi, sphi], [0.0, sphi / cth"),
        (FAST, "theta_dot = cphi * q - sphi * r", "theta_dot = cphi * q + sphi * r"),
        (KERNEL, "out[4] = cphi * q - sphi * r", "out[4] = cphi * q + sphi * r"),
        (LAWS, "J[4, 4], J[4, 5] = cphi, -sphi", "J[4, 4], J[4, 5] = cphi, sphi"),
    ]),
    ("T_22_cos", "T(phi, theta)[2,2] = cos(phi) cos(theta) instead of cos(phi) / cos(theta)", [
        (KIN, "[0.0, sphi / cth, cphi / cth]]", "[0.0, sphi / cth, cphi * cth]]"),
        (FAST, "psi_dot = (sphi * q + cphi * r) / cth", "psi_dot = sphi * q / cth + cphi * r * cth"),
        (KERNEL, "out[5] = (sphi * q + cphi * r) / cth", "out[5] = sphi * q / cth + cphi * r * cth"),
        (LAWS, "J[5, 4], J[5, 5] = sphi / cth, cphi / cth", "J[5, 4], J[5, 5] = sphi / cth, cphi * cth"),
    ]),
    ("Tinv_21_sign", "T^-1[2,1] = +sin(phi) instead of -sin(phi), in every copy of J^-1", [
        (KIN, "[0.0, -sphi, cth * cphi]]", "[0.0, sphi, cth * cphi]]"),
        (STACKED, "out[:, 5, 4] = -sphi", "out[:, 5, 4] = sphi"),
        (LAWS, "J_inv[5, 4], J_inv[5, 5] = -sphi, cth * cphi", "J_inv[5, 4], J_inv[5, 5] = sphi, cth * cphi"),
    ]),
    ("J_R_transposed", "J(eta) holds R_zyx^T instead of R_zyx", [
        (KIN, "return _block_diagonal(_rotation_rows(c), _rate_rows(c))",
         "return _block_diagonal([list(col) for col in zip(*_rotation_rows(c))], _rate_rows(c))"),
        (KIN, "return (_block_diagonal(R, _rate_rows(c)),",
         "return (_block_diagonal([list(col) for col in zip(*R)], _rate_rows(c)),"),
    ]),
    ("gimbal_margin_inverted", "gimbal-lock test inverted: refused where |cos theta| > sin(1e-3)", [
        (KIN, "abs(math.cos(theta)) < MIN_COS_THETA", "abs(math.cos(theta)) > MIN_COS_THETA"),
        (STACKED, "(np.abs(scalar_map(_cos, theta)) < MIN_COS_THETA)",
         "(np.abs(scalar_map(_cos, theta)) > MIN_COS_THETA)"),
        (FAST, "if not abs(cth) >= _MIN_COS_THETA:", "if abs(cth) >= _MIN_COS_THETA:"),
    ]),
    ("gimbal_nonfinite_accepted", "a non-finite theta is not refused as gimbal lock", [
        (KIN, "if not math.isfinite(theta) or abs(math.cos(theta)) < MIN_COS_THETA:",
         "if abs(math.cos(theta)) < MIN_COS_THETA:"),
        (STACKED, "return ~np.isfinite(theta) | (np.abs(", "return (np.abs("),
    ]),
    ("wrap_0_2pi", "angles wrapped to [0, 2 pi) instead of (-pi, pi]", [
        (KIN, "wrapped = np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi",
         "wrapped = np.mod(np.asarray(angle, dtype=float), 2.0 * np.pi)"),
        (KIN, "wrapped = (angle + math.pi) % _TWO_PI - math.pi", "wrapped = angle % _TWO_PI"),
        (LAWS, "wrapped = (out[i] + math.pi) % (2.0 * math.pi) - math.pi",
         "wrapped = out[i] % (2.0 * math.pi)"),
    ]),
    ("quaternion_y_sign", "euler_to_quaternion: q_y with -sin(phi/2)cos(theta/2)sin(psi/2)", [
        (KIN, "cphi * sth * cpsi + sphi * cth * spsi,", "cphi * sth * cpsi - sphi * cth * spsi,"),
    ]),
    ("stacked_Jinv_entry", "J_inv_many[1,2] = cos(theta)cos(phi) instead of cos(theta)sin(phi) "
     "(the stacked copy only)", [
        (STACKED, "out[:, 1, 2] = cth * sphi", "out[:, 1, 2] = cth * cphi"),
    ]),
    # --- Fossen terms of the plant ---------------------------------------------------------
    ("coriolis_rot_sign", "C(nu): -S(b) block's sign flipped (b x omega enters with +)", [
        (DYN, "out[3:, 3:] = -skew(b)", "out[3:, 3:] = skew(b)"),
        (FAST, "(b2 * r - b3 * q)", "(b3 * q - b2 * r)"),
        (FAST, "(b3 * p - b1 * r)", "(b1 * r - b3 * p)"),
        (FAST, "(b1 * q - b2 * p)", "(b2 * p - b1 * q)"),
        (KERNEL, "(b2 * r - b3 * q)", "(b3 * q - b2 * r)"),
        (KERNEL, "(b3 * p - b1 * r)", "(b1 * r - b3 * p)"),
        (KERNEL, "(b1 * q - b2 * p)", "(b2 * p - b1 * q)"),
        (REGRESSOR, "U[i + 3, 3:, 3:] = -M_diag[i + 3] * S_e", "U[i + 3, 3:, 3:] = M_diag[i + 3] * S_e"),
    ]),
    ("coriolis_force_sign", "C(nu): upper-right -S(a) block's sign flipped (force +a x omega)", [
        (DYN, "out[:3, 3:] = -skew(a)", "out[:3, 3:] = skew(a)"),
        (FAST, "tau[0] + (a2 * r - a3 * q),", "tau[0] + (a3 * q - a2 * r),"),
        (FAST, "tau[1] + (a3 * p - a1 * r),", "tau[1] + (a1 * r - a3 * p),"),
        (FAST, "tau[2] + (a1 * q - a2 * p),", "tau[2] + (a2 * p - a1 * q),"),
        (KERNEL, "out[6] = tau[0] + (a2 * r - a3 * q)", "out[6] = tau[0] + (a3 * q - a2 * r)"),
        (KERNEL, "out[7] = tau[1] + (a3 * p - a1 * r)", "out[7] = tau[1] + (a1 * r - a3 * p)"),
        (KERNEL, "out[8] = tau[2] + (a1 * q - a2 * p)", "out[8] = tau[2] + (a2 * p - a1 * q)"),
        (REGRESSOR, "U[i, :3, 3:] = -M_diag[i] * S_e", "U[i, :3, 3:] = M_diag[i] * S_e"),
    ]),
    ("C_A_munk_dropped", "C_A dropped where it differs from C_RB: no Munk moment (lower-left "
     "-S(a) block; it vanishes for the isotropic M_b alone)", [
        (DYN, "out[3:, :3] = -skew(a)", "out[3:, :3] = 0.0"),
        (FAST, "tau[3] + (a2 * w - a3 * v) + ", "tau[3] + "),
        (FAST, "tau[4] + (a3 * u - a1 * w) + ", "tau[4] + "),
        (FAST, "tau[5] + (a1 * v - a2 * u) + ", "tau[5] + "),
        (KERNEL, "out[9] = tau[3] + (a2 * w - a3 * v) + ", "out[9] = tau[3] + "),
        (KERNEL, "out[10] = tau[4] + (a3 * u - a1 * w) + ", "out[10] = tau[4] + "),
        (KERNEL, "out[11] = tau[5] + (a1 * v - a2 * u) + ", "out[11] = tau[5] + "),
        (REGRESSOR, "U[i, 3:, :3] = -M_diag[i] * S_e", "U[i, 3:, :3] = 0.0 * S_e"),
    ]),
    ("D_l_coupling_swapped", "D_l coupling at [1,3] instead of [3,1] (the paper's D_l42)", [
        (PARAMS, "D_l_couplings: tuple = ((3, 1, 2.4375), (4, 0, 1.5625))",
         "D_l_couplings: tuple = ((1, 3, 2.4375), (4, 0, 1.5625))"),
    ]),
    ("D_q_coupling_wrong_block", "D_q couplings put in the |nu_row| block instead of |nu_i|", [
        (PARAMS, "out[i, row, col] = value", "out[row, row, col] = value"),
    ]),
    ("D_q_abs_dropped", "quadratic damping with nu_i instead of |nu_i|, in every copy", [
        (DYN, "np.tensordot(np.abs(nu), D_q, axes=1)", "np.tensordot(nu, D_q, axes=1)"),
        (FAST, "force[i] -= value * abs(nu[k]) * nu[j]", "force[i] -= value * nu[k] * nu[j]"),
        (KERNEL, "abs(x[6 + D_q_kij[n, 0]])", "x[6 + D_q_kij[n, 0]]"),
    ]),
    ("D_l_transposed", "linear damping D_l^T nu instead of D_l nu, in every copy", [
        (DYN, "return D_l + np.tensordot", "return D_l.T + np.tensordot"),
        (FAST, "force[i] -= value * nu[j]", "force[j] -= value * nu[i]"),
        (KERNEL, "out[6 + D_l_ij[n, 0]] -= D_l_v[n] * x[6 + D_l_ij[n, 1]]",
         "out[6 + D_l_ij[n, 1]] -= D_l_v[n] * x[6 + D_l_ij[n, 0]]"),
    ]),
    ("restoring_sign", "restoring g_F enters M nu_dot with + instead of -, in every copy", [
        (DYN, "+ self.restoring(eta))", "- self.restoring(eta))"),
        (FAST, "force[i] -= value * g[j]", "force[i] += value * g[j]"),
        (FAST, "force[i] -= value * g[j - 3]", "force[i] += value * g[j - 3]"),
        (KERNEL, "out[6 + B1_ij[n, 0]] -= B1_v[n]", "out[6 + B1_ij[n, 0]] += B1_v[n]"),
        (KERNEL, "out[6 + B2_ij[n, 0]] -= B2_v[n]", "out[6 + B2_ij[n, 0]] += B2_v[n]"),
    ]),
    ("B2_34_sign", "B2[3,4] = -(z_g W - z_b B): roll restoring moment destabilising", [
        (DYN, "B2[3, 4], B2[3, 5] = mz, -my", "B2[3, 4], B2[3, 5] = -mz, -my"),
    ]),
    ("B1_11_sign", "B1[1,1] = +(W - B): Fossen 4.6 sway row's sign", [
        (DYN, "B1[1, 1] = -(W_N - B_N)", "B1[1, 1] = (W_N - B_N)"),
    ]),
    ("W_from_M_a", "weight W = M_a[0] g instead of M_b[0] g", [
        (DYN, "W = M_b[0] * vehicle.g_mps2", "W = M_a[0] * vehicle.g_mps2"),
    ]),
    ("W_from_nominal_M_b", "W from the nominal M_b: B2 does not follow the mass events", [
        (DYN, "W = M_b[0] * vehicle.g_mps2", "W = vehicle.M_b[0] * vehicle.g_mps2"),
    ]),
    ("g_trig_swapped", "g1/g2 with cos(theta)cos(phi) and cos(theta)sin(phi) swapped, in every copy", [
        (REGRESSOR, "return [np.sin(theta), cth * np.sin(phi), cth * np.cos(phi)]",
         "return [np.sin(theta), cth * np.cos(phi), cth * np.sin(phi)]"),
        (FAST, "g = (sth, cth * sphi, cth * cphi)", "g = (sth, cth * cphi, cth * sphi)"),
        (KERNEL, "g0, g1, g2 = sth, cth * sphi, cth * cphi", "g0, g1, g2 = sth, cth * cphi, cth * sphi"),
        (LAWS, "trig = (math.sin(eta[4]), cth * math.sin(eta[3]), cth * math.cos(eta[3]))",
         "trig = (math.sin(eta[4]), cth * math.cos(eta[3]), cth * math.sin(eta[3]))"),
    ]),
    # --- RK4, ZOH, masses, noise -------------------------------------------------------------
    ("rk4_weight", "RK4 weight of k2 is 1 instead of 2", [
        (RK4, "(k1 + 2.0 * k2 + 2.0 * k3 + k4)", "(k1 + 1.0 * k2 + 2.0 * k3 + k4)"),
        (KERNEL, "(k1[i] + 2.0 * k2[i]", "(k1[i] + 1.0 * k2[i]"),
    ]),
    ("rk4_stage", "RK4's last stage evaluated at x + dt k2 instead of x + dt k3", [
        (RK4, "k4 = f(t_s + dt_s, x + dt_s * k3)", "k4 = f(t_s + dt_s, x + dt_s * k2)"),
        (KERNEL, "stage[i] = x_out[i] + dt * k3[i]", "stage[i] = x_out[i] + dt * k2[i]"),
    ]),
    ("tau_not_held", "ZOH broken: tau acts over the first substep only, zero after", [
        (FAST, "x = rk4_step(lambda _t, state: self(state, tau_values), k * dt_s, x, dt_s)",
         "x = rk4_step(lambda _t, state: self(state, tau_values if k == 0 else [0.0] * 6), "
         "k * dt_s, x, dt_s)"),
    ]),
    ("mass_event_substep_late", "a mass event inside a sample applies one substep late", [
        (PLANT, "index = self.configuration_index(t_n + k * dt)",
         "index = self.configuration_index(t_n + (k - 1) * dt)"),
    ]),
    ("mass_event_start_excluded", "a substep starting exactly at the event time does not "
     "reach it (strict >, tolerance the wrong way)", [
        (PLANT, "if t_s >= event.t_s - tolerance)", "if t_s > event.t_s + tolerance)"),
    ]),
    ("mass_event_M_a_skipped", "mass events change M_b only (the M_a delta is skipped)", [
        (PLANT, "M_a = M_a + np.asarray(event.delta_M_a)",
         "M_a = M_a + 0.0 * np.asarray(event.delta_M_a)"),
    ]),
    ("pickup_number", "pickup delta M_b[4] = 4.25 instead of 4.225", [
        (PARAMS, "PICKUP_DELTA_M_b = (10.0, 10.0, 10.0, 0.625, 4.225, 3.6)",
         "PICKUP_DELTA_M_b = (10.0, 10.0, 10.0, 0.625, 4.25, 3.6)"),
    ]),
    ("M_lower_number", "M_lower[3] = 6 instead of 5 (eq. 60)", [
        (PARAMS, "PAPER_M_LOWER = (60.0, 60.0, 60.0, 5.0, 10.0, 10.0)",
         "PAPER_M_LOWER = (60.0, 60.0, 60.0, 6.0, 10.0, 10.0)"),
    ]),
    ("noise_order_swapped", "noise draws 6 for nu first, then 6 for eta", [
        (PLANT, "eta_m = self.eta + np.asarray(noise.sigma_eta) * self._rng.standard_normal(6)",
         "nu_draw = self._rng.standard_normal(6)\n"
         "        eta_m = self.eta + np.asarray(noise.sigma_eta) * self._rng.standard_normal(6)"),
        (PLANT, "nu_m = self.nu + np.asarray(noise.sigma_nu) * self._rng.standard_normal(6)",
         "nu_m = self.nu + np.asarray(noise.sigma_nu) * nu_draw"),
    ]),
    ("noise_sigma_nu", "sigma_nu 0.01 rad/s on the rates instead of 0.001", [
        (PARAMS, "sigma_nu: tuple = (0.01, 0.01, 0.01, 0.001, 0.001, 0.001)",
         "sigma_nu: tuple = (0.01, 0.01, 0.01, 0.01, 0.01, 0.01)"),
    ]),
    # --- regressor -----------------------------------------------------------------------------
    ("regressor_g_rows_swapped", "regressor rows g1 and g2 swapped (x[13] = g2, x[14] = g1)", [
        (REGRESSOR, "x[13, :3] = trig", "x[13, 3:] = trig"),
        (REGRESSOR, "x[14, 3:] = trig", "x[14, :3] = trig"),
    ]),
    ("regressor_quadratic_rows", "quadratic rows nu_i |nu| instead of |nu_i| nu", [
        (REGRESSOR, "np.multiply(np.abs(nu)[:, None], nu, out=x[QUADRATIC_DAMPING_BLOCKS])",
         "np.multiply(nu[:, None], np.abs(nu), out=x[QUADRATIC_DAMPING_BLOCKS])"),
    ]),
    ("mask_rotational_block", "S(e_i) of the rotational block put into S_i instead of S_(i+3)", [
        (REGRESSOR, "out[i + 3, 3:, 3:] = s", "out[i, 3:, 3:] = s"),
    ]),
    # --- reference paths ----------------------------------------------------------------------
    ("reference_index_n_plus_1", "ReferenceTable.sample(n) returns the rows of n + 1", [
        (BASE, "self.eta_r[n], self.eta_r_dot[n],", "self.eta_r[n + 1], self.eta_r_dot[n + 1],"),
    ]),
    ("reference_v_r_with_J", "v_r = J eta_r_dot instead of J^-1 eta_r_dot", [
        (BASE, "from rov_adaptive_control.model.kinematics import GimbalLockError, J_inv",
         "from rov_adaptive_control.model.kinematics import GimbalLockError, J, J_inv"),
        (BASE, "J_inv(eta_r) @ eta_r_dot)", "J(eta_r) @ eta_r_dot)"),
    ]),
    ("smoothstep_coefficient", "smoothstep 10 - 15x + 5x^2 instead of 10 - 15x + 6x^2", [
        (TIMING, "(10.0 - 15.0 * x + 6.0 * x ** 2)", "(10.0 - 15.0 * x + 5.0 * x ** 2)"),
    ]),
    ("smoothstep_derivative_coefficient", "dS/dx = 20 x^2 (1-x)^2 instead of 30 x^2 (1-x)^2", [
        (TIMING, "return 30.0 * x ** 2 * (1.0 - x) ** 2", "return 20.0 * x ** 2 * (1.0 - x) ** 2"),
    ]),
    ("ramp_quartic", "s(t) ramp U T_r (x^3 - x^4/4) instead of U T_r (x^3 - x^4/2)", [
        (TIMING, "return U_mps * T_r_s * (x ** 3 - 0.5 * x ** 4)",
         "return U_mps * T_r_s * (x ** 3 - 0.25 * x ** 4)"),
    ]),
    ("ramp_time", "T_r = 12 s instead of 10 s", [
        (MISSION, "T_r_s: float = 10.0", "T_r_s: float = 12.0"),
    ]),
    ("dive_offset", "dives start 12 m into sides 1 and 3 instead of 10 m", [
        (MISSION, "dive_offset_m: float = 10.0", "dive_offset_m: float = 12.0"),
    ]),
    ("event_at_level_end", "A', B' at the end of the level stretch instead of its centre", [
        (MISSION, "d + p.dive_ramp_m + 0.5 * p.dive_level_m", "d + p.dive_ramp_m + p.dive_level_m"),
    ]),
    ("psi_not_unwrapped", "psi_r not unwrapped lap after lap (no +2 pi per lap)", [
        (MISSION, "eta[5] = psi + 2.0 * math.pi * lap", "eta[5] = psi"),
        (MISSION, "eta[:, 5] = psi + 2.0 * math.pi * lap", "eta[:, 5] = psi"),
    ]),
    ("corner_turning_left", "corners turn left (psi decreasing), geometry consistent", [
        (MISSION, "centre = point + params.R_m * np.array([-math.sin(psi), math.cos(psi)])",
         "centre = point + params.R_m * np.array([math.sin(psi), -math.cos(psi)])"),
        (MISSION, "psi += 0.5 * math.pi", "psi -= 0.5 * math.pi"),
        (MISSION, "point = centre + params.R_m * np.array([math.sin(psi), -math.cos(psi)])",
         "point = centre + params.R_m * np.array([-math.sin(psi), math.cos(psi)])"),
        (MISSION, "centre = point + p.R_m * np.array([-math.sin(psi0), math.cos(psi0)])",
         "centre = point + p.R_m * np.array([math.sin(psi0), -math.cos(psi0)])"),
        (MISSION, "psi = psi0 + (sigma - sigma0) / p.R_m", "psi = psi0 - (sigma - sigma0) / p.R_m"),
        (MISSION, "eta[:2] = centre + p.R_m * np.array([math.sin(psi), -math.cos(psi)])",
         "eta[:2] = centre + p.R_m * np.array([-math.sin(psi), math.cos(psi)])"),
        (MISSION, "d_eta[5] = 1.0 / p.R_m", "d_eta[5] = -1.0 / p.R_m"),
    ]),
]
