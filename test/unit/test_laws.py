"""DAC and DAAC: gains validation, the tau2 rule, and every adaptive-law gradient."""
from types import SimpleNamespace

import numpy as np
import pytest

from rov_adaptive_control.control.gains import (DAAC_BLOCKS, DAC_BLOCKS, make_gains, paper_gains)
from rov_adaptive_control.control.laws import DAAC, DAC, make_law
from rov_adaptive_control.model.regressor import (MASKS, N_BLOCKS, phi, phi_gradient,
                                            regressor_vectors)
from rov_adaptive_control.control.tracking import tracking_errors
from rov_adaptive_control.model.vehicle import PAPER_M_LOWER

H = 0.05
RNG = np.random.default_rng(3)
M_LOWER = np.array(PAPER_M_LOWER)


def random_reference(t):
    return SimpleNamespace(eta_r=RNG.uniform(-1, 1, 6) * [5, 5, 5, 0.3, 0.3, 3],
                           eta_r_dot=RNG.uniform(-1, 1, 6) * [1, 1, 1, 0.1, 0.1, 0.1])


def random_measurement():
    eta = RNG.uniform(-1, 1, 6) * [5, 5, 5, 0.3, 0.3, 3]
    return eta, RNG.uniform(-1, 1, 6)


def next_reference(ref):
    """The reference h later, moved along its rate, so that d and v_ref change smoothly."""
    return SimpleNamespace(eta_r=ref.eta_r + H * ref.eta_r_dot,
                           eta_r_dot=ref.eta_r_dot + H * RNG.normal(size=6) * 0.1)


def central_difference(objective, U, step=1e-3):
    """Exact up to rounding for the linear and quadratic objectives tested here."""
    grad = np.zeros_like(U)
    for index in np.ndindex(U.shape):
        plus, minus = U.copy(), U.copy()
        plus[index] += step
        minus[index] -= step
        grad[index] = (objective(plus) - objective(minus)) / (2 * step)
    return grad


def random_gains(n_blocks, gamma=1.0):
    K_p = RNG.uniform(2.0, 30.0, 6)
    K_v = RNG.uniform(0.2, 1.5, 6) * M_LOWER / H
    return make_gains(H, K_p, K_v, M_LOWER, gamma, n_blocks, "paper")


# ---- gains and the sampling conditions (42)-(43) ----

def test_paper_gains_are_I_over_h_and_M_lower_over_h():
    gains = paper_gains(H, M_LOWER, DAC_BLOCKS)
    np.testing.assert_allclose(np.diag(gains.K_p), 20.0)
    np.testing.assert_allclose(np.diag(gains.K_v), [1200, 1200, 1200, 100, 200, 200])
    assert gains.sampling_condition_violations() == []


def test_dac_refuses_K_p_of_2_5_over_h_naming_condition_42():
    gains = make_gains(H, np.full(6, 2.5 / H), M_LOWER / H, M_LOWER, 1.0, DAC_BLOCKS)
    with pytest.raises(ValueError, match=r"\(42\).*50.*40"):
        DAC(gains)


def test_dac_refuses_K_v_above_2_M_lower_over_h_naming_condition_43():
    gains = make_gains(H, np.full(6, 1 / H), 2.01 * M_LOWER / H, M_LOWER, 1.0, DAC_BLOCKS)
    with pytest.raises(ValueError, match=r"\(43\)"):
        DAC(gains)


def test_daac_takes_gains_outside_42_43_since_the_paper_does_not_bound_them():
    gains = make_gains(H, np.full(6, 2.5 / H), M_LOWER / H, M_LOWER, 1.0, DAAC_BLOCKS)
    assert DAAC(gains).gains is gains


@pytest.mark.parametrize("kwargs, match", [
    (dict(K_p=np.full(5, 1.0)), "K_p must be a 6-vector"),
    (dict(K_v=np.full(6, -1.0)), "K_v must be >= 0"),
    (dict(K_p=np.array([np.nan] * 6)), "K_p must be finite"),
    (dict(M_lower=np.zeros(6)), "M_lower must be positive definite"),
    (dict(K_p=np.arange(36.0).reshape(6, 6)), "K_p must be symmetric"),
    (dict(Gamma=-1.0), "Gamma_1 must be symmetric >= 0"),
    (dict(Gamma=np.ones(3)), "Gamma must be a scalar"),
    (dict(tau2_rule="best"), "tau2_rule"),
    (dict(h_s=0.0), "h_s"),
])
def test_invalid_gains_are_refused_with_a_reason(kwargs, match):
    args = dict(h_s=H, K_p=np.full(6, 20.0), K_v=M_LOWER / H, M_lower=M_LOWER, Gamma=1.0,
                tau2_rule="paper")
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        make_gains(args["h_s"], args["K_p"], args["K_v"], args["M_lower"], args["Gamma"],
                   DAC_BLOCKS, args["tau2_rule"])


