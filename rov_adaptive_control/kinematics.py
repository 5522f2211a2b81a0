"""Fossen's 6-DOF kinematics with zyx Euler angles (Fossen 2011, eqs. 2.18, 2.29, 2.40).

eta = [x, y, z, phi, theta, psi]: position in the earth frame (NED, m) and zyx Euler
angles (rad). nu = [u, v, w, p, q, r]: body velocity, m/s and rad/s, FRD.
"""
import numpy as np

# T(phi, theta) has 1/cos(theta); closer than this to +-pi/2 it is refused, not evaluated.
GIMBAL_LOCK_MARGIN_RAD = 1e-3


class GimbalLockError(ValueError):
    """Raised when theta is within GIMBAL_LOCK_MARGIN_RAD of +-pi/2, where T is singular."""


def _check_theta(theta: float) -> None:
    if not np.isfinite(theta) or abs(np.cos(theta)) < np.sin(GIMBAL_LOCK_MARGIN_RAD):
        raise GimbalLockError(
            f"theta = {theta!r} rad is within {GIMBAL_LOCK_MARGIN_RAD} rad of +-pi/2: "
            "the Euler-angle rate matrix T(phi, theta) is singular there")


def skew(x: np.ndarray) -> np.ndarray:
    """S(x) (3, 3) with S(x) y = x cross y, Fossen eq. 2.10."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_b^n (3, 3): body (FRD) to earth (NED) rotation, Fossen eq. 2.18."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    return np.array([
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi],
    ])


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """T(phi, theta) (3, 3): body rates [p, q, r] to Euler-angle rates, Fossen eq. 2.29.

    Raises GimbalLockError near theta = +-pi/2.
    """
    _check_theta(theta)
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, tth = np.cos(theta), np.tan(theta)
    return np.array([
        [1.0, sphi * tth, cphi * tth],
        [0.0, cphi, -sphi],
        [0.0, sphi / cth, cphi / cth],
    ])


def euler_rate_matrix_inverse(phi: float, theta: float) -> np.ndarray:
    """T^-1(phi, theta) (3, 3): Euler-angle rates to body rates, Fossen eq. 2.30.

    Defined everywhere, but checked like T so that J and J^-1 fail at the same place.
    """
    _check_theta(theta)
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    return np.array([
        [1.0, 0.0, -sth],
        [0.0, cphi, cth * sphi],
        [0.0, -sphi, cth * cphi],
    ])


def J(eta: np.ndarray) -> np.ndarray:
    """J(eta) (6, 6) = diag(R_zyx, T): eta_dot = J(eta) nu, Fossen eq. 2.40 and paper eq. (2)."""
    out = np.zeros((6, 6))
    out[:3, :3] = rotation_zyx(eta[3], eta[4], eta[5])
    out[3:, 3:] = euler_rate_matrix(eta[3], eta[4])
    return out


def J_inv(eta: np.ndarray) -> np.ndarray:
    """J(eta)^-1 (6, 6) = diag(R_zyx^T, T^-1), so that nu = J^-1(eta) eta_dot."""
    out = np.zeros((6, 6))
    out[:3, :3] = rotation_zyx(eta[3], eta[4], eta[5]).T
    out[3:, 3:] = euler_rate_matrix_inverse(eta[3], eta[4])
    return out


def wrap_angle(angle):
    """Wrap angle(s) in rad to (-pi, pi]."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped == -np.pi, np.pi, wrapped)


def pose_error(eta: np.ndarray, eta_r: np.ndarray) -> np.ndarray:
    """eta~ (6,) = eta - eta_r with the three angle errors wrapped to (-pi, pi], paper eq. (19)."""
    err = np.asarray(eta, dtype=float) - np.asarray(eta_r, dtype=float)
    err[3:] = wrap_angle(err[3:])
    return err


def euler_to_quaternion(phi: float, theta: float, psi: float) -> np.ndarray:
    """Unit quaternion [w, x, y, z] of R_zyx(phi, theta, psi), Fossen eq. 2.83."""
    cphi, sphi = np.cos(phi / 2), np.sin(phi / 2)
    cth, sth = np.cos(theta / 2), np.sin(theta / 2)
    cpsi, spsi = np.cos(psi / 2), np.sin(psi / 2)
    return np.array([
        cphi * cth * cpsi + sphi * sth * spsi,
        sphi * cth * cpsi - cphi * sth * spsi,
        cphi * sth * cpsi + sphi * cth * spsi,
        cphi * cth * spsi - sphi * sth * cpsi,
    ])


def quaternion_to_euler(q: np.ndarray) -> np.ndarray:
    """zyx Euler angles [phi, theta, psi] (rad) of a unit quaternion [w, x, y, z]."""
    w, x, y, z = q
    phi = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    theta = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([phi, theta, psi])
