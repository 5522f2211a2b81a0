"""Optional numba kernels of one control step: DAC (eqs. (19)-(47)), DAAC (eqs. (48)-(52)).

numba is an optional extra ('fast'). When it imports (and ROV_NO_NUMBA is not '1'),
`dac_step` and `daac_step` are compiled and laws.DAC / laws.DAAC run a whole sample in one
native call: tracking errors (19)-(20) with J and J^-1 at eta_m and at the Euler-predicted
pose, the regressor and phi, the wrench, the estimate update and the diagnostics. Otherwise
`ENABLED` is False and the laws keep their numpy path (tracking.py, regressor.py, laws.py).

Each kernel performs the numpy path's operations term by term, with loops for the matrix
products; the sums run in another order than BLAS and einsum, so both agree to rounding,
not bit for bit (test/test_compiled_laws.py). Only numpy and numba are imported here: the
controller node and the offline simulator share these kernels.

Arrays are float64, C-contiguous. Vectors are (6,), matrices (6, 6); U, U_next and masks
(n_blocks, 6, 6); eta in NED (m, rad), nu and tau in the body frame FRD.
"""
import functools
import math

import numpy as np

# One switch for both kernels (rov_adaptive_control.compilation).
from rov_adaptive_control.compilation import ENABLED, numba

# Rows of the kernels' inputs (6, 6), one sample's measurement and references.
INPUT_ROWS = ("eta_m", "nu_m", "eta_r,n", "eta_r_dot,n", "eta_r,n+1", "eta_r_dot,n+1")
# Rows of the per-gains constants stack (n, 6, 6) the kernels read. DAAC needs the first three.
K_P, K_V, M_LOWER = 0, 1, 2
VELOCITY_CONTRACTION = 3  # I - h M_lower^-1 K_v (zero below laws.ZERO_CONTRACTION_NORM)
POSE_CONTRACTION = 4      # I - h K_p
M_LOWER_OVER_H = 5        # M_lower / h
H_M_LOWER_INV = 6         # h M_lower^-1
GRADIENT_OF_E = 7         # 2h M_lower^-1: d|e|^2/dphi = 2h M_lower^-1 e
B_BAR_MAP = 8             # 2h (I - h M_lower^-1 K_v)
ETA_DECAY = 9             # (I - h K_p)^T (I - h K_p) - I
NU_DECAY = 10             # (I - h M_lower^-1 K_v)^T (I - h M_lower^-1 K_v) - I
DAC_CONSTANTS = 11
DAAC_CONSTANTS = 3

# The kernels' return value: an index into BRANCHES (DAC's tau2 branch; DAAC returns NONE),
# or a refusal of J at the measured or at the predicted pose (its theta in scalars[THETA]).
BRANCHES = ("root", "real_part", "vertex", "none")
ROOT, REAL_PART, VERTEX, NONE = range(4)
GIMBAL_LOCK_AT_MEASUREMENT = -1
GIMBAL_LOCK_AT_PREDICTION = -2
# Entries of the kernels' scalars output (3,).
Q, DELTA_Q, THETA = 0, 1, 2
N_REGRESSOR_BLOCKS = 15  # regressor.N_BLOCKS (not imported: this module needs numpy only)


def _jacobians(eta, min_cos_theta, J, J_inv):
    """J(eta) and J(eta)^-1 (6, 6) into J and J_inv, kinematics.J_and_inverse term by term.

    Returns False, touching neither, when |cos(theta)| < min_cos_theta or theta is not
    finite (kinematics' gimbal-lock refusal).
    """
    cth = math.cos(eta[4])
    if not abs(cth) >= min_cos_theta:
        return False
    cphi, sphi = math.cos(eta[3]), math.sin(eta[3])
    sth = math.sin(eta[4])
    cpsi, spsi = math.cos(eta[5]), math.sin(eta[5])
    J[:] = 0.0
    J_inv[:] = 0.0
    # R_zyx, Fossen eq. 2.18; J_inv holds its transpose.
    R = ((cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth),
         (spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi),
         (-sth, cth * sphi, cth * cphi))
    for i in range(3):
        for j in range(3):
            J[i, j] = R[i][j]
            J_inv[j, i] = R[i][j]
    # T (Fossen eq. 2.29) and T^-1 (eq. 2.30).
    tth = sth / cth
    J[3, 3], J[3, 4], J[3, 5] = 1.0, sphi * tth, cphi * tth
    J[4, 4], J[4, 5] = cphi, -sphi
    J[5, 4], J[5, 5] = sphi / cth, cphi / cth
    J_inv[3, 3], J_inv[3, 5] = 1.0, -sth
    J_inv[4, 4], J_inv[4, 5] = cphi, cth * sphi
    J_inv[5, 4], J_inv[5, 5] = -sphi, cth * cphi
    return True


