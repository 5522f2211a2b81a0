"""DAAC (Design II): the digitalised analog speed-gradient law, paper eqs. (48)-(52).

As docs/equations.md, section 6, reads the paper: d the forward difference of v_ref (51) with
its sign corrected (D10), tau (48), the speed gradient (50) and its sampled update (52) from
n = 0 on, U_16 (the estimate of M) starting at M_lower.

Each equation is one kernel (rov_adaptive_control.compilation); `daac_step` composes them
into one sample, which numba compiles into one native call where it is enabled and which
runs as Python otherwise. `DAAC` keeps the state between samples.

Units and frames: eta in NED (m, rad), nu and tau in the body frame FRD (m/s, rad/s; N,
N m); vectors (6,), matrices (6, 6), the estimates U (16, 6, 6) with U[15] = U_16; h_s in s.
"""
from collections import namedtuple

import numpy as np

from rov_adaptive_control.compilation import kernel
from rov_adaptive_control.control.adaptation import (AdaptiveLaw, StepDiagnostics,
                                                     masked_norms, write_updated_estimates)
from rov_adaptive_control.control.gains import DAAC_BLOCKS, AdaptiveGains
from rov_adaptive_control.control.tracking import (ERRORS_OK, ETA_M, NU_M, sample_errors,
                                                   stack_sample)
from rov_adaptive_control.model.kinematics import gimbal_lock_error
from rov_adaptive_control.model.regressor import (N_BLOCKS, phi, phi_gradient,
                                                  write_regressor_vectors)
from rov_adaptive_control.products import (dot, matvec, matvec_transposed, outer,
                                          quadratic_form)

M_BLOCK = N_BLOCKS  # U[M_BLOCK] is U_16, the estimate of M
# daac_step's arguments that stay fixed between gain changes, by name and in its order.
DAACTerms = namedtuple("DAACTerms", "h_s K_p K_v M_lower Gamma gamma_scalars scalar_gamma "
                                    "masks")


def reference_acceleration(v_ref, v_ref_next, h_s):
    """d_n = (v_ref,n+1 - v_ref,n)/h (6,), eq. (51) with its sign corrected (D10)."""
    return (v_ref_next - v_ref) / h_s


def daac_tau(U, x, d, K_v, J_n, eta_err, nu_err):
    """tau_n = phi(U_n) + U_16,n d_n - K_v nu~_n - J_n^T eta~_n, eq. (48); x (>= 15, 6)."""
    return (phi(U, x) + matvec(U[M_BLOCK], d) - matvec(K_v, nu_err)
            - matvec_transposed(J_n, eta_err))


def speed_gradient(x, d, nu_err):
    """dQ'/dU (16, 6, 6), eq. (50): S_k o (nu~_n x_k^T) for the 15 regressor blocks (x (>=
    15, 6)) and nu~_n d_n^T for U_16."""
    G = np.empty((N_BLOCKS + 1, 6, 6))
    G[:N_BLOCKS] = phi_gradient(nu_err, x)
    G[M_BLOCK] = outer(nu_err, d)
    return G


def daac_cost(M_lower, eta_err, nu_err):
    """Q_n = 1/2 eta~^T eta~ + 1/2 nu~^T M_lower nu~ (M_lower for the unknown M)."""
    return 0.5 * (dot(eta_err, eta_err) + quadratic_form(nu_err, M_lower, nu_err))


def daac_cost_change(K_p, K_v, h_s, eta_err, nu_err):
    """delta_Q_n = -h (eta~^T K_p eta~ + nu~^T K_v nu~): h times Q' at exact estimates."""
    return -h_s * (quadratic_form(eta_err, K_p, eta_err) + quadratic_form(nu_err, K_v, nu_err))


