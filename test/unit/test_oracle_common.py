"""Test-side oracles of the control laws, written again from the equations.

Nothing here imports the code under test (laws, tracking, kinematics, regressor): the
kinematics, the tracking errors (19)-(20), the regressor phi, the masks S_i, the DAC step
(22)-(34) with our misprint corrections and the DAAC step (48)-(52) are restated below, so
that a wrong sign in the package cannot be copied into its own check. The other
test_oracle_* files import these helpers; the tests at the end check the oracles themselves
against physical facts (Fossen's C(nu) nu, orthogonal rotations, the Euler plant).

Reading of the paper used here (the same as the package's documentation states):
- tau1 = -K_v nu~ - (M_lower/h)(v_ref,n - v_ref,n+1) - r_hat, r_hat = -phi(U).
- b_bar = 2h (I - h M_lower^-1 K_v) nu~ (taken as 0 when that matrix has norm < 1e-12),
  a = h (J_n nu~ + eta_r_dot,n) + eta_r,n - eta_r,n+1, c_bar = 2 a^T (I - h K_p) eta~ + a^T a.
- tau2 = M_lower tau2_bar; root of (32) with o = ones (|o|^2 = 6), sign +1 when o^T b_bar >= 0
  else -1; without a real root the real part -b_bar / (2 h^2).
- DAC update from n = 1: p_bar = M_lower (nu_n - nu_n-1)/h - tau_(n-1),
  e = (I - h M_lower^-1 K_v) nu~ + h M_lower^-1 (tau2 + p_bar - r_hat),
  U_k <- (U_k - Gamma_k (S_k o 2h M_lower^-1 e x_k^T)) o S_k.
- DAAC: d = (v_ref,n+1 - v_ref,n)/h, tau = phi(U) + U_16 d - K_v nu~ - J_n^T eta~,
  U_k <- (U_k - h Gamma_k (S_k o nu~ x_k^T)) o S_k, U_16 <- U_16 - h Gamma_16 nu~ d^T, from n = 0;
  U_16(0) = M_lower.
"""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.vehicle import PAPER_M_LOWER, VehicleParams

H = 0.05
M_LOWER_DIAG = np.array(PAPER_M_LOWER, dtype=float)
M_LOWER = np.diag(M_LOWER_DIAG)
N_REG = 15
ROOT_ZERO_NORM = 1e-12


def random_gamma(rng, kind: str, n_blocks: int) -> tuple:
    """(Gamma as the law takes it, Gamma as (n_blocks, 6, 6) matrices): per-block scalars in
    [100, 1000] (kind "scalars"), or symmetric positive-definite matrices, so that a block
    mix-up or a missing Gamma product shows."""
    if kind == "scalars":
        Gamma = rng.uniform(100, 1000, n_blocks)
        return Gamma, Gamma[:, None, None] * np.eye(6)
    A = rng.normal(size=(n_blocks, 6, 6))
    Gamma_m = 100 * (np.einsum("kij,klj->kil", A, A) / 6 + np.eye(6))
    return Gamma_m, Gamma_m


def case_study_damping() -> tuple:
    """(D_l (6, 6), D_q (6, 6, 6)) of the case study (docs/equations.md §3), written here:
    the diagonal with the couplings D_l[3, 1], D_l[4, 0], and D_q[i] the |nu_i| block with the
    couplings [3, 1] of the |nu_1| block and [4, 0] of the |nu_0| block."""
    D_l = np.diag([6.5, 9.75, 14.3, 0.1747, 0.3682, 0.3553])
    D_l[3, 1], D_l[4, 0] = 2.4375, 1.5625
    D_q = np.zeros((6, 6, 6))
    for i, d in enumerate([130.0, 195.0, 286.0, 5.0052, 10.5485, 10.1787]):
        D_q[i, i, i] = d
    D_q[1, 3, 1] = 48.75
    D_q[0, 4, 0] = 32.5
    return D_l, D_q


# ---------------------------------------------------------------- kinematics (Fossen 2.18, 2.29)

