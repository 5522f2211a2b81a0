"""Kinematics: J, its inverse (one pose and N poses), the gimbal-lock guard, angle wrapping,
quaternions."""
import math

import numpy as np
import pytest

from rov_adaptive_control.model.kinematics import (
    GIMBAL_LOCK_MARGIN_RAD, GimbalLockError, J, J_inv, J_inv_many, body_velocities,
    euler_rate_matrix, euler_rate_matrix_inverse, euler_to_quaternion, gimbal_locked,
    matvec_many, pose_error, quaternion_to_euler, rotation_zyx, skew, wrap_angle)

RNG = np.random.default_rng(7)


def random_pose():
    eta = RNG.uniform(-3.0, 3.0, 6)
    eta[4] = RNG.uniform(-1.4, 1.4)
    return eta


@pytest.mark.parametrize("trial", range(20))
def test_J_times_its_inverse_is_identity(trial):
    eta = random_pose()
    np.testing.assert_allclose(J(eta) @ J_inv(eta), np.eye(6), atol=1e-12)


def test_rotation_is_orthonormal_with_unit_determinant():
    for _ in range(20):
        R = rotation_zyx(*random_pose()[3:])
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-13)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_heading_rotation_maps_surge_to_the_heading_direction():
    R = rotation_zyx(0.0, 0.0, np.pi / 2)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("theta", [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-5, np.nan])
def test_T_fails_loudly_near_gimbal_lock(theta):
    eta = np.array([0.0, 0.0, 0.0, 0.1, theta, 0.2])
    with pytest.raises(GimbalLockError, match="theta"):
        J(eta)
    with pytest.raises(GimbalLockError):
        J_inv(eta)


def test_wrap_angle_range_is_minus_pi_exclusive_to_pi_inclusive():
    np.testing.assert_allclose(wrap_angle([np.pi, -np.pi, 3 * np.pi, 0.5, -7.0]),
                               [np.pi, np.pi, np.pi, 0.5, -7.0 + 2 * np.pi], atol=1e-12)


def test_pose_error_wraps_angles_only():
    err = pose_error([10.0, 0, 0, 0, 0, 2 * np.pi + 0.1], [0.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(err, [10.0, 0, 0, 0, 0, 0.1], atol=1e-12)


def test_quaternion_round_trip_and_rotation_agree():
    for _ in range(20):
        angles = random_pose()[3:]
        q = euler_to_quaternion(*angles)
        assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(wrap_angle(quaternion_to_euler(q) - angles), 0.0, atol=1e-10)
        w, v = q[0], q[1:]
        R_q = (w * w - v @ v) * np.eye(3) + 2 * np.outer(v, v) + 2 * w * skew(v)
        np.testing.assert_allclose(R_q, rotation_zyx(*angles), atol=1e-12)


def test_J_maps_body_rates_to_euler_rates_as_a_small_rotation_does():
    """eta_dot = J nu against a finite difference of R_zyx: R(eta + h eta_dot) ~ R(eta) (I + h S(omega))."""
    eta = np.array([1.0, -2.0, 3.0, 0.3, -0.4, 1.1])
    nu = np.array([0.5, -0.2, 0.1, 0.2, -0.3, 0.4])
    eta_dot = J(eta) @ nu
    h = 1e-6
    R_plus, R_minus = (rotation_zyx(*(eta[3:] + s * h * eta_dot[3:])) for s in (1.0, -1.0))
    R_dot = (R_plus - R_minus) / (2 * h)
    R = rotation_zyx(*eta[3:])
    np.testing.assert_allclose(R.T @ R_dot, skew(nu[3:]), atol=1e-8)
    np.testing.assert_allclose(eta_dot[:3], R @ nu[:3], rtol=1e-15)
    np.testing.assert_allclose(euler_rate_matrix(*eta[3:5]) @ euler_rate_matrix_inverse(*eta[3:5]),
                               np.eye(3), atol=1e-13)


def random_poses(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    eta = rng.uniform(-50.0, 50.0, (n, 6))
    eta[:, 3:] = rng.uniform(-4.0, 4.0, (n, 3))
    eta[:, 4] = rng.uniform(-1.5, 1.5, n)
    return eta


def test_J_inv_many_is_J_inv_row_by_row():
    eta = random_poses(3000, seed=1)
    stacked = J_inv_many(eta)
    assert stacked.shape == (3000, 6, 6)
    for n in range(len(eta)):
        np.testing.assert_array_equal(stacked[n], J_inv(eta[n]), err_msg=f"row {n}")


def test_J_inv_many_takes_any_layout_and_no_poses():
    eta = random_poses(20, seed=5)
    np.testing.assert_array_equal(J_inv_many(np.asfortranarray(eta)), J_inv_many(eta))
    np.testing.assert_array_equal(J_inv_many(eta[::2]), J_inv_many(eta)[::2])
    assert J_inv_many(np.zeros((0, 6))).shape == (0, 6, 6)


def test_J_inv_many_computes_gimbal_locked_rows_without_raising():
    eta = np.zeros((2, 6))
    eta[1, 4] = 0.5 * math.pi
    stacked = J_inv_many(eta)
    np.testing.assert_array_equal(stacked[0], np.eye(6))
    # T^-1 is regular at the lock: its rows are still those of Fossen eq. 2.30.
    np.testing.assert_allclose(stacked[1, 3:, 3:], [[1, 0, -1], [0, 1, 0], [0, 0, 0]],
                               atol=1e-15)


def test_body_velocities_and_matvec_are_the_per_row_products():
    eta = random_poses(3000, seed=2)
    eta_dot = np.random.default_rng(3).normal(size=(3000, 6))
    K = np.random.default_rng(4).normal(size=(6, 6))
    nu, K_x = body_velocities(eta, eta_dot), matvec_many(K, eta_dot)
    for n in range(len(eta)):
        np.testing.assert_array_equal(nu[n], J_inv(eta[n]) @ eta_dot[n], err_msg=f"row {n}")
        np.testing.assert_array_equal(K_x[n], K @ eta_dot[n], err_msg=f"row {n}")
    np.testing.assert_allclose(np.einsum("nij,nj->ni", np.stack([J(e) for e in eta[:50]]),
                                         nu[:50]), eta_dot[:50], atol=1e-12)


def test_gimbal_locked_where_J_inv_raises():
    edge = 0.5 * math.pi - GIMBAL_LOCK_MARGIN_RAD
    theta = np.array([0.0, 1.0, -1.5, edge, np.nextafter(edge, 0.0), np.nextafter(edge, 4.0),
                      0.5 * math.pi, -0.5 * math.pi, 1.5 * math.pi, np.inf, -np.inf, np.nan])
    eta = np.zeros((len(theta), 6))
    eta[:, 4] = theta
    for locked, pose in zip(gimbal_locked(theta), eta):
        if locked:
            with pytest.raises(GimbalLockError):
                J_inv(pose)
        else:
            J_inv(pose)
    assert gimbal_locked(theta).tolist()[:3] == [False] * 3
    assert gimbal_locked(theta).tolist()[-3:] == [True] * 3
    assert gimbal_locked(theta.reshape(3, 4)).shape == (3, 4)
