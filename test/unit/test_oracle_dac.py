"""Oracle tests of DAC (Design I) at gains where every term of the law is active.

K_p = 0.5/h (so I - h K_p = I/2 and c_bar's cross term counts), K_v = 10 M_lower = 0.5
M_lower/h (so I - h M_lower^-1 K_v = I/2: b_bar != 0 and the root (32) runs), Gamma in the
hundreds where adaptation changes the errors severalfold. Expected values come from
test_oracle_common (the equations written again), from the discrete Euler plant the law was
derived on, and from finite differences of that plant's realised next-step error.
"""
import numpy as np
import pytest

from rov_adaptive_control.control.gains import DAC_BLOCKS, make_gains
from rov_adaptive_control.control.laws import DAC
from rov_adaptive_control.model.regressor import MASKS
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.vehicle import VehicleParams
from test_oracle_common import (H, M_LOWER, M_LOWER_DIAG, N_REG, OracleDAC, J_inv_o,
                                coriolis_structures_o, dac_tau_o, errors_o, euler_plant_step,
                                gains_args, masks_o, moving_reference, phi_o, pose_err_o,
                                random_gamma, random_masked_blocks, random_refs, random_state,
                                reference, rk4_vehicle_step, vehicle_blocks)

K_P, K_V = gains_args()


def dac(K_p=K_P, K_v=K_V, Gamma=300.0, U0=None, rule="paper", enforce=False):
    gains = make_gains(H, K_p, K_v, M_LOWER, Gamma, DAC_BLOCKS, rule)
    return DAC(gains, U0=U0, enforce_sampling_conditions=enforce)


def assert_close(got, want, rtol=1e-10, atol=1e-10, msg=""):
    np.testing.assert_allclose(got, want, rtol=rtol, atol=atol * (1 + np.abs(want).max()),
                               err_msg=msg)


# ---------------------------------------------------------------- the known structure S_i

def test_masks_are_the_S_e_i_blocks_and_the_others_full():
    assert MASKS.shape == (N_REG, 6, 6)
    np.testing.assert_array_equal(MASKS[:6], coriolis_structures_o())
    assert [int(m.sum()) for m in MASKS[:6]] == [4, 4, 4, 2, 2, 2]
    np.testing.assert_array_equal(MASKS[6:], 1.0)


def test_adaptation_keeps_every_block_on_its_known_structure():
    """U0 with every entry nonzero: the norms and the adapted U are those of the masked U."""
    rng = np.random.default_rng(20)
    U0 = rng.normal(size=(N_REG, 6, 6))
    law, oracle = dac(U0=U0), OracleDAC(K_P, K_V, M_LOWER, H, 300.0, U0=U0)
    eta, nu = random_state(rng)
    for n in range(3):
        ref_n, ref_n1 = random_refs(rng, eta)
        tau = law.step(n * H, eta, nu, ref_n, ref_n1)
        want = oracle.step(eta, nu, ref_n, ref_n1)
        assert_close(tau, want.tau)
        assert_close(law.last.U_norms, want.U_norms, msg=f"U_norms at n = {n}")
        if n == 0:
            np.testing.assert_array_equal(law.U, U0)  # no update at n = 0
        else:
            for k in range(6):
                assert np.all(law.U[k][masks_o()[k] == 0] == 0.0), f"U_{k + 1} off S_{k}"
            assert_close(law.U, want.U)
        eta, nu = eta + rng.normal(size=6) * 0.02, nu + rng.normal(size=6) * 0.1


# ---------------------------------------------------------------- tau_n, eqs. (22)-(32)

def test_tau_and_Q_match_the_closed_forms_on_the_root_branch():
    rng = np.random.default_rng(21)
    branches = []
    for _ in range(40):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        U0 = random_masked_blocks(rng, N_REG, 20.0)
        law = dac(U0=U0)
        tau = law.step(0.0, eta, nu, ref_n, ref_n1)
        want = dac_tau_o(U0, eta, nu, ref_n, ref_n1, K_P, K_V, M_LOWER, H)
        assert law.last.tau2_branch == want.branch
        branches.append(want.branch)
        # every term is large here: tau2 is not negligible against tau1
        assert np.linalg.norm(want.tau2) > 0.05 * np.linalg.norm(want.tau1)
        assert_close(tau, want.tau)
        assert law.last.Q == pytest.approx(want.Q, rel=1e-12)
        assert law.last.delta_Q_pred == pytest.approx(want.delta_Q, rel=1e-9, abs=1e-9)
        assert_close(law.last.eta_err, want.err.eta_err)
        assert_close(law.last.nu_err, want.err.nu_err)
    assert branches.count("root") >= 30


