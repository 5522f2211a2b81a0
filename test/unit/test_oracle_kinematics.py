"""Kinematics against independent oracles (Fossen 2011, eqs. 2.18, 2.29, 2.30, 2.40).

Every expected value is built here from first principles (elementary rotations, a
rotation integrated with body rates, the quaternion rotation matrix), never from another
copy of the package's formulas, so a mutation applied to all copies at once still fails.
eta = [x, y, z, phi, theta, psi] NED, nu = [u, v, w, p, q, r] FRD, radians.
"""
import math

import numpy as np
import pytest

from rov_adaptive_control.model.kinematics import (
    GIMBAL_LOCK_MARGIN_RAD, GimbalLockError, J, J_and_inverse, J_inv, euler_rate_matrix,
    euler_rate_matrix_inverse, euler_to_quaternion, pose_error, quaternion_to_euler,
    rotation_zyx, wrap_angle)
from rov_adaptive_control.model.kinematics import (
    J_inv_many, body_velocities, gimbal_locked)

RNG = np.random.default_rng(20261215)


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def oracle_R(phi, theta, psi):
    """R_b^n = Rz(psi) Ry(theta) Rx(phi) (Fossen eq. 2.18 as a product)."""
    return Rz(psi) @ Ry(theta) @ Rx(phi)


def hat(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def expm_so3(w):
    """exp(hat(w)) by Rodrigues' formula."""
    angle = np.linalg.norm(w)
    if angle == 0.0:
        return np.eye(3)
    K = hat(w / angle)
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * K @ K


def euler_of(R):
    """zyx Euler angles of a rotation matrix (theta in (-pi/2, pi/2))."""
    return np.array([math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]),
                     math.atan2(R[1, 0], R[0, 0])])


def oracle_T_by_integration(phi, theta, psi, omega, dt=1e-6):
    """Euler-angle rates of the rotation R(t) with R_dot = R hat(omega) (body rates), by
    central differences of the Euler angles of R(+-dt)."""
    R0 = oracle_R(phi, theta, psi)
    plus = euler_of(R0 @ expm_so3(omega * dt))
    minus = euler_of(R0 @ expm_so3(-omega * dt))
    d = plus - minus
    d[[0, 2]] = (d[[0, 2]] + math.pi) % (2 * math.pi) - math.pi
    return d / (2 * dt)


