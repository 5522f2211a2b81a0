"""Fossen's 6-DOF vehicle dynamics, paper eqs. (1)-(6), for the case study's ROV.

M nu_dot = p(eta, nu) + tau with p = -(C(nu) nu + D(|nu|) nu + g_F(eta)), the note's form.
g_F is Fossen's restoring vector; the paper's g in (1) is -g_F.
nu : (6,) body velocity, m/s and rad/s, FRD. eta : (6,) NED position (m) and zyx Euler angles.
"""
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.model.kinematics import J, skew
from rov_adaptive_control.model.regressor import gravity_regressors
from rov_adaptive_control.model.vehicle import VehicleParams


def coriolis(M_diag: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C(nu) = C_RB(nu) + C_A(nu) (6, 6) for diagonal M_b and M_a, Fossen eqs. 3.57 and 6.43.

    C = [[0, -S(a)], [-S(a), -S(b)]] with a = M[:3,:3] nu[:3], b = M[3:,3:] nu[3:].
    """
    a = M_diag[:3] * nu[:3]
    b = M_diag[3:] * nu[3:]
    out = np.zeros((6, 6))
    out[:3, 3:] = -skew(a)
    out[3:, :3] = -skew(a)
    out[3:, 3:] = -skew(b)
    return out


def damping(D_l: np.ndarray, D_q: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """D(|nu|) = D_l + sum_i |nu_i| D_q,i (6, 6), paper eq. (5). D_q : (6, 6, 6)."""
    return D_l + np.tensordot(np.abs(nu), D_q, axes=1)


def restoring_matrices(W_N: float, B_N: float, r_g_m: np.ndarray, r_b_m: np.ndarray) -> tuple:
    """B1, B2 (6, 6) such that g_F(eta) = B1 g1 + B2 g2 is Fossen's eq. 4.6.

    W_N weight, B_N buoyancy; r_g_m, r_b_m (3,) CG and CB in the body frame, m, FRD.
    """
    B1 = np.zeros((6, 6))
    B1[0, 0] = W_N - B_N
    B1[1, 1] = -(W_N - B_N)
    B1[2, 2] = -(W_N - B_N)
    mx, my, mz = W_N * np.asarray(r_g_m) - B_N * np.asarray(r_b_m)
    B2 = np.zeros((6, 6))
    B2[3, 4], B2[3, 5] = mz, -my
    B2[4, 3], B2[4, 5] = mz, mx
    B2[5, 3], B2[5, 4] = -my, -mx
    return B1, B2


@dataclass(frozen=True)
class RigidBody:
    """The vehicle's matrices at one mass configuration. All arrays are read-only.

    M_diag (6,), D_l (6, 6), D_q (6, 6, 6), B1 and B2 (6, 6).
    """
    M_diag: np.ndarray
    D_l: np.ndarray
    D_q: np.ndarray
    B1: np.ndarray
    B2: np.ndarray

    @classmethod
    def from_params(cls, vehicle: VehicleParams, M_b=None, M_a=None) -> "RigidBody":
        """Matrices of `vehicle`, with M_b and M_a (6,) overriding its nominal masses.

        W = m_b g and B = buoyancy_ratio W, with m_b = M_b[0] (note: neutral for ratio 1).
        """
        M_b = np.asarray(vehicle.M_b if M_b is None else M_b, dtype=float)
        M_a = np.asarray(vehicle.M_a if M_a is None else M_a, dtype=float)
        W = M_b[0] * vehicle.g_mps2
        B1, B2 = restoring_matrices(W, vehicle.buoyancy_ratio * W, np.zeros(3),
                                    np.array([0.0, 0.0, -vehicle.BG_z_m]))
        arrays = (M_b + M_a, vehicle.D_l(), vehicle.D_q(), B1, B2)
        for arr in arrays:
            arr.setflags(write=False)
        return cls(*arrays)

    @property
    def M(self) -> np.ndarray:
        """M = M_b + M_a (6, 6), paper eq. (3)."""
        return np.diag(self.M_diag)

    def restoring(self, eta: np.ndarray) -> np.ndarray:
        """g_F(eta) (6,) = B1 g1 + B2 g2, N and N m, FRD."""
        g1, g2 = gravity_regressors(eta)
        return self.B1 @ g1 + self.B2 @ g2

    def p(self, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """p(eta, nu) (6,) = -(C(nu) nu + D(|nu|) nu + g_F(eta)), paper eqs. (7), (11)-(12)."""
        return -(coriolis(self.M_diag, nu) @ nu + damping(self.D_l, self.D_q, nu) @ nu
                 + self.restoring(eta))

    def state_derivative(self, eta: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> tuple:
        """(eta_dot, nu_dot), paper eqs. (1)-(2) with tau_c = nu_c = 0."""
        return J(eta) @ nu, (self.p(eta, nu) + tau) / self.M_diag

    def kinetic_energy(self, nu: np.ndarray) -> float:
        """T = 1/2 nu^T M nu, J."""
        return 0.5 * float(nu @ (self.M_diag * nu))