def test_tau_on_the_real_part_branch_and_with_the_vertex_rule():
    """A reference that steps by ~3 m between t_n and t_(n+1) makes c_bar large: (32) has no
    real root and tau2_bar = -b_bar / (2 h^2)."""
    rng = np.random.default_rng(22)
    for rule in ("paper", "vertex"):
        for _ in range(10):
            eta, nu = random_state(rng)
            ref_n, ref_n1 = random_refs(rng, eta)
            # place eta_r,n+1 so that a = A_p eta~ + 3 sign(A_p eta~): c_bar >> |b_bar|^2/4h^2
            err = errors_o(eta, nu, ref_n, ref_n1, K_P, H)
            A_p_err = (np.eye(6) - H * K_P) @ err.eta_err
            a_wanted = A_p_err + 3.0 * np.sign(A_p_err) * [1, 1, 1, 0.1, 0.1, 0.1]
            ref_n1 = reference(ref_n1.eta_r + err.a - a_wanted, ref_n1.eta_r_dot)
            law = dac(rule=rule)
            tau = law.step(0.0, eta, nu, ref_n, ref_n1)
            want = dac_tau_o(law.U, eta, nu, ref_n, ref_n1, K_P, K_V, M_LOWER, H, rule)
            assert want.branch == ("vertex" if rule == "vertex" else "real_part")
            assert law.last.tau2_branch == want.branch
            assert_close(tau, want.tau)
            assert law.last.delta_Q_pred == pytest.approx(want.delta_Q, rel=1e-9)


def test_root_is_the_minimum_norm_one_with_the_sign_of_o_dot_b_bar():
    rng = np.random.default_rng(23)
    signs = set()
    for _ in range(40):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        law = dac()
        tau = law.step(0.0, eta, nu, ref_n, ref_n1)
        want = dac_tau_o(law.U, eta, nu, ref_n, ref_n1, K_P, K_V, M_LOWER, H)
        if want.branch != "root":
            continue
        tau2_bar = np.linalg.solve(M_LOWER, tau - want.tau1)  # tau2 = M_lower tau2_bar
        vertex = -want.b_bar / (2 * H * H)
        shift = tau2_bar - vertex  # s * sqrt(disc / 6) / (2 h^2) * ones
        assert np.ptp(shift) < 1e-6 * (1 + abs(shift[0]))
        assert np.sign(shift[0]) == (1.0 if want.b_bar.sum() >= 0 else -1.0)
        signs.add(np.sign(shift[0]))
        # the root solves h^2 |t|^2 + b_bar^T t + c_bar = 0 (eq. (30) = 0) ...
        quad = H * H * tau2_bar @ tau2_bar + want.b_bar @ tau2_bar + want.c_bar
        assert abs(quad) < 1e-6 * (1 + want.b_bar @ want.b_bar / H ** 2)
        # ... and is the shorter of the two roots
        assert np.linalg.norm(tau2_bar) <= np.linalg.norm(vertex - shift) + 1e-9
    assert signs == {1.0, -1.0}