def rotation(phi, theta, psi):
    """R_zyx = Rz(psi) Ry(theta) Rx(phi), as a product of elementary rotations."""
    cx, sx = math.cos(phi), math.sin(phi)
    cy, sy = math.cos(theta), math.sin(theta)
    cz, sz = math.cos(psi), math.sin(psi)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def euler_rates(phi, theta):
    """T(phi, theta): [p, q, r] -> [phi_dot, theta_dot, psi_dot]."""
    return np.array([
        [1.0, math.sin(phi) * math.tan(theta), math.cos(phi) * math.tan(theta)],
        [0.0, math.cos(phi), -math.sin(phi)],
        [0.0, math.sin(phi) / math.cos(theta), math.cos(phi) / math.cos(theta)]])


def J_o(eta):
    out = np.zeros((6, 6))
    out[:3, :3] = rotation(*eta[3:6])
    out[3:, 3:] = euler_rates(eta[3], eta[4])
    return out


def J_inv_o(eta):
    return np.linalg.inv(J_o(eta))


def wrap(angle):
    out = (angle + math.pi) % (2 * math.pi) - math.pi
    return math.pi if out == -math.pi else out


def pose_err_o(eta, eta_r):
    out = np.array(eta, dtype=float) - np.array(eta_r, dtype=float)
    out[3:] = [wrap(v) for v in out[3:]]
    return out


