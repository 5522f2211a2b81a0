"""Hand-picked semantic mutations of the control laws, for bench/mutations.py.

MUTATIONS: [(id, description, [(relative path, old text, new text), ...]), ...]. Each
`old` occurs exactly once in its file when its edit is applied (the edits of one mutation
are applied in order). All of them change the numpy path of laws.py / tracking.py, which is
the path the runner exercises (numba off). Each one passed every pure test before the
oracle tests (test/test_oracle_*.py) were written, or is a sign or index an oracle must see.
"""

LAWS = "rov_adaptive_control/laws.py"
TRACKING = "rov_adaptive_control/tracking.py"

MUTATIONS = [
    # --- DAC, tau2 (30)-(32) ---------------------------------------------------------------
    ("dac_b_bar_sign", "b_bar = -2h (I - h M_lower^-1 K_v) nu~ (sign flipped)", [
        (LAWS, "b_bar = self._b_bar_map @ err.nu_err",
         "b_bar = -(self._b_bar_map @ err.nu_err)"),
    ]),
    ("dac_c_bar_no_factor_2", "c_bar = a^T (I - h K_p) eta~ + a^T a (factor 2 lost)", [
        (LAWS, "c_bar = float(2.0 * err.a @ self._pose_contraction",
         "c_bar = float(err.a @ self._pose_contraction"),
    ]),
    ("dac_c_bar_cross_sign", "c_bar = -2 a^T (I - h K_p) eta~ + a^T a", [
        (LAWS, "c_bar = float(2.0 * err.a @ self._pose_contraction",
         "c_bar = float(-2.0 * err.a @ self._pose_contraction"),
    ]),
    ("dac_root_sign_inverted", "root sign -1 when o^T b_bar >= 0, +1 otherwise", [
        (LAWS, "sign = 1.0 if float(ONES @ b_bar) >= 0.0 else -1.0",
         "sign = -1.0 if float(ONES @ b_bar) >= 0.0 else 1.0"),
    ]),
    ("dac_root_sign_numpy", "root sign = numpy's sign(o^T b_bar) (0 when b_bar = 0)", [
        (LAWS, "sign = 1.0 if float(ONES @ b_bar) >= 0.0 else -1.0",
         "sign = float(np.sign(ONES @ b_bar))"),
    ]),
    ("dac_ones_norm_1", "|o|^2 = 1 instead of 6 in the root (32)", [
        (LAWS, "np.sqrt(discriminant / 6.0)", "np.sqrt(discriminant / 1.0)"),
    ]),
    ("dac_vertex_h_not_h2", "tau2_bar = -b_bar / (2h) instead of / (2h^2)", [
        (LAWS, "vertex = -b_bar / (2.0 * h2)", "vertex = -b_bar / (2.0 * self.gains.h_s)"),
    ]),
    ("dac_root_h_not_h2", "root shift sqrt(disc/6) / (2h) instead of / (2h^2)", [
        (LAWS, "np.sqrt(discriminant / 6.0) / (2.0 * h2)",
         "np.sqrt(discriminant / 6.0) / (2.0 * self.gains.h_s)"),
    ]),
    ("dac_discriminant_4h", "discriminant b^T b - 4h c instead of - 4h^2 c", [
        (LAWS, "float(b_bar @ b_bar) - 4.0 * h2 * c_bar",
         "float(b_bar @ b_bar) - 4.0 * self.gains.h_s * c_bar"),
    ]),
    ("dac_zero_rule_ignored", "b_bar = 0 rule ignored (rounding residue kept)", [
        (LAWS, "if np.linalg.norm(contraction) < ZERO_CONTRACTION_NORM:",
         "if np.linalg.norm(contraction) < 0.0:"),
    ]),
    ("dac_vertex_rule_ignored", "tau2_rule 'vertex' takes the paper's rule", [
        (LAWS, 'if self.gains.tau2_rule == "vertex":\n            return vertex, "vertex"',
         'if self.gains.tau2_rule == "never":\n            return vertex, "vertex"'),
    ]),
    ("dac_tau2_without_M_lower", "tau2 = tau2_bar instead of M_lower tau2_bar", [
        (LAWS, "tau2 = g.M_lower @ tau2_bar  # eq. (31)", "tau2 = tau2_bar  # eq. (31)"),
    ]),
    # --- DAC, tau1 (23) --------------------------------------------------------------------
    ("dac_tau1_K_v_sign", "tau1 = +K_v nu~ ...", [
        (LAWS, "tau1 = -g.K_v @ err.nu_err - self._M_lower_over_h",
         "tau1 = g.K_v @ err.nu_err - self._M_lower_over_h"),
    ]),
    ("dac_tau1_v_ref_sign", "tau1 = ... + (M_lower/h)(v_ref,n - v_ref,n+1) ...", [
        (LAWS, "- self._M_lower_over_h @ (err.v_ref - err.v_ref_next) - r_hat",
         "+ self._M_lower_over_h @ (err.v_ref - err.v_ref_next) - r_hat"),
    ]),
    ("dac_tau1_r_hat_sign", "tau1 = ... + r_hat", [
        (LAWS, "(err.v_ref - err.v_ref_next) - r_hat", "(err.v_ref - err.v_ref_next) + r_hat"),
    ]),
    # --- DAC, adaptive law (33)-(34) -------------------------------------------------------
    ("dac_e_without_contraction", "e without (I - h M_lower^-1 K_v) nu~", [
        (LAWS, "return (self._velocity_contraction @ nu_err\n                + ",
         "return (0.0 * nu_err\n                + "),
    ]),
    ("dac_p_bar_tau_n", "p_bar with tau_n instead of tau_(n-1) (the paper's misprint)", [
        (LAWS, "p_bar = g.M_lower @ (nu_m - nu_prev) / h - tau_prev",
         "p_bar = g.M_lower @ (nu_m - nu_prev) / h - tau"),
    ]),
    ("dac_p_bar_without_M_lower", "p_bar = (nu_n - nu_n-1)/h - tau_(n-1), M_lower lost", [
        (LAWS, "p_bar = g.M_lower @ (nu_m - nu_prev) / h - tau_prev",
         "p_bar = (nu_m - nu_prev) / h - tau_prev"),
    ]),
    ("dac_e_r_hat_sign", "e with p_bar + r_hat instead of p_bar - r_hat", [
        (LAWS, "+ self._h_M_lower_inv @ (tau2 + p_bar - r_hat))",
         "+ self._h_M_lower_inv @ (tau2 + p_bar + r_hat))"),
    ]),
    ("dac_e_without_tau2", "e without h M_lower^-1 tau2", [
        (LAWS, "+ self._h_M_lower_inv @ (tau2 + p_bar - r_hat))",
         "+ self._h_M_lower_inv @ (p_bar - r_hat))"),
    ]),
    ("dac_gradient_no_factor_2", "gradient h M_lower^-1 e x^T (factor 2 lost)", [
        (LAWS, "self._gradient_of_e = 2.0 * h * self._M_lower_inv",
         "self._gradient_of_e = h * self._M_lower_inv"),
    ]),
    ("dac_gradient_without_M_lower_inv", "gradient 2h e x^T (M_lower^-1 lost)", [
        (LAWS, "self._gradient_of_e = 2.0 * h * self._M_lower_inv",
         "self._gradient_of_e = 2.0 * h * np.eye(6)"),
    ]),
    ("dac_update_sign", "U <- U + Gamma grad (ascent)", [
        (LAWS, "self._adapt(phi_gradient(self._gradient_of_e @ e, x), 1.0, err.nu_err)",
         "self._adapt(phi_gradient(self._gradient_of_e @ e, x), -1.0, err.nu_err)"),
    ]),
    ("dac_gradient_block_swap_g1_g2", "DAC gradient of U_14 with g2 and of U_15 with g1", [
        (LAWS, "self._adapt(phi_gradient(self._gradient_of_e @ e, x), 1.0, err.nu_err)",
         "self._adapt(phi_gradient(self._gradient_of_e @ e, x[[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, "
         "10, 11, 12, 14, 13]]), 1.0, err.nu_err)"),
    ]),
    ("dac_update_at_n0", "DAC adapts at n = 0 (with nu_m,-1 = nu_m,0 and tau_-1 = 0)", [
        (LAWS, "adapted = self._previous is not None  # no nu_m,-1 and tau_-1 at n = 0\n"
               "        if adapted:\n            nu_prev, tau_prev = self._previous",
         "adapted = True\n        if adapted:\n            nu_prev, tau_prev = "
         "self._previous or (nu_m, np.zeros(6))"),
    ]),
    ("dac_applied_tau_ignored", "set_applied_tau does not replace tau_(n-1)", [
        (LAWS, "self._previous = (self._previous[0], np.array(applied_tau, dtype=float))",
         "self._previous = (self._previous[0], self._previous[1])"),
    ]),
    ("dac_delta_Q_b_bar_sign", "delta_Q_pred with -b_bar^T tau2_bar", [
        (LAWS, "delta_Q = (h * h * tau2_bar @ tau2_bar + b_bar @ tau2_bar + c_bar",
         "delta_Q = (h * h * tau2_bar @ tau2_bar - b_bar @ tau2_bar + c_bar"),
    ]),
    ("dac_delta_Q_no_nu_decay", "delta_Q_pred without nu~^T (A_v^T A_v - I) nu~", [
        (LAWS, "+ err.eta_err @ self._eta_decay @ err.eta_err\n"
               "                   + err.nu_err @ self._nu_decay @ err.nu_err)",
         "+ err.eta_err @ self._eta_decay @ err.eta_err)"),
    ]),
    # --- the known structure --------------------------------------------------------------
    ("mask_U1_dropped", "the Coriolis mask S_0 of U_1 dropped (all ones) in the laws", [
        (LAWS, "return np.concatenate([MASKS, np.ones((n_blocks - N_BLOCKS, 6, 6))])",
         "out = np.concatenate([MASKS, np.ones((n_blocks - N_BLOCKS, 6, 6))])\n"
         "    out[0] = 1.0\n    return out"),
    ]),
    ("mask_U5_dropped", "the Coriolis mask S_4 of U_5 dropped (all ones) in the laws", [
        (LAWS, "return np.concatenate([MASKS, np.ones((n_blocks - N_BLOCKS, 6, 6))])",
         "out = np.concatenate([MASKS, np.ones((n_blocks - N_BLOCKS, 6, 6))])\n"
         "    out[4] = 1.0\n    return out"),
    ]),
    # --- DAAC (48)-(52) --------------------------------------------------------------------
    ("daac_d_sign", "d = (v_ref,n - v_ref,n+1)/h (the paper's printed sign)", [
        (LAWS, "d = (err.v_ref_next - err.v_ref) / h", "d = (err.v_ref - err.v_ref_next) / h"),
    ]),
    ("daac_U16_init_zero", "U_16(0) = 0 instead of M_lower", [
        (LAWS, "U[N_BLOCKS] = self.gains.M_lower", "U[N_BLOCKS] = 0.0"),
    ]),
    ("daac_update_from_n1", "DAAC adapts from n = 1 instead of n = 0", [
        (LAWS, "        self._adapt(self.speed_gradient(x, d, err.nu_err), h, err.nu_err)",
         "        if self.last is not None:\n"
         "            self._adapt(self.speed_gradient(x, d, err.nu_err), h, err.nu_err)"),
    ]),
    ("daac_no_J_T_eta_err", "DAAC tau without -J^T eta~", [
        (LAWS, "- g.K_v @ err.nu_err\n               - err.J_n.T @ err.eta_err)",
         "- g.K_v @ err.nu_err)"),
    ]),
    ("daac_J_not_transposed", "DAAC tau with -J eta~ instead of -J^T eta~", [
        (LAWS, "- err.J_n.T @ err.eta_err)", "- err.J_n @ err.eta_err)"),
    ]),
    ("daac_K_v_sign", "DAAC tau with +K_v nu~", [
        (LAWS, "- g.K_v @ err.nu_err\n               - err.J_n.T",
         "+ g.K_v @ err.nu_err\n               - err.J_n.T"),
    ]),
    ("daac_phi_sign", "DAAC tau with -phi(U)", [
        (LAWS, "tau = (phi(self.U[:N_BLOCKS], x) + self.U[N_BLOCKS] @ d",
         "tau = (-phi(self.U[:N_BLOCKS], x) + self.U[N_BLOCKS] @ d"),
    ]),
    ("daac_update_sign", "DAAC U <- U + h Gamma dQ'/dU", [
        (LAWS, "self._adapt(self.speed_gradient(x, d, err.nu_err), h, err.nu_err)",
         "self._adapt(self.speed_gradient(x, d, err.nu_err), -h, err.nu_err)"),
    ]),
    ("daac_update_without_h", "DAAC U <- U - Gamma dQ'/dU (h lost)", [
        (LAWS, "self._adapt(self.speed_gradient(x, d, err.nu_err), h, err.nu_err)",
         "self._adapt(self.speed_gradient(x, d, err.nu_err), 1.0, err.nu_err)"),
    ]),
    ("daac_U16_gradient_transposed", "dQ'/dU_16 = d nu~^T instead of nu~ d^T", [
        (LAWS, "out[N_BLOCKS] = np.outer(nu_err, d)", "out[N_BLOCKS] = np.outer(d, nu_err)"),
    ]),
    ("daac_gradient_block_swap", "DAAC gradient of U_8 with x_9 and of U_9 with x_8", [
        (LAWS, "out[:N_BLOCKS] = phi_gradient(nu_err, x)",
         "out[:N_BLOCKS] = phi_gradient(nu_err, x[[0, 1, 2, 3, 4, 5, 6, 8, 7, 9, 10, 11, "
         "12, 13, 14]])"),
    ]),
    ("daac_Q_without_M_lower", "DAAC Q = 1/2 (eta~^T eta~ + nu~^T nu~), M_lower lost", [
        (LAWS, "err.nu_err @ g.M_lower @ err.nu_err)", "err.nu_err @ err.nu_err)"),
    ]),
    ("daac_delta_Q_without_h", "DAAC delta_Q_pred = -(eta~ K_p eta~ + nu~ K_v nu~), h lost", [
        (LAWS, "delta_Q = -h * float(err.eta_err @ g.K_p", "delta_Q = -float(err.eta_err @ g.K_p"),
    ]),
    # --- tracking errors (19)-(20) and the prediction (10)/(16) ----------------------------
    ("track_K_p_sign_v_ref", "v_ref,n = J^-1 (eta_r_dot + K_p eta~)", [
        (TRACKING, "v_ref = J_n_inv @ (ref_n.eta_r_dot - K_p @ eta_err)",
         "v_ref = J_n_inv @ (ref_n.eta_r_dot + K_p @ eta_err)"),
    ]),
    ("track_K_p_sign_v_ref_next", "v_ref,n+1 = J^-1 (eta_r_dot,n+1 + K_p eta~_n+1)", [
        (TRACKING, "(ref_n1.eta_r_dot - K_p @ eta_err_next)",
         "(ref_n1.eta_r_dot + K_p @ eta_err_next)"),
    ]),
    ("track_v_ref_next_J_measured", "v_ref,n+1 with J at the measured pose, not the predicted", [
        (TRACKING, "v_ref_next = J_inv(eta_pred) @", "v_ref_next = J_n_inv @"),
    ]),
    ("track_v_ref_next_rate_t_n", "v_ref,n+1 with eta_r_dot at t_n", [
        (TRACKING, "(ref_n1.eta_r_dot - K_p @ eta_err_next)",
         "(ref_n.eta_r_dot - K_p @ eta_err_next)"),
    ]),
    ("track_eta_err_next_ref_t_n", "eta~_(n+1) against eta_r at t_n", [
        (TRACKING, "eta_err_next = pose_error(eta_pred, ref_n1.eta_r)",
         "eta_err_next = pose_error(eta_pred, ref_n.eta_r)"),
    ]),
    ("track_eta_pred_without_h", "Euler prediction eta_m + J nu_m (h lost)", [
        (TRACKING, "eta_pred = eta_m + h_s * (J_n @ nu_m)", "eta_pred = eta_m + (J_n @ nu_m)"),
    ]),
    ("track_eta_pred_nu_err", "Euler prediction with nu~ instead of nu_m", [
        (TRACKING, "eta_pred = eta_m + h_s * (J_n @ nu_m)",
         "eta_pred = eta_m + h_s * (J_n @ nu_err)"),
    ]),
    ("track_a_eta_r_n", "a with eta_r,n in place of eta_r,n+1 (the reference step lost)", [
        (TRACKING, "- pose_error(ref_n1.eta_r, ref_n.eta_r)",
         "- pose_error(ref_n.eta_r, ref_n.eta_r)"),
    ]),
    ("track_a_rate_t_n1", "a with eta_r_dot,n+1 instead of eta_r_dot,n", [
        (TRACKING, "a = h_s * (J_n @ nu_err + ref_n.eta_r_dot)",
         "a = h_s * (J_n @ nu_err + ref_n1.eta_r_dot)"),
    ]),
    ("track_a_step_sign", "a with + (eta_r,n+1 - eta_r,n)", [
        (TRACKING, "- pose_error(ref_n1.eta_r, ref_n.eta_r)",
         "+ pose_error(ref_n1.eta_r, ref_n.eta_r)"),
    ]),
]