def _pose_error(eta, eta_r, out):
    """out (6,) = eta - eta_r with the angle errors wrapped to (-pi, pi], kinematics.pose_error.

    numba's float % has Python's semantics (sign of the divisor), as _wrap_scalar relies on.
    """
    for i in range(6):
        out[i] = eta[i] - eta_r[i]
    for i in range(3, 6):
        wrapped = (out[i] + math.pi) % (2.0 * math.pi) - math.pi
        out[i] = math.pi if wrapped == -math.pi else wrapped


def _matvec(A, x, out):
    """out (6,) = A (6, 6) @ x (6,)."""
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += A[i, j] * x[j]
        out[i] = s


def _dot(x, y):
    s = 0.0
    for i in range(6):
        s += x[i] * y[i]
    return s


def _quadratic_form(x, A, y):
    """x^T A y, summed as numpy's (x @ A) @ y."""
    s = 0.0
    for j in range(6):
        row = 0.0
        for i in range(6):
            row += x[i] * A[i, j]
        s += row * y[j]
    return s


def _tracking_errors(inputs, K_p, h, min_cos_theta, eta_err, nu_err, v_ref, J_n, v_ref_next,
                     a, scalars):
    """tracking.tracking_errors: eta~_n, nu~_n, v_ref,n, J_n, v_ref,n+1 and a, eqs. (19)-(20).

    inputs : (6, 6), rows as INPUT_ROWS. Returns 0, or a GIMBAL_LOCK_* code with that theta
    in scalars[THETA]; nothing after the refusal is computed.
    """
    eta_m, nu_m, eta_r, eta_r_dot = inputs[0], inputs[1], inputs[2], inputs[3]
    eta_r_next, eta_r_dot_next = inputs[4], inputs[5]
    J_n_inv = np.empty((6, 6))
    if not _jacobians(eta_m, min_cos_theta, J_n, J_n_inv):
        scalars[THETA] = eta_m[4]
        return GIMBAL_LOCK_AT_MEASUREMENT
    work = np.empty(6)
    other = np.empty(6)
    _pose_error(eta_m, eta_r, eta_err)
    _matvec(K_p, eta_err, work)
    for i in range(6):
        work[i] = eta_r_dot[i] - work[i]
    _matvec(J_n_inv, work, v_ref)
    for i in range(6):
        nu_err[i] = nu_m[i] - v_ref[i]
    # Euler prediction of the pose, eq. (10)/(16), and the errors there.
    eta_pred = np.empty(6)
    _matvec(J_n, nu_m, work)
    for i in range(6):
        eta_pred[i] = eta_m[i] + h * work[i]
    J_pred, J_pred_inv = np.empty((6, 6)), np.empty((6, 6))
    if not _jacobians(eta_pred, min_cos_theta, J_pred, J_pred_inv):
        scalars[THETA] = eta_pred[4]
        return GIMBAL_LOCK_AT_PREDICTION
    eta_err_next = np.empty(6)
    _pose_error(eta_pred, eta_r_next, eta_err_next)
    _matvec(K_p, eta_err_next, work)
    for i in range(6):
        work[i] = eta_r_dot_next[i] - work[i]
    _matvec(J_pred_inv, work, v_ref_next)
    _matvec(J_n, nu_err, work)
    _pose_error(eta_r_next, eta_r, other)
    for i in range(6):
        a[i] = h * (work[i] + eta_r_dot[i]) - other[i]
    return 0