def test_b_bar_zero_root_takes_the_plus_sign():
    """K_v = M_lower/h: b_bar = 0, o^T b_bar = 0 and the sign is +1 (never numpy's sign(0) =
    0). eta_r,n+1 is placed so that a = -(I - h K_p) eta~, which makes c_bar < 0: the root
    branch runs with tau2_bar = +sqrt(-4 h^2 c_bar / 6) / (2 h^2) in every component."""
    rng = np.random.default_rng(24)
    K_v = M_LOWER / H
    A_p = np.eye(6) - H * K_P
    for _ in range(10):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        err = errors_o(eta, nu, ref_n, ref_n1, K_P, H)
        ref_n1 = reference(ref_n1.eta_r + err.a + A_p @ err.eta_err, ref_n1.eta_r_dot)
        want = dac_tau_o(np.zeros((N_REG, 6, 6)), eta, nu, ref_n, ref_n1, K_P, K_v, M_LOWER, H)
        assert want.c_bar < 0 and np.all(want.b_bar == 0.0) and want.branch == "root"
        law = dac(K_v=K_v)
        tau = law.step(0.0, eta, nu, ref_n, ref_n1)
        assert law.last.tau2_branch == "root"
        tau2_bar = np.linalg.solve(M_LOWER, tau - want.tau1)
        expected = np.sqrt(-4 * H * H * want.c_bar / 6) / (2 * H * H)
        assert expected > 1.0
        assert_close(tau2_bar, np.full(6, expected), rtol=1e-8, atol=1e-8)


def test_b_bar_is_exactly_zero_when_the_contraction_rounds_to_zero():
    """At K_v = M_lower/h, I - h M_lower^-1 K_v is 0 up to rounding (norm ~4e-16): the law
    must take it as exactly 0. Visible in an exact zero: with U = 0, p_bar = 0 (same velocity,
    applied tau_(n-1) = 0) and tau2 = 0, e = 0 and U stays exactly 0. Without the rule, the
    rounding residue gives b_bar ~ 1e-17, tau2 != 0, e != 0 and U moves."""
    rng = np.random.default_rng(25)
    for K_v, K_p, stays_zero in ((M_LOWER / H, np.eye(6) / H, True),
                                 ((1 + 1e-14) * M_LOWER / H, np.eye(6) / H, True),
                                 ((1 + 1e-9) * M_LOWER / H, np.eye(6) / H, False)):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        law = dac(K_p=K_p, K_v=K_v, Gamma=1000.0, enforce=True)
        law.step(0.0, eta, nu, ref_n, ref_n1)
        law.set_applied_tau(np.zeros(6))
        law.step(H, eta, nu, ref_n, ref_n1)
        assert law.last.adapted
        assert (np.count_nonzero(law.U) == 0) == stays_zero, (K_v[0, 0], np.abs(law.U).max())


# ---------------------------------------------------------------- the predicted change of Q (25)

def exact_euler_case(rng):
    """A state, references and U* of the Euler plant with M = M_lower (exact cancellation)."""
    eta, nu = random_state(rng)
    ref_n, ref_n1 = random_refs(rng, eta)
    return eta, nu, ref_n, ref_n1, vehicle_blocks(M_LOWER_DIAG)


def realised_Q(eta1, nu1, ref_n1, K_p):
    """Q (17) at t_(n+1) of the plant state, with the reference at t_(n+1)."""
    zero_ref = reference(ref_n1.eta_r, ref_n1.eta_r_dot)
    err = errors_o(eta1, nu1, zero_ref, zero_ref, K_p, H)
    return err.eta_err @ err.eta_err + err.nu_err @ err.nu_err


@pytest.mark.parametrize("K_p", [K_P, np.diag([4.0, 8.0, 12.0, 16.0, 6.0, 14.0])])
def test_predicted_delta_Q_is_the_realised_change_on_the_euler_plant(K_p):
    rng = np.random.default_rng(26)
    roots = 0
    for _ in range(20):
        eta, nu, ref_n, ref_n1, U_star = exact_euler_case(rng)
        law = dac(K_p=K_p, U0=U_star)
        tau = law.step(0.0, eta, nu, ref_n, ref_n1)
        p = -phi_o(U_star, eta, nu)
        eta1, nu1 = euler_plant_step(eta, nu, tau, p, M_LOWER, H)
        err = errors_o(eta, nu, ref_n, ref_n1, K_p, H)
        Q0 = err.eta_err @ err.eta_err + err.nu_err @ err.nu_err
        Q1 = realised_Q(eta1, nu1, ref_n1, K_p)
        assert law.last.Q == pytest.approx(Q0, rel=1e-12)
        assert law.last.delta_Q_pred == pytest.approx(Q1 - Q0, rel=1e-8, abs=1e-8 * Q0)
        if law.last.tau2_branch == "root":
            roots += 1
            # the root zeroes (30): only the decay of both contractions is left
            A_p, A_v = np.eye(6) - H * K_p, np.eye(6) - H * np.linalg.solve(M_LOWER, K_V)
            decayed = (np.sum((A_p @ err.eta_err) ** 2) + np.sum((A_v @ err.nu_err) ** 2))
            assert Q1 == pytest.approx(decayed, rel=1e-8, abs=1e-10)
    assert roots >= 10


