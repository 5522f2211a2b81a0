"""The stacked J^-1 and nu = J^-1 eta_dot give kinematics.J_inv's numbers bit for bit."""
import math

import numpy as np
import pytest

from rov_adaptive_control.model.kinematics import GIMBAL_LOCK_MARGIN_RAD, GimbalLockError, J_inv
from rov_adaptive_control.model.stacked_kinematics import (
    J_inv_many, body_velocities, gimbal_locked, matvec_many)


def random_poses(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    eta = rng.uniform(-50.0, 50.0, (n, 6))
    eta[:, 3:] = rng.uniform(-4.0, 4.0, (n, 3))
    eta[:, 4] = rng.uniform(-1.5, 1.5, n)
    return eta


def test_J_inv_many_is_J_inv_row_by_row():
    eta = random_poses(3000, seed=1)
    stacked = J_inv_many(eta)
    for n in range(len(eta)):
        np.testing.assert_array_equal(stacked[n], J_inv(eta[n]), err_msg=f"row {n}")


def test_body_velocities_and_matvec_are_the_per_row_products():
    eta = random_poses(3000, seed=2)
    eta_dot = np.random.default_rng(3).normal(size=(3000, 6))
    K = np.random.default_rng(4).normal(size=(6, 6))
    nu, K_x = body_velocities(eta, eta_dot), matvec_many(K, eta_dot)
    for n in range(len(eta)):
        np.testing.assert_array_equal(nu[n], J_inv(eta[n]) @ eta_dot[n], err_msg=f"row {n}")
        np.testing.assert_array_equal(K_x[n], K @ eta_dot[n], err_msg=f"row {n}")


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
