"""Validated, frozen gain sets of the two designs.

K_p, K_v and M_lower are stored as (6, 6) matrices; a 6-vector means a diagonal matrix.
Gamma is stored as (n_blocks, 6, 6): Gamma_i of the adaptive law of block U_(i+1).
"""
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.model.regressor import N_BLOCKS

TAU2_RULES = ("paper", "vertex")
DAC_BLOCKS = N_BLOCKS
DAAC_BLOCKS = N_BLOCKS + 1  # U_16 estimates M


def gain_matrix(value, name: str) -> np.ndarray:
    """A 6-vector (diagonal) or a (6, 6) matrix as a finite, symmetric (6, 6) array."""
    arr = np.array(value, dtype=float)
    if arr.shape == (6,):
        arr = np.diag(arr)
    if arr.shape != (6, 6):
        raise ValueError(f"{name} must be a 6-vector or a 6x6 matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(arr).max())):
        raise ValueError(f"{name} must be symmetric, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def adaptation_gains(value, n_blocks: int) -> np.ndarray:
    """Gamma (n_blocks, 6, 6) from a scalar (alpha I for all), n_blocks scalars (alpha_i I)
    or an (n_blocks, 6, 6) array."""
    arr = np.array(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n_blocks, float(arr))
    if arr.shape == (n_blocks,):
        arr = arr[:, None, None] * np.eye(6)[None]
    if arr.shape != (n_blocks, 6, 6):
        raise ValueError(f"Gamma must be a scalar, {n_blocks} scalars or ({n_blocks}, 6, 6), "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"Gamma must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _min_eig(matrix: np.ndarray) -> float:
    return float(np.linalg.eigvalsh(matrix).min())


@dataclass(frozen=True, eq=False)
class AdaptiveGains:
    """Gains of either design, at sampling period h_s.

    K_p : (6, 6) 1/s; K_v : (6, 6) N s/m and N m s/rad; M_lower : (6, 6) lower bound of M,
    kg and kg m^2; Gamma : (n_blocks, 6, 6); tau2_rule : "paper" (eq. (32), else (46)) or
    "vertex" (always (46)). Build with `make_gains` so that vectors become matrices.
    """
    h_s: float
    K_p: np.ndarray
    K_v: np.ndarray
    M_lower: np.ndarray
    Gamma: np.ndarray
    tau2_rule: str = "paper"

    @property
    def n_blocks(self) -> int:
        return self.Gamma.shape[0]

    def validate(self) -> None:
        """Structural checks every design needs: shapes, symmetry, K >= 0, M_lower > 0."""
        if not np.isfinite(self.h_s) or self.h_s <= 0.0:
            raise ValueError(f"h_s must be finite and > 0, got {self.h_s!r}")
        for name in ("K_p", "K_v", "M_lower"):
            gain_matrix(getattr(self, name), name)
        if _min_eig(self.K_p) < 0.0:
            raise ValueError(f"K_p must be >= 0 (K_p = K_p^T >= 0, eq. (20)); "
                             f"min eigenvalue {_min_eig(self.K_p):g}")
        if _min_eig(self.K_v) < 0.0:
            raise ValueError(f"K_v must be >= 0 (K_v = K_v^T >= 0, eq. (23)); "
                             f"min eigenvalue {_min_eig(self.K_v):g}")
        if _min_eig(self.M_lower) <= 0.0:
            raise ValueError(f"M_lower must be positive definite; "
                             f"min eigenvalue {_min_eig(self.M_lower):g}")
        adaptation_gains(self.Gamma, self.n_blocks)
        for i, gamma_i in enumerate(self.Gamma):
            if not np.allclose(gamma_i, gamma_i.T) or _min_eig(gamma_i) < 0.0:
                raise ValueError(f"Gamma_{i + 1} must be symmetric >= 0 (eq. (33)), "
                                 f"got {gamma_i.tolist()}")
        if self.tau2_rule not in TAU2_RULES:
            raise ValueError(f"tau2_rule must be one of {TAU2_RULES}, got {self.tau2_rule!r}")

    def sampling_condition_violations(self) -> list:
        """Which of the DAC stability conditions (42)-(43) these gains break, as messages."""
        bound = 2.0 / self.h_s
        out = []
        kp_max = float(np.linalg.eigvalsh(self.K_p).max())
        if kp_max >= bound:
            out.append(f"(42) 2/h I > K_p: max eigenvalue of K_p is {kp_max:g}, "
                       f"not below 2/h = {bound:g} 1/s (h = {self.h_s:g} s)")
        margin = _min_eig(bound * self.M_lower - self.K_v)
        if margin <= 0.0:
            out.append(f"(43) (2/h) M_lower > K_v: min eigenvalue of (2/h) M_lower - K_v is "
                       f"{margin:g}, not positive (h = {self.h_s:g} s)")
        return out

    def validate_sampling_conditions(self) -> None:
        """Raise ValueError naming (42) or (43) when the gains break them for h_s."""
        violations = self.sampling_condition_violations()
        if violations:
            raise ValueError("; ".join(violations))


def make_gains(h_s: float, K_p, K_v, M_lower, Gamma, n_blocks: int,
               tau2_rule: str = "paper") -> AdaptiveGains:
    """AdaptiveGains from vectors or matrices, validated structurally (not against (42)-(43))."""
    gains = AdaptiveGains(float(h_s), gain_matrix(K_p, "K_p"), gain_matrix(K_v, "K_v"),
                          gain_matrix(M_lower, "M_lower"), adaptation_gains(Gamma, n_blocks),
                          tau2_rule)
    gains.validate()
    return gains


def paper_gains(h_s: float, M_lower, n_blocks: int, gamma: float = 1.0,
                tau2_rule: str = "paper") -> AdaptiveGains:
    """The case study's choice scaled to h: K_p = I/h, K_v = M_lower/h, Gamma_i = gamma I."""
    M_lower = gain_matrix(M_lower, "M_lower")
    return make_gains(h_s, np.full(6, 1.0 / h_s), M_lower / h_s, M_lower, gamma, n_blocks,
                      tau2_rule)