# ---------------------------------------------------------------- the update (33)-(34)

def next_velocity_error(law_U, eta1, nu1, ref1, ref2, p_c, eta2):
    """nu~_2 of the Euler plant (M = M_lower, constant p_c) when tau_1 is computed from
    law_U; the reference at t_2 and the plant's own next pose eta2."""
    tau = dac(U0=law_U).step(H, eta1, nu1, ref1, ref2)
    nu2 = nu1 + H * np.linalg.solve(M_LOWER, p_c + tau)
    eta_err2 = pose_err_o(eta2, ref2.eta_r)
    v_ref2 = J_inv_o(eta2) @ (ref2.eta_r_dot - K_P @ eta_err2)
    return nu2 - v_ref2


def fd_gradient_of_realised_error(U, eta1, nu1, ref1, ref2, p_c):
    """d |nu~_2|^2 / dU by finite differences of the plant (nu~_2 is affine in U)."""
    eta2 = eta1 + H * np.linalg.solve(J_inv_o(eta1), nu1)
    base = next_velocity_error(U, eta1, nu1, ref1, ref2, p_c, eta2)
    grad = np.zeros_like(U)
    for index in np.ndindex(U.shape):
        moved = U.copy()
        moved[index] += 1.0
        column = next_velocity_error(moved, eta1, nu1, ref1, ref2, p_c, eta2) - base
        grad[index] = 2.0 * column @ base
    return grad


@pytest.mark.parametrize("gamma_kind", ["scalars", "matrices"])
def test_update_is_minus_gamma_times_the_gradient_of_the_realised_next_error(gamma_kind):
    """On the Euler plant with M = M_lower and a constant p, p_bar = p and e is the realised
    nu~_(n+1): the update must be U - Gamma grad |nu~_(n+1)|^2, grad by finite differences of
    the plant (not of the law's e). Per-block Gamma so that a block mix-up shows."""
    rng = np.random.default_rng(27)
    Gamma, Gamma_m = random_gamma(rng, gamma_kind, N_REG)
    eta0, nu0 = random_state(rng)
    ref0, ref1 = random_refs(rng, eta0)
    ref2 = reference(ref1.eta_r + H * ref1.eta_r_dot + 0.02, ref1.eta_r_dot - 0.1)
    p_c = rng.normal(size=6) * [50, 50, 50, 5, 5, 5]
    U_a = random_masked_blocks(rng, N_REG, 5.0)

    law = dac(U0=U_a, Gamma=Gamma)
    tau0 = law.step(0.0, eta0, nu0, ref0, ref1)
    eta1, nu1 = euler_plant_step(eta0, nu0, tau0, p_c, M_LOWER, H)
    law.step(H, eta1, nu1, ref1, ref2)
    assert law.last.adapted and law.last.tau2_branch == "root"

    grad = fd_gradient_of_realised_error(U_a, eta1, nu1, ref1, ref2, p_c)
    masks = masks_o()
    assert np.all(grad[masks == 0] == 0.0)
    want = (U_a - np.einsum("kij,kjl->kil", Gamma_m, grad)) * masks
    assert_close(law.U, want, rtol=1e-7, atol=1e-8)
    # the step really moves U (relative to its size)
    assert np.abs(law.U - U_a).max() > 0.1 * np.abs(U_a).max()