def test_full_spd_gain_matrices_are_accepted():
    A = RNG.normal(size=(6, 6))
    K_p = 5 * np.eye(6) + 0.5 * (A + A.T) / 3
    gains = make_gains(H, K_p, M_LOWER / H, M_LOWER, 1.0, DAC_BLOCKS)
    np.testing.assert_allclose(gains.K_p, K_p)


def test_unknown_design_is_refused():
    with pytest.raises(ValueError, match="DAC"):
        make_law("PID", paper_gains(H, M_LOWER, DAC_BLOCKS))


# ---- tau2, eqs. (30)-(32) and (46) ----

def dac_with(K_p_scale=0.6, K_v_scale=0.7, rule="paper"):
    return DAC(make_gains(H, np.full(6, K_p_scale / H), K_v_scale * M_LOWER / H, M_LOWER, 1.0,
                          DAC_BLOCKS, rule))


def test_tau2_root_solves_eq_30_with_the_minimum_norm_sign():
    law = dac_with()
    for _ in range(50):
        b = RNG.normal(size=6)
        c = float(RNG.uniform(-5, 0.25 * (b @ b) / H ** 2))
        tau2, branch = law.tau2_bar(b, c)
        assert branch == "root"
        assert H ** 2 * tau2 @ tau2 + b @ tau2 + c == pytest.approx(0.0, abs=1e-9 * (1 + abs(c)))
        other = -b / (2 * H ** 2) - (tau2 + b / (2 * H ** 2))
        assert np.linalg.norm(tau2) <= np.linalg.norm(other) + 1e-12


def test_tau2_sign_is_plus_when_o_dot_b_is_zero():
    tau2, branch = dac_with().tau2_bar(np.zeros(6), -1.0)
    assert branch == "root" and np.all(tau2 > 0)


def test_tau2_real_part_when_there_is_no_real_root_and_vertex_minimises_eq_30():
    b = RNG.normal(size=6)
    c = (b @ b) / (4 * H ** 2) + 1.0
    tau2, branch = dac_with().tau2_bar(b, c)
    assert branch == "real_part"
    np.testing.assert_allclose(tau2, -b / (2 * H ** 2))
    tau2_v, branch_v = dac_with(rule="vertex").tau2_bar(b, c - 2.0)
    assert branch_v == "vertex"
    quadratic = lambda x: H ** 2 * x @ x + b @ x + c  # noqa: E731
    for _ in range(20):
        assert quadratic(tau2_v) <= quadratic(tau2_v + 1e-3 * RNG.normal(size=6))


def test_b_bar_is_exactly_zero_with_the_papers_gains():
    law = DAC(paper_gains(H, M_LOWER, DAC_BLOCKS))
    np.testing.assert_array_equal(law._A_v, 0.0)
    eta, nu = random_measurement()
    law.step(0.0, eta, nu, random_reference(0), random_reference(H))
    assert law.last.tau2_branch in ("real_part", "root")


# ---- gradients against central finite differences ----

@pytest.mark.parametrize("trial", range(3))
def test_dac_gradient_matches_finite_difference_of_its_objective(trial):
    law = DAC(random_gains(DAC_BLOCKS))
    eta, nu = random_measurement()
    x = regressor_vectors(eta, nu)
    U = RNG.normal(size=(N_BLOCKS, 6, 6)) * MASKS
    nu_err, tau2, p_bar = RNG.normal(size=6), 50 * RNG.normal(size=6), 50 * RNG.normal(size=6)

    def objective(U_):
        e = law.prediction_error(U_, x, nu_err, tau2, p_bar)
        return float(e @ e)

    e = law.prediction_error(U, x, nu_err, tau2, p_bar)
    analytic = phi_gradient(2 * H * np.linalg.solve(law.gains.M_lower, e), x)
    numeric = central_difference(objective, U) * MASKS
    np.testing.assert_allclose(analytic, numeric, rtol=1e-5, atol=1e-7 * np.abs(numeric).max())


