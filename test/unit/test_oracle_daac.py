"""Oracle tests of DAAC (Design II), eqs. (48)-(52) as our reading corrects them.

Expected values come from test_oracle_common (the equations written again) and from finite
differences of the realised Q' of the continuous plant with respect to U. Gains: K_p = 0.5/h,
K_v = 10 M_lower, Gamma in the hundreds (U_16 slower, as a faster one destabilises the short
closed-loop run).
"""
import numpy as np
import pytest

from rov_adaptive_control.control.gains import DAAC_BLOCKS, make_gains
from rov_adaptive_control.control.laws import DAAC, make_law
from test_oracle_common import (H, M_LOWER, N_REG, OracleDAAC, J_inv_o, J_o, errors_o,
                                gains_args, masks_o, moving_reference, phi_o,
                                random_gamma, random_masked_blocks, random_refs, random_state,
                                reference, rk4_vehicle_step)
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.vehicle import VehicleParams

K_P, K_V = gains_args()
N_DAAC = N_REG + 1


def daac(Gamma=300.0, U0=None, K_p=K_P, K_v=K_V):
    return DAAC(make_gains(H, K_p, K_v, M_LOWER, Gamma, DAAC_BLOCKS), U0=U0)


def assert_close(got, want, rtol=1e-10, atol=1e-10, msg=""):
    np.testing.assert_allclose(got, want, rtol=rtol, atol=atol * (1 + np.abs(want).max()),
                               err_msg=msg)


def random_U(rng):
    U = random_masked_blocks(rng, N_DAAC, 10.0)
    U[N_REG] = M_LOWER + rng.normal(size=(6, 6)) * 5.0
    return U


def test_initial_estimates_are_zero_and_U16_is_M_lower():
    law = make_law("DAAC", make_gains(H, K_P, K_V, M_LOWER, 1.0, DAAC_BLOCKS))
    assert law.U.shape == (N_DAAC, 6, 6)
    np.testing.assert_array_equal(law.U[:N_REG], 0.0)
    np.testing.assert_array_equal(law.U[N_REG], M_LOWER)
    law.step(0.0, *random_state(np.random.default_rng(0)),
             *random_refs(np.random.default_rng(1), np.zeros(6)))
    law.reset()
    np.testing.assert_array_equal(law.U[N_REG], M_LOWER)


def test_tau_Q_and_delta_Q_match_the_closed_forms():
    """tau (48) = phi(U) + U_16 d - K_v nu~ - J_n^T eta~, d = (v_ref,n+1 - v_ref,n)/h."""
    rng = np.random.default_rng(30)
    for i in range(30):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        U0 = None if i < 5 else random_U(rng)
        law = daac(U0=U0)
        oracle = OracleDAAC(K_P, K_V, M_LOWER, H, 300.0, U0=U0)
        tau = law.step(0.0, eta, nu, ref_n, ref_n1)
        want = oracle.step(eta, nu, ref_n, ref_n1)
        # every term of (48) is far above the tolerance here
        assert np.linalg.norm(want.err.J_n.T @ want.err.eta_err) > 1e-5 * np.linalg.norm(tau)
        assert np.linalg.norm(M_LOWER @ want.d) > 0.05 * np.linalg.norm(tau)
        assert_close(tau, want.tau)
        assert law.last.Q == pytest.approx(want.Q, rel=1e-12)
        assert law.last.delta_Q_pred == pytest.approx(want.delta_Q, rel=1e-12)
        assert law.last.tau2_branch == "none" and law.last.adapted
        assert_close(law.last.eta_err, want.err.eta_err)
        assert_close(law.last.nu_err, want.err.nu_err)