def daac_step(sample, U, h_s, K_p, K_v, M_lower, Gamma, gamma_scalars, scalar_gamma, masks,
              tau, eta_err, nu_err, U_next, U_norms):
    """One DAAC sample: tau_n (48) from U_n, then the update (52).

    sample : (6, 6), rows as tracking.SAMPLE_ROWS (tracking.stack_sample); U : (16, 6, 6).
    h_s ... masks : DAACTerms; Gamma, gamma_scalars, scalar_gamma, masks : as
    adaptation.write_updated_estimates.

    Writes tau_n, eta~_n and nu~_n into tau, eta_err, nu_err (6,), U_(n+1) before the robust
    modifications into U_next (16, 6, 6) and its masked norms into U_norms (16,). Returns
    (status, theta, Q, delta_Q): status and theta as tracking.sample_errors gives them
    (nothing is written unless status is ERRORS_OK), Q and delta_Q of daac_cost and
    daac_cost_change.
    """
    status, theta, err = sample_errors(sample, K_p, h_s)
    if status != ERRORS_OK:
        return status, theta, np.nan, np.nan
    x = np.empty((N_BLOCKS, 6))
    write_regressor_vectors(sample[ETA_M], sample[NU_M], x)
    d = reference_acceleration(err.v_ref, err.v_ref_next, h_s)
    tau[:] = daac_tau(U, x, d, K_v, err.J_n, err.eta_err, err.nu_err)
    write_updated_estimates(U, speed_gradient(x, d, err.nu_err), Gamma, gamma_scalars,
                            scalar_gamma, h_s, masks, U_next)  # eq. (52)
    U_norms[:] = masked_norms(U_next, masks)
    eta_err[:] = err.eta_err
    nu_err[:] = err.nu_err
    return (status, theta, daac_cost(M_lower, err.eta_err, err.nu_err),
            daac_cost_change(K_p, K_v, h_s, err.eta_err, err.nu_err))


reference_acceleration = kernel(reference_acceleration)
daac_tau = kernel(daac_tau)
speed_gradient = kernel(speed_gradient)
daac_cost = kernel(daac_cost)
daac_cost_change = kernel(daac_cost_change)
daac_step = kernel(daac_step)


class DAAC(AdaptiveLaw):
    """Design II, paper eqs. (48)-(52) as docs/equations.md, section 6, reads them. U[15] is
    U_16 (estimates M)."""

    design = "DAAC"
    n_blocks = DAAC_BLOCKS

    def __init__(self, gains: AdaptiveGains, U0=None, robust=None):
        super().__init__(gains, U0, robust)

    def set_gains(self, gains: AdaptiveGains) -> None:
        super().set_gains(gains)
        self._terms = DAACTerms(self._h_s, self._K_p, self._K_v, self._M_lower, self._Gamma,
                                self._gamma_scalars, self._scalar_gamma, self._masks)

    def initial_estimates(self) -> np.ndarray:
        """U_i(0) = 0 and U_16(0) = M_lower (docs/equations.md, section 6)."""
        U = np.zeros((self.n_blocks, 6, 6))
        U[M_BLOCK] = self.gains.M_lower
        return U

    def speed_gradient(self, x, d, nu_err) -> np.ndarray:
        """dQ'/dU_i (16, 6, 6), eq. (50) (the kernel speed_gradient): S_i o (nu~ x_i^T) for
        the 15 regressor blocks (x (15, 6)) and nu~ d^T for U_16."""
        return speed_gradient(*(np.array(v, dtype=np.float64) for v in (x, d, nu_err)))

    def step(self, t_s, eta_m, nu_m, ref_n, ref_n1):
        sample = stack_sample(eta_m, nu_m, ref_n, ref_n1)
        tau, eta_err, nu_err = np.empty(6), np.empty(6), np.empty(6)
        U_next, U_norms = np.empty((DAAC_BLOCKS, 6, 6)), np.empty(DAAC_BLOCKS)
        status, theta, Q, delta_Q = daac_step(sample, self._U, *self._terms, tau, eta_err,
                                              nu_err, U_next, U_norms)
        if status != ERRORS_OK:
            raise gimbal_lock_error(theta)
        self._U, U_norms = self._robust_update(U_next, nu_err, U_norms)
        self.last = StepDiagnostics(t_s, eta_err, nu_err, tau, float(Q), float(delta_Q),
                                    "none", U_norms, True)
        return tau

