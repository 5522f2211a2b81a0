"""Oracle tests of the tracking errors (19)-(20) and their one-step prediction (10)/(16).

The expected values come from test_oracle_common (the formulas written again) and from the
discrete Euler model eta_(n+1) = eta_n + h J_n nu_n, on which the prediction must be exact.
"""
import numpy as np

from rov_adaptive_control.control.tracking import tracking_errors
from test_oracle_common import (H, J_o, M_LOWER, errors_o, euler_plant_step, gains_args,
                                pose_err_o, random_refs, random_state, reference)

FIELDS = ("eta_err", "nu_err", "v_ref", "J_n", "eta_err_next", "v_ref_next", "a")


def test_every_field_matches_the_closed_forms_at_large_rates():
    """Body rates of 1 rad/s turn the predicted pose by ~0.05 rad, so J(eta_pred) differs
    from J_n by a few percent: v_ref,n+1 must use the predicted pose and the reference at
    t_(n+1)."""
    rng = np.random.default_rng(10)
    for K_p in (gains_args()[0], np.diag([3.0, 7.0, 11.0, 13.0, 17.0, 19.0])):
        for _ in range(20):
            eta, nu = random_state(rng)
            ref_n, ref_n1 = random_refs(rng, eta)
            got = tracking_errors(eta, nu, ref_n, ref_n1, K_p, H)
            want = errors_o(eta, nu, ref_n, ref_n1, K_p, H)
            for name in FIELDS:
                np.testing.assert_allclose(getattr(got, name), getattr(want, name),
                                           rtol=1e-11, atol=1e-12, err_msg=name)


def test_prediction_is_exact_on_the_euler_model():
    """eta~_(n+1) and v_ref,n+1 equal the values of the Euler plant's next state (not of the
    measured pose), with the reference at t_(n+1)."""
    rng = np.random.default_rng(11)
    K_p, _ = gains_args()
    for _ in range(10):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        got = tracking_errors(eta, nu, ref_n, ref_n1, K_p, H)
        eta1, _ = euler_plant_step(eta, nu, np.zeros(6), np.zeros(6), M_LOWER, H)
        eta_err1 = pose_err_o(eta1, ref_n1.eta_r)
        np.testing.assert_allclose(got.eta_err_next, eta_err1, atol=1e-12)
        v_ref1 = np.linalg.solve(J_o(eta1), ref_n1.eta_r_dot - K_p @ eta_err1)
        np.testing.assert_allclose(got.v_ref_next, v_ref1, rtol=1e-11, atol=1e-12)
        # and the recursion the DAC's c_bar rests on
        np.testing.assert_allclose(eta_err1, (np.eye(6) - H * K_p) @ got.eta_err + got.a,
                                   atol=1e-12)


def test_which_reference_sample_each_term_reads():
    """v_ref,n reads only ref_n; v_ref,n+1 and eta~_(n+1) only ref_n1; a reads eta_r_dot,n
    and both poses. Checked by moving one reference field at a time (linear in each)."""
    rng = np.random.default_rng(12)
    K_p, _ = gains_args()
    eta, nu = random_state(rng)
    ref_n, ref_n1 = random_refs(rng, eta)
    base = tracking_errors(eta, nu, ref_n, ref_n1, K_p, H)
    J_n_inv = np.linalg.inv(J_o(eta))
    J_pred_inv = np.linalg.inv(J_o(eta + H * J_o(eta) @ nu))
    delta = np.array([0.1, -0.2, 0.3, 0.01, -0.02, 0.03])

    moved = tracking_errors(eta, nu, reference(ref_n.eta_r, ref_n.eta_r_dot + delta), ref_n1,
                            K_p, H)
    np.testing.assert_allclose(moved.v_ref - base.v_ref, J_n_inv @ delta, atol=1e-12)
    np.testing.assert_allclose(moved.v_ref_next, base.v_ref_next, atol=1e-14)
    np.testing.assert_allclose(moved.a - base.a, H * delta - H * J_o(eta) @ J_n_inv @ delta,
                               atol=1e-12)

    moved = tracking_errors(eta, nu, ref_n, reference(ref_n1.eta_r, ref_n1.eta_r_dot + delta),
                            K_p, H)
    np.testing.assert_allclose(moved.v_ref_next - base.v_ref_next, J_pred_inv @ delta,
                               atol=1e-12)
    np.testing.assert_allclose(moved.v_ref, base.v_ref, atol=1e-14)
    np.testing.assert_allclose(moved.a, base.a, atol=1e-14)

    moved = tracking_errors(eta, nu, ref_n, reference(ref_n1.eta_r + delta, ref_n1.eta_r_dot),
                            K_p, H)
    np.testing.assert_allclose(moved.eta_err_next - base.eta_err_next, -delta, atol=1e-12)
    np.testing.assert_allclose(moved.v_ref_next - base.v_ref_next, J_pred_inv @ K_p @ delta,
                               atol=1e-12)
    np.testing.assert_allclose(moved.a - base.a, -delta, atol=1e-12)

    moved = tracking_errors(eta, nu, reference(ref_n.eta_r + delta, ref_n.eta_r_dot), ref_n1,
                            K_p, H)
    np.testing.assert_allclose(moved.eta_err - base.eta_err, -delta, atol=1e-12)
    # v_ref = J^-1 (eta_r_dot - K_p eta~): moving eta_r forward raises v_ref along K_p delta
    np.testing.assert_allclose(moved.v_ref - base.v_ref, J_n_inv @ K_p @ delta, atol=1e-12)
    np.testing.assert_allclose(moved.eta_err_next, base.eta_err_next, atol=1e-14)
    np.testing.assert_allclose(moved.a - base.a, (np.eye(6) - H * K_p) @ delta, atol=1e-12)


def test_angle_errors_wrap_and_a_uses_the_wrapped_reference_step():
    K_p, _ = gains_args()
    eta = np.array([0, 0, 0, 0.0, 0.0, np.pi - 0.01])
    ref_n = reference([0, 0, 0, 0, 0, -np.pi + 0.01], np.zeros(6))
    ref_n1 = reference([0, 0, 0, 0, 0, np.pi - 0.02], np.zeros(6))
    got = tracking_errors(eta, np.zeros(6), ref_n, ref_n1, K_p, H)
    np.testing.assert_allclose(got.eta_err[5], -0.02, atol=1e-12)
    np.testing.assert_allclose(got.eta_err_next[5], 0.01, atol=1e-12)
    # a = h (J nu~ + eta_r_dot) + wrap(eta_r,n - eta_r,n+1), with nu~ = J^-1 K_p eta~ here
    np.testing.assert_allclose(got.a[5], 0.03 + H * K_p[5, 5] * (-0.02), atol=1e-12)
