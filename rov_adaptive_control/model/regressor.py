"""The linear-in-parameters model phi(U; eta, nu) shared by DAC and DAAC.

phi(U) = sum_i (U_(1+i) o nu_i S_i) nu + U_7 nu + sum_i U_(8+i) |nu_i| nu + U_14 g1 + U_15 g2

(the note, 'The regressor', after paper eqs. (4)-(6) and (24)). With the 15 blocks stacked
as U (15, 6, 6), block k (0-based) enters as (U_k o MASKS[k]) x_k with the regressor
vectors x (15, 6) of `regressor_vectors`, so phi = sum_k (U_k o MASKS[k]) x_k. Only the
Coriolis blocks are masked: (U o nu_i S_i) nu = (U o S_i)(nu_i nu).
"""
import numpy as np

from rov_adaptive_control.model.kinematics import skew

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
    """S_i (6, 6, 6): the 0/1 structure of C_i = dC/dnu_i for diagonal M (the note).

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


def _gravity_trig(eta) -> list:
    """[s(theta), c(theta)s(phi), c(theta)c(phi)], the nonzero half of g1 and of g2."""
    phi, theta = float(eta[3]), float(eta[4])
    cth = np.cos(theta)
    return [np.sin(theta), cth * np.sin(phi), cth * np.cos(phi)]


def gravity_regressors(eta: np.ndarray) -> tuple:
    """g1, g2 (6,): [s(theta), c(theta)s(phi), c(theta)c(phi)] in rows 0-2, resp. 3-5, eq. (6)."""
    trig = _gravity_trig(eta)
    return np.array(trig + [0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0] + trig)


def regressor_vectors(eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """x (15, 6): nu_i nu (i = 0..5), nu, |nu_i| nu (i = 0..5), g1, g2.

    eta : (6,) NED pose, m and rad; nu : (6,) body velocity, m/s and rad/s, FRD.
    """
    x = np.zeros((N_BLOCKS, 6))
    np.multiply(nu[:, None], nu, out=x[CORIOLIS_BLOCKS])
    x[LINEAR_DAMPING_BLOCK] = nu
    np.multiply(np.abs(nu)[:, None], nu, out=x[QUADRATIC_DAMPING_BLOCKS])
    trig = _gravity_trig(eta)
    x[13, :3] = trig
    x[14, 3:] = trig
    return x


def phi(U: np.ndarray, x: np.ndarray) -> np.ndarray:
    """phi(U; eta, nu) (6,), N and N m: U (15, 6, 6), x (15, 6) from regressor_vectors."""
    return np.einsum("kij,kj->i", U * MASKS, x)


def phi_gradient(w: np.ndarray, x: np.ndarray) -> np.ndarray:
    """d(w^T phi(U))/dU (15, 6, 6) = MASKS o (w x_k^T) for each block k; w (6,)."""
    return MASKS * (w[None, :, None] * x[:, None, :])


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

