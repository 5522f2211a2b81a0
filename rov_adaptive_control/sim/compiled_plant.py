"""Optional numba kernel of the plant's sample: 10 RK4 substeps of Fossen's model in one call.

numba is an optional extra ('fast'). When it imports (and ROV_NO_NUMBA is not '1'),
`rk4_substeps` is compiled and the plant integrates a whole sample in one native call;
otherwise `ENABLED` is False and the plant keeps its numpy/scalar-Python path
(fast_dynamics.FastStateDerivative with integrators.rk4_step). The kernel performs the
same floating-point operations in the same order as that path, so both give the same
numbers (test/test_performance_paths.py checks them against each other).
"""
import math

import numpy as np

from rov_adaptive_control.compilation import ENABLED, numba


def _state_derivative(x, tau, M, D_l_ij, D_l_v, D_q_kij, D_q_v, B1_ij, B1_v, B2_ij, B2_v,
                      out):
    """out (12,) = [J(eta) nu, M^-1 (tau - C(nu) nu - D(|nu|) nu - g_F(eta))], paper eqs.
    (1)-(6); the term-by-term form of fast_dynamics.FastStateDerivative.__call__.

    Returns cos(theta) so that the caller can refuse gimbal lock like the numpy path.
    M (6,) diagonal; D_l, B1, B2 as (n, 2) int indices [i, j] and (n,) values; D_q as (n, 3)
    indices [k, i, j] (the |nu_k| block) and (n,) values.
    """
    phi, theta, psi = x[3], x[4], x[5]
    u, v, w, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    out[0] = (cpsi * cth * u + (cpsi * sth * sphi - spsi * cphi) * v
              + (spsi * sphi + cpsi * cphi * sth) * w)
    out[1] = (spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v
              + (sth * spsi * cphi - cpsi * sphi) * w)
    out[2] = -sth * u + cth * sphi * v + cth * cphi * w
    tth = sth / cth
    out[3] = p + sphi * tth * q + cphi * tth * r
    out[4] = cphi * q - sphi * r
    out[5] = (sphi * q + cphi * r) / cth
    a1, a2, a3 = M[0] * u, M[1] * v, M[2] * w
    b1, b2, b3 = M[3] * p, M[4] * q, M[5] * r
    # out[6:] holds the generalised force until it is divided by M.
    out[6] = tau[0] + (a2 * r - a3 * q)
    out[7] = tau[1] + (a3 * p - a1 * r)
    out[8] = tau[2] + (a1 * q - a2 * p)
    out[9] = tau[3] + (a2 * w - a3 * v) + (b2 * r - b3 * q)
    out[10] = tau[4] + (a3 * u - a1 * w) + (b3 * p - b1 * r)
    out[11] = tau[5] + (a1 * v - a2 * u) + (b1 * q - b2 * p)
    for n in range(D_l_v.shape[0]):
        out[6 + D_l_ij[n, 0]] -= D_l_v[n] * x[6 + D_l_ij[n, 1]]
    for n in range(D_q_v.shape[0]):
        out[6 + D_q_kij[n, 1]] -= D_q_v[n] * abs(x[6 + D_q_kij[n, 0]]) * x[6 + D_q_kij[n, 2]]
    g0, g1, g2 = sth, cth * sphi, cth * cphi
    for n in range(B1_v.shape[0]):
        j = B1_ij[n, 1]
        out[6 + B1_ij[n, 0]] -= B1_v[n] * (g0 if j == 0 else (g1 if j == 1 else g2))
    for n in range(B2_v.shape[0]):
        j = B2_ij[n, 1] - 3
        out[6 + B2_ij[n, 0]] -= B2_v[n] * (g0 if j == 0 else (g1 if j == 1 else g2))
    for i in range(6):
        out[6 + i] = out[6 + i] / M[i]
    return cth


def _rk4_substeps(x0, tau, dt, substeps, min_cos_theta, M, D_l_ij, D_l_v, D_q_kij, D_q_v,
                  B1_ij, B1_v, B2_ij, B2_v, x_out):
    """`substeps` classical RK4 steps of dt (s) from x0 (12,) with tau (6,) held, into x_out.

    Same operations as integrators.rk4_step. Returns -1 on success, else the index of the
    substep whose derivative met |cos(theta)| < min_cos_theta (or NaN); x_out[4] then holds
    that theta (rad), for the caller's GimbalLockError, and the rest of x_out is unspecified.
    """
    k1, k2, k3, k4, stage = (np.empty(12), np.empty(12), np.empty(12), np.empty(12),
                             np.empty(12))
    for i in range(12):
        x_out[i] = x0[i]
    half = 0.5 * dt
    sixth = dt / 6.0
    for s in range(substeps):
        # Each stage checks its own theta, as FastStateDerivative does on every call.
        cth = _state_derivative(x_out, tau, M, D_l_ij, D_l_v, D_q_kij, D_q_v, B1_ij, B1_v,
                                B2_ij, B2_v, k1)
        if not abs(cth) >= min_cos_theta:
            return s  # x_out[4] is that stage's theta
        for i in range(12):
            stage[i] = x_out[i] + half * k1[i]
        cth = _state_derivative(stage, tau, M, D_l_ij, D_l_v, D_q_kij, D_q_v, B1_ij, B1_v,
                                B2_ij, B2_v, k2)
        if not abs(cth) >= min_cos_theta:
            x_out[4] = stage[4]
            return s
        for i in range(12):
            stage[i] = x_out[i] + half * k2[i]
        cth = _state_derivative(stage, tau, M, D_l_ij, D_l_v, D_q_kij, D_q_v, B1_ij, B1_v,
                                B2_ij, B2_v, k3)
        if not abs(cth) >= min_cos_theta:
            x_out[4] = stage[4]
            return s
        for i in range(12):
            stage[i] = x_out[i] + dt * k3[i]
        cth = _state_derivative(stage, tau, M, D_l_ij, D_l_v, D_q_kij, D_q_v, B1_ij, B1_v,
                                B2_ij, B2_v, k4)
        if not abs(cth) >= min_cos_theta:
            x_out[4] = stage[4]
            return s
        for i in range(12):
            x_out[i] = x_out[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return -1


if ENABLED:
    # cache=True: worker processes of a sweep load the machine code instead of compiling.
    # error_model="numpy": cos(theta) = 0 gives inf, then the gimbal-lock refusal, as in
    # the numpy path, instead of a ZeroDivisionError raised inside the kernel.
    _state_derivative = numba.njit(cache=True, error_model="numpy")(_state_derivative)
    rk4_substeps = numba.njit(cache=True, error_model="numpy")(_rk4_substeps)
else:
    rk4_substeps = None
