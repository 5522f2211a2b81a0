"""The interface shared by all reference paths, and their parameter checks."""
import abc
import math
import numbers
from dataclasses import dataclass

import numpy as np

from rov_adaptive_control.model.kinematics import (
    GimbalLockError, J_inv, body_velocities, gimbal_locked)


def scalar_map(function, x: np.ndarray) -> np.ndarray:
    """function (float -> float) at every element of x, as an array of x's shape.

    On Python floats, so that math's libm calls are the ones the scalar code makes:
    numpy's SIMD loops for sin, cos and power may round differently in the last bit
    (power does on AVX-512 CPUs).
    """
    x = np.asarray(x, dtype=float)
    return np.array(list(map(function, x.ravel().tolist())), dtype=float).reshape(x.shape)


@dataclass(frozen=True)
class ReferenceSample:
    """The reference at time t_s (s).

    eta_r : (6,) pose [x, y, z, phi, theta, psi], earth frame NED, m and rad; psi unwrapped.
    eta_r_dot : (6,) d eta_r / dt, NED, m/s and rad/s (Euler-angle rates).
    v_r : (6,) body velocity J(eta_r)^-1 eta_r_dot, FRD, m/s and rad/s.
    The arrays are read-only so that a sample can be shared safely.
    """
    t_s: float
    eta_r: np.ndarray
    eta_r_dot: np.ndarray
    v_r: np.ndarray

    def __post_init__(self):
        for name in ("eta_r", "eta_r_dot", "v_r"):
            getattr(self, name).setflags(write=False)

    @classmethod
    def of_read_only(cls, t_s: float, eta_r, eta_r_dot, v_r) -> "ReferenceSample":
        """The sample of arrays that are read-only already (rows of a ReferenceTable): the
        same object as the constructor's, without __post_init__ setting their flags again
        (a simulation takes one per sample, where that was a twentieth of its time)."""
        sample = object.__new__(cls)
        sample.__dict__.update(t_s=t_s, eta_r=eta_r, eta_r_dot=eta_r_dot, v_r=v_r)
        return sample


@dataclass(frozen=True)
class ReferenceTable:
    """ReferencePath.sample at each of the times t_s (N,), s, as read-only arrays.

    eta_r, eta_r_dot, v_r : (N, 6), rows as in ReferenceSample. A run's whole reference,
    computed at once instead of sample by sample.
    """
    t_s: np.ndarray
    eta_r: np.ndarray
    eta_r_dot: np.ndarray
    v_r: np.ndarray

    def __post_init__(self):
        for name in ("t_s", "eta_r", "eta_r_dot", "v_r"):
            getattr(self, name).setflags(write=False)

    def __len__(self) -> int:
        return self.t_s.shape[0]

    def sample(self, n: int) -> ReferenceSample:
        """Row n as the ReferenceSample that ReferencePath.sample(t_s[n]) returns."""
        return ReferenceSample.of_read_only(
            float(self.t_s[n]), self.eta_r[n], self.eta_r_dot[n], self.v_r[n])


class ReferencePath(abc.ABC):
    """A reference eta_r(t) with analytic eta_r_dot(t); t in s from the start of the run."""

    def sample(self, t_s: float) -> ReferenceSample:
        """The reference at t_s (s), with v_r = J(eta_r)^-1 eta_r_dot.

        See docs/equations.md §3, The paper mission (reference rates). Raises
        kinematics.GimbalLockError if theta_r is near +-pi/2 (no path here does that).
        """
        eta_r, eta_r_dot = self._pose_and_rate(float(t_s))
        return ReferenceSample(float(t_s), eta_r, eta_r_dot, J_inv(eta_r) @ eta_r_dot)

    def sample_many(self, t_s) -> ReferenceTable:
        """sample at each of the times t_s (N,), s: the same numbers, element for element.

        Raises kinematics.GimbalLockError if theta_r is near +-pi/2 at any of the times.
        """
        t_s = np.array(t_s, dtype=float).reshape(-1)
        eta_r, eta_r_dot = self._poses_and_rates(t_s)
        locked = gimbal_locked(eta_r[:, 4])
        if np.any(locked):
            raise GimbalLockError(f"theta_r is within the gimbal-lock margin of +-pi/2 at "
                                  f"t = {float(t_s[locked][0])!r} s")
        return ReferenceTable(t_s, eta_r, eta_r_dot, body_velocities(eta_r, eta_r_dot))

    @abc.abstractmethod
    def _pose_and_rate(self, t_s: float) -> tuple:
        """eta_r (6,) and eta_r_dot (6,) at t_s, NED, m, rad, m/s, rad/s."""

    @abc.abstractmethod
    def _poses_and_rates(self, t_s: np.ndarray) -> tuple:
        """eta_r (N, 6) and eta_r_dot (N, 6) at the times t_s (N,): row n equal to
        _pose_and_rate(t_s[n]) bit for bit."""

    @property
    def mass_event_times_s(self) -> tuple:
        """Times (s) of the payload mass steps this path is designed for; none by default."""
        return ()

    @abc.abstractmethod
    def polyline(self, ds_m: float) -> np.ndarray:
        """eta_r (N, 6), NED, at steps of at most ds_m (m) along the path; one lap if periodic.

        For drawing (e.g. as a nav_msgs/Path); each path says how it measures the step.
        """


def require(owner, field: str, ok: bool, rule: str) -> None:
    """Raise ValueError 'Owner.field must <rule>, got <value>' unless ok."""
    if not ok:
        raise ValueError(
            f"{type(owner).__name__}.{field} must {rule}, got {getattr(owner, field)!r}")


def is_finite_number(value) -> bool:
    """True for a finite real scalar (bool excluded)."""
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(value))


def require_finite(owner, *fields: str) -> None:
    """Each named field must be a finite real number."""
    for field in fields:
        require(owner, field, is_finite_number(getattr(owner, field)), "be a finite number")


def require_positive(owner, *fields: str) -> None:
    """Each named field must be a finite number > 0."""
    for field in fields:
        value = getattr(owner, field)
        require(owner, field, is_finite_number(value) and value > 0.0, "be finite and > 0")


def require_nonnegative(owner, *fields: str) -> None:
    """Each named field must be a finite number >= 0."""
    for field in fields:
        value = getattr(owner, field)
        require(owner, field, is_finite_number(value) and value >= 0.0, "be finite and >= 0")


def check_spacing(ds_m: float) -> None:
    """polyline spacing ds_m (m) must be finite and > 0."""
    if not (is_finite_number(ds_m) and ds_m > 0.0):
        raise ValueError(f"ds_m must be finite and > 0, got {ds_m!r}")