def quaternion_matrix(q):
    """Rotation matrix of the unit quaternion [w, x, y, z] (vector rotated body -> earth)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def random_angles(n, theta_max=1.4):
    out = RNG.uniform(-math.pi, math.pi, (n, 3))
    out[:, 1] = RNG.uniform(-theta_max, theta_max, n)
    return out


def random_poses(n, theta_max=1.4):
    eta = np.zeros((n, 6))
    eta[:, :3] = RNG.uniform(-50.0, 50.0, (n, 3))
    eta[:, 3:] = random_angles(n, theta_max)
    return eta


POSES = random_poses(40)
SPECIAL_ANGLES = [(0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.0, 0.4, 0.0), (0.0, 0.0, 0.5),
                  (0.2, -0.7, 2.9), (-2.5, 1.2, -1.0), (math.pi, 0.1, -math.pi)]


# --- R_zyx ---------------------------------------------------------------------------

@pytest.mark.parametrize("angles", SPECIAL_ANGLES + [tuple(a) for a in random_angles(20)])
def test_rotation_is_product_of_elementary_rotations(angles):
    np.testing.assert_allclose(rotation_zyx(*angles), oracle_R(*angles), atol=1e-14)


def test_rotation_signs_with_one_angle():
    # Body x axis pitched down by +theta points down in NED (z positive).
    R = rotation_zyx(0.0, 0.3, 0.0)
    assert R[2, 0] == pytest.approx(-math.sin(0.3))
    # Yaw +psi turns the body x axis from north towards east.
    R = rotation_zyx(0.0, 0.0, 0.3)
    np.testing.assert_allclose(R @ [1, 0, 0], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-15)
    # Roll +phi turns the body y axis (starboard) down.
    R = rotation_zyx(0.3, 0.0, 0.0)
    np.testing.assert_allclose(R @ [0, 1, 0], [0.0, math.cos(0.3), math.sin(0.3)], atol=1e-15)


def test_rotation_is_orthonormal_with_det_one():
    for phi, theta, psi in random_angles(30):
        R = rotation_zyx(phi, theta, psi)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


# --- T(phi, theta) -----------------------------------------------------------------------

def oracle_T(phi, theta):
    """Fossen eq. 2.29 written out."""
    c, s, t = math.cos, math.sin, math.tan
    return np.array([[1.0, s(phi) * t(theta), c(phi) * t(theta)],
                     [0.0, c(phi), -s(phi)],
                     [0.0, s(phi) / c(theta), c(phi) / c(theta)]])


@pytest.mark.parametrize("angles", SPECIAL_ANGLES[1:] + [tuple(a) for a in random_angles(12, 1.3)])
def test_T_matches_euler_rates_of_a_rotation_integrated_with_body_rates(angles):
    phi, theta, psi = angles
    T = euler_rate_matrix(phi, theta)
    for omega in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]),
                  np.array([0.0, 0.0, 1.0]), RNG.uniform(-1.0, 1.0, 3)):
        rates = oracle_T_by_integration(phi, theta, psi, omega)
        np.testing.assert_allclose(T @ omega, rates, atol=2e-7 / math.cos(theta) ** 2)


@pytest.mark.parametrize("angles", [tuple(a) for a in random_angles(20)])
def test_T_known_entries_and_inverse(angles):
    phi, theta, _ = angles
    T = euler_rate_matrix(phi, theta)
    T_inv = euler_rate_matrix_inverse(phi, theta)
    np.testing.assert_allclose(T, oracle_T(phi, theta), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(T @ T_inv, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(T_inv @ T, np.eye(3), atol=1e-12)
    # T^-1 maps Euler rates to body rates: Fossen eq. 2.30 written out.
    c, s = math.cos, math.sin
    np.testing.assert_allclose(T_inv, [[1.0, 0.0, -s(theta)],
                                       [0.0, c(phi), c(theta) * s(phi)],
                                       [0.0, -s(phi), c(theta) * c(phi)]], atol=1e-15)


# --- J and J^-1 ----------------------------------------------------------------------------

@pytest.mark.parametrize("eta", list(POSES))
def test_J_is_block_diagonal_R_T_and_J_inv_its_inverse(eta):
    phi, theta, psi = eta[3:]
    expected = np.zeros((6, 6))
    expected[:3, :3] = oracle_R(phi, theta, psi)
    expected[3:, 3:] = oracle_T(phi, theta)
    np.testing.assert_allclose(J(eta), expected, rtol=1e-12, atol=1e-13)
    expected_inv = np.linalg.inv(expected)
    np.testing.assert_allclose(J_inv(eta), expected_inv, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(J_inv(eta)[:3, :3], oracle_R(phi, theta, psi).T, atol=1e-14)
    J_a, J_b = J_and_inverse(eta)
    np.testing.assert_allclose(J_a, expected, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(J_b, expected_inv, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(J(eta) @ J_inv(eta), np.eye(6), atol=1e-11)


def test_J_maps_body_velocity_to_earth_rates():
    # Heading east (psi = pi/2), level: surge moves +y, sway moves -x, heave moves +z (down).
    eta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2])
    np.testing.assert_allclose(J(eta) @ [1, 2, 3, 0, 0, 0], [-2, 1, 3, 0, 0, 0], atol=1e-15)
    # Level: yaw rate r is psi_dot.
    np.testing.assert_allclose(J(eta) @ [0, 0, 0, 0.1, 0.2, 0.3], [0, 0, 0, 0.1, 0.2, 0.3],
                               atol=1e-15)


def test_stacked_J_inv_many_equals_J_inv_and_oracle():
    eta = random_poses(50)
    stacked = J_inv_many(eta)
    for n in range(eta.shape[0]):
        np.testing.assert_array_equal(stacked[n], J_inv(eta[n]))
        expected = np.zeros((6, 6))
        expected[:3, :3] = oracle_R(*eta[n, 3:]).T
        expected[3:, 3:] = np.linalg.inv(oracle_T(*eta[n, 3:5]))
        np.testing.assert_allclose(stacked[n], expected, rtol=1e-9, atol=1e-12)
    eta_dot = RNG.uniform(-1.0, 1.0, (50, 6))
    nu = body_velocities(eta, eta_dot)
    for n in range(eta.shape[0]):
        np.testing.assert_allclose(J(eta[n]) @ nu[n], eta_dot[n], rtol=1e-10, atol=1e-12)


# --- gimbal lock ---------------------------------------------------------------------------

def _pose(theta):
    return np.array([1.0, 2.0, 3.0, 0.2, theta, -0.4])


LOCKED = [math.pi / 2, -math.pi / 2, math.pi / 2 - GIMBAL_LOCK_MARGIN_RAD * (1 - 1e-6),
          -math.pi / 2 + GIMBAL_LOCK_MARGIN_RAD * (1 - 1e-6), math.pi / 2 + 0.5e-3,
          3 * math.pi / 2, math.nan, math.inf, -math.inf]
FREE = [0.0, 1.0, -1.0, math.pi / 2 - GIMBAL_LOCK_MARGIN_RAD * (1 + 1e-6),
        -math.pi / 2 + GIMBAL_LOCK_MARGIN_RAD * (1 + 1e-6), math.pi / 2 + 2e-3, math.pi]


def test_margin_constant():
    assert GIMBAL_LOCK_MARGIN_RAD == 1e-3
    assert issubclass(GimbalLockError, ValueError)


@pytest.mark.parametrize("theta", LOCKED)
def test_gimbal_lock_refused(theta):
    for call in (lambda: J(_pose(theta)), lambda: J_inv(_pose(theta)),
                 lambda: J_and_inverse(_pose(theta)), lambda: euler_rate_matrix(0.2, theta),
                 lambda: euler_rate_matrix_inverse(0.2, theta)):
        with pytest.raises(GimbalLockError):
            call()
    assert gimbal_locked(np.array([theta]))[0]


@pytest.mark.parametrize("theta", FREE)
def test_gimbal_lock_not_refused_outside_margin(theta):
    eta = _pose(theta)
    assert np.all(np.isfinite(J(eta)))
    assert np.all(np.isfinite(J_inv(eta)))
    assert np.all(np.isfinite(euler_rate_matrix(0.2, theta)))
    assert not gimbal_locked(np.array([theta]))[0]


# --- wrap_angle -------------------------------------------------------------------------------

@pytest.mark.parametrize("angle, expected", [
    (0.0, 0.0), (0.5, 0.5), (-0.5, -0.5), (math.pi, math.pi), (-math.pi, math.pi),
    (3 * math.pi, math.pi), (-3 * math.pi, math.pi), (2 * math.pi - 0.1, -0.1),
    (-2 * math.pi + 0.1, 0.1), (4 * math.pi + 1.0, 1.0), (-4 * math.pi - 1.0, -1.0),
    (math.pi + 0.25, -math.pi + 0.25)])
def test_wrap_angle_known_values(angle, expected):
    assert float(wrap_angle(angle)) == pytest.approx(expected, abs=1e-12)
    err = pose_error(np.array([0, 0, 0, angle, angle, angle]), np.zeros(6))
    np.testing.assert_allclose(err[3:], [expected] * 3, atol=1e-12)


def test_wrap_angle_range_and_equivalence():
    angles = RNG.uniform(-50.0, 50.0, 500)
    wrapped = np.asarray(wrap_angle(angles))
    assert np.all(wrapped > -math.pi) and np.all(wrapped <= math.pi)
    turns = (angles - wrapped) / (2 * math.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-9)


def test_pose_error_positions_unwrapped():
    eta = np.array([10.0, -7.0, 20.0, 0.1, 0.2, 3.0])
    eta_r = np.array([1.0, 1.0, 1.0, 0.0, 0.0, -3.0])
    err = pose_error(eta, eta_r)
    np.testing.assert_allclose(err[:3], [9.0, -8.0, 19.0])
    np.testing.assert_allclose(err[3:], [0.1, 0.2, 6.0 - 2 * math.pi], atol=1e-12)


# --- quaternions ------------------------------------------------------------------------------

@pytest.mark.parametrize("angles", SPECIAL_ANGLES[:-1] + [tuple(a) for a in random_angles(20)])
def test_quaternion_matches_rotation_and_round_trips(angles):
    q = euler_to_quaternion(*angles)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(quaternion_matrix(q), oracle_R(*angles), atol=1e-14)
    back = quaternion_to_euler(q)
    np.testing.assert_allclose(back[1], angles[1], atol=1e-9)
    np.testing.assert_allclose(wrap_angle(back - np.array(angles)), 0.0, atol=1e-9)


def test_quaternion_to_euler_of_known_quaternions():
    half = math.sqrt(0.5)
    np.testing.assert_allclose(quaternion_to_euler(np.array([half, 0, 0, half])),
                               [0, 0, math.pi / 2], atol=1e-15)
    np.testing.assert_allclose(quaternion_to_euler(np.array([half, half, 0, 0])),
                               [math.pi / 2, 0, 0], atol=1e-15)
    np.testing.assert_allclose(quaternion_to_euler(np.array([math.cos(0.2), 0, math.sin(0.2), 0])),
                               [0, 0.4, 0], atol=1e-15)
