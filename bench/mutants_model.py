"""Hand-picked semantic mutations of the model and the plant, for bench/mutations.py.

MUTATIONS: [(id, description, [(relative path, old text, new text), ...]), ...]. Each
`old` occurs exactly once in its file when its edit is applied (the edits of one mutation
apply in order).

Each equation has one implementation (model/kinematics.py, model/fossen.py,
model/regressor.py, sim/integrators.py, sim/plant.py, model/vehicle.py, sim/reference/), a
kernel that numba compiles or Python runs, used by the plant and by the controller alike: a
mutation is one edit there, and it is a consistent wrong model (the plant and the laws see
the same wrong R_zyx, the same wrong Coriolis term...), so that only tests against
independent oracles (test/unit/test_oracle_*.py, formulas written in the test) can see it.
Where two places still describe the same quantity (the Coriolis term C(nu) in fossen's
kernels and its derivative dC/dnu_i in regressor.true_blocks; g1, g2 in the restoring term
and in the regressor), the mutation edits both. The ids and meanings are those of the
catalogue written for the copies this layout deleted (fast_dynamics, compiled_plant,
stacked_kinematics, compiled_laws); where the new code has no such line the description
says which equivalent edit stands in for it.
"""

KIN = "rov_adaptive_control/model/kinematics.py"
REGRESSOR = "rov_adaptive_control/model/regressor.py"
FOSSEN = "rov_adaptive_control/model/fossen.py"
PARAMS = "rov_adaptive_control/model/vehicle.py"
PLANT = "rov_adaptive_control/sim/plant.py"
FINITE = "rov_adaptive_control/finite.py"
RK4 = "rov_adaptive_control/sim/integrators.py"
BASE = "rov_adaptive_control/sim/reference/base.py"
TIMING = "rov_adaptive_control/sim/reference/timing.py"
MISSION = "rov_adaptive_control/sim/reference/paper_mission.py"

