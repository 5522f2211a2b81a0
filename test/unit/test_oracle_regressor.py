"""The regressor phi(U; eta, nu) against the model written here (docs/equations.md §2).

phi(U*) = C(nu) nu + D(|nu|) nu + g_F(eta) = -p, with U* = true_blocks of the case study's
matrices built in this file; the Coriolis masks S_i at their exact positions; the regressor
vectors in the order nu_i nu (i = 0..5), nu, |nu_i| nu (i = 0..5), g1, g2.
"""
import math

import numpy as np
import pytest

from rov_adaptive_control.model.regressor import (
    CORIOLIS_BLOCKS, LINEAR_DAMPING_BLOCK, MASKS, N_BLOCKS, QUADRATIC_DAMPING_BLOCKS,
    RESTORING_BLOCKS, coriolis_structures, gravity_regressors, phi, phi_gradient,
    regressor_vectors, true_blocks)
from rov_adaptive_control.model.fossen import RigidBody
from rov_adaptive_control.model.vehicle import VehicleParams
from test_oracle_common import case_study_damping

RNG = np.random.default_rng(99)
G = 9.81
M_DIAG = np.array([80.0, 80.0, 80.0, 4.39, 8.06, 9.17]) + np.array(
    [75.0, 126.0, 308.0, 2.3, 5.21, 5.51])
D_L, D_Q = case_study_damping()
W = 80.0 * G
B1 = np.zeros((6, 6))
B2 = np.zeros((6, 6))
B2[3, 4] = B2[4, 3] = 0.05 * W


def oracle_g1_g2(eta):
    phi_, theta = eta[3], eta[4]
    trig = [math.sin(theta), math.cos(theta) * math.sin(phi_), math.cos(theta) * math.cos(phi_)]
    return np.array(trig + [0.0] * 3), np.array([0.0] * 3 + trig)


def oracle_minus_p(eta, nu, M=M_DIAG, D_l=D_L, D_q=D_Q, b1=B1, b2=B2):
    """C(nu) nu + D(|nu|) nu + g_F(eta), C in cross-product form."""
    v, w = nu[:3], nu[3:]
    a, b = M[:3] * v, M[3:] * w
    C_nu = -np.concatenate([np.cross(a, w), np.cross(a, v) + np.cross(b, w)])
    D_nu = D_l @ nu + sum(abs(nu[i]) * (D_q[i] @ nu) for i in range(6))
    g1, g2 = oracle_g1_g2(eta)
    return C_nu + D_nu + b1 @ g1 + b2 @ g2


def oracle_C(nu, M=M_DIAG):
    def S(x):
        return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])
    a, b = M[:3] * nu[:3], M[3:] * nu[3:]
    C = np.zeros((6, 6))
    C[:3, 3:] = -S(a)
    C[3:, :3] = -S(a)
    C[3:, 3:] = -S(b)
    return C


def random_state():
    eta = RNG.uniform(-3.0, 3.0, 6)
    eta[4] = RNG.uniform(-1.3, 1.3)
    return eta, RNG.uniform(-1.5, 1.5, 6)


STATES = [random_state() for _ in range(20)]

# Exact nonzero positions of S_i (0-based [row, col]) for diagonal M.
MASK_POSITIONS = {
    0: {(1, 5), (2, 4), (4, 2), (5, 1)},
    1: {(0, 5), (2, 3), (3, 2), (5, 0)},
    2: {(0, 4), (1, 3), (3, 1), (4, 0)},
    3: {(4, 5), (5, 4)},
    4: {(3, 5), (5, 3)},
    5: {(3, 4), (4, 3)},
}


def test_block_layout():
    assert N_BLOCKS == 15
    assert (CORIOLIS_BLOCKS, LINEAR_DAMPING_BLOCK) == (slice(0, 6), 6)
    assert (QUADRATIC_DAMPING_BLOCKS, RESTORING_BLOCKS) == (slice(7, 13), slice(13, 15))


@pytest.mark.parametrize("i", range(6))
def test_coriolis_masks_exact_positions(i):
    S = coriolis_structures()[i]
    positions = {(int(r), int(c)) for r, c in zip(*np.nonzero(S))}
    assert positions == MASK_POSITIONS[i]
    assert len(positions) == (4 if i < 3 else 2)
    np.testing.assert_array_equal(S[S != 0], 1.0)
    np.testing.assert_array_equal(MASKS[i], S)


def test_other_masks_are_all_ones():
    np.testing.assert_array_equal(MASKS[6:], np.ones((9, 6, 6)))
    assert MASKS.shape == (15, 6, 6)


def test_masks_are_the_structure_of_dC_dnu_i():
    for i in range(6):
        e = np.zeros(6)
        e[i] = 1.0
        C_i = oracle_C(e)  # C is linear in nu
        np.testing.assert_array_equal(MASKS[i], (C_i != 0).astype(float))


