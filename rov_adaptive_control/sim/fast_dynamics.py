"""The plant's right-hand side in scalar arithmetic, for speed.

Computes exactly what RigidBody.state_derivative computes with matrices (paper eqs.
(1)-(6), Fossen's C, D and g_F), term by term on the nonzero entries: at this size numpy's
per-call cost dominates, and the plant evaluates it 40 times per sample. The tests check it
against the matrix form. `integrate` runs a sample's RK4 substeps either through
rov_adaptive_control.sim.compiled_plant (numba, when available) or through integrators.rk4_step on this
right-hand side; both give the same numbers.
"""
import math

import numpy as np

from rov_adaptive_control.model.kinematics import GIMBAL_LOCK_MARGIN_RAD, GimbalLockError
from rov_adaptive_control.sim import compiled_plant as compiled
from rov_adaptive_control.sim.integrators import rk4_step

_MIN_COS_THETA = math.sin(GIMBAL_LOCK_MARGIN_RAD)


def gimbal_lock_error(theta: float) -> GimbalLockError:
    """The refusal of T(phi, theta) at theta (rad), raised by both integration paths."""
    return GimbalLockError(f"theta = {theta!r} rad is within {GIMBAL_LOCK_MARGIN_RAD} rad "
                           "of +-pi/2: T(phi, theta) is singular there")


def _packed(terms: tuple, n_indices: int) -> tuple:
    """(indices (n, n_indices) int64, values (n,)) of nonzero terms, for the kernel."""
    indices = np.array([t[:n_indices] for t in terms], dtype=np.int64).reshape(-1, n_indices)
    return indices, np.array([t[-1] for t in terms], dtype=float)


def _nonzeros(matrix: np.ndarray) -> tuple:
    return tuple((int(i), int(j), float(matrix[i, j])) for i, j in zip(*np.nonzero(matrix)))


class FastStateDerivative:
    """f(x, tau) -> x_dot (12,) for x = [eta, nu], of one RigidBody configuration."""

    def __init__(self, body):
        self.M = tuple(float(m) for m in body.M_diag)
        self.D_l = _nonzeros(body.D_l)
        self.D_q = tuple((k, i, j, v) for k in range(6) for i, j, v in _nonzeros(body.D_q[k]))
        self.B1 = _nonzeros(body.B1)
        self.B2 = _nonzeros(body.B2)
        # The kernel's arguments, built once per mass configuration.
        self._kernel_constants = (
            np.array(self.M), *_packed(self.D_l, 2), *_packed(self.D_q, 3),
            *_packed(self.B1, 2), *_packed(self.B2, 2))

    def integrate(self, x: np.ndarray, tau: np.ndarray, dt_s: float, substeps: int,
                  use_compiled: bool = None) -> np.ndarray:
        """x (12,) after `substeps` RK4 steps of dt_s (s) with tau (6,) held (ZOH).

        use_compiled : the numba kernel or the numpy path; default compiled.ENABLED, read
        at each call. Raises GimbalLockError like __call__.
        """
        if not (compiled.ENABLED if use_compiled is None else use_compiled):
            tau_values = tau.tolist()
            for k in range(substeps):
                x = rk4_step(lambda _t, state: self(state, tau_values), k * dt_s, x, dt_s)
            return x
        out = np.empty(12)
        failed = compiled.rk4_substeps(x, tau, dt_s, substeps, _MIN_COS_THETA,
                                       *self._kernel_constants, out)
        if failed >= 0:
            raise gimbal_lock_error(float(out[4]))
        return out

    def __call__(self, x: np.ndarray, tau) -> np.ndarray:
        _, _, _, phi, theta, psi, u, v, w, p, q, r = x.tolist()
        cphi, sphi = math.cos(phi), math.sin(phi)
        cth, sth = math.cos(theta), math.sin(theta)
        cpsi, spsi = math.cos(psi), math.sin(psi)
        if not abs(cth) >= _MIN_COS_THETA:
            raise gimbal_lock_error(theta)
        nu = (u, v, w, p, q, r)
        m = self.M
        # Kinematics, eta_dot = J(eta) nu (Fossen eqs. 2.18, 2.29).
        x_dot = (cpsi * cth * u + (cpsi * sth * sphi - spsi * cphi) * v
                 + (spsi * sphi + cpsi * cphi * sth) * w)
        y_dot = (spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v
                 + (sth * spsi * cphi - cpsi * sphi) * w)
        z_dot = -sth * u + cth * sphi * v + cth * cphi * w
        tth = sth / cth
        phi_dot = p + sphi * tth * q + cphi * tth * r
        theta_dot = cphi * q - sphi * r
        psi_dot = (sphi * q + cphi * r) / cth
        # C(nu) nu = [-a x omega, -a x v - b x omega], a = M_t v, b = M_r omega.
        a1, a2, a3 = m[0] * u, m[1] * v, m[2] * w
        b1, b2, b3 = m[3] * p, m[4] * q, m[5] * r
        force = [
            tau[0] + (a2 * r - a3 * q),
            tau[1] + (a3 * p - a1 * r),
            tau[2] + (a1 * q - a2 * p),
            tau[3] + (a2 * w - a3 * v) + (b2 * r - b3 * q),
            tau[4] + (a3 * u - a1 * w) + (b3 * p - b1 * r),
            tau[5] + (a1 * v - a2 * u) + (b1 * q - b2 * p),
        ]
        for i, j, value in self.D_l:
            force[i] -= value * nu[j]
        for k, i, j, value in self.D_q:
            force[i] -= value * abs(nu[k]) * nu[j]
        g = (sth, cth * sphi, cth * cphi)
        for i, j, value in self.B1:
            force[i] -= value * g[j]
        for i, j, value in self.B2:
            force[i] -= value * g[j - 3]
        return np.array([x_dot, y_dot, z_dot, phi_dot, theta_dot, psi_dot,
                         force[0] / m[0], force[1] / m[1], force[2] / m[2],
                         force[3] / m[3], force[4] / m[4], force[5] / m[5]])