MUTATIONS = [
    # --- kinematics: R_zyx (Fossen 2.18), T (2.29), T^-1 (2.30), J (2.40), gimbal lock ----
    ("rzyx_r20_sign", "R_zyx[2,0] = +sin(theta) instead of -sin(theta) (plant and laws: the "
     "one write_rotation)", [
        (KIN, "(-sth, cth * sphi, cth * cphi))", "(sth, cth * sphi, cth * cphi))"),
    ]),
    ("rzyx_r01_sign", "R_zyx[0,1]: +sin(psi)cos(phi) instead of -sin(psi)cos(phi)", [
        (KIN, "((cpsi * cth, -spsi * cphi + cpsi * sth * sphi,",
         "((cpsi * cth, spsi * cphi + cpsi * sth * sphi,"),
    ]),
    ("T_12_sign", "T(phi, theta)[1,2] = +sin(phi) instead of -sin(phi) (theta_dot = c q + s r)", [
        (KIN, "out[row + 1, col + 2] = 0.0, cphi, -sphi",
         "out[row + 1, col + 2] = 0.0, cphi, sphi"),
    ]),
    ("T_22_cos", "T(phi, theta)[2,2] = cos(phi) cos(theta) instead of cos(phi) / cos(theta)", [
        (KIN, "0.0, sphi / cth, cphi / cth", "0.0, sphi / cth, cphi * cth"),
    ]),
    ("Tinv_21_sign", "T^-1[2,1] = +sin(phi) instead of -sin(phi), in J^-1 (one kernel for J_inv "
     "and J_inv_many)", [
        (KIN, "out[row + 2, col + 2] = 0.0, -sphi, cth * cphi",
         "out[row + 2, col + 2] = 0.0, sphi, cth * cphi"),
    ]),
    ("J_R_transposed", "J(eta) holds R_zyx^T instead of R_zyx (write_jacobian, used by J and the "
     "laws; the plant writes R_zyx itself)", [
        (KIN, "    write_rotation(c, out, 0, 0, False)\n    write_rates(c, out, 3, 3)",
         "    write_rotation(c, out, 0, 0, True)\n    write_rates(c, out, 3, 3)"),
    ]),
    ("gimbal_margin_inverted", "gimbal-lock rule inverted: refused where |cos theta| >= "
     "sin(1e-3) (the one pitch_is_locked)", [
        (KIN, "abs(math.cos(theta)) >= MIN_COS_THETA)", "abs(math.cos(theta)) < MIN_COS_THETA)"),
    ]),
    ("gimbal_nonfinite_accepted", "a non-finite theta is not refused as gimbal lock", [
        (KIN, "return not (math.isfinite(theta) and abs(math.cos(theta)) >= MIN_COS_THETA)",
         "return math.isfinite(theta) and abs(math.cos(theta)) < MIN_COS_THETA"),
    ]),
    ("wrap_0_2pi", "angles wrapped to [0, 2 pi) instead of (-pi, pi] (the one wrap kernel, "
     "behind pose_difference, pose_error and wrap_angle)", [
        (KIN, "wrapped = (float(angle) + math.pi) % _TWO_PI - math.pi",
         "wrapped = float(angle) % _TWO_PI"),
    ]),
    ("wrap_minus_pi_kept", "wrap gives -pi instead of pi at the boundary (range [-pi, pi))", [
        (KIN, "return math.pi if wrapped == -math.pi else wrapped", "return wrapped"),
    ]),
    ("pose_difference_roll_unwrapped", "eta~ of eq. (19) leaves phi unwrapped (only theta, psi "
     "wrapped)", [
        (KIN, "    for i in range(3, 6):\n        err[i] = wrap(err[i])",
         "    for i in range(4, 6):\n        err[i] = wrap(err[i])"),
    ]),
    ("quaternion_y_sign", "euler_to_quaternion: q_y with -sin(phi/2)cos(theta/2)sin(psi/2)", [
        (KIN, "cphi * sth * cpsi + sphi * cth * spsi,", "cphi * sth * cpsi - sphi * cth * spsi,"),
    ]),
    ("stacked_Jinv_entry", "T^-1[1,2] = cos(theta)cos(phi) instead of cos(theta)sin(phi): the "
     "stacked J_inv_many has no copy of its own any more, so the entry is mutated in the one "
     "write_rate_inverse", [
        (KIN, "out[row + 1, col + 2] = 0.0, cphi, cth * sphi",
         "out[row + 1, col + 2] = 0.0, cphi, cth * cphi"),
    ]),
    ("J_inv_many_first_pose", "J_inv_many (the references' v_r) takes every row's J^-1 at the "
     "first pose (a wrong index in the stacked loop)", [
        (KIN, "write_jacobian_inverse(trig(float(eta[n, 3]), float(eta[n, 4]), float(eta[n, 5])),",
         "write_jacobian_inverse(trig(float(eta[0, 3]), float(eta[0, 4]), float(eta[0, 5])),"),
    ]),
    # --- Fossen terms of the plant: C_RB (3.57), C_A (6.43), D (5), g_F (4.6), M (3) -------
    ("coriolis_rot_sign", "C(nu): -S(b) block's sign flipped (b x omega enters with +), in the "
     "diagonal-inertia form C_RB and C_A share and in true_blocks' dC/dnu_i", [
        (FOSSEN, "(y4 * b2 - y5 * b1)", "(y5 * b1 - y4 * b2)"),
        (FOSSEN, "(y5 * b0 - y3 * b2)", "(y3 * b2 - y5 * b0)"),
        (FOSSEN, "(y3 * b1 - y4 * b0)", "(y4 * b0 - y3 * b1)"),
        (REGRESSOR, "U[i + 3, 3:, 3:] = -M_diag[i + 3] * S_e",
         "U[i + 3, 3:, 3:] = M_diag[i + 3] * S_e"),
    ]),
    ("coriolis_force_sign", "C(nu): upper-right -S(a) block's sign flipped (force +a x omega), "
     "in C_RB and C_A and in true_blocks", [
        (FOSSEN, "out[0] += y4 * a2 - y5 * a1", "out[0] += y5 * a1 - y4 * a2"),
        (FOSSEN, "out[1] += y5 * a0 - y3 * a2", "out[1] += y3 * a2 - y5 * a0"),
        (FOSSEN, "out[2] += y3 * a1 - y4 * a0", "out[2] += y4 * a0 - y3 * a1"),
        (REGRESSOR, "U[i, :3, 3:] = -M_diag[i] * S_e", "U[i, :3, 3:] = M_diag[i] * S_e"),
    ]),
    ("coriolis_munk_block_dropped", "C(nu): lower-left -S(a) block dropped (no Munk moment "
     "v x a), in C_RB and C_A and in true_blocks: the old C_A_munk_dropped's edit, now of the "
     "form both terms share", [
        (FOSSEN, "out[3] += (y1 * a2 - y2 * a1) + ", "out[3] += "),
        (FOSSEN, "out[4] += (y2 * a0 - y0 * a2) + ", "out[4] += "),
        (FOSSEN, "out[5] += (y0 * a1 - y1 * a0) + ", "out[5] += "),
        (REGRESSOR, "U[i, 3:, :3] = -M_diag[i] * S_e", "U[i, 3:, :3] = 0.0 * S_e"),
    ]),
    ("C_A_munk_dropped", "C_A dropped from the plant's right-hand side: now literal (C_RB and C_A "
     "are separate kernels; the old edit, C's lower-left block, is coriolis_munk_block_dropped)",
     [
        (FOSSEN, "    add_coriolis_added_mass(M_A_diag, nu_r, nu_r, p_out)\n", ""),
    ]),
    ("C_RB_dropped", "C_RB dropped from the plant's right-hand side (C_A kept)", [
        (FOSSEN, "    add_coriolis_rigid_body(M_RB_diag, nu, nu, p_out)\n", ""),
    ]),
    ("C_A_with_M_RB", "C_A(nu) built from M_RB's diagonal instead of M_A's", [
        (FOSSEN, "add_coriolis_added_mass(M_A_diag, nu_r, nu_r, p_out)",
         "add_coriolis_added_mass(M_RB_diag, nu_r, nu_r, p_out)"),
    ]),
    ("M_A_dropped", "M = M_RB instead of M_RB + M_A (eq. (3)): the added mass left out of the "
     "plant's inertia", [
        (FOSSEN, "return M_RB_diag[i] + M_A_diag[i]", "return M_RB_diag[i]"),
    ]),
    ("D_l_coupling_swapped", "D_l coupling at [1,3] instead of [3,1] (the paper's D_l42)", [
        (PARAMS, "D_l_couplings: tuple = ((3, 1, 2.4375), (4, 0, 1.5625))",
         "D_l_couplings: tuple = ((1, 3, 2.4375), (4, 0, 1.5625))"),
    ]),
    ("D_q_coupling_wrong_block", "D_q couplings put in the |nu_row| block instead of |nu_i|", [
        (PARAMS, "out[i, row, col] = value", "out[row, row, col] = value"),
    ]),
    ("D_q_abs_dropped", "quadratic damping with nu_k instead of |nu_k| (the one add_damping)", [
        (FOSSEN, "out[i] += D_value[m] * abs(nu_r[k]) * y[j]",
         "out[i] += D_value[m] * nu_r[k] * y[j]"),
    ]),
    ("D_l_transposed", "linear damping D_l^T nu instead of D_l nu (the one add_damping)", [
        (FOSSEN, "out[i] += D_value[m] * y[j]\n", "out[j] += D_value[m] * y[i]\n"),
    ]),
    ("restoring_sign", "restoring g_F enters M nu_dot with + instead of - (p = -(C nu + D nu) "
     "+ g_F in the plant's right-hand side)", [
        (FOSSEN, "add_restoring(g_index, g_value, g1_0, g1_1, g1_2, p_out)",
         "add_restoring(g_index, -g_value, g1_0, g1_1, g1_2, p_out)"),
    ]),
    ("B2_34_sign", "B2[3,4] = -(z_g W - z_b B): roll restoring moment destabilising", [
        (FOSSEN, "B2[3, 4], B2[3, 5] = mz, -my", "B2[3, 4], B2[3, 5] = -mz, -my"),
    ]),
    ("B1_11_sign", "B1[1,1] = +(W - B): Fossen 4.6 sway row's sign", [
        (FOSSEN, "B1[1, 1] = -(W_N - B_N)", "B1[1, 1] = (W_N - B_N)"),
    ]),
    ("W_from_M_a", "weight W = M_a[0] g instead of M_b[0] g", [
        (FOSSEN, "W = M_b[0] * vehicle.g_mps2", "W = M_a[0] * vehicle.g_mps2"),
    ]),
    ("W_from_nominal_M_b", "W from the nominal M_b: B2 does not follow the mass events", [
        (FOSSEN, "W = M_b[0] * vehicle.g_mps2", "W = vehicle.M_b[0] * vehicle.g_mps2"),
    ]),
    ("g_trig_swapped", "g1/g2 with cos(theta)cos(phi) and cos(theta)sin(phi) swapped, in the "
     "plant's g_F and in the regressor", [
        (FOSSEN, "return -R[2, 0], R[2, 1], R[2, 2]",
         "return -R[2, 0], R[2, 2], R[2, 1]"),
        (REGRESSOR, "out[0, 0], out[0, 1], out[0, 2] = sth, cth * sphi, cth * cphi",
         "out[0, 0], out[0, 1], out[0, 2] = sth, cth * cphi, cth * sphi"),
        (REGRESSOR, "out[1, 3], out[1, 4], out[1, 5] = sth, cth * sphi, cth * cphi",
         "out[1, 3], out[1, 4], out[1, 5] = sth, cth * cphi, cth * sphi"),
    ]),
    # --- RK4, ZOH, masses, noise -----------------------------------------------------------
    ("rk4_weight", "RK4 weight of k2 is 1 instead of 2", [
        (RK4, "(k[0, i] + 2.0 * k[1, i]", "(k[0, i] + 1.0 * k[1, i]"),
    ]),
    ("rk4_stage", "RK4's last stage evaluated at x + dt k2 instead of x + dt k3", [
        (RK4, "stage[i] = x_out[i] + offset * k[s - 1, i]",
         "stage[i] = x_out[i] + offset * k[1 if s == 3 else s - 1, i]"),
    ]),
    ("tau_not_held", "ZOH broken: tau acts over the first substep only, zero after", [
        (RK4, "ok = state_derivative_quaternion(stage, tau, v_c",
         "ok = state_derivative_quaternion(stage, tau if n == 0 else 0.0 * tau, v_c"),
        (RK4, "ok = state_derivative(stage, tau, v_c",
         "ok = state_derivative(stage, tau if n == 0 else 0.0 * tau, v_c"),
    ]),
    ("mass_event_substep_late", "a mass event inside a sample applies one substep late", [
        (PLANT, "index = self.configuration_index(t_n + k * dt)",
         "index = self.configuration_index(t_n + (k - 1) * dt)"),
    ]),
    ("mass_event_start_excluded", "a substep starting exactly at the event time does not "
     "reach it (strict >, tolerance the wrong way)", [
        (PLANT, "self._event_starts_s = [event.t_s - EVENT_TIME_TOLERANCE * self.h_s",
         "self._event_starts_s = [event.t_s + EVENT_TIME_TOLERANCE * self.h_s"),
        (PLANT, "return bisect.bisect_right(self._event_starts_s, t_s)",
         "return bisect.bisect_left(self._event_starts_s, t_s)"),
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
    ("plant_event_run_first_substep", "a sample counts as one run of masses when its first "
     "substep has none due (an event due at a later substep waits a sample)", [
        (PLANT, "if first == len(starts) or t_n + (substeps - 1) * dt < starts[first]:",
         "if first == len(starts) or t_n < starts[first]:"),
    ]),
    ("plant_finite_check_short", "the plant's finiteness check of its wrench and state skips "
     "the last entry (a NaN in N or r, or in the last velocity, passes)", [
        (FINITE, "for i in range(v.shape[0]):", "for i in range(v.shape[0] - 1):"),
    ]),
    ("noise_sigma_nu", "sigma_nu 0.01 rad/s on the rates instead of 0.001", [
        (PARAMS, "sigma_nu: tuple = (0.01, 0.01, 0.01, 0.001, 0.001, 0.001)",
         "sigma_nu: tuple = (0.01, 0.01, 0.01, 0.01, 0.01, 0.01)"),
    ]),
    # --- regressor ---------------------------------------------------------------------------
    ("regressor_g_rows_swapped", "regressor rows g1 and g2 swapped (x[13] = g2, x[14] = g1; "
     "gravity_regressors itself unchanged)", [
        (REGRESSOR, "write_gravity_regressors(eta, x[13:15])",
         "write_gravity_regressors(eta, x[14:12:-1])"),
    ]),
    ("regressor_quadratic_rows", "quadratic rows nu_i |nu| instead of |nu_i| nu", [
        (REGRESSOR, "x[7:13] = outer(np.abs(nu), nu)", "x[7:13] = outer(nu, np.abs(nu))"),
    ]),
    ("mask_rotational_block", "S(e_i) of the rotational block put into S_i instead of S_(i+3)", [
        (REGRESSOR, "out[i + 3, 3:, 3:] = s", "out[i, 3:, 3:] = s"),
    ]),
    # --- reference paths ---------------------------------------------------------------------
    ("reference_index_n_plus_1", "ReferenceTable.sample(n) returns the rows of n + 1", [
        (BASE, "self.eta_r[n], self.eta_r_dot[n],", "self.eta_r[n + 1], self.eta_r_dot[n + 1],"),
    ]),
    ("reference_v_r_with_J", "v_r = J eta_r_dot instead of J^-1 eta_r_dot (sample and "
     "sample_many both)", [
        (BASE, "GimbalLockError, J_inv, body_velocities, gimbal_locked)",
         "GimbalLockError, J, J_inv, body_velocities, gimbal_locked)"),
        (BASE, "J_inv(eta_r) @ eta_r_dot)", "J(eta_r) @ eta_r_dot)"),
        (BASE, "body_velocities(eta_r, eta_r_dot))",
         "np.array([J(e) @ d for e, d in zip(eta_r, eta_r_dot)]).reshape(-1, 6))"),
    ]),
    ("smoothstep_coefficient", "smoothstep 10 - 15x + 5x^2 instead of 10 - 15x + 6x^2", [
        (TIMING, "(10.0 - 15.0 * x + 6.0 * x ** 2)", "(10.0 - 15.0 * x + 5.0 * x ** 2)"),
    ]),
    ("smoothstep_derivative_coefficient", "dS/dx = 20 x^2 (1-x)^2 instead of 30 x^2 (1-x)^2", [
        (TIMING, "return 30.0 * x ** 2 * (1.0 - x) ** 2",
         "return 20.0 * x ** 2 * (1.0 - x) ** 2"),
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
        (MISSION, "psi = psi0 + (sigma - sigma0) / p.R_m",
         "psi = psi0 - (sigma - sigma0) / p.R_m"),
        (MISSION, "eta[:2] = centre + p.R_m * np.array([math.sin(psi), -math.cos(psi)])",
         "eta[:2] = centre + p.R_m * np.array([-math.sin(psi), math.cos(psi)])"),
        (MISSION, "d_eta[5] = 1.0 / p.R_m", "d_eta[5] = -1.0 / p.R_m"),
    ]),
]
