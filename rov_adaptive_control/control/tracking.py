"""Tracking errors and their one-step-ahead prediction, paper eqs. (10), (16), (19)-(20).

Both designs use these; the note, 'Errors and references (19)-(20)'.
"""
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.model.kinematics import J_and_inverse, J_inv, pose_error


@dataclass(frozen=True, eq=False)
class TrackingErrors:
    """The errors of one sample n. All (6,); J_n (6, 6).

    eta_err : eta~_n = eta_m,n - eta_r,n, m and rad (angles wrapped).
    v_ref : v_ref,n = J_n^-1 (eta_r_dot,n - K_p eta~_n), body frame FRD.
    nu_err : nu~_n = nu_m,n - v_ref,n.
    eta_err_next, v_ref_next : the same at t_(n+1), from the Euler-predicted pose.
    a : h (J_n nu~_n + eta_r_dot,n) + eta_r,n - eta_r,n+1, so that
        eta~_(n+1) = (I - h K_p) eta~_n + a (the note's eq. (30)-(32) terms).
    """
    eta_err: np.ndarray
    nu_err: np.ndarray
    v_ref: np.ndarray
    J_n: np.ndarray
    eta_err_next: np.ndarray
    v_ref_next: np.ndarray
    a: np.ndarray


def tracking_errors(eta_m, nu_m, ref_n, ref_n1, K_p: np.ndarray, h_s: float) -> TrackingErrors:
    """Errors at t_n and predicted at t_(n+1).

    eta_m, nu_m : (6,) measured pose (NED) and body velocity (FRD).
    ref_n, ref_n1 : references at t_n and t_(n+1), with eta_r and eta_r_dot (6,) each.
    """
    J_n, J_n_inv = J_and_inverse(eta_m)
    eta_err = pose_error(eta_m, ref_n.eta_r)
    v_ref = J_n_inv @ (ref_n.eta_r_dot - K_p @ eta_err)
    nu_err = nu_m - v_ref
    eta_pred = eta_m + h_s * (J_n @ nu_m)  # eq. (10)/(16)
    eta_err_next = pose_error(eta_pred, ref_n1.eta_r)
    v_ref_next = J_inv(eta_pred) @ (ref_n1.eta_r_dot - K_p @ eta_err_next)
    a = h_s * (J_n @ nu_err + ref_n.eta_r_dot) - pose_error(ref_n1.eta_r, ref_n.eta_r)
    return TrackingErrors(eta_err, nu_err, v_ref, J_n, eta_err_next, v_ref_next, a)
