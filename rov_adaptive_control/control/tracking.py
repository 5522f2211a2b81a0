"""Tracking errors and their one-step-ahead prediction, paper eqs. (10), (16), (19)-(20).

Both designs use these (docs/equations.md, section 4). `sample_errors` is a kernel
(rov_adaptive_control.compilation) that the laws' compiled steps call; `tracking_errors` is
its checked form for Python callers. J and J^-1 come from kinematics.jacobians, with its
gimbal-lock rule.
"""
from collections import namedtuple

import numpy as np

from rov_adaptive_control.compilation import kernel
from rov_adaptive_control.products import matvec
from rov_adaptive_control.model.kinematics import gimbal_lock_error, jacobians, pose_difference

# A sample (6, 6), the one input array of the laws' kernels: these rows, the measurement at
# t_n and the references at t_n and t_(n+1). stack_sample builds it.
SAMPLE_ROWS = ("eta_m", "nu_m", "ref_n.eta_r", "ref_n.eta_r_dot", "ref_n1.eta_r",
               "ref_n1.eta_r_dot")
ETA_M, NU_M, ETA_R, ETA_R_DOT, ETA_R_NEXT, ETA_R_DOT_NEXT = range(6)
# sample_errors' status: the errors exist, or J was refused at the measured pose eta_m,n or at
# the Euler-predicted pose eta_(n+1) (its theta is returned with the status).
ERRORS_OK = 0
LOCKED_AT_MEASUREMENT = 1
LOCKED_AT_PREDICTION = 2

TrackingErrors = namedtuple(
    "TrackingErrors", "eta_err nu_err v_ref J_n eta_pred eta_err_next v_ref_next a")
TrackingErrors.__doc__ = """The errors of one sample n. All (6,); J_n (6, 6).

eta_err : eta~_n = eta_m,n - eta_r,n, m and rad (angles wrapped), eq. (19).
nu_err : nu~_n = nu_m,n - v_ref,n, body frame FRD, eq. (20).
v_ref : v_ref,n = J_n^-1 (eta_r_dot,n - K_p eta~_n), J_n = J(eta_m,n).
eta_pred : eta_(n+1) = eta_m,n + h J_n nu_m,n, the Euler prediction (10)/(16).
eta_err_next, v_ref_next : eta~ and v_ref at t_(n+1), at eta_pred and the reference there.
a : h (J_n nu~_n + eta_r_dot,n) + eta_r,n - eta_r,n+1 (angles wrapped), so that
    eta~_(n+1) = (I - h K_p) eta~_n + a (the terms of b_bar, c_bar in (30)-(32)).
"""


def sample_errors(sample, K_p, h_s):
    """(status, theta, TrackingErrors) of one sample, eqs. (10), (16), (19)-(20). A kernel.

    sample : (6, 6) float64, rows as SAMPLE_ROWS: eta_m (NED, m and rad) and nu_m (FRD, m/s
    and rad/s) measured at t_n, eta_r and eta_r_dot at t_n and at t_(n+1). K_p : (6, 6) 1/s;
    h_s : s. status is ERRORS_OK, or LOCKED_AT_MEASUREMENT / LOCKED_AT_PREDICTION with that
    pose's theta (rad); the errors are then NaN, unread.
    """
    eta_m, nu_m = sample[ETA_M], sample[NU_M]
    eta_r, eta_r_dot = sample[ETA_R], sample[ETA_R_DOT]
    eta_r_next, eta_r_dot_next = sample[ETA_R_NEXT], sample[ETA_R_DOT_NEXT]
    J_n, J_n_inv = np.empty((6, 6)), np.empty((6, 6))
    if not jacobians(eta_m, J_n, J_n_inv):
        return LOCKED_AT_MEASUREMENT, float(eta_m[4]), _unread_errors()
    eta_err = pose_difference(eta_m, eta_r)
    v_ref = matvec(J_n_inv, eta_r_dot - matvec(K_p, eta_err))
    nu_err = nu_m - v_ref
    eta_pred = eta_m + h_s * matvec(J_n, nu_m)  # eq. (10)/(16)
    J_pred, J_pred_inv = np.empty((6, 6)), np.empty((6, 6))
    if not jacobians(eta_pred, J_pred, J_pred_inv):
        return LOCKED_AT_PREDICTION, float(eta_pred[4]), _unread_errors()
    eta_err_next = pose_difference(eta_pred, eta_r_next)
    v_ref_next = matvec(J_pred_inv, eta_r_dot_next - matvec(K_p, eta_err_next))
    a = h_s * (matvec(J_n, nu_err) + eta_r_dot) - pose_difference(eta_r_next, eta_r)
    return ERRORS_OK, 0.0, TrackingErrors(eta_err, nu_err, v_ref, J_n, eta_pred, eta_err_next,
                                          v_ref_next, a)


def _unread_errors():
    """NaN TrackingErrors, the placeholder of a refused sample (a kernel's return types are
    the same on every path)."""
    nan6 = np.full(6, np.nan)
    return TrackingErrors(nan6, nan6, nan6, np.full((6, 6), np.nan), nan6, nan6, nan6, nan6)


_unread_errors = kernel(_unread_errors)
sample_errors = kernel(sample_errors)


def as_vector(value, name: str) -> np.ndarray:
    """value as a new float64 (6,) array; ValueError naming it otherwise."""
    vector = np.array(value, dtype=np.float64)
    if vector.shape != (6,):
        raise ValueError(f"{name} must be a 6-vector, got shape {vector.shape}")
    return vector


def stack_sample(eta_m, nu_m, ref_n, ref_n1) -> np.ndarray:
    """The sample (6, 6) of the kernels, rows SAMPLE_ROWS, as a new float64 array.

    eta_m, nu_m : (6,) measured pose (NED) and body velocity (FRD); ref_n, ref_n1 :
    references at t_n and t_(n+1) with eta_r and eta_r_dot (6,) each. ValueError naming the
    first one that is not a 6-vector.
    """
    rows = (eta_m, nu_m, ref_n.eta_r, ref_n.eta_r_dot, ref_n1.eta_r, ref_n1.eta_r_dot)
    try:
        sample = np.array(rows, dtype=np.float64)
    except ValueError:  # rows of different shapes
        sample = None
    if sample is None or sample.shape != (6, 6):
        for name, row in zip(SAMPLE_ROWS, rows):
            as_vector(row, name)
        raise ValueError(f"a sample is six 6-vectors, got shape {sample.shape}")
    return sample


def tracking_errors(eta_m, nu_m, ref_n, ref_n1, K_p: np.ndarray, h_s: float) -> TrackingErrors:
    """Errors at t_n and predicted at t_(n+1) (sample_errors, checked).

    eta_m, nu_m : (6,) measured pose (NED) and body velocity (FRD).
    ref_n, ref_n1 : references at t_n and t_(n+1), with eta_r and eta_r_dot (6,) each.
    K_p : (6, 6) 1/s; h_s : s. Raises GimbalLockError near theta = +-pi/2 at the measured or
    at the predicted pose, ValueError for an input that is not a 6-vector.
    """
    status, theta, errors = sample_errors(stack_sample(eta_m, nu_m, ref_n, ref_n1),
                                          np.array(K_p, dtype=np.float64), float(h_s))
    if status != ERRORS_OK:
        raise gimbal_lock_error(theta)
    return errors