def skew_o(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


# ---------------------------------------------------------------- regressor, eqs. (4)-(6), (24)

def coriolis_matrix(M_diag, nu):
    """C(nu) = [[0, -S(M_t nu_t)], [-S(M_t nu_t), -S(M_r nu_r)]] (Fossen, diagonal M)."""
    a = M_diag[:3] * nu[:3]
    b = M_diag[3:] * nu[3:]
    C = np.zeros((6, 6))
    C[:3, 3:] = -skew_o(a)
    C[3:, :3] = -skew_o(a)
    C[3:, 3:] = -skew_o(b)
    return C


def coriolis_structures_o():
    """S_i: where C(e_i) (all masses 1) is nonzero."""
    return np.array([(coriolis_matrix(np.ones(6), np.eye(6)[i]) != 0).astype(float)
                     for i in range(6)])


def masks_o(n_blocks=N_REG):
    out = np.ones((n_blocks, 6, 6))
    out[:6] = coriolis_structures_o()
    return out


def regressor_o(eta, nu):
    """x_k (15, 6): nu_i nu, nu, |nu_i| nu, g1, g2."""
    phi, theta = eta[3], eta[4]
    trig = [math.sin(theta), math.cos(theta) * math.sin(phi), math.cos(theta) * math.cos(phi)]
    rows = [nu[i] * np.asarray(nu) for i in range(6)] + [np.asarray(nu, dtype=float)]
    rows += [abs(nu[i]) * np.asarray(nu) for i in range(6)]
    rows += [np.array(trig + [0.0] * 3), np.array([0.0] * 3 + trig)]
    return np.array(rows, dtype=float)


def phi_o(U, eta, nu):
    """sum_k (U_k o S_k) x_k over the 15 regressor blocks (U may hold a 16th block)."""
    x = regressor_o(eta, nu)
    masks = masks_o()
    return sum((U[k] * masks[k]) @ x[k] for k in range(N_REG))


def vehicle_blocks(M_diag, vehicle=None):
    """U* (15, 6, 6) of the case-study vehicle with inertia diag M_diag: Coriolis blocks
    C_i = dC/dnu_i, D_l, the |nu_i| damping blocks, B1 = 0 and B2 from BG_z W."""
    vehicle = VehicleParams() if vehicle is None else vehicle
    U = np.zeros((N_REG, 6, 6))
    for i in range(6):
        U[i] = coriolis_matrix(M_diag, np.eye(6)[i])  # C is linear in nu
    U[6] = vehicle.D_l()
    U[7:13] = vehicle.D_q()
    W = vehicle.M_b[0] * vehicle.g_mps2
    U[14][3, 4] = U[14][4, 3] = vehicle.BG_z_m * W
    return U


# ---------------------------------------------------------------- references and gains

def reference(eta_r, eta_r_dot):
    return SimpleNamespace(eta_r=np.array(eta_r, dtype=float),
                           eta_r_dot=np.array(eta_r_dot, dtype=float))


def moving_reference(t):
    """A smooth 6-DOF reference with analytic rate (moderate angles, all axes moving)."""
    w = np.array([0.5, 0.4, 0.3, 0.7, 0.6, 0.25])
    amp = np.array([3.0, 2.0, 1.0, 0.25, 0.2, 1.5])
    ph = np.array([0.1, 0.7, 1.3, 0.4, 2.0, 0.9])
    return reference(amp * np.sin(w * t + ph), amp * w * np.cos(w * t + ph))


def gains_args(K_p=10.0, K_v_scale=10.0):
    """(K_p (6, 6), K_v (6, 6)) of the oracle tests: K_p = 0.5/h, K_v = 10 M_lower."""
    return np.eye(6) * K_p, K_v_scale * M_LOWER


def gamma_matrices(Gamma, n_blocks):
    G = np.asarray(Gamma, dtype=float)
    if G.ndim == 0:
        G = np.full(n_blocks, float(G))
    if G.ndim == 1:
        G = G[:, None, None] * np.eye(6)
    return G


# ---------------------------------------------------------------- tracking errors (19)-(20)

def errors_o(eta_m, nu_m, ref_n, ref_n1, K_p, h):
    J_n = J_o(eta_m)
    eta_err = pose_err_o(eta_m, ref_n.eta_r)
    v_ref = np.linalg.solve(J_n, ref_n.eta_r_dot - K_p @ eta_err)
    nu_err = nu_m - v_ref
    eta_pred = eta_m + h * J_n @ nu_m
    eta_err_next = pose_err_o(eta_pred, ref_n1.eta_r)
    v_ref_next = np.linalg.solve(J_o(eta_pred), ref_n1.eta_r_dot - K_p @ eta_err_next)
    a = h * (J_n @ nu_err + ref_n.eta_r_dot) + pose_err_o(ref_n.eta_r, ref_n1.eta_r)
    return SimpleNamespace(J_n=J_n, eta_err=eta_err, v_ref=v_ref, nu_err=nu_err,
                           eta_pred=eta_pred, eta_err_next=eta_err_next,
                           v_ref_next=v_ref_next, a=a)


# ---------------------------------------------------------------- DAC, eqs. (22)-(34)

def velocity_contraction(K_v, M_l, h):
    A = np.eye(6) - h * np.linalg.solve(M_l, K_v)
    return np.zeros((6, 6)) if np.linalg.norm(A) < ROOT_ZERO_NORM else A


def tau2_bar_o(b_bar, c_bar, h, rule="paper"):
    vertex = -b_bar / (2 * h * h)
    if rule == "vertex":
        return vertex, "vertex"
    disc = b_bar @ b_bar - 4 * h * h * c_bar
    if disc < 0:
        return vertex, "real_part"
    sign = 1.0 if np.sum(b_bar) >= 0 else -1.0
    return vertex + sign * math.sqrt(disc / 6.0) / (2 * h * h) * np.ones(6), "root"


def dac_tau_o(U, eta_m, nu_m, ref_n, ref_n1, K_p, K_v, M_l, h, rule="paper"):
    err = errors_o(eta_m, nu_m, ref_n, ref_n1, K_p, h)
    r_hat = -phi_o(U, eta_m, nu_m)
    tau1 = -K_v @ err.nu_err - (M_l / h) @ (err.v_ref - err.v_ref_next) - r_hat
    A_v = velocity_contraction(K_v, M_l, h)
    A_p = np.eye(6) - h * K_p
    b_bar = 2 * h * A_v @ err.nu_err
    c_bar = 2 * err.a @ A_p @ err.eta_err + err.a @ err.a
    tau2_bar, branch = tau2_bar_o(b_bar, c_bar, h, rule)
    tau2 = M_l @ tau2_bar
    Q = err.eta_err @ err.eta_err + err.nu_err @ err.nu_err
    dQ = (h * h * tau2_bar @ tau2_bar + b_bar @ tau2_bar + c_bar
          + err.eta_err @ (A_p.T @ A_p - np.eye(6)) @ err.eta_err
          + err.nu_err @ (A_v.T @ A_v - np.eye(6)) @ err.nu_err)
    return SimpleNamespace(err=err, r_hat=r_hat, tau1=tau1, b_bar=b_bar, c_bar=c_bar,
                           tau2_bar=tau2_bar, tau2=tau2, tau=tau1 + tau2, branch=branch,
                           A_v=A_v, A_p=A_p, Q=Q, delta_Q=dQ)


def masked_norms(U, n_blocks):
    m = masks_o(n_blocks)
    return np.sqrt(((U * m) ** 2).sum(axis=(1, 2)))


class OracleDAC:
    """DAC (Design I) from the equations, history and update order as docs/equations.md §5 fixes them."""

    def __init__(self, K_p, K_v, M_l, h, Gamma, U0=None, rule="paper"):
        self.K_p, self.K_v, self.M_l, self.h, self.rule = K_p, K_v, M_l, h, rule
        self.Gamma = gamma_matrices(Gamma, N_REG)
        self.U = np.zeros((N_REG, 6, 6)) if U0 is None else np.array(U0, dtype=float)
        self.prev = None

    def step(self, eta_m, nu_m, ref_n, ref_n1):
        h, M_l = self.h, self.M_l
        out = dac_tau_o(self.U, eta_m, nu_m, ref_n, ref_n1, self.K_p, self.K_v, M_l, h,
                        self.rule)
        out.adapted = self.prev is not None
        if out.adapted:
            nu_prev, tau_prev = self.prev
            p_bar = M_l @ (nu_m - nu_prev) / h - tau_prev
            e = out.A_v @ out.err.nu_err + h * np.linalg.solve(M_l, out.tau2 + p_bar - out.r_hat)
            w = 2 * h * np.linalg.solve(M_l.T, e)
            x = regressor_o(eta_m, nu_m)
            masks = masks_o()
            for k in range(N_REG):
                G = masks[k] * np.outer(w, x[k])
                self.U[k] = (self.U[k] - self.Gamma[k] @ G) * masks[k]
            out.e, out.p_bar = e, p_bar
        self.prev = (np.array(nu_m, dtype=float), out.tau.copy())
        out.U = self.U.copy()
        out.U_norms = masked_norms(self.U, N_REG)
        return out


# ---------------------------------------------------------------- DAAC, eqs. (48)-(52)

class OracleDAAC:
    def __init__(self, K_p, K_v, M_l, h, Gamma, U0=None):
        self.K_p, self.K_v, self.M_l, self.h = K_p, K_v, M_l, h
        self.Gamma = gamma_matrices(Gamma, N_REG + 1)
        if U0 is None:
            U0 = np.zeros((N_REG + 1, 6, 6))
            U0[N_REG] = M_l
        self.U = np.array(U0, dtype=float)

    def step(self, eta_m, nu_m, ref_n, ref_n1):
        h = self.h
        err = errors_o(eta_m, nu_m, ref_n, ref_n1, self.K_p, h)
        d = (err.v_ref_next - err.v_ref) / h
        tau = (phi_o(self.U, eta_m, nu_m) + self.U[N_REG] @ d - self.K_v @ err.nu_err
               - err.J_n.T @ err.eta_err)
        x = regressor_o(eta_m, nu_m)
        masks = masks_o(N_REG + 1)
        rows = list(x) + [d]
        for k in range(N_REG + 1):
            G = masks[k] * np.outer(err.nu_err, rows[k])
            self.U[k] = (self.U[k] - h * self.Gamma[k] @ G) * masks[k]
        Q = 0.5 * (err.eta_err @ err.eta_err + err.nu_err @ self.M_l @ err.nu_err)
        dQ = -h * (err.eta_err @ self.K_p @ err.eta_err + err.nu_err @ self.K_v @ err.nu_err)
        return SimpleNamespace(err=err, d=d, tau=tau, Q=Q, delta_Q=dQ, U=self.U.copy(),
                               U_norms=masked_norms(self.U, N_REG + 1))


# ---------------------------------------------------------------- plants

def euler_plant_step(eta, nu, tau, p, M, h):
    """The discrete model the DAC was derived on:
    eta+ = eta + h J(eta) nu, nu+ = nu + h M^-1 (p + tau)."""
    return eta + h * J_o(eta) @ nu, nu + h * np.linalg.solve(M, p + tau)


def rk4_vehicle_step(body, eta, nu, tau, h, substeps=10):
    """The case-study vehicle (M > M_lower), RK4 with tau held over the sample."""
    dt = h / substeps

    def f(e, v):
        return J_o(e) @ v, (body.p(e, v) + tau) / body.M_diag

    for _ in range(substeps):
        k1 = f(eta, nu)
        k2 = f(eta + dt / 2 * k1[0], nu + dt / 2 * k1[1])
        k3 = f(eta + dt / 2 * k2[0], nu + dt / 2 * k2[1])
        k4 = f(eta + dt * k3[0], nu + dt * k3[1])
        eta = eta + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        nu = nu + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return eta, nu


def random_state(rng, ang=0.5, rate=1.0):
    eta = rng.uniform(-1, 1, 6) * [5, 5, 5, ang, ang, 3]
    nu = rng.uniform(-1, 1, 6) * [1, 1, 1, rate, rate, rate]
    return eta, nu


def random_refs(rng, eta, spread=0.5):
    """ref_n near eta and ref_n1 a different, nearby sample (rates differ as well)."""
    eta_r = eta + rng.uniform(-1, 1, 6) * spread * np.array([1, 1, 1, 0.2, 0.2, 0.2])
    eta_r_dot = rng.uniform(-1, 1, 6) * [1, 1, 1, 0.3, 0.3, 0.3]
    ref_n = reference(eta_r, eta_r_dot)
    ref_n1 = reference(eta_r + H * eta_r_dot + rng.normal(size=6) * 0.01,
                       eta_r_dot + rng.normal(size=6) * 0.2)
    return ref_n, ref_n1


def random_masked_blocks(rng, n_blocks, scale=1.0):
    return rng.normal(size=(n_blocks, 6, 6)) * scale * masks_o(n_blocks)


# ---------------------------------------------------------------- tests of the oracles

def test_oracle_rotation_is_orthonormal_and_T_inverts_body_rates():
    rng = np.random.default_rng(0)
    for _ in range(20):
        eta, _ = random_state(rng)
        R = rotation(*eta[3:6])
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0)
        # phi_dot about x only: body rate p = phi_dot at any attitude (T's first column)
        np.testing.assert_allclose(euler_rates(eta[3], eta[4])[:, 0], [1, 0, 0])


