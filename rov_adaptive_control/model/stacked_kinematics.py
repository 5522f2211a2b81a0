"""J(eta)^-1 and nu = J^-1 eta_dot for N poses at once, with the numbers of kinematics.J_inv.

Fossen 2011, eqs. 2.18, 2.30, 2.40; frames and units as in rov_adaptive_control.model.kinematics.
Every entry is formed by the same IEEE operations, in the same order, as kinematics builds
it from Python floats, so row n equals J_inv(eta[n]) bit for bit; the tests check it.
"""
import math

import numpy as np

from rov_adaptive_control.model.kinematics import MIN_COS_THETA


def scalar_map(function, x: np.ndarray) -> np.ndarray:
    """function (float -> float) at every element of x, as an array of x's shape.

    On Python floats, so that math's libm calls are the ones the scalar code makes:
    numpy's SIMD loops for sin, cos and power may round differently in the last bit
    (power does on AVX-512 CPUs).
    """
    x = np.asarray(x, dtype=float)
    return np.array(list(map(function, x.ravel().tolist())), dtype=float).reshape(x.shape)


def _cos(angle: float) -> float:
    # math.cos raises on +-inf where kinematics (through numpy) gives NaN.
    return math.cos(angle) if math.isfinite(angle) else math.nan


def _sin(angle: float) -> float:
    return math.sin(angle) if math.isfinite(angle) else math.nan


def gimbal_locked(theta: np.ndarray) -> np.ndarray:
    """(N,) bool: where kinematics.J_inv would raise GimbalLockError for pitch theta (N,)
    rad, i.e. theta is not finite or within GIMBAL_LOCK_MARGIN_RAD of +-pi/2."""
    theta = np.asarray(theta, dtype=float)
    return ~np.isfinite(theta) | (np.abs(scalar_map(_cos, theta)) < MIN_COS_THETA)


def J_inv_many(eta: np.ndarray) -> np.ndarray:
    """(N, 6, 6): J(eta[n])^-1 = diag(R_zyx^T, T^-1) of every pose eta (N, 6), no check.

    Rows whose theta is gimbal-locked (see gimbal_locked) are computed all the same; the
    caller decides what they mean.
    """
    eta = np.asarray(eta, dtype=float)
    cphi, sphi = scalar_map(_cos, eta[:, 3]), scalar_map(_sin, eta[:, 3])
    cth, sth = scalar_map(_cos, eta[:, 4]), scalar_map(_sin, eta[:, 4])
    cpsi, spsi = scalar_map(_cos, eta[:, 5]), scalar_map(_sin, eta[:, 5])
    out = np.zeros((eta.shape[0], 6, 6))
    # R_zyx rows (eq. 2.18) written into the columns of the top block: R^T.
    out[:, 0, 0] = cpsi * cth
    out[:, 1, 0] = -spsi * cphi + cpsi * sth * sphi
    out[:, 2, 0] = spsi * sphi + cpsi * cphi * sth
    out[:, 0, 1] = spsi * cth
    out[:, 1, 1] = cpsi * cphi + sphi * sth * spsi
    out[:, 2, 1] = -cpsi * sphi + sth * spsi * cphi
    out[:, 0, 2] = -sth
    out[:, 1, 2] = cth * sphi
    out[:, 2, 2] = cth * cphi
    # T^-1 (eq. 2.30).
    out[:, 3, 3] = 1.0
    out[:, 3, 5] = -sth
    out[:, 4, 4] = cphi
    out[:, 4, 5] = cth * sphi
    out[:, 5, 4] = -sphi
    out[:, 5, 5] = cth * cphi
    return out


def matvec_many(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(N, 6): A[n] @ x[n] for A (N, 6, 6) or one (6, 6) for every n, and x (N, 6).

    A stacked np.matmul runs the same BLAS matrix-vector product per row as A[n] @ x[n];
    x @ A.T would be one matrix-matrix product, whose rounding differs.
    """
    return np.matmul(A, np.asarray(x, dtype=float)[:, :, None])[:, :, 0]


def body_velocities(eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
    """(N, 6): nu[n] = J(eta[n])^-1 eta_dot[n] (Fossen eq. 2.40), FRD, m/s and rad/s, for
    poses eta (N, 6) NED and their rates eta_dot (N, 6); no gimbal-lock check."""
    return matvec_many(J_inv_many(eta), eta_dot)