@pytest.mark.parametrize("eta, nu", STATES)
def test_gravity_regressors(eta, nu):
    g1, g2 = gravity_regressors(eta)
    e1, e2 = oracle_g1_g2(eta)
    np.testing.assert_allclose(g1, e1, atol=1e-15)
    np.testing.assert_allclose(g2, e2, atol=1e-15)


@pytest.mark.parametrize("eta, nu", STATES)
def test_regressor_vector_rows_in_order(eta, nu):
    x = regressor_vectors(eta, nu)
    assert x.shape == (15, 6)
    g1, g2 = oracle_g1_g2(eta)
    for i in range(6):
        np.testing.assert_allclose(x[i], nu[i] * nu, rtol=1e-15)
        np.testing.assert_allclose(x[7 + i], abs(nu[i]) * nu, rtol=1e-15)
    np.testing.assert_array_equal(x[6], nu)
    np.testing.assert_allclose(x[13], g1, atol=1e-15)
    np.testing.assert_allclose(x[14], g2, atol=1e-15)


def test_true_blocks_of_the_case_study():
    U = true_blocks(M_DIAG, D_L, D_Q, B1, B2)
    assert U.shape == (15, 6, 6)
    # Coriolis blocks: C(nu) = sum_i nu_i U*_i exactly (C is linear in nu).
    for _ in range(5):
        nu = RNG.uniform(-2.0, 2.0, 6)
        np.testing.assert_allclose(np.tensordot(nu, U[:6], axes=1), oracle_C(nu), atol=1e-12)
    for i in range(6):
        e = np.zeros(6)
        e[i] = 1.0
        np.testing.assert_allclose(U[i], oracle_C(e), atol=1e-14)
    np.testing.assert_array_equal(U[6], D_L)
    np.testing.assert_array_equal(U[7:13], D_Q)
    np.testing.assert_array_equal(U[13], B1)
    np.testing.assert_array_equal(U[14], B2)


@pytest.mark.parametrize("eta, nu", STATES)
def test_phi_of_true_blocks_is_minus_p(eta, nu):
    U = true_blocks(M_DIAG, D_L, D_Q, B1, B2)
    np.testing.assert_allclose(phi(U, regressor_vectors(eta, nu)), oracle_minus_p(eta, nu),
                               rtol=1e-12, atol=1e-11)


@pytest.mark.parametrize("eta, nu", STATES[:8])
def test_phi_of_the_plant_blocks_is_minus_p(eta, nu):
    # The plant's own case-study matrices, through true_blocks, against the test's model.
    rigid = RigidBody.from_params(VehicleParams())
    U = true_blocks(rigid.M_diag, rigid.D_l, rigid.D_q, rigid.B1, rigid.B2)
    expected = oracle_minus_p(eta, nu)
    np.testing.assert_allclose(phi(U, regressor_vectors(eta, nu)), expected,
                               rtol=1e-12, atol=1e-11)
    np.testing.assert_allclose(-rigid.p(eta, nu), expected, rtol=1e-12, atol=1e-11)


def test_phi_with_general_restoring_blocks():
    b1 = RNG.uniform(-50, 50, (6, 6))
    b2 = RNG.uniform(-50, 50, (6, 6))
    eta, nu = random_state()
    U = true_blocks(M_DIAG, D_L, D_Q, b1, b2)
    np.testing.assert_allclose(phi(U, regressor_vectors(eta, nu)),
                               oracle_minus_p(eta, nu, b1=b1, b2=b2), rtol=1e-12, atol=1e-10)


def test_phi_masks_coriolis_blocks_only():
    # Full (unmasked) junk in the Coriolis blocks off the structure does not enter phi;
    # everything in the other blocks does.
    eta, nu = random_state()
    x = regressor_vectors(eta, nu)
    U = np.zeros((15, 6, 6))
    U[:6] = RNG.uniform(-1, 1, (6, 6, 6)) * (1.0 - MASKS[:6])
    np.testing.assert_allclose(phi(U, x), 0.0, atol=1e-15)
    for k in range(6, 15):
        U = np.zeros((15, 6, 6))
        U[k] = RNG.uniform(-1, 1, (6, 6))
        np.testing.assert_allclose(phi(U, x), U[k] @ x[k], rtol=1e-13, atol=1e-15)


def test_phi_gradient_by_finite_differences():
    eta, nu = random_state()
    x = regressor_vectors(eta, nu)
    w = RNG.uniform(-1, 1, 6)
    U = RNG.uniform(-1, 1, (15, 6, 6))
    grad = phi_gradient(w, x)
    eps = 1e-6
    for k, i, j in [(0, 1, 5), (2, 3, 1), (5, 3, 4), (6, 2, 2), (7, 4, 0), (13, 1, 1),
                    (14, 4, 3), (0, 0, 0), (3, 0, 0)]:
        dU = np.zeros_like(U)
        dU[k, i, j] = eps
        fd = (w @ phi(U + dU, x) - w @ phi(U - dU, x)) / (2 * eps)
        assert grad[k, i, j] == pytest.approx(fd, abs=1e-8)