def test_oracle_regressor_reproduces_the_vehicle_p():
    """phi(U*) = -p for the case-study vehicle, p from the plant simulator (a physical fact of
    the oracle, not of the code under test)."""
    rng = np.random.default_rng(1)
    body = RigidBody.from_params(VehicleParams())
    U_star = vehicle_blocks(body.M_diag)
    for _ in range(20):
        eta, nu = random_state(rng)
        np.testing.assert_allclose(phi_o(U_star, eta, nu), -body.p(eta, nu), rtol=1e-12,
                                   atol=1e-10)


def test_oracle_coriolis_masks_are_the_S_e_i_blocks():
    S = coriolis_structures_o()
    assert [int(s.sum()) for s in S] == [4, 4, 4, 2, 2, 2]
    expected = {0: [(1, 5), (2, 4), (4, 2), (5, 1)], 1: [(0, 5), (2, 3), (3, 2), (5, 0)],
                2: [(0, 4), (1, 3), (3, 1), (4, 0)], 3: [(4, 5), (5, 4)],
                4: [(3, 5), (5, 3)], 5: [(3, 4), (4, 3)]}
    for i, cells in expected.items():
        assert sorted(zip(*np.nonzero(S[i]))) == cells


def test_oracle_euler_plant_error_recursions_hold():
    """eta~_(n+1) = (I - h K_p) eta~_n + a on the Euler model (the terms of (30)-(32), docs/equations.md §5)."""
    rng = np.random.default_rng(2)
    K_p, _ = gains_args()
    for _ in range(10):
        eta, nu = random_state(rng)
        ref_n, ref_n1 = random_refs(rng, eta)
        err = errors_o(eta, nu, ref_n, ref_n1, K_p, H)
        eta1, _ = euler_plant_step(eta, nu, np.zeros(6), np.zeros(6), M_LOWER, H)
        np.testing.assert_allclose(pose_err_o(eta1, ref_n1.eta_r),
                                   (np.eye(6) - H * K_p) @ err.eta_err + err.a, atol=1e-12)
