"""Classical 4th-order Runge-Kutta integration of the plant over one sample, tau held (ZOH).

A kernel (rov_adaptive_control.compilation) over model.fossen.state_derivative: compiled by
numba where enabled (a whole sample in one native call), the same code as Python otherwise.
"""
import numpy as np

from rov_adaptive_control.compilation import kernel
from rov_adaptive_control.model.fossen import WORK_SHAPE, state_derivative


def rk4_sample(x0, tau, M_RB_diag, M_A_diag, D_index, D_value, g_index, g_value,
               dt_s: float, substeps: int, x_out) -> bool:
    """`substeps` classical RK4 steps of dt_s (s) of x_dot = state_derivative(x, tau) from
    x0 (12,) = [eta, nu], with tau (6,) N and N m held over all of them, into x_out (12,).

    M_RB_diag ... g_value : the mass configuration's model.fossen.BodyTerms, as separate
    arrays (rk4_sample(x0, tau, *body.terms, dt_s, substeps, x_out): numba types separate
    arrays faster than a tuple of them at each call from Python). Returns True on success; False where a stage's derivative is refused (its pitch is
    gimbal-locked, kinematics.pitch_is_locked): x_out then holds that stage's state
    (x_out[4] its theta, rad), not an integrated one. One return, after the loop: with
    early returns numba would count references on the arrays at every call.
    """
    work, p = np.empty(WORK_SHAPE), np.empty(6)
    k, stage = np.empty((4, 12)), np.empty(12)  # k[s]: the derivative at stage s
    for i in range(12):
        x_out[i] = x0[i]
        stage[i] = x0[i]
    ok = True
    n = 0
    while ok and n < substeps:
        s = 0
        while ok and s < 4:
            if s > 0:  # stages s = 1, 2, 3 start at x + (dt/2, dt/2, dt) k[s - 1]
                step = dt_s if s == 3 else 0.5 * dt_s
                for i in range(12):
                    stage[i] = x_out[i] + step * k[s - 1, i]
            ok = state_derivative(stage, tau, M_RB_diag, M_A_diag, D_index, D_value,
                                  g_index, g_value, work, p, k[s])
            s += 1
        if ok:
            for i in range(12):
                x_out[i] = x_out[i] + (dt_s / 6.0) * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i]
                                                      + k[3, i])
                stage[i] = x_out[i]
        n += 1
    if not ok:
        for i in range(12):
            x_out[i] = stage[i]
    return ok


rk4_sample = kernel(rk4_sample)
