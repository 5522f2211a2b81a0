"""Fossen's 6-DOF kinematics with zyx Euler angles (Fossen 2011, eqs. 2.18, 2.29, 2.40).

eta = [x, y, z, phi, theta, psi]: position in the earth frame (NED, m) and zyx Euler
angles (rad). nu = [u, v, w, p, q, r]: body velocity, m/s and rad/s, FRD.

The control step evaluates J and J^-1 several times per sample, so they are built from
Python floats (math, one trigonometric evaluation per pose) and one array conversion:
numpy's per-call cost dominates at 3x3 and 6x6.
"""
import math

import numpy as np

# T(phi, theta) has 1/cos(theta); closer than this to +-pi/2 it is refused, not evaluated.
GIMBAL_LOCK_MARGIN_RAD = 1e-3
MIN_COS_THETA = math.sin(GIMBAL_LOCK_MARGIN_RAD)  # refused where |cos(theta)| < this
_TWO_PI = 2.0 * math.pi


class GimbalLockError(ValueError):
    """Raised when theta is within GIMBAL_LOCK_MARGIN_RAD of +-pi/2, where T is singular."""


def gimbal_lock_error(theta: float) -> GimbalLockError:
    """The refusal of T(phi, theta) at theta (rad, a Python float), as J, J^-1 and the
    compiled laws (compiled_laws.py) raise it."""
    return GimbalLockError(
        f"theta = {theta!r} rad is within {GIMBAL_LOCK_MARGIN_RAD} rad of +-pi/2: "
        "the Euler-angle rate matrix T(phi, theta) is singular there")


def _check_theta(theta: float) -> None:
    if not math.isfinite(theta) or abs(math.cos(theta)) < MIN_COS_THETA:
        raise gimbal_lock_error(theta)


def skew(x: np.ndarray) -> np.ndarray:
    """S(x) (3, 3) with S(x) y = x cross y, Fossen eq. 2.10."""
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _trig(phi: float, theta: float, psi: float) -> tuple:
    """(cos phi, sin phi, cos theta, sin theta, cos psi, sin psi) as Python floats."""
    try:
        return (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                math.cos(psi), math.sin(psi))
    except ValueError:  # an infinite angle: NaN entries, as numpy gives, not an exception
        return tuple(float(f(a)) for a in (phi, theta, psi) for f in (np.cos, np.sin))


def _rotation_rows(c: tuple) -> list:
    """Rows of R_zyx (Fossen eq. 2.18) from _trig's values."""
    cphi, sphi, cth, sth, cpsi, spsi = c
    return [
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi],
    ]


def _rate_rows(c: tuple) -> list:
    """Rows of T(phi, theta) (Fossen eq. 2.29) from _trig's values."""
    cphi, sphi, cth, sth = c[:4]
    tth = sth / cth
    return [[1.0, sphi * tth, cphi * tth], [0.0, cphi, -sphi], [0.0, sphi / cth, cphi / cth]]


def _rate_inverse_rows(c: tuple) -> list:
    """Rows of T^-1(phi, theta) (Fossen eq. 2.30) from _trig's values."""
    cphi, sphi, cth, sth = c[:4]
    return [[1.0, 0.0, -sth], [0.0, cphi, cth * sphi], [0.0, -sphi, cth * cphi]]


def _block_diagonal(top: list, bottom: list) -> np.ndarray:
    """diag(top, bottom) (6, 6) from two 3x3 row lists, in one array conversion."""
    zeros = [0.0, 0.0, 0.0]
    return np.array([row + zeros for row in top] + [zeros + row for row in bottom])


def _pose_trig(eta) -> tuple:
    """_trig of eta's angles, after the gimbal-lock check on theta."""
    phi, theta, psi = (float(a) for a in eta[3:6])
    _check_theta(theta)
    return _trig(phi, theta, psi)


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_b^n (3, 3): body (FRD) to earth (NED) rotation, Fossen eq. 2.18."""
    return np.array(_rotation_rows(_trig(float(phi), float(theta), float(psi))))


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """T(phi, theta) (3, 3): body rates [p, q, r] to Euler-angle rates, Fossen eq. 2.29.

    Raises GimbalLockError near theta = +-pi/2.
    """
    _check_theta(float(theta))
    return np.array(_rate_rows(_trig(float(phi), float(theta), 0.0)))


def euler_rate_matrix_inverse(phi: float, theta: float) -> np.ndarray:
    """T^-1(phi, theta) (3, 3): Euler-angle rates to body rates, Fossen eq. 2.30.

    Defined everywhere, but checked like T so that J and J^-1 fail at the same place.
    """
    _check_theta(float(theta))
    return np.array(_rate_inverse_rows(_trig(float(phi), float(theta), 0.0)))


def J(eta: np.ndarray) -> np.ndarray:
    """J(eta) (6, 6) = diag(R_zyx, T): eta_dot = J(eta) nu, Fossen eq. 2.40 and paper eq. (2)."""
    c = _pose_trig(eta)
    return _block_diagonal(_rotation_rows(c), _rate_rows(c))


def J_inv(eta: np.ndarray) -> np.ndarray:
    """J(eta)^-1 (6, 6) = diag(R_zyx^T, T^-1), so that nu = J^-1(eta) eta_dot."""
    c = _pose_trig(eta)
    return _block_diagonal([list(col) for col in zip(*_rotation_rows(c))],
                           _rate_inverse_rows(c))


def J_and_inverse(eta: np.ndarray) -> tuple:
    """(J(eta), J(eta)^-1) (6, 6) each, from one trigonometric evaluation."""
    c = _pose_trig(eta)
    R = _rotation_rows(c)
    return (_block_diagonal(R, _rate_rows(c)),
            _block_diagonal([list(col) for col in zip(*R)], _rate_inverse_rows(c)))


def wrap_angle(angle):
    """Wrap angle(s) in rad to (-pi, pi]."""
    wrapped = np.mod(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped == -np.pi, np.pi, wrapped)


def _wrap_scalar(angle: float) -> float:
    """wrap_angle of one Python float: Python's % on floats is numpy's mod (sign of the
    divisor), so both give the same numbers."""
    wrapped = (angle + math.pi) % _TWO_PI - math.pi
    return math.pi if wrapped == -math.pi else wrapped


def pose_error(eta: np.ndarray, eta_r: np.ndarray) -> np.ndarray:
    """eta~ (6,) = eta - eta_r with the three angle errors wrapped to (-pi, pi], paper eq. (19)."""
    err = np.asarray(eta, dtype=float) - np.asarray(eta_r, dtype=float)
    err[3:] = [_wrap_scalar(a) for a in err[3:].tolist()]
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
