"""The linear-in-parameters model phi(U; eta, nu) shared by DAC and DAAC.

phi(U) = sum_i (U_(1+i) o nu_i S_i) nu + U_7 nu + sum_i U_(8+i) |nu_i| nu + U_14 g1 + U_15 g2

(paper eqs. (4)-(6) and (24), restoring signs as docs/equations.md, D3, corrects them).
With the 15 blocks stacked as U (15, 6, 6), block k (0-based) enters as (U_k o MASKS[k]) x_k
with the regressor vectors x (15, 6) of `regressor_vectors`, so phi = sum_k (U_k o MASKS[k])
x_k. Only the Coriolis blocks are masked: (U o nu_i S_i) nu = (U o S_i)(nu_i nu).

The regressor vectors, phi and its gradient are kernels (rov_adaptive_control.compilation):
the control laws call them inside their compiled steps.
"""
import numpy as np

from rov_adaptive_control.compilation import kernel
from rov_adaptive_control.model.kinematics import skew, trig
from rov_adaptive_control.products import masked_block_matvec_sum, masked_block_outer, outer

N_BLOCKS = 15
CORIOLIS_BLOCKS = slice(0, 6)
LINEAR_DAMPING_BLOCK = 6
QUADRATIC_DAMPING_BLOCKS = slice(7, 13)
RESTORING_BLOCKS = slice(13, 15)
BLOCK_NAMES = tuple(f"U_{k + 1}" for k in range(N_BLOCKS))


def _skew_structure(i: int) -> np.ndarray:
    """0/1 structure (3, 3) of S(e_i)."""
    return np.abs(skew(np.eye(3)[i]))


def coriolis_structures() -> np.ndarray:
    """S_i (6, 6, 6): the 0/1 structure of C_i = dC/dnu_i for diagonal M, eq. (4).

    S_i has 4 nonzero entries for i = 0, 1, 2 and 2 for i = 3, 4, 5.
    """
    out = np.zeros((6, 6, 6))
    for i in range(3):
        s = _skew_structure(i)
        out[i, :3, 3:] = s
        out[i, 3:, :3] = s
        out[i + 3, 3:, 3:] = s
    return out


def block_masks() -> np.ndarray:
    """MASKS (15, 6, 6): S_i for the Coriolis blocks, all ones for the others."""
    masks = np.ones((N_BLOCKS, 6, 6))
    masks[CORIOLIS_BLOCKS] = coriolis_structures()
    masks.setflags(write=False)
    return masks


MASKS = block_masks()


def write_gravity_regressors(eta, out) -> None:
    """g1, g2 of eq. (6) into the rows out[0] and out[1] (2, 6): [s(theta), c(theta)s(phi),
    c(theta)c(phi)] in columns 0-2 of g1 and 3-5 of g2, zeros elsewhere.

    eta : (6,) NED pose, m and rad. A kernel; NaN for a non-finite phi or theta.
    """
    cphi, sphi, cth, sth, _, _ = trig(float(eta[3]), float(eta[4]), 0.0)
    out[0:2, :] = 0.0
    out[0, 0], out[0, 1], out[0, 2] = sth, cth * sphi, cth * cphi
    out[1, 3], out[1, 4], out[1, 5] = sth, cth * sphi, cth * cphi


def gravity_regressors(eta: np.ndarray) -> tuple:
    """(g1, g2) (6,) each, eq. (6); eta : (6,) NED pose, m and rad."""
    out = np.empty((2, 6))
    write_gravity_regressors(np.asarray(eta, dtype=float), out)
    return out[0], out[1]


def write_regressor_vectors(eta, nu, x) -> None:
    """The regressor vectors of phi into the rows 0-14 of x (>= 15, 6): nu_i nu (i = 0..5),
    nu, |nu_i| nu (i = 0..5), g1, g2. A kernel.

    eta : (6,) NED pose, m and rad; nu : (6,) body velocity, m/s and rad/s, FRD.
    """
    # Row ranges as CORIOLIS_BLOCKS, LINEAR_DAMPING_BLOCK, QUADRATIC_DAMPING_BLOCKS and
    # RESTORING_BLOCKS (literal here: numba takes no slice objects from globals).
    x[0:6] = outer(nu, nu)
    x[6] = nu
    x[7:13] = outer(np.abs(nu), nu)
    write_gravity_regressors(eta, x[13:15])


def regressor_vectors(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """x (15, 6) of write_regressor_vectors, from eta (6,) and nu (6,)."""
    x = np.empty((N_BLOCKS, 6))
    write_regressor_vectors(np.asarray(eta, dtype=float), np.asarray(nu, dtype=float), x)
    return x


def phi(U, x):
    """phi(U; eta, nu) (6,), N and N m, eq. (24): sum_k (U_k o MASKS_k) x_k over the 15
    regressor blocks. U : (>= 15, 6, 6) (a 16th block, DAAC's U_16, is not read); x : (>= 15,
    6) from write_regressor_vectors. A kernel.
    """
    return masked_block_matvec_sum(U, MASKS, x)


def phi_gradient(w, x):
    """d(w^T phi(U))/dU (15, 6, 6) = MASKS_k o (w x_k^T) for each block k; w (6,), x (>= 15,
    6). A kernel."""
    return masked_block_outer(MASKS, w, x)


write_gravity_regressors = kernel(write_gravity_regressors)
write_regressor_vectors = kernel(write_regressor_vectors)
phi = kernel(phi)
phi_gradient = kernel(phi_gradient)


def true_blocks(M_diag, D_l, D_q, B1, B2) -> np.ndarray:
    """U* (15, 6, 6) for which phi(U*) = C(nu) nu + D(|nu|) nu + g_F(eta) = -p, eqs. (27)-(29).

    M_diag (6,) diagonal of M_b + M_a; D_l (6, 6); D_q (6, 6, 6) with D_q[i] the |nu_i| block;
    B1, B2 (6, 6) with g_F = B1 g1 + B2 g2. U*_(1+i) = C_i = dC/dnu_i.
    """
    U = np.zeros((N_BLOCKS, 6, 6))
    for i in range(3):
        # C = [[0, -S(a)], [-S(a), -S(b)]], a = M_t nu_t, b = M_r nu_r: dC/dnu_i = -M_ii S(e_i).
        S_e = skew(np.eye(3)[i])
        U[i, :3, 3:] = -M_diag[i] * S_e
        U[i, 3:, :3] = -M_diag[i] * S_e
        U[i + 3, 3:, 3:] = -M_diag[i + 3] * S_e
    U[LINEAR_DAMPING_BLOCK] = D_l
    U[QUADRATIC_DAMPING_BLOCKS] = D_q
    U[13], U[14] = B1, B2
    return U