def _regressor_vectors(eta, nu, x):
    """x (15, 6): nu_i nu, nu, |nu_i| nu, g1, g2 (regressor.regressor_vectors)."""
    x[:] = 0.0
    for i in range(6):
        for j in range(6):
            x[i, j] = nu[i] * nu[j]
            x[7 + i, j] = abs(nu[i]) * nu[j]
        x[6, i] = nu[i]
    cth = math.cos(eta[4])
    trig = (math.sin(eta[4]), cth * math.sin(eta[3]), cth * math.cos(eta[3]))
    for i in range(3):
        x[13, i] = trig[i]
        x[14, 3 + i] = trig[i]


def _phi(U, masks, x, out):
    """out (6,) = phi(U; eta, nu) = sum_k (U_k o masks_k) x_k over the 15 regressor blocks."""
    for i in range(6):
        s = 0.0
        for k in range(N_REGRESSOR_BLOCKS):
            for j in range(6):
                s += U[k, i, j] * masks[k, i, j] * x[k, j]
        out[i] = s


def _update(U, masks, w, x, Gamma, alphas, scalar_gamma, scale, U_next):
    """U_next = (U - scale Gamma_k G_k) o masks_k with G_k = masks_k o (w x_k^T), per block k.

    x : (n_blocks, 6), the row each block's gradient takes (DAAC's last row is d). Gamma
    (n_blocks, 6, 6), or alphas (n_blocks,) when scalar_gamma (Gamma_k = alpha_k I).
    U_next may be U: each entry of the step depends on the gradient only.
    """
    for k in range(U.shape[0]):
        for i in range(6):
            for j in range(6):
                if scalar_gamma:
                    step = alphas[k] * (masks[k, i, j] * (w[i] * x[k, j]))
                else:
                    step = 0.0
                    for m in range(6):
                        step += Gamma[k, i, m] * (masks[k, m, j] * (w[m] * x[k, j]))
                U_next[k, i, j] = (U[k, i, j] - scale * step) * masks[k, i, j]


def _norms(U, masks, out):
    """out (n_blocks,) = Frobenius norms of the masked U_k."""
    for k in range(U.shape[0]):
        s = 0.0
        for i in range(6):
            for j in range(6):
                entry = U[k, i, j] * masks[k, i, j]
                s += entry * entry
        out[k] = math.sqrt(s)