def test_dac_update_is_minus_gamma_times_the_gradient_of_the_predicted_error():
    """Run two real steps and compare U_1 - U_0 with a finite difference at sample 1."""
    gamma = RNG.uniform(0.5, 2.0, DAC_BLOCKS)
    gains = paper_gains(H, M_LOWER, DAC_BLOCKS)
    gains = make_gains(H, gains.K_p, gains.K_v, M_LOWER, gamma, DAC_BLOCKS)
    U0 = RNG.normal(size=(N_BLOCKS, 6, 6)) * MASKS
    law = DAC(gains, U0=U0)
    refs = [random_reference(0)]
    refs += [next_reference(refs[0])]
    refs += [next_reference(refs[1])]
    eta0, nu0 = random_measurement()
    tau0 = law.step(0.0, eta0, nu0, refs[0], refs[1])
    assert not law.last.adapted
    np.testing.assert_array_equal(law.U, U0)
    eta1, nu1 = random_measurement()
    law.step(H, eta1, nu1, refs[1], refs[2])
    assert law.last.adapted and law.last.tau2_branch == "real_part"  # so tau2 = 0

    err = tracking_errors(eta1, nu1, refs[1], refs[2], gains.K_p, H)
    x = regressor_vectors(eta1, nu1)
    p_bar = M_LOWER * (nu1 - nu0) / H - tau0

    def objective(U_):
        e = law.prediction_error(U_, x, err.nu_err, np.zeros(6), p_bar)
        return float(e @ e)

    expected = U0 - np.einsum("kij,kjl->kil", gains.Gamma, central_difference(objective, U0))
    np.testing.assert_allclose(law.U, expected * MASKS, rtol=1e-5, atol=1e-8)


@pytest.mark.parametrize("trial", range(3))
def test_daac_gradient_matches_finite_difference_of_Q_dot(trial):
    """Q' depends on U through nu~^T (phi(U) + U_16 d), eqs. (50)/(52)."""
    law = DAAC(random_gains(DAAC_BLOCKS))
    eta, nu = random_measurement()
    x = regressor_vectors(eta, nu)
    d, nu_err = RNG.normal(size=6), RNG.normal(size=6)
    U = RNG.normal(size=(DAAC_BLOCKS, 6, 6))

    def Q_dot(U_):
        return float(nu_err @ (phi(U_[:N_BLOCKS], x) + U_[N_BLOCKS] @ d))

    numeric = central_difference(Q_dot, U)
    numeric[:N_BLOCKS] *= MASKS
    np.testing.assert_allclose(law.speed_gradient(x, d, nu_err), numeric, rtol=1e-6, atol=1e-8)


def test_daac_update_is_minus_h_gamma_times_the_speed_gradient_from_sample_zero():
    gamma = RNG.uniform(0.5, 2.0, DAAC_BLOCKS)
    law = DAAC(make_gains(H, np.full(6, 20.0), M_LOWER / H, M_LOWER, gamma, DAAC_BLOCKS))
    U0 = law.U.copy()
    np.testing.assert_allclose(U0[N_BLOCKS], np.diag(M_LOWER))
    refs = [random_reference(0)]
    refs += [next_reference(refs[0])]
    eta, nu = random_measurement()
    law.step(0.0, eta, nu, refs[0], refs[1])
    err = tracking_errors(eta, nu, refs[0], refs[1], law.gains.K_p, H)
    x = regressor_vectors(eta, nu)
    d = (err.v_ref_next - err.v_ref) / H

    def Q_dot(U_):
        return float(err.nu_err @ (phi(U_[:N_BLOCKS], x) + U_[N_BLOCKS] @ d))

    grad = central_difference(Q_dot, U0)
    expected = U0 - H * np.einsum("kij,kjl->kil", law.gains.Gamma, grad)
    expected[:N_BLOCKS] *= MASKS
    np.testing.assert_allclose(law.U, expected, rtol=1e-6, atol=1e-9)


def test_reset_restores_the_initial_estimates_and_forgets_history():
    law = DAC(paper_gains(H, M_LOWER, DAC_BLOCKS))
    for n in range(3):
        eta, nu = random_measurement()
        law.step(n * H, eta, nu, random_reference(0), random_reference(H))
    assert np.any(law.U != 0)
    law.reset()
    np.testing.assert_array_equal(law.U, 0.0)
    eta, nu = random_measurement()
    law.step(0.0, eta, nu, random_reference(0), random_reference(H))
    assert not law.last.adapted