def test_no_update_at_n0_nor_after_forget_history_and_p_bar_takes_tau_n_minus_1():
    rng = np.random.default_rng(28)
    U0 = random_masked_blocks(rng, N_REG, 5.0)
    law, oracle = dac(U0=U0), OracleDAC(K_P, K_V, M_LOWER, H, 300.0, U0=U0)
    eta, nu = random_state(rng)
    ref_n, ref_n1 = random_refs(rng, eta)
    law.step(0.0, eta, nu, ref_n, ref_n1)
    oracle.step(eta, nu, ref_n, ref_n1)
    assert not law.last.adapted
    np.testing.assert_array_equal(law.U, U0)
    for n in (1, 2):
        eta, nu = eta + rng.normal(size=6) * 0.02, nu + rng.normal(size=6) * 0.1
        ref_n, ref_n1 = random_refs(rng, eta)
        law.step(n * H, eta, nu, ref_n, ref_n1)
        want = oracle.step(eta, nu, ref_n, ref_n1)
        assert law.last.adapted
        assert_close(law.U, want.U)
    # the applied wrench replaces tau_(n-1) in p_bar
    applied = rng.normal(size=6) * 100
    law.set_applied_tau(applied)
    oracle.prev = (oracle.prev[0], applied)
    eta, nu = eta + rng.normal(size=6) * 0.02, nu + rng.normal(size=6) * 0.1
    law.step(3 * H, eta, nu, ref_n, ref_n1)
    assert_close(law.U, oracle.step(eta, nu, ref_n, ref_n1).U)
    # a gap: no p_bar across it, so no update
    law.forget_history()
    before = law.U.copy()
    law.step(4 * H, eta, nu, ref_n, ref_n1)
    assert not law.last.adapted
    np.testing.assert_array_equal(law.U, before)


# ---------------------------------------------------------------- closed loop

def closed_loop(law, oracle, samples=50, offset=0.1):
    """The case-study vehicle (M > M_lower, RK4) driven by the law; the oracle sees the same
    measurements. Returns the per-sample |nu~| of the oracle."""
    body = RigidBody.from_params(VehicleParams())
    r0 = moving_reference(0.0)
    eta = r0.eta_r + offset * np.array([0.5, -0.4, 0.3, 0.05, -0.05, 0.1])
    nu = J_inv_o(r0.eta_r) @ r0.eta_r_dot
    norms = []
    for n in range(samples):
        ref_n, ref_n1 = moving_reference(n * H), moving_reference((n + 1) * H)
        want = oracle.step(eta, nu, ref_n, ref_n1)
        norms.append(np.linalg.norm(want.err.nu_err))
        if law is not None:
            tau = law.step(n * H, eta, nu, ref_n, ref_n1)
            last = law.last
            msg = f"sample {n}"
            assert_close(tau, want.tau, rtol=1e-9, atol=1e-9, msg=msg)
            assert_close(law.U, want.U, rtol=1e-9, atol=1e-9, msg=msg)
            assert_close(last.U_norms, want.U_norms, rtol=1e-9, atol=1e-9, msg=msg)
            assert last.Q == pytest.approx(want.Q, rel=1e-9)
            assert last.delta_Q_pred == pytest.approx(want.delta_Q, rel=1e-7, abs=1e-9 * want.Q)
            assert last.tau2_branch == want.branch and last.adapted == want.adapted
            assert_close(last.nu_err, want.err.nu_err, rtol=1e-9, atol=1e-9, msg=msg)
        else:
            tau = want.tau
        eta, nu = rk4_vehicle_step(body, eta, nu, tau, H)
    return np.array(norms)


def test_closed_loop_with_strong_adaptation_follows_the_oracle_for_50_samples():
    Gamma = np.full(N_REG, 200.0)
    law = dac(Gamma=Gamma, enforce=True)
    adaptive = closed_loop(law, OracleDAC(K_P, K_V, M_LOWER, H, Gamma))
    frozen = closed_loop(None, OracleDAC(K_P, K_V, M_LOWER, H, 0.0))
    # adaptation matters here: it shrinks the velocity error severalfold
    rms = lambda v: np.sqrt(np.mean(v[10:] ** 2))  # noqa: E731
    assert rms(frozen) > 3.0 * rms(adaptive)
    assert np.abs(law.U).max() > 5.0