def _dac_step(inputs, h, vertex_rule, constants, Gamma, alphas, scalar_gamma, masks,
              min_cos_theta, U, U_next, adapt, nu_prev, tau_prev, tau, eta_err, nu_err, U_norms,
              nu_kept, scalars):
    """One DAC step (laws.DAC.step): tau_n into tau, the raw update (33)-(34) into U_next.

    inputs : (6, 6), rows as INPUT_ROWS; h : s; vertex_rule : tau2_rule "vertex".
    constants : (DAC_CONSTANTS, 6, 6), rows as the indices above. adapt : whether
    nu_m,n-1 = nu_prev and tau_(n-1) = tau_prev exist (no update otherwise; U_next is then
    U). nu_kept receives nu_m for the next step's p_bar. scalars receives Q (17) and
    delta_Q_pred (25). Returns the tau2 branch index, or a GIMBAL_LOCK_* code (then only
    scalars[THETA] is written).
    """
    v_ref, J_n = np.empty(6), np.empty((6, 6))
    v_ref_next, a = np.empty(6), np.empty(6)
    status = _tracking_errors(inputs, constants[K_P], h, min_cos_theta, eta_err, nu_err, v_ref,
                              J_n, v_ref_next, a, scalars)
    if status != 0:
        return status
    eta_m, nu_m = inputs[0], inputs[1]
    x = np.empty((N_REGRESSOR_BLOCKS, 6))
    _regressor_vectors(eta_m, nu_m, x)
    r_hat = np.empty(6)
    _phi(U, masks, x, r_hat)
    for i in range(6):
        r_hat[i] = -r_hat[i]  # eq. (24)
    work, other = np.empty(6), np.empty(6)
    # tau1, eq. (23): -K_v nu~ - (M_lower/h)(v_ref,n - v_ref,n+1) - r_hat.
    _matvec(constants[K_V], nu_err, work)
    for i in range(6):
        other[i] = v_ref[i] - v_ref_next[i]
    tau1 = np.empty(6)
    _matvec(constants[M_LOWER_OVER_H], other, tau1)
    for i in range(6):
        tau1[i] = -work[i] - tau1[i] - r_hat[i]
    b_bar = np.empty(6)
    _matvec(constants[B_BAR_MAP], nu_err, b_bar)  # eq. (30)
    for i in range(6):
        work[i] = 2.0 * a[i]
    c_bar = _quadratic_form(work, constants[POSE_CONTRACTION], eta_err) + _dot(a, a)
    # tau2_bar: eq. (32) with the minimum-norm root, else the real part / vertex (46).
    h2 = h ** 2
    tau2_bar = np.empty(6)
    for i in range(6):
        tau2_bar[i] = -b_bar[i] / (2.0 * h2)
    if vertex_rule:
        branch = VERTEX
    else:
        discriminant = _dot(b_bar, b_bar) - 4.0 * h2 * c_bar
        if discriminant < 0.0:
            branch = REAL_PART
        else:
            branch = ROOT
            o_b = 0.0
            for i in range(6):
                o_b += b_bar[i]
            sign = 1.0 if o_b >= 0.0 else -1.0
            shift = sign * math.sqrt(discriminant / 6.0) / (2.0 * h2)
            for i in range(6):
                tau2_bar[i] = tau2_bar[i] + shift
    tau2 = np.empty(6)
    _matvec(constants[M_LOWER], tau2_bar, tau2)  # eq. (31)
    for i in range(6):
        tau[i] = tau1[i] + tau2[i]  # eq. (22)

    if adapt:
        # p_bar = M_lower (nu_m,n - nu_m,n-1)/h - tau_(n-1) (Sec. III-C).
        for i in range(6):
            other[i] = nu_m[i] - nu_prev[i]
        p_bar = np.empty(6)
        _matvec(constants[M_LOWER], other, p_bar)
        for i in range(6):
            p_bar[i] = p_bar[i] / h - tau_prev[i]
        # e: the predicted nu~_(n+1) with M_lower for M (the note, (33)-(34)).
        for i in range(6):
            other[i] = tau2[i] + p_bar[i] - r_hat[i]
        _matvec(constants[H_M_LOWER_INV], other, work)
        e = np.empty(6)
        _matvec(constants[VELOCITY_CONTRACTION], nu_err, e)
        for i in range(6):
            e[i] = e[i] + work[i]
        _matvec(constants[GRADIENT_OF_E], e, work)
        _update(U, masks, work, x, Gamma, alphas, scalar_gamma, 1.0, U_next)
    else:
        U_next[:] = U
    for i in range(6):
        nu_kept[i] = nu_m[i]
    _norms(U_next, masks, U_norms)
    scalars[DELTA_Q] = (h * h * _dot(tau2_bar, tau2_bar) + _dot(b_bar, tau2_bar) + c_bar
                        + _quadratic_form(eta_err, constants[ETA_DECAY], eta_err)
                        + _quadratic_form(nu_err, constants[NU_DECAY], nu_err))  # eq. (25)
    scalars[Q] = _dot(eta_err, eta_err) + _dot(nu_err, nu_err)  # eq. (17)
    return branch


