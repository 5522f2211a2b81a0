"""Kinematics: J, its inverse, the gimbal-lock guard, angle wrapping, quaternions."""
import numpy as np
import pytest

from rov_adaptive_control.model.kinematics import (GimbalLockError, J, J_inv, euler_to_quaternion,
                                             pose_error, quaternion_to_euler, rotation_zyx,
                                             skew, wrap_angle)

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