def test_d_is_the_forward_difference_of_v_ref_at_the_predicted_pose():
    """With U = 0 except U_16 = I, tau + K_v nu~ + J^T eta~ is d itself."""
    rng = np.random.default_rng(31)
    U0 = np.zeros((N_DAAC, 6, 6))
    U0[N_REG] = np.eye(6)
    for _ in range(10):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        tau = daac(U0=U0).step(0.0, eta, nu, ref_n, ref_n1)
        err = errors_o(eta, nu, ref_n, ref_n1, K_P, H)
        d = tau + K_V @ err.nu_err + J_o(eta).T @ err.eta_err
        eta_pred = eta + H * J_o(eta) @ nu
        eta_err1 = eta_pred - ref_n1.eta_r
        v_ref1 = J_inv_o(eta_pred) @ (ref_n1.eta_r_dot - K_P @ eta_err1)
        v_ref0 = J_inv_o(eta) @ (ref_n.eta_r_dot - K_P @ err.eta_err)
        assert_close(d, (v_ref1 - v_ref0) / H, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("gamma_kind", ["scalars", "matrices"])
def test_update_from_n0_is_minus_h_gamma_times_the_fd_gradient_of_the_realised_Q_dot(gamma_kind):
    """Q' = eta~^T eta~' + nu~^T M (nu' - v_ref') on the plant M nu' = p + tau(U): only
    nu~^T tau(U) depends on U. The update at n = 0 must be U - h Gamma dQ'/dU, the gradient by
    finite differences of nu~^T tau(U) (tau from the law, nu~ from the oracle)."""
    rng = np.random.default_rng(32)
    Gamma, Gamma_m = random_gamma(rng, gamma_kind, N_DAAC)
    eta, nu = random_state(rng)
    ref_n, ref_n1 = random_refs(rng, eta)
    U0 = random_U(rng)
    law = daac(Gamma=Gamma, U0=U0)
    law.step(0.0, eta, nu, ref_n, ref_n1)

    nu_err = errors_o(eta, nu, ref_n, ref_n1, K_P, H).nu_err

    def q_dot_part(U):
        return nu_err @ daac(Gamma=Gamma, U0=U).step(0.0, eta, nu, ref_n, ref_n1)

    base = q_dot_part(U0)
    grad = np.zeros_like(U0)
    for index in np.ndindex(U0.shape):
        moved = U0.copy()
        moved[index] += 1.0  # tau is affine in U
        grad[index] = q_dot_part(moved) - base
    masks = masks_o(N_DAAC)
    assert np.all(np.abs(grad[masks == 0]) < 1e-9)
    want = (U0 - H * np.einsum("kij,kjl->kil", Gamma_m, grad * masks)) * masks
    assert_close(law.U, want, rtol=1e-6, atol=1e-7)
    assert np.abs(law.U[N_REG] - U0[N_REG]).max() > 1.0  # U_16 really adapts


def test_every_sample_adapts_including_n0_and_the_structure_is_kept():
    rng = np.random.default_rng(33)
    U0 = rng.normal(size=(N_DAAC, 6, 6)) * 3  # entries off the known structure as well
    law, oracle = daac(U0=U0), OracleDAAC(K_P, K_V, M_LOWER, H, 300.0, U0=U0)
    eta, nu = random_state(rng)
    for n in range(4):
        ref_n, ref_n1 = random_refs(rng, eta)
        tau = law.step(n * H, eta, nu, ref_n, ref_n1)
        want = oracle.step(eta, nu, ref_n, ref_n1)
        assert law.last.adapted
        assert_close(tau, want.tau)
        assert_close(law.U, want.U)
        assert_close(law.last.U_norms, want.U_norms)
        for k in range(6):
            assert np.all(law.U[k][masks_o()[k] == 0] == 0.0)
        eta, nu = eta + rng.normal(size=6) * 0.02, nu + rng.normal(size=6) * 0.1


def test_closed_loop_with_strong_adaptation_follows_the_oracle_for_50_samples():
    Gamma = np.array([100.0] * N_REG + [3.0])
    body = RigidBody.from_params(VehicleParams())
    law = daac(Gamma=Gamma)
    runs = {}
    for name, oracle in (("adaptive", OracleDAAC(K_P, K_V, M_LOWER, H, Gamma)),
                         ("frozen", OracleDAAC(K_P, K_V, M_LOWER, H, 0.0))):
        r0 = moving_reference(0.0)
        eta = r0.eta_r + 0.1 * np.array([0.5, -0.4, 0.3, 0.05, -0.05, 0.1])
        nu = J_inv_o(r0.eta_r) @ r0.eta_r_dot
        norms = []
        for n in range(50):
            ref_n, ref_n1 = moving_reference(n * H), moving_reference((n + 1) * H)
            want = oracle.step(eta, nu, ref_n, ref_n1)
            tau = want.tau
            if name == "adaptive":
                tau = law.step(n * H, eta, nu, ref_n, ref_n1)
                msg = f"sample {n}"
                assert_close(tau, want.tau, rtol=1e-9, atol=1e-9, msg=msg)
                assert_close(law.U, want.U, rtol=1e-9, atol=1e-9, msg=msg)
                assert law.last.Q == pytest.approx(want.Q, rel=1e-9)
                assert law.last.delta_Q_pred == pytest.approx(want.delta_Q, rel=1e-9)
                assert_close(law.last.U_norms, want.U_norms, rtol=1e-9, atol=1e-9, msg=msg)
            norms.append(np.linalg.norm(want.err.nu_err))
            eta, nu = rk4_vehicle_step(body, eta, nu, tau, H)
        runs[name] = np.array(norms)
    rms = {k: np.sqrt(np.mean(v[10:] ** 2)) for k, v in runs.items()}
    assert rms["frozen"] > 3.0 * rms["adaptive"]  # adaptation matters in this run
    assert np.abs(law.U[N_REG] - M_LOWER).max() > 0.05


def test_oracle_phi_is_what_daac_cancels():
    """With K_v = 0, eta~ = 0 and U_16 = 0, tau is phi(U) alone."""
    rng = np.random.default_rng(34)
    U0 = random_U(rng)
    U0[N_REG] = 0.0
    eta, nu = random_state(rng)
    ref = reference(eta, random_refs(rng, eta)[0].eta_r_dot)
    tau = daac(U0=U0, K_v=np.zeros((6, 6))).step(0.0, eta, nu, ref, ref)
    assert_close(tau, phi_o(U0, eta, nu))