def _daac_step(inputs, h, constants, Gamma, alphas, scalar_gamma, masks, min_cos_theta, U,
               U_next, tau, eta_err, nu_err, U_norms, scalars):
    """One DAAC step (laws.DAAC.step): tau_n (48) into tau, the raw update (52) into U_next.

    constants : (DAAC_CONSTANTS, 6, 6); U (16, 6, 6) with U[15] = U_16, the estimate of M.
    scalars receives Q and delta_Q_pred. Returns NONE, or a GIMBAL_LOCK_* code.
    """
    v_ref, J_n = np.empty(6), np.empty((6, 6))
    v_ref_next, a = np.empty(6), np.empty(6)
    status = _tracking_errors(inputs, constants[K_P], h, min_cos_theta, eta_err, nu_err, v_ref,
                              J_n, v_ref_next, a, scalars)
    if status != 0:
        return status
    eta_m, nu_m = inputs[0], inputs[1]
    # Rows 0-14: the regressor vectors; row 15: d, eq. (51), the row of U_16's gradient.
    x = np.empty((N_REGRESSOR_BLOCKS + 1, 6))
    _regressor_vectors(eta_m, nu_m, x[:N_REGRESSOR_BLOCKS])
    d = x[N_REGRESSOR_BLOCKS]
    for i in range(6):
        d[i] = (v_ref_next[i] - v_ref[i]) / h
    # eq. (48): phi(U) + U_16 d - K_v nu~ - J_n^T eta~.
    phi_U, work = np.empty(6), np.empty(6)
    _phi(U, masks, x, phi_U)
    _matvec(U[N_REGRESSOR_BLOCKS], d, work)
    for i in range(6):
        phi_U[i] = phi_U[i] + work[i]
    _matvec(constants[K_V], nu_err, work)
    for i in range(6):
        phi_U[i] = phi_U[i] - work[i]
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += J_n[j, i] * eta_err[j]
        tau[i] = phi_U[i] - s
    _update(U, masks, nu_err, x, Gamma, alphas, scalar_gamma, h, U_next)  # eq. (52)
    _norms(U_next, masks, U_norms)
    scalars[Q] = 0.5 * (_dot(eta_err, eta_err)
                        + _quadratic_form(nu_err, constants[M_LOWER], nu_err))
    scalars[DELTA_Q] = -h * (_quadratic_form(eta_err, constants[K_P], eta_err)
                             + _quadratic_form(nu_err, constants[K_V], nu_err))
    return NONE


@functools.cache
def warm_up() -> None:
    """Run both kernels once on a zero sample, with the argument types laws.py passes, so
    that numba loads them from its cache (or compiles them, the first time) now rather than
    at a controller's first sample. Does the work once per process."""
    if not ENABLED:
        return
    z = np.zeros
    n = N_REGRESSOR_BLOCKS
    dac_step(z((6, 6)), 0.05, False, z((DAC_CONSTANTS, 6, 6)), z((n, 6, 6)), z(n), True,
             z((n, 6, 6)), 0.5, z((n, 6, 6)), z((n, 6, 6)), True, z(6), z(6), z(6), z(6), z(6),
             z(n), z(6), z(3))
    n += 1
    daac_step(z((6, 6)), 0.05, z((DAAC_CONSTANTS, 6, 6)), z((n, 6, 6)), z(n), True,
              z((n, 6, 6)), 0.5, z((n, 6, 6)), z((n, 6, 6)), z(6), z(6), z(6), z(n), z(3))


if ENABLED:
    # cache=True: the controller node, the simulator and a sweep's workers load the machine
    # code instead of compiling it. error_model="numpy": a division by zero gives inf or NaN,
    # as numpy does, instead of raising inside the kernel.
    _jit = numba.njit(cache=True, error_model="numpy")
    _jacobians = _jit(_jacobians)
    _pose_error = _jit(_pose_error)
    _matvec = _jit(_matvec)
    _dot = _jit(_dot)
    _quadratic_form = _jit(_quadratic_form)
    _tracking_errors = _jit(_tracking_errors)
    _regressor_vectors = _jit(_regressor_vectors)
    _phi = _jit(_phi)
    _update = _jit(_update)
    _norms = _jit(_norms)
    dac_step = _jit(_dac_step)
    daac_step = _jit(_daac_step)
else:
    dac_step = daac_step = None
