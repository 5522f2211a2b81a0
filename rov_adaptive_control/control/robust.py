"""Standard robust-adaptive modifications of the estimate update (numpy only).

The paper's laws (33)-(34) and (52) are pure gradient laws: under measurement noise and
unmodelled dynamics nothing stops the estimates U_i from drifting (parameter drift, Ioannou
& Sun, 'Robust Adaptive Control', ch. 8). Three textbook remedies, each off by default, so that
the default is exactly the paper's law:

* projection: after the update each masked block is projected onto the Frobenius ball
  ||U_i - U_i(0)||_F <= projection_bound. The ball is centred on the initial estimate, not on
  zero, because DAAC starts U_16 at M_lower (a ball around zero smaller than ||M_lower|| would
  pull the mass estimate away from a valid value at the first sample).
* sigma-modification (leakage): U <- U_gradient - h sigma (U_n - U(0)), a first-order pull at
  rate sigma (1/s) towards the initial estimate, for the same reason as above.
* dead zone: no update at all (estimates frozen) while the tracking error |nu~_n| is below
  dead_zone, so that noise alone cannot integrate into the estimates.

The units of the blocks differ (kg, N s/m, N, ...), so projection_bound is a plain number in
the units of the blocks' entries; a single bound is the usual simple choice.
"""
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class RobustAdaptation:
    """projection_bound : Frobenius-norm radius of ||U_i - U_i(0)||_F per block (None = off).
    sigma : leakage rate, 1/s (0 = off); needs h sigma < 1 at the running h.
    dead_zone : threshold on |nu~_n| (mixed m/s and rad/s, the norm of the 6-vector) below
    which the estimates are not updated (0 = off)."""
    projection_bound: Optional[float] = None
    sigma: float = 0.0
    dead_zone: float = 0.0

    def validate(self, h_s: float = None) -> None:
        """ValueError naming the field and value; with h_s also checks h sigma < 1."""
        if self.projection_bound is not None and not (
                isinstance(self.projection_bound, (int, float))
                and math.isfinite(self.projection_bound) and self.projection_bound > 0.0):
            raise ValueError("RobustAdaptation.projection_bound must be None or finite and "
                             f"> 0, got {self.projection_bound!r}")
        for name in ("sigma", "dead_zone"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"RobustAdaptation.{name} must be finite and >= 0, "
                                 f"got {value!r}")
        if h_s is not None and self.sigma * h_s >= 1.0:
            raise ValueError(f"RobustAdaptation.sigma = {self.sigma!r} 1/s needs h sigma < 1 "
                             f"(h = {h_s!r} s): the leakage would overshoot")

    @property
    def active(self) -> bool:
        return self.projection_bound is not None or self.sigma > 0.0 or self.dead_zone > 0.0

    @property
    def label(self) -> str:
        """A short name: none, projection, sigma, dead_zone or their '+'-joined combination."""
        parts = [name for name, on in (("projection", self.projection_bound is not None),
                                       ("sigma", self.sigma > 0.0),
                                       ("dead_zone", self.dead_zone > 0.0)) if on]
        return "+".join(parts) or "none"

    def apply(self, U_before: np.ndarray, U_gradient: np.ndarray, U_initial: np.ndarray,
              masks: np.ndarray, nu_err, h_s: float) -> np.ndarray:
        """The modified U_(n+1) (n_blocks, 6, 6).

        U_before : U_n; U_gradient : U_n after the paper's gradient step (masked);
        U_initial : U(0); masks : the known structure (n_blocks, 6, 6); nu_err : nu~_n (6,)
        or None (no dead zone test); h_s : sampling period, s.
        """
        if self.dead_zone > 0.0 and nu_err is not None and \
                float(np.linalg.norm(nu_err)) < self.dead_zone:
            return U_before
        U = U_gradient
        if self.sigma > 0.0:
            U = U - (h_s * self.sigma) * (U_before - U_initial) * masks
        if self.projection_bound is not None:
            deviation = U - U_initial * masks
            norms = np.sqrt(np.einsum("kij,kij->k", deviation, deviation))
            over = norms > self.projection_bound
            if np.any(over):
                shrink = np.ones_like(norms)
                shrink[over] = self.projection_bound / norms[over]
                U = U_initial * masks + deviation * shrink[:, None, None]
        return U


NO_ROBUST = RobustAdaptation()
