"""Paths parameterised by planar arc length and travelled with the mission's speed law."""
import abc
import math

import numpy as np

from rov_adaptive_control.sim.reference.base import ReferencePath, check_spacing
from rov_adaptive_control.sim.reference.timing import (
    ramp_distance, ramp_distance_many, ramp_speed, ramp_speed_many)


class RampedPath(ReferencePath):
    """eta_r(t) = pose(s(t)) with s(t) of timing.ramp_distance: at rest at t = 0, speed U_mps
    after T_r_s (the speed law of docs/equations.md §3). Subclasses give the geometry,
    _pose_at(s) and its array form _poses_at, and polyline_length_m; their params carry U_mps
    and T_r_s."""

    @abc.abstractmethod
    def _pose_at(self, s_m: float) -> tuple:
        """eta_r (6,) and d eta_r / ds (6,) at planar distance s_m >= 0 (m, rad, per m)."""

    @abc.abstractmethod
    def _poses_at(self, s_m: np.ndarray) -> tuple:
        """eta_r (N, 6) and d eta_r / ds (N, 6) at the distances s_m (N,): row n equal to
        _pose_at(s_m[n]) bit for bit."""

    @property
    @abc.abstractmethod
    def polyline_length_m(self) -> float:
        """Planar length (m) that polyline draws: one lap or one turn."""

    def _pose_and_rate(self, t_s: float) -> tuple:
        # Chain rule: d eta/dt = d eta/ds * ds/dt.
        p = self.params
        eta, d_eta = self._pose_at(ramp_distance(t_s, p.U_mps, p.T_r_s))
        return eta, d_eta * ramp_speed(t_s, p.U_mps, p.T_r_s)

    def _poses_and_rates(self, t_s: np.ndarray) -> tuple:
        p = self.params
        eta, d_eta = self._poses_at(ramp_distance_many(t_s, p.U_mps, p.T_r_s))
        return eta, d_eta * ramp_speed_many(t_s, p.U_mps, p.T_r_s)[:, None]

    def polyline(self, ds_m: float) -> np.ndarray:
        """eta_r (N, 6), NED, over polyline_length_m at equal planar steps <= ds_m (m); the
        last row is the end of that length."""
        check_spacing(ds_m)
        n = math.ceil(self.polyline_length_m / ds_m) + 1
        return np.array([self._pose_at(s)[0]
                         for s in np.linspace(0.0, self.polyline_length_m, n)])
